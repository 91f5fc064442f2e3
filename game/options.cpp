// options.cpp - see options.h.
#include "options.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <utility>
#include <vector>

#include "cli_numbers.h"
#include "sim/file_io.h"

namespace game {

bool parse_options(int argc, char** argv, Options* o, int* exit_code) {
  CLI::App app{
      "crowdctl-game: command a crowd by drawing multi-finger gestures (mouse: left = one "
      "finger, right-drag = two mirrored fingers laid along the drag, Shift+click pins a finger). "
      "See docs/game.md."};
  app.add_option("--scene", o->scene,
                 "scene: open_field, canyon, forest, two_gates, u_wall, far_bank");
  app.add_option("--agents", o->agents,
                 "crowd size [" + std::to_string(kMinAgents) + ", " + std::to_string(kMaxAgents) +
                     "]; default: the scene's")
      ->check(cli::Integer(kMinAgents, kMaxAgents));
  o->command.assign(argv, argv + argc);
  app.add_option("--db", o->db, "example database (SQLite; `crowdctl db build --out FILE`)");
  app.add_flag("--create-db", o->create_db,
               "create the --db file if it does not exist (an empty database for designer mode)");
  app.add_option("--record", o->record, "record this session's touches (.touch.jsonl)");
  app.add_option("--replay", o->replay, "replay a touch recording through the SDL event queue")
      ->check(CLI::ExistingFile);
  app.add_option("--replay-mouse", o->replay_mouse,
                 "replay the recording's first finger as this mouse button (tests the emulation)")
      ->check(CLI::IsMember({"left", "right"}));
  app.add_option("--replay-delay", o->replay_delay, "s of game time before the replay starts")
      ->check(cli::Real(0.0, 60.0, "s"));
  app.add_option("--replay-dpi", o->replay_dpi,
                 "evemu replays: screen pixels per inch of the converted recording")
      ->check(cli::Real(1.0, 2000.0))
      ->capture_default_str();
  app.add_option("--replay-device-width-mm", o->replay_width_mm,
                 "evemu replays: touch area width in mm when the device states no resolution")
      ->check(cli::Real(1.0, 5000.0, "mm"))
      ->capture_default_str();
  app.add_flag("--headless", o->headless,
               "no visible window (SDL offscreen driver, else Xvfb); fixed 1/60 s time step");
  app.add_option("--frames", o->frames, "stop after N frames (0 = until closed)")
      ->check(cli::Integer<int>(0));
  app.add_option("--screenshot", o->screenshot, "write a PNG of the last frame");
  app.add_option("--report", o->report,
                 "write a JSON report (centroids, groups, answers to each gesture)");
  app.add_option("--demo", o->demo,
                 "headless demo: replay the shipped sessions and write screenshots to DIR");
  app.add_flag("--bench", o->bench,
               "print FPS and the frame-time breakdown at 5,000 and 20,000 agents (--screenshot "
               "F.png: also F_5000.png, F_20000.png)");
  app.add_option("--bench-frames", o->bench_frames, "frames per benchmark size")
      ->check(cli::Integer(10, 100000));
  app.add_option("--bench-json", o->bench_json, "also write the benchmark figures as JSON");
  app.add_option("--designer", o->designer, "start in designer mode under this designer name");
  app.add_option("--clip", o->clip, "designer mode: the library clip to show");
  app.add_flag("--scene-crowd", o->scene_crowd,
               "designer mode: show the --scene's crowd (its spawn, obstacles, --agents) "
               "performing the --clip's motion instead of the library clip itself");
  app.add_flag("--autosave", o->autosave, "designer mode: save every finished gesture");
  app.add_option("--k", o->k, "neighbours interpolated")
      ->capture_default_str()
      ->check(cli::Integer(1, 64));
  app.add_option("--threshold-factor", o->threshold_factor,
                 "unknown-gesture threshold factor (default: control's QueryParams)")
      ->capture_default_str()
      ->check(cli::Real(0.01, 100.0));
  app.add_option("--seed", o->seed, "crowd spawn seed")->check(cli::Integer<unsigned>());
  app.add_option("--zoom", o->zoom,
                 "play mode: start zoomed by this factor about the crowd's centroid [0.1, 10]")
      ->check(cli::Real(0.1, 10.0));
  app.add_flag("--compact", o->compact, "start with the panels collapsed into a strip (F2)");
  app.add_flag("--nav-overlay", o->nav_overlay,
               "start with the navigation overlay on (N): the mesh, each group's route and "
               "its formation frame; screenshots show it");
  app.add_flag("--stop-when-won", o->stop_when_won,
               "headless: stop after the frame in which the last objective is met (--frames "
               "stays the limit)");
  app.add_option("--width", o->width, "window width")->check(cli::Integer(320, 7680));
  app.add_option("--height", o->height, "window height")->check(cli::Integer(240, 4320));
  std::string sim_thread = "on";
  app.add_option("--sim-thread", sim_thread,
                 "on: the crowd step runs on a worker thread while the previous state renders; "
                 "off: step then render on the main thread")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  bool no_vsync = false;
  app.add_flag("--no-vsync", no_vsync, "do not wait for the display refresh");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    *exit_code = app.exit(e);
    return false;
  }
  // An output never replaces an input (--record F --replay F would truncate the replay).
  const std::vector<std::string> inputs = {o->replay, o->db, o->db.empty() ? "" : o->db + "-wal"};
  using Output = std::pair<std::string, const char*>;
  for (const auto& [out, what] :
       {Output{o->record, "--record"}, Output{o->report, "--report"},
        Output{o->screenshot, "--screenshot"}, Output{o->bench_json, "--bench-json"}}) {
    sim::Status s = sim::check_output_not_input(out, inputs, what);
    if (s && std::string(what) != "--record")  // nor the session being recorded
      s = sim::check_output_not_input(out, {o->record}, what);
    if (!s) {
      std::cerr << "crowdctl-game: " << s.message() << "\n";
      *exit_code = 2;
      return false;
    }
  }
  // A --db that does not exist is a typo or a wrong directory, not a new database.
  std::error_code ec;
  if (!o->db.empty() && !o->create_db && !std::filesystem::exists(o->db, ec)) {
    std::cerr << "crowdctl-game: --db " << o->db
              << ": no such file (build one with `crowdctl db build --out " << o->db
              << "`, or pass --create-db to start an empty one)\n";
    *exit_code = 2;
    return false;
  }
  o->vsync = !no_vsync;
  o->sim_thread = sim_thread == "on";
  if (!o->demo.empty()) o->headless = true;
  if (o->bench) o->vsync = false;
  return true;
}

}  // namespace game
