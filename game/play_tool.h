// play_tool.h - play mode: gestures on the world command the crowd. While a gesture is drawn
// the partial gesture is queried and the predicted motion previewed (each group's Gaussian as
// ellipses along its future path); on release the answer is shown (label and confidence, or
// "unknown gesture" and the crowd does not move) and the crowd executes in the next frame.
// Sub-group control: a gesture starting on a squad commands that squad alone; one enclosing
// several squads commands them together; otherwise the whole crowd.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "capture.h"
#include "control/query.h"
#include "examples.h"
#include "renderer.h"
#include "world.h"

namespace game {

/// What happened to one gesture (the report and the panels show these).
struct GestureLogEntry {
  int frame_end = 0;              ///< frame in which the gesture ended
  int frame_command = -1;         ///< frame in which the crowd was commanded (-1 = never)
  int frame_shown = -1;           ///< first frame that drew positions stepped under the command
  double t_start = 0, t_end = 0;  ///< game time, s
  int fingers = 0;                ///< tracks in the gesture
  std::vector<int> squads;        ///< squads commanded (empty = whole crowd)
  int agents = 0;
  std::string status;  ///< "accepted", "unknown", or "error"
  /// The query's answer as the store gave it (default-constructed on "error"), without its
  /// motion: that goes to the crowd as the command; the log keeps what was decided.
  control::QueryAnswer answer;
  std::string message;  ///< error text or note
  int groups = 0;       ///< groups of the executed motion
  /// The command's route per motion group (sim::CrowdSim::last_routes after it): the way
  /// each group takes on the navigation mesh and the note for the player when the
  /// destination was moved or cannot be reached.
  std::vector<sim::GroupRouteInfo> routes;
  /// The commanded agents' frame when the gesture started (when it ended, for squads it
  /// encloses), world metres: with gestures far
  /// enough apart, the next gesture's is where this one left the crowd.
  sim::CrowdFrame crowd_start;
};

class PlayTool {
 public:
  PlayTool(World* world, ExampleStore* store, const Camera* cam);
  GestureCapture& capture() { return capture_; }

  /// After input: finishes gestures (queries them) and refreshes the live preview.
  void update(double t, int frame);
  /// Drops the gesture in progress, finished-but-unanswered gestures and a pending command
  /// (scene change: agent indices are no longer valid).
  void reset();
  /// Before the sim step: executes the command of a gesture that ended in an earlier frame.
  void apply_pending(int frame);
  void draw(Renderer& r, double t) const;
  /// The navigation overlay's routes: each commanded group's route (routed: bright; walking
  /// straight: thin) and its formation frame now (the box its agents' targets span, with the
  /// route's direction as its long axis). `targets`: each agent's target, copied with the
  /// positions drawn (the step may be running on the worker meanwhile).
  void draw_routes(Renderer& r, const std::vector<sim::Vec2>& targets) const;
  /// Render phase: frame `frame` draws positions produced by the step of frame `step_frame`;
  /// commands executed at or before that step get `frame_shown = frame` (first time only).
  void mark_shown(int step_frame, int frame);
  /// Banner text of the last answer ("" when none is to be shown at time t), and its colour.
  std::string banner(double t, bool* bad) const;

  const std::vector<GestureLogEntry>& log() const { return log_; }
  const control::QueryAnswer* last_answer() const { return has_last_ ? &last_ : nullptr; }
  double preview_ms() const { return preview_ms_; }
  double answer_ms() const { return answer_ms_; }
  sim::CommandParams& command_params() { return params_; }

 private:
  void finish_gesture(CapturedGesture cg, int frame);
  World* world_;
  ExampleStore* store_;
  const Camera* cam_;
  GestureCapture capture_;
  sim::CommandParams params_;
  // live state of the gesture in progress
  std::vector<int> start_squads_;  // decided at its start ({} = whole crowd)
  std::optional<control::QueryAnswer> preview_;
  sim::CrowdFrame preview_frame_;
  double last_preview_t_ = -1e9;
  double preview_ms_ = 0, answer_ms_ = 0;
  // the last finished gesture
  control::QueryAnswer last_;
  bool has_last_ = false;
  double last_t_ = -1e9;
  sim::CrowdFrame last_frame_;
  struct Pending {
    std::vector<int> agents;
    sim::CrowdMotion motion;
    size_t log_index;
    std::vector<int> squads;
  };
  std::optional<Pending> pending_;
  std::vector<GestureLogEntry> log_;
  /// Each group of the commands still in force: its agents and its route.
  struct RouteShown {
    std::vector<int> agents;
    sim::GroupRouteInfo info;
  };
  std::vector<RouteShown> routes_shown_;
};

/// The player's words for a command's route notes ("" if every group goes where it was sent);
/// `*unreachable` is set when some group cannot get to its destination (another island).
std::string route_notes(const std::vector<sim::GroupRouteInfo>& routes, bool* unreachable);

/// A label in a player's words: "move_ne" -> "move north-east", "split2_x" -> "split in two
/// (east-west)", "expand" -> "spread out"; unknown labels with their underscores as spaces.
std::string label_words(const std::string& label);
/// How sure an accepted answer is, in a player's words, from its calibrated confidence
/// (control::confidence_words: "sure", "likely", "not sure"); "as drawn" for a route;
/// "" for an answer that was not accepted.
std::string certainty_words(const GestureLogEntry& e);

/// Draws a crowd motion's groups (in `frame`) as Gaussian ellipses along their path.
void draw_motion_preview(Renderer& r, const sim::CrowdMotion& m, const sim::CrowdFrame& frame,
                         std::uint8_t alpha);

}  // namespace game
