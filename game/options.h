// options.h - command line of crowdctl-game (CLI11). See docs/game.md.
#pragma once
#include <string>
#include <vector>

#include "control/query.h"

namespace game {

/// The crowd sizes the game accepts (`--agents`, the panel's slider): from a small squad to the
/// 20,000 agents the frame-time benchmark runs.
constexpr int kMinAgents = 20;
constexpr int kMaxAgents = 20000;

struct Options {
  std::string scene = "open_field";  ///< content::scenes() name
  int agents = 0;  ///< crowd size [kMinAgents, kMaxAgents]; 0 (not given) = the scene's default
  std::string db;  ///< example database (SQLite); empty = none (all unknown)
  bool create_db = false;            ///< a missing --db file is created (else an error)
  std::string record;                ///< write this session's touches here (.touch.jsonl)
  std::string replay;                ///< push this recording's events through SDL
  std::string replay_mouse;          ///< "", "left" or "right": replay finger 1 as that button
  double replay_delay = 0.5;         ///< s of game time before the recording's t = 0 [>= 0]
  double replay_dpi = 96;            ///< evemu replays: screen pixels per inch [1, 2000]
  double replay_width_mm = 250;      ///< evemu replays without a resolution: device mm [1, 5000]
  bool headless = false;             ///< no visible window; fixed 1/60 s time step
  int frames = 0;                    ///< stop after this many frames (0 = run until closed)
  std::string screenshot;            ///< PNG written after the last frame
  std::string report;                ///< JSON report written at exit
  std::string demo;                  ///< headless demo: replay shipped sessions, PNGs here
  bool bench = false;                ///< frame-time benchmark at 5,000 and 20,000 agents
  int bench_frames = 300;            ///< frames per benchmark size [>= 10]
  std::string bench_json;            ///< also write the benchmark figures as JSON here
  std::vector<std::string> command;  ///< argv as given (the benchmark record keeps it)
  std::string designer;              ///< start in designer mode under this designer name
  std::string clip;                  ///< designer mode: library clip to show
  bool scene_crowd = false;          ///< designer mode: --scene's crowd performs --clip
  bool autosave = false;             ///< designer mode: save every finished gesture (tests)
  int k = control::QueryParams().k;  ///< neighbours interpolated [1, 64] (control's default)
  /// Unknown-gesture threshold factor [> 0]: control's default (one source of truth,
  /// calibrated by `crowdctl db calibrate`); the panel's slider changes it live.
  double threshold_factor = control::QueryParams().threshold_factor;
  /// Play mode: the start camera's zoom times this, about the crowd's centroid [0.1, 10]
  double zoom = 1.0;
  bool compact = false;  ///< start with the panels collapsed into the strip
  /// Start with the navigation overlay on (N): the mesh, each group's route and its
  /// formation frame (also in --screenshot)
  bool nav_overlay = false;
  /// Headless: end the run after the frame in which the scene's last objective is met
  /// (--frames stays the limit; --screenshot is then taken of the frame after it)
  bool stop_when_won = false;
  unsigned seed = 1;
  int width = 1280, height = 720;  ///< window size, pixels
  bool vsync = true;
  bool sim_thread = true;  ///< crowd step on a worker, overlapped with rendering
};

/// Parses argv; returns false (after printing help or the error) if the program should exit
/// with `*exit_code`.
bool parse_options(int argc, char** argv, Options* out, int* exit_code);

}  // namespace game
