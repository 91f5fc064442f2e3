// app.h - everything the main loop (main.cpp) works on: window, camera, renderer, input,
// replay, recording, the world, the example store and the two tools (play, designer).
#pragma once
#include <SDL.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "designer_tool.h"
#include "examples.h"
#include "input.h"
#include "layout.h"
#include "options.h"
#include "play_tool.h"
#include "renderer.h"
#include "replay.h"
#include "sim_worker.h"
#include "world.h"

namespace game {

enum class Mode { Play, Designer };

/// Milliseconds spent per frame in each phase (main thread). With the threaded sim, `sim` is
/// the main thread's part (waiting for the previous step, the command, the hand-off) and
/// `sim_step` the step itself on the worker, overlapped with `render`.
struct FrameTimes {
  double input = 0, control = 0, sim = 0, render = 0, total = 0, sim_step = 0;
};

/// What an outside harness needs to aim gestures: the camera and, per squad, where it is
/// (the report's `start` and `end`; zones come from the scene).
struct ViewState {
  Camera cam;
  struct Squad {
    int id = 0, agents = 0;
    sim::Vec2 centroid;
    double spread = 0;
    std::vector<sim::Vec2> hull;  ///< convex hull of its agents, world metres
  };
  std::vector<Squad> squads;
};

/// A window ImGui drew in the last frame (window pixels); `input` false for the banner,
/// which lets touches through.
struct PanelRect {
  std::string name;
  PixelRect rect;
  bool input = true;
};

struct App {
  Options opt;
  SDL_Window* window = nullptr;
  SDL_GLContext gl = nullptr;
  std::string video_driver;
  std::string gl_renderer;

  Camera cam;
  Renderer renderer;
  InputMapper input;
  Replayer replay;
  World world;
  ExampleStore store;
  std::unique_ptr<PlayTool> play;
  std::unique_ptr<DesignerTool> designer;
  Mode mode = Mode::Play;

  double clock = 0;  ///< game time, s (fixed 1/60 steps when headless)
  int frame = 0;
  bool quit = false;
  bool paused = false;
  bool show_help = true;
  bool compact_panels = false;  ///< panels collapsed into the strip (F2, or the button)
  /// Navigation overlay (N): the scene's mesh, each group's route and its formation frame.
  bool nav_overlay = false;
  int overlay_mesh_build = -1;  ///< World::nav_builds() when overlay_polys were read
  std::vector<std::vector<sim::Vec2>> overlay_polys;  ///< its polygons, world metres

  // Session recording (--record): every touch of the session, window pixels.
  bool recording = false;
  control::Recording session;

  FrameTimes last, avg;  ///< last frame, and an exponential moving average
  /// Render phase of the last frame, ms: world draw calls (CPU), ImGui (build + draw calls),
  /// GPU wait (glFinish, bench only: llvmpipe rasterises here), swap.
  struct RenderTimes {
    double world = 0, ui = 0, gpu = 0, swap = 0;
  } last_render;
  std::vector<PixelRect> ui_rects;      ///< panels of the last frame
  std::vector<PanelRect> panels_drawn;  ///< every ImGui window of the last frame
  ViewState view_start;                 ///< camera and squads when the session started
  sim::Vec2 centroid_start;
  std::vector<sim::Vec2> positions_start;  ///< every agent when the session started (world)
  int agents_setting = 200;                ///< the crowd-size panel's value
  std::string scene_setting;
  std::string message;         ///< transient status line
  std::string screenshot_now;  ///< if set, written after this frame's drawing
  bool output_failed = false;  ///< an output file could not be written: stop, exit code 1
  bool benchmarking = false;   ///< bench: glFinish in the render phase, no panels moved

  // Frame pipeline: the crowd's step of frame N runs on `sim_worker` while frame N renders
  // the state of step N-1 (a copy, `shown_positions`); frame N+1 waits for it first.
  bool threaded_sim = true;  ///< false: step, then render, on the main thread
  bool step_in_flight = false;
  double step_dt = 0;
  std::atomic<double> step_ms{0};  ///< duration of the last step, ms (written by the worker)
  int last_step_frame = -1;        ///< frame whose step produced world positions
  int shown_step_frame = -1;       ///< frame whose step produced the positions drawn
  std::vector<sim::Vec2> shown_positions;
  std::vector<sim::Vec2> shown_velocities;  ///< with them: the headings drawn when zoomed in
  std::vector<sim::Vec2> shown_targets;     ///< the agents' targets with them (overlay on only)
  /// Each agent's squad with them: the render phase (crowd colours, the panels' squad and agent
  /// counts) reads these copies, never the world, which the worker's step writes meanwhile
  /// (sim::CrowdSim::step rewrites its public arrays, squads() included, and its reordering
  /// reallocates the agents' arrays that num_agents() reads).
  std::vector<int> shown_squads;
  SimWorker sim_worker;  ///< declared after `world`: joined before it is destroyed

  /// Waits for a step in flight and finishes it (objectives). Call before touching the world
  /// outside run_frame (scene load, mode switch, reports).
  void sync_sim();
  /// Mode switch: releases fingers, ends gestures in progress, moves the camera.
  void set_mode(Mode m);
  /// Loads a scene (by name) with n agents and fits the camera to it.
  bool load_scene(const std::string& name, int n);
  /// The panel layout for the window now.
  PanelLayout layout() const {
    return panel_layout(cam.width, cam.height, compact_panels, show_help);
  }
  /// Play mode: fits the camera so the crowd and every objective zone lie in the part of
  /// the window the panels leave free (layout().world), with a margin.
  void fit_camera();
  /// Collapses / expands the panels and refits the camera to the new free area.
  void set_compact(bool compact);
  /// The camera and squads now.
  ViewState view() const;
};

/// Draws every ImGui panel of the current mode (panels.cpp).
void draw_panels(App& app);
/// Draws the world (scene, crowd, tool overlays) with the renderer (main.cpp's render phase).
void draw_world(App& app);

/// The shipped demo sessions: recordings synthesised for a scene's crowd (demo.cpp).
struct DemoShot {
  std::string scene;
  std::string file;        ///< screenshot file name
  control::Recording rec;  ///< touches in window pixels for the scene's default camera
  int frames = 0;          ///< frames to run before the screenshot
};
/// Builds a gesture recording of `kind` (drag_e, drag_n, split, scribble) drawn on
/// the crowd frame `crowd` as seen through `cam`; t in seconds from the recording start.
control::Recording make_gesture(const std::string& kind, const sim::CrowdFrame& crowd,
                                const Camera& cam, double t0);
/// Re-maps a recording so it is drawn on `crowd` in the same crowd-local way as it was drawn
/// on its own meta.crowd, expressed in the pixels of camera `cam` (its mapping becomes cam's).
void retarget_recording(control::Recording* rec, const sim::CrowdFrame& crowd, const Camera& cam);
/// A one-finger drag from the centroid of `crowd` to world point `to` (the lift point), as seen
/// through `cam`, over `dur` seconds from t0 (eased like a hand).
control::Recording make_drag_to(const sim::CrowdFrame& crowd, sim::Vec2 to, const Camera& cam,
                                double t0, double dur = 1.0);

}  // namespace game
