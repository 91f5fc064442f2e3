// headless.cpp - see headless.h.
// [SECTION] Session (interactive or headless)
// [SECTION] Report
// [SECTION] Demo
// [SECTION] Benchmark
#include "headless.h"

#include <GL/glcorearb.h>
#include <SDL.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "content/library.h"
#include "content/scenes.h"
#include "control/outcome.h"
#include "sim/file_io.h"
#include "sim/motion.h"

namespace game {
namespace {
constexpr double kFixedDt = 1.0 / 60.0;

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/// CPU time (s) the process's threads have run so far, by role: the main thread, the crowd
/// step's worker ("crowd-step"), Mesa llvmpipe's rasteriser threads ("llvmpipe-N") and the rest
/// (/proc/self/task/*/schedstat: nanoseconds on a CPU). All zero where /proc is unavailable.
struct ThreadCpu {
  double main = 0, step = 0, raster = 0, other = 0;
};
ThreadCpu thread_cpu() {
  namespace fs = std::filesystem;
  ThreadCpu t;
  std::error_code ec;
  const std::string self = std::to_string(getpid());
  for (const fs::directory_entry& d : fs::directory_iterator("/proc/self/task", ec)) {
    std::ifstream ss(d.path() / "schedstat"), cs(d.path() / "comm");
    double ns = 0;
    std::string comm;
    if (!(ss >> ns)) continue;
    std::getline(cs, comm);
    const double sec = ns * 1e-9;
    if (d.path().filename() == self)
      t.main += sec;
    else if (comm == "crowd-step")
      t.step += sec;
    else if (comm.rfind("llvmpipe", 0) == 0)
      t.raster += sec;
    else
      t.other += sec;
  }
  return t;
}

double load_average() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1;
}

std::string iso_now() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

/// The machine a benchmark ran on, as scripts/bench_record.sh records it: host name, CPU model
/// (/proc/cpuinfo), cores and the load averages over 1, 5 and 15 minutes.
nlohmann::json machine_json() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t v = line.find_first_not_of(" \t", line.find(':') + 1);
    if (v != std::string::npos) cpu = line.substr(v);
    break;
  }
  double load[3] = {-1, -1, -1};
  if (getloadavg(load, 3) != 3) load[0] = load[1] = load[2] = -1;
  return {{"host", host},
          {"cpu", cpu},
          {"cores", std::thread::hardware_concurrency()},
          {"load_average", {load[0], load[1], load[2]}}};
}

/// The first line a shell command prints ("" if it cannot run or prints nothing).
std::string first_line_of(const std::string& command) {
  FILE* p = popen(command.c_str(), "r");
  if (!p) return "";
  char buf[256] = {};
  std::string line = std::fgets(buf, sizeof buf, p) ? buf : "";
  pclose(p);
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return line;
}

/// The commit of the source tree this binary was built from (CROWDCTL_SOURCE_DIR, 12 hex
/// digits) and whether the tree has local changes to tracked files, as bench_record.sh records
/// them; "unknown" (and no changes) where that tree is not a git checkout.
std::string source_commit(bool* dirty) {
  const std::string git = std::string("git -C '") + CROWDCTL_SOURCE_DIR + "' ";
  const std::string commit = first_line_of(git + "rev-parse --short=12 HEAD 2>/dev/null");
  *dirty = !commit.empty() &&
           !first_line_of(git + "status --porcelain --untracked-files=no 2>/dev/null").empty();
  return commit.empty() ? "unknown" : commit;
}

void start_recording(App& app) {
  app.recording = true;
  control::RecordingMeta& m = app.session.meta;
  m.designer = "player";
  m.source = "game";
  m.created = iso_now();
  m.screen_w = app.cam.width;
  m.screen_h = app.cam.height;
  m.world_per_px = app.cam.world_per_px();
  m.world_origin = app.cam.world_origin();
  m.crowd = app.world.frame_of(app.world.agents_of({}));
}

/// Starts replaying app.replay's recording, retargeted to the crowd on screen now.
void start_replay(App& app, double delay) {
  control::Recording rec = app.replay.recording();
  sim::CrowdFrame crowd = app.mode == Mode::Designer ? sim::start_frame(app.designer->clip())
                                                     : app.world.frame_of(app.world.agents_of({}));
  retarget_recording(&rec, crowd, app.cam);
  app.replay.set(std::move(rec));
  app.replay.start(app.clock + delay, &app.cam);
}
}  // namespace

// [SECTION] Session (interactive or headless)
std::int64_t headless_replay_frames(double end_time) {
  const double n = (end_time + 8) / kFixedDt;
  if (!std::isfinite(n) || n < 0 || n > static_cast<double>(kMaxHeadlessFrames)) return -1;
  return static_cast<std::int64_t>(n);
}

int run_session(App& app) {
  const Options& o = app.opt;
  app.compact_panels = o.compact;
  if (!app.load_scene(o.scene, o.agents)) return 1;
  if (!o.designer.empty() || !o.clip.empty() || o.scene_crowd) {
    app.set_mode(Mode::Designer);
    bool ok = true;
    if (o.scene_crowd) {
      const std::string clip =
          !o.clip.empty()
              ? o.clip
              : (content::clip_library().empty() ? "" : content::clip_library().front().name);
      ok = app.designer->select_scene_crowd(
          app.world.scene(), clip, o.agents > 0 ? o.agents : app.world.scene().default_agents);
    } else if (!o.clip.empty()) {
      ok = app.designer->select_clip(o.clip);
    }
    if (!ok) {
      std::fprintf(stderr, "crowdctl-game: %s\n", app.designer->status().c_str());
      return 1;
    }
  }
  // Before the replay: it is retargeted to the camera as it is then.
  if (o.zoom != 1.0 && app.mode == Mode::Play) {
    // Zoom about the crowd's centroid: it stays where it is on screen.
    app.cam.zoom_at(app.cam.to_screen(app.world.centroid()), o.zoom);
  }
  if (!o.replay.empty()) {
    control::EvemuOptions evemu;
    evemu.screen_dpi = o.replay_dpi;
    evemu.device_width_mm = o.replay_width_mm;
    sim::Status s = app.replay.load(o.replay, evemu);
    if (!s) {
      std::fprintf(stderr, "crowdctl-game: %s\n", s.message().c_str());
      return 1;
    }
    if (o.replay_mouse == "left") app.replay.set_mouse_button(SDL_BUTTON_LEFT);
    if (o.replay_mouse == "right") app.replay.set_mouse_button(SDL_BUTTON_RIGHT);
    start_replay(app, o.replay_delay);
  }
  if (!o.record.empty()) {
    // A path that cannot be written is reported now, not after the session.
    start_recording(app);
    if (sim::Status s = control::save_recording(o.record, app.session); !s) {
      std::fprintf(stderr, "crowdctl-game: --record: %s\n", s.message().c_str());
      return 1;
    }
  }
  app.view_start = app.view();
  int frames = o.frames;
  if (o.headless && frames == 0) {  // run through the replay and let the crowd act on it
    const std::int64_t n =
        app.replay.loaded() ? headless_replay_frames(app.replay.end_time()) : 600;
    if (n < 0) {
      std::fprintf(stderr,
                   "crowdctl-game: replay '%s': its last event is at t = %g s; a headless run "
                   "through it would exceed %lld frames (%.0f s of game time). \"t\" is seconds "
                   "since the session start: rebase absolute timestamps, or pass --frames N\n",
                   o.replay.c_str(), app.replay.end_time(),
                   static_cast<long long>(kMaxHeadlessFrames), kMaxHeadlessFrames * kFixedDt);
      return 1;
    }
    frames = static_cast<int>(n);
  }
  size_t logged = 0;
  auto prev = std::chrono::steady_clock::now();
  while (!app.quit) {
    auto now = std::chrono::steady_clock::now();
    double dt = o.headless
                    ? kFixedDt
                    : std::clamp(std::chrono::duration<double>(now - prev).count(), 1e-4, 0.1);
    prev = now;
    if (frames > 0 && app.frame == frames - 1 && !o.screenshot.empty())
      app.screenshot_now = o.screenshot;
    run_frame(app, dt);
    if (frames > 0 && app.frame >= frames) break;
    if (o.stop_when_won && o.headless && app.mode == Mode::Play) {
      app.sync_sim();  // the objectives of this frame's step
      if (app.world.won()) {
        if (!o.screenshot.empty()) {  // one more frame, drawn and written
          app.screenshot_now = o.screenshot;
          run_frame(app, dt);
        }
        break;
      }
    }
    if (app.recording && app.play->log().size() != logged) {
      logged = app.play->log().size();  // keep the file current: a crash loses one gesture at most
      if (sim::Status s = control::save_recording(o.record, app.session); !s) {
        std::fprintf(stderr, "crowdctl-game: --record: %s\n", s.message().c_str());
        app.output_failed = true;
        break;
      }
    }
  }
  int code = app.output_failed || app.designer->failed_saves > 0 ? 1 : 0;
  if (app.recording && !app.output_failed) {
    sim::Status s = control::save_recording(o.record, app.session);
    if (!s) {
      std::fprintf(stderr, "crowdctl-game: %s\n", s.message().c_str());
      code = 1;
    }
  }
  app.sync_sim();
  if (!o.report.empty()) {
    sim::Status s = write_report(app, o.report);
    if (!s) {
      std::fprintf(stderr, "crowdctl-game: %s\n", s.message().c_str());
      code = 1;
    }
  }
  return code;
}

// [SECTION] Report
namespace {
using nlohmann::json;

json xy(sim::Vec2 p) {
  return json::array({p.x, p.y});
}
json rect_json(sim::Vec2 lo, sim::Vec2 hi) {
  return {{"min", xy(lo)}, {"max", xy(hi)}};
}

/// The camera, each squad and each zone, in world metres and window pixels.
json view_json(const ViewState& v, const content::Scene& scene) {
  const Camera& c = v.cam;
  json j;
  j["camera"] = {{"world_per_px", c.world_per_px()},
                 {"world_origin", xy(c.world_origin())},
                 {"width", c.width},
                 {"height", c.height},
                 {"px_per_m", c.px_per_m},
                 {"center", xy(c.center)},
                 {"view", {{"min", {c.view_x0, c.view_y0}}, {"max", {c.view_x1, c.view_y1}}}}};
  json squads = json::array();
  for (const ViewState::Squad& q : v.squads) {
    json hw = json::array(), hs = json::array();
    sim::Vec2 lo{1e18, 1e18}, hi{-1e18, -1e18};
    for (sim::Vec2 p : q.hull) {
      hw.push_back(xy(p));
      sim::Vec2 s = c.to_screen(p);
      hs.push_back(xy(s));
      lo = {std::min(lo.x, s.x), std::min(lo.y, s.y)};
      hi = {std::max(hi.x, s.x), std::max(hi.y, s.y)};
    }
    squads.push_back(
        {{"squad", q.id},
         {"agents", q.agents},
         {"spread", q.spread},
         {"centroid", {{"world", xy(q.centroid)}, {"screen", xy(c.to_screen(q.centroid))}}},
         {"hull", {{"world", hw}, {"screen", hs}}},
         {"screen_rect", q.hull.empty() ? json() : rect_json(lo, hi)}});
  }
  j["squads"] = squads;
  json zones = json::array();
  for (size_t z = 0; z < scene.zones.size(); ++z) {
    const content::Zone& zone = scene.zones[z];
    sim::Vec2 wlo{1e18, 1e18}, whi{-1e18, -1e18}, slo{1e18, 1e18}, shi{-1e18, -1e18};
    json poly = json::array();
    for (sim::Vec2 p : zone.polygon) {
      poly.push_back(xy(p));
      sim::Vec2 s = c.to_screen(p);
      wlo = {std::min(wlo.x, p.x), std::min(wlo.y, p.y)};
      whi = {std::max(whi.x, p.x), std::max(whi.y, p.y)};
      slo = {std::min(slo.x, s.x), std::min(slo.y, s.y)};
      shi = {std::max(shi.x, s.x), std::max(shi.y, s.y)};
    }
    json objectives = json::array();
    for (size_t o = 0; o < scene.objectives.size(); ++o)
      for (int oz : scene.objectives[o].zones)
        if (oz == static_cast<int>(z)) objectives.push_back(o);
    zones.push_back({{"zone", z},
                     {"name", zone.name},
                     {"objectives", objectives},
                     {"world", rect_json(wlo, whi)},
                     {"world_polygon", poly},
                     {"screen", zone.polygon.empty() ? json() : rect_json(slo, shi)}});
  }
  j["zones"] = zones;
  return j;
}
}  // namespace

sim::Status write_report(const App& app, const std::string& path) {
  json j;
  const World& w = app.world;
  j["scene"] = w.scene().name;
  j["agents"] = w.num_agents();
  j["frames"] = app.frame;
  j["game_time_s"] = app.clock;
  j["video_driver"] = app.video_driver;
  j["gl_renderer"] = app.gl_renderer;
  j["mode"] = app.mode == Mode::Play ? "play" : "designer";
  j["database"] = {{"path", app.store.path()},
                   {"ready", app.store.ready()},
                   {"examples", app.store.ready() ? app.store.engine().size() : 0},
                   {"recordings", app.store.recordings()},
                   {"synthetic", app.store.synthetic()},
                   {"error", app.store.ready() ? "" : app.store.last_error()}};
  sim::Vec2 c = w.centroid();
  j["centroid_start"] = {app.centroid_start.x, app.centroid_start.y};
  j["centroid_end"] = {c.x, c.y};
  {  // the whole crowd since the start: Procrustes turn and RMS spread ratio (realhands' rule)
    const auto& now = w.sim().positions();
    const control::CrowdOutcome o = control::measure_outcome(app.positions_start, now);
    j["crowd_rotation_deg"] = app.positions_start.size() == now.size() ? o.rotation_deg : 0.0;
    j["crowd_spread_ratio"] = app.positions_start.size() == now.size() ? o.spread_ratio : 1.0;
  }
  j["groups_end"] = static_cast<int>(w.squad_ids().size());
  j["spatial_clusters_end"] = w.spatial_clusters();
  json squads = json::array();
  for (int s : w.squad_ids()) {
    std::vector<int> a = w.agents_of({s});
    sim::Vec2 sc = w.centroid_of(a);
    squads.push_back({{"squad", s},
                      {"agents", a.size()},
                      {"centroid", {sc.x, sc.y}},
                      {"spread", w.frame_of(a).spread}});
  }
  j["squads_end"] = squads;
  bool any_nan = false;
  for (const sim::Vec2& p : w.sim().positions()) any_nan |= !sim::is_finite(p);
  j["positions_finite"] = !any_nan;
  json gestures = json::array();
  for (const GestureLogEntry& e : app.play->log()) {
    const std::string certainty = certainty_words(e);
    json g = {
        {"frame_end", e.frame_end},
        {"frame_command", e.frame_command},
        {"frame_shown", e.frame_shown},
        {"t_start", e.t_start},
        {"t_end", e.t_end},
        {"fingers", e.fingers},
        {"squads", e.squads},
        {"agents", e.agents},
        {"status", e.status},
        {"label", e.answer.label},
        {"guess", e.answer.guess},
        {"words", label_words(e.status == "accepted" ? e.answer.label : e.answer.guess)},
        {"certainty", certainty},
        {"runner_up", e.answer.runner_up},
        {"route", e.answer.route},
        {"confidence", e.answer.confidence},
        {"nearest_distance", e.answer.nearest_distance},
        {"threshold", e.answer.threshold},
        {"groups", e.groups},
        {"reason", e.answer.reason},
        {"placement",
         {{"valid", e.answer.placement.valid},
          {"tap", e.answer.placement.tap},
          {"on_crowd", e.answer.placement.on_crowd},
          {"travel_mm", e.answer.placement.travel_mm},
          {"end_world", xy(e.crowd_start.to_world(e.answer.placement.end))},
          {"scale_ratio", e.answer.placement.has_scale ? e.answer.placement.scale_ratio : 1.0},
          {"rotation_deg", e.answer.placement.has_rotation
                               ? e.answer.placement.rotation * 57.29577951308232
                               : 0.0}}},
        {"applied",
         {{"moved", e.answer.applied.moved},
          {"destination_world", xy(e.crowd_start.to_world(e.answer.applied.destination))},
          {"scaled", e.answer.applied.scaled},
          {"scale_ratio", e.answer.applied.scale_ratio},
          {"turned", e.answer.applied.turned},
          {"turn_deg", e.answer.applied.turn * 57.29577951308232},
          {"note", e.answer.applied.note}}},
        {"crowd_start",
         {{"centroid", xy(e.crowd_start.centroid)}, {"spread", e.crowd_start.spread}}},
        {"message", e.message}};
    json nb = json::array();
    for (const auto& n : e.answer.neighbours)
      nb.push_back({{"recording_id", n.recording_id},
                    {"clip", app.store.clip_name(n.clip_id)},
                    {"label", n.label},
                    {"distance", n.distance},
                    {"weight", n.weight},
                    {"synthetic", n.synthetic}});
    g["neighbours"] = nb;
    json routes = json::array();
    for (const sim::GroupRouteInfo& ri : e.routes) {
      json pts = json::array();
      for (sim::Vec2 p : ri.route.points) pts.push_back(xy(p));
      routes.push_back({{"routed", ri.routed},
                        {"reachable", ri.route.reachable},
                        {"end_moved", ri.route.end_moved},
                        {"requested_end", xy(ri.route.requested_end)},
                        {"length_m", ri.route.length},
                        {"min_width_m", ri.min_width},
                        {"duration_s", ri.duration},
                        {"note", ri.note},
                        {"points", pts}});
    }
    g["routes"] = routes;
    bool unreachable = false;
    g["route_notes"] = route_notes(e.routes, &unreachable);
    g["unreachable"] = unreachable;
    gestures.push_back(g);
  }
  j["gestures"] = gestures;
  {  // what the banner says at the end (empty when none is shown)
    bool bad = false;
    j["banner"] = app.mode == Mode::Play ? app.play->banner(app.clock, &bad) : "";
    j["banner_warning"] = bad;
  }
  j["nav_overlay"] = app.nav_overlay;
  j["designer"] = {
      {"name", app.designer->designer},
      {"clip", app.designer->clip().name},
      {"clip_label", app.designer->clip().label},
      {"clip_characters", app.designer->clip().tracks.size()},
      {"clip_obstacles", app.designer->clip().obstacles.size()},
      {"scene_crowd", app.designer->scene_crowd() ? app.designer->scene_crowd()->name : ""},
      {"saved_recordings", app.designer->saved_ids()},
      {"status", app.designer->status()}};
  j["objective"] = {{"index", w.objective()},   {"of", w.scene().objectives.size()},
                    {"progress", w.progress()}, {"score", w.score()},
                    {"won", w.won()},           {"failed", w.failed()},
                    {"elapsed_s", w.elapsed()}, {"met_at_s", w.objectives_met_at()}};
  // Where things are (for a harness that aims gestures): at the start and now.
  j["start"] = view_json(app.view_start, w.scene());
  j["end"] = view_json(app.view(), w.scene());
  j["camera"] = j["start"]["camera"];
  json panels = json::array();
  for (const PanelRect& p : app.panels_drawn)
    panels.push_back({{"name", p.name},
                      {"min", {p.rect.x0, p.rect.y0}},
                      {"max", {p.rect.x1, p.rect.y1}},
                      {"input", p.input}});
  j["panels"] = panels;
  j["compact_panels"] = app.layout().compact;
  j["frame_ms_avg"] = {{"input", app.avg.input},
                       {"control", app.avg.control},
                       {"sim", app.avg.sim},
                       {"render", app.avg.render},
                       {"total", app.avg.total}};
  sim::Status s = sim::write_file_atomic(path, j.dump(2) + "\n");
  return s ? s : sim::Status::Error("report: " + s.message());
}

// [SECTION] Demo
int run_demo(App& app) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(app.opt.demo, ec);
  if (ec) {
    std::fprintf(stderr, "crowdctl-game: cannot create '%s': %s\n", app.opt.demo.c_str(),
                 ec.message().c_str());
    return 1;
  }
  // One replayed gesture per scene: a drag east on the open field, a north-south split on two
  // gates, and on the canyon, forest and u_wall a drag from the crowd to the centre of the
  // objective's zone, run until the crowd is there (the routed way through the pass, the
  // trees, and out of the U round the wall's end).
  struct Step {
    std::string scene, kind;
  };
  const std::vector<Step> steps = {{"open_field", "drag_e"},
                                   {"canyon", "drag_goal"},
                                   {"forest", "drag_goal"},
                                   {"two_gates", "split"},
                                   {"u_wall", "drag_goal"}};
  int written = 0;
  for (const Step& st : steps) {
    if (!content::find_scene(st.scene)) continue;
    if (!app.load_scene(st.scene, app.opt.agents)) continue;
    app.set_mode(Mode::Play);
    const sim::CrowdFrame crowd = app.world.frame_of(app.world.agents_of({}));
    const content::Scene& scene = app.world.scene();
    const bool to_goal =
        st.kind == "drag_goal" && !scene.objectives.empty() && !scene.objectives[0].zones.empty();
    sim::Vec2 goal;
    if (to_goal) {  // the centre of the first objective's first zone
      const std::vector<sim::Vec2>& poly = scene.zones[scene.objectives[0].zones[0]].polygon;
      for (const sim::Vec2& p : poly) goal += p * (1.0 / poly.size());
    }
    app.replay.set(to_goal ? make_drag_to(crowd, goal, app.cam, 0.0)
                           : make_gesture(st.kind, crowd, app.cam, 0.0));
    // The game clock runs on across scenes (touch streams need non-decreasing time).
    const double t_begin = app.clock;
    start_replay(app, 0.5);
    app.view_start = app.view();
    const double t_end = app.replay.end_time();
    const int f0 = app.frame;
    const int f_draw = f0 + static_cast<int>((0.5 + 0.75 * (t_end - t_begin - 0.5)) / kFixedDt);
    // A drag to the goal runs until the objective is met (at most its time limit), so the
    // "after" screenshot shows the crowd there; other gestures 6 s past their end.
    const double after_s = to_goal ? scene.objectives[0].time_limit : 6.0;
    const int f_after = f0 + static_cast<int>((t_end - t_begin + after_s) / kFixedDt);
    const std::string base = app.opt.demo + "/demo_" + st.scene;
    while (app.frame < f_after) {
      if (app.frame == f_draw) app.screenshot_now = base + "_drawing.png";
      bool last = app.frame == f_after - 1;
      if (to_goal && app.frame > f_draw) {
        app.sync_sim();  // the objectives of the last step
        last = last || app.world.objective() > 0;
      }
      if (last) app.screenshot_now = base + "_after.png";
      run_frame(app, kFixedDt);
      if (last) break;
    }
    written += 2;
    const auto& log = app.play->log();
    std::printf(
        "demo: %-10s gesture %-7s -> %s %s (confidence %.2f); screenshots %s_{drawing,after}.png\n",
        st.scene.c_str(), st.kind.c_str(), log.empty() ? "none" : log.back().status.c_str(),
        log.empty() ? "" : log.back().answer.label.c_str(),
        log.empty() ? 0.0 : log.back().answer.confidence, base.c_str());
    app.sync_sim();
    if (to_goal)
      std::printf("demo: %-10s objective %s after %.1f s of game time\n", st.scene.c_str(),
                  app.world.objective() > 0 ? "met" : "not met", app.clock - t_begin);
    write_report(app, base + ".json");
    app.replay.set(control::Recording());
  }
  // Designer mode, with the first library clip playing.
  if (!content::clip_library().empty()) {
    // The designer draws a drag for the clip; the panel shows how the database reads it now
    // (nothing is saved: the demo never writes to the database).
    app.set_mode(Mode::Designer);
    app.designer->autosave = false;
    const std::string clip = content::find_scene("open_field") ? "move_e_10m" : "";
    if (!clip.empty()) app.designer->select_clip(clip);
    app.replay.set(make_gesture("drag_e", sim::start_frame(app.designer->clip()), app.cam, 0.0));
    start_replay(app, 0.3);
    const int f_shot =
        app.frame + static_cast<int>((app.replay.end_time() - app.clock + 0.5) / kFixedDt);
    while (app.frame <= f_shot) {
      if (app.frame == f_shot) app.screenshot_now = app.opt.demo + "/demo_designer.png";
      run_frame(app, kFixedDt);
    }
    app.replay.set(control::Recording());
    ++written;
  }
  std::printf("demo: wrote %d screenshots to %s\n", written, app.opt.demo.c_str());
  return written > 0 ? 0 : 1;
}

// [SECTION] Benchmark
int run_bench(App& app) {
  using nlohmann::json;
  app.benchmarking = true;
  const bool threaded_setting = app.threaded_sim;
  json out = json::array();
  std::printf("crowdctl-game --bench: %dx%d, video driver %s, GL renderer %s, load average %.2f\n",
              app.cam.width, app.cam.height, app.video_driver.c_str(), app.gl_renderer.c_str(),
              load_average());
  std::printf(
      "%7s %-8s %6s %8s %8s %8s %8s %8s %6s %7s | render: %6s %6s %6s %6s | cpu: %6s %6s %6s\n",
      "agents", "pipeline", "frames", "input", "control", "sim", "step", "render", "frame", "FPS",
      "world", "ui", "gpu", "swap", "main", "worker", "lp");
  // A command that keeps every agent moving: the first 'move' clip of the library, fitted.
  sim::CrowdMotion motion;
  bool have_motion = false;
  for (const auto& spec : content::clip_library()) {
    if (spec.motion_type != "move") continue;
    sim::CrowdClip clip;
    if (content::make_clip(spec.name, 80, 1, &clip) &&
        sim::fit_crowd_motion(clip, sim::MotionFitParams(), &motion))
      have_motion = true;
    break;
  }
  // The scene, with its bounds grown so 20,000 agents fit (spawn spacing 0.8 m), and the
  // camera on the crowd so every agent is on screen and rasterised.
  static content::Scene bench_scene;
  const content::Scene* base = content::find_scene(app.opt.scene);
  if (!base) base = &content::scenes().front();
  for (int n : {5000, 20000}) {
    // Both frame pipelines on the same scene, one after the other: the step on the main
    // thread before rendering ("serial"), and on the worker overlapped with rendering.
    for (bool threaded : {false, true}) {
      app.sync_sim();
      app.threaded_sim = threaded;
      bench_scene = *base;
      bench_scene.name = base->name + "_bench";
      const double need = std::sqrt(n * 0.8 * 0.8 * 2.5);  // m of side for n agents, with room
      sim::Vec2 c = bench_scene.spawn_center;
      bench_scene.world_min = {std::min(base->world_min.x, c.x - need),
                               std::min(base->world_min.y, c.y - need)};
      bench_scene.world_max = {std::max(base->world_max.x, c.x + need),
                               std::max(base->world_max.y, c.y + need)};
      app.world.load(bench_scene, n, app.opt.seed);
      {
        sim::Vec2 lo{1e18, 1e18}, hi{-1e18, -1e18};
        for (const sim::Vec2& p : app.world.sim().positions()) {
          lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
          hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
        }
        app.cam.fit(lo - sim::Vec2(20, 5), hi + sim::Vec2(40, 5), 0.02);
      }
      app.frame = 0;
      app.last_step_frame = -1;
      if (have_motion)
        app.world.sim().command(app.world.agents_of({}), motion, sim::CommandParams());
      for (int i = 0; i < 20; ++i) run_frame(app, kFixedDt);  // warm-up
      FrameTimes sum;
      App::RenderTimes rs;
      auto w0 = std::chrono::steady_clock::now();
      const double c0 = process_cpu_s();
      const ThreadCpu tc0 = thread_cpu();
      const int frames = app.opt.bench_frames;
      for (int i = 0; i < frames; ++i) {
        run_frame(app, kFixedDt);
        sum.input += app.last.input;
        sum.control += app.last.control;
        sum.sim += app.last.sim;
        sum.sim_step += app.last.sim_step;
        sum.render += app.last.render;
        sum.total += app.last.total;
        rs.world += app.last_render.world;
        rs.ui += app.last_render.ui;
        rs.gpu += app.last_render.gpu;
        rs.swap += app.last_render.swap;
      }
      app.sync_sim();
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      const ThreadCpu tc1 = thread_cpu();
      const double c1 = process_cpu_s();
      if (threaded && !app.opt.screenshot.empty()) {
        // --screenshot F.png: one more frame after the timed ones, as F_<agents>.png.
        std::string shot = app.opt.screenshot;
        if (shot.size() > 4 && shot.compare(shot.size() - 4, 4, ".png") == 0)
          shot.resize(shot.size() - 4);
        app.screenshot_now = shot + "_" + std::to_string(n) + ".png";
        run_frame(app, kFixedDt);
        app.sync_sim();
      }
      const double fps = frames / wall;
      const double cpu_ms = (c1 - c0) * 1000 / frames;  // all threads (llvmpipe's too)
      const double k = 1000.0 / frames;                 // s in total -> ms per frame
      const ThreadCpu tcpu{(tc1.main - tc0.main) * k, (tc1.step - tc0.step) * k,
                           (tc1.raster - tc0.raster) * k, (tc1.other - tc0.other) * k};
      const double f = frames;
      std::printf(
          "%7d %-8s %6d %8.3f %8.3f %8.3f %8.3f %8.3f %6.2f %7.1f | render: %6.2f %6.2f %6.2f "
          "%6.2f | cpu: %6.2f %6.2f %6.2f\n",
          app.world.num_agents(), threaded ? "threaded" : "serial", frames, sum.input / f,
          sum.control / f, sum.sim / f, sum.sim_step / f, sum.render / f, sum.total / f, fps,
          rs.world / f, rs.ui / f, rs.gpu / f, rs.swap / f, tcpu.main, tcpu.step, tcpu.raster);
      out.push_back({{"agents", app.world.num_agents()},
                     {"pipeline", threaded ? "threaded" : "serial"},
                     {"frames", frames},
                     {"input_ms", sum.input / f},
                     {"control_ms", sum.control / f},
                     {"sim_ms", sum.sim / f},
                     {"sim_step_ms", sum.sim_step / f},
                     {"render_ms", sum.render / f},
                     {"render_world_ms", rs.world / f},
                     {"render_ui_ms", rs.ui / f},
                     {"render_gpu_ms", rs.gpu / f},
                     {"render_swap_ms", rs.swap / f},
                     {"frame_ms", sum.total / f},
                     {"fps", fps},
                     {"cpu_ms_per_frame", cpu_ms},
                     {"thread_cpu_ms_per_frame",
                      {{"main", tcpu.main},
                       {"step_worker", tcpu.step},
                       {"llvmpipe", tcpu.raster},
                       {"other", tcpu.other}}},
                     {"load_average_1min", load_average()},
                     {"moving", have_motion},
                     {"width", app.cam.width},
                     {"height", app.cam.height},
                     {"video_driver", app.video_driver},
                     {"gl_renderer", app.gl_renderer}});
    }
  }
  app.threaded_sim = threaded_setting;
  std::printf(
      "(ms per frame, main thread; sim = main thread's sim phase incl. waiting for the worker;\n"
      " step = the crowd step itself (on the worker when threaded, overlapped with render);\n"
      " render = world + ui + gpu (glFinish: llvmpipe rasterises here) + swap;\n"
      " cpu = thread CPU per frame: main thread, step worker, llvmpipe's rasteriser threads;\n"
      " load average now %.2f on %u cores)\n",
      load_average(), std::thread::hardware_concurrency());
  if (!app.opt.bench_json.empty()) {
    // One record per run, in the form of bench/results' other files (bench/tabulate.py).
    bool dirty = false;
    const std::string commit = source_commit(&dirty);
    const json record = {
        {"bench", "game"},   {"machine", machine_json()},  {"commit", commit}, {"dirty", dirty},
        {"date", iso_now()}, {"command", app.opt.command}, {"rows", out}};
    if (sim::Status s = sim::write_file_atomic(app.opt.bench_json, record.dump(2) + "\n"); !s) {
      std::fprintf(stderr, "crowdctl-game: --bench-json: %s\n", s.message().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace game
