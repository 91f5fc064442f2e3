// main.cpp - crowdctl-game: the whole main loop in one file.
// Each frame: input (SDL events -> touches -> the active tool's gesture capture), control
// (finished gestures are answered by the example database, the live preview is refreshed),
// sim (a command from a gesture that ended in an earlier frame is executed, the crowd steps),
// render (world, crowd in one instanced draw call, overlays, ImGui panels).
//
// [SECTION] Window, GL context, ImGui
// [SECTION] App methods
// [SECTION] One frame
// [SECTION] World drawing
// [SECTION] main
#include <GL/glcorearb.h>
#include <SDL.h>
#include <backends/imgui_impl_opengl3.h>
#include <backends/imgui_impl_sdl.h>
#include <imgui.h>
#include <imgui_internal.h>  // the windows drawn in a frame (ImGuiContext::Windows)

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "app.h"
#include "content/library.h"
#include "gl_window.h"
#include "headless.h"
#include "screenshot.h"

namespace game {

// [SECTION] Window, GL context, ImGui
namespace {

bool try_create_window(App& app, std::string* error) {
  if (!cli::open_gl_window("crowdctl - gesture crowd control", app.opt.width, app.opt.height,
                           !app.opt.headless, 0, &app.window, &app.gl, error))
    return false;
  SDL_GL_SetSwapInterval(app.opt.vsync ? 1 : 0);
  app.video_driver = SDL_GetCurrentVideoDriver() ? SDL_GetCurrentVideoDriver() : "?";
  const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  app.gl_renderer = r ? r : "?";
  return true;
}

/// Headless: SDL's offscreen driver (EGL, no X server) first, then whatever SDL picks (Xvfb).
bool create_window(App& app) {
  std::string err, first_err;
  if (app.opt.headless && !std::getenv("SDL_VIDEODRIVER")) {
    setenv("SDL_VIDEODRIVER", "offscreen", 1);
    if (try_create_window(app, &first_err)) return true;
    unsetenv("SDL_VIDEODRIVER");
    std::fprintf(stderr, "crowdctl-game: offscreen driver failed (%s); trying the default\n",
                 first_err.c_str());
  }
  if (try_create_window(app, &err)) return true;
  std::fprintf(stderr,
               "crowdctl-game: cannot open an OpenGL 3.3 window: %s\n"
               "  (no display? run with --headless, or under `xvfb-run -a -s \"-screen 0 "
               "1280x720x24\"`)\n",
               err.c_str());
  return false;
}

void init_imgui(App& app) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no file written next to wherever the game was started
  ImGui::StyleColorsDark();
  ImGui::GetStyle().WindowRounding = 4;
  ImGui::GetStyle().Alpha = 0.94f;
  ImGui_ImplSDL2_InitForOpenGL(app.window, app.gl);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  // The font atlas sampled nearest instead of bilinear: ImGui draws its pixel font at whole
  // pixels, so text looks the same, and llvmpipe (software) shades the panels for less. Lines
  // and borders then anti-alias with geometry, which needs no bilinear texture.
  ImGui_ImplOpenGL3_CreateDeviceObjects();
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<intptr_t>(io.Fonts->TexID)));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  ImGui::GetStyle().AntiAliasedLinesUseTex = false;
}

double ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

// [SECTION] App methods
void App::sync_sim() {
  if (!step_in_flight) return;
  sim_worker.wait();
  step_in_flight = false;
  world.update_objectives(step_dt);
}

bool App::load_scene(const std::string& name, int n) {
  sync_sim();
  const content::Scene* s = content::find_scene(name);
  if (!s) {
    std::fprintf(stderr, "crowdctl-game: unknown scene '%s'; scenes:", name.c_str());
    for (const auto& sc : content::scenes()) std::fprintf(stderr, " %s", sc.name.c_str());
    std::fprintf(stderr, "\n");
    return false;
  }
  if (n <= 0) n = s->default_agents;
  std::vector<control::TouchEvent> ups;
  input.release_all(clock, &ups);
  for (const auto& e : ups) play->capture().feed(e);
  play->reset();
  world.load(*s, n, opt.seed);
  if (world.num_agents() < n)  // said, not silently fewer
    std::fprintf(stderr, "crowdctl-game: scene '%s' fits %d characters; %d asked, %d placed\n",
                 s->name.c_str(), world.num_agents(), n, world.num_agents());
  scene_setting = s->name;
  agents_setting = world.num_agents();
  fit_camera();
  centroid_start = world.centroid();
  positions_start = world.sim().positions();
  return true;
}

namespace {
void set_view(Camera* cam, const PanelLayout& l) {
  cam->view_x0 = l.world.x0;
  cam->view_y0 = l.world.y0;
  cam->view_x1 = l.world.x1;
  cam->view_y1 = l.world.y1;
}
}  // namespace

void App::fit_camera() {
  set_view(&cam, layout());
  if (mode != Mode::Play) {
    designer->refit();
    return;
  }
  // The crowd and every zone of the scene, with 3 m round them.
  sim::Vec2 lo{1e18, 1e18}, hi{-1e18, -1e18};
  auto add = [&](sim::Vec2 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  };
  for (const sim::Vec2& p : world.sim().positions()) add(p);
  for (const content::Zone& z : world.scene().zones)
    for (const sim::Vec2& p : z.polygon) add(p);
  if (lo.x > hi.x) {  // nothing to show: the whole scene
    lo = world.scene().world_min;
    hi = world.scene().world_max;
  }
  cam.fit(lo - sim::Vec2(3, 3), hi + sim::Vec2(3, 3), 0.03);
}

void App::set_compact(bool compact) {
  compact_panels = compact;
  fit_camera();
}

ViewState App::view() const {
  ViewState v;
  v.cam = cam;
  for (int s : world.squad_ids()) {
    ViewState::Squad q;
    std::vector<int> a = world.agents_of({s});
    sim::CrowdFrame f = world.frame_of(a);
    q.id = s;
    q.agents = static_cast<int>(a.size());
    q.centroid = f.centroid;
    q.spread = f.spread;
    std::vector<sim::Vec2> pts;
    pts.reserve(a.size());
    for (int i : a) pts.push_back(world.sim().positions()[i]);
    q.hull = convex_hull(std::move(pts));
    v.squads.push_back(std::move(q));
  }
  return v;
}

void App::set_mode(Mode m) {
  if (m == mode) return;
  sync_sim();
  std::vector<control::TouchEvent> ups;
  input.release_all(clock, &ups);
  GestureCapture& cap = mode == Mode::Play ? play->capture() : designer->capture();
  for (const auto& e : ups) cap.feed(e);
  cap.finish();
  mode = m;
  set_view(&cam, layout());
  if (mode == Mode::Designer) {
    if (designer->clip().tracks.empty() && !content::clip_library().empty())
      designer->select_clip(opt.clip.empty() ? content::clip_library().front().name : opt.clip);
    else if (!designer->clip().tracks.empty())
      designer->refit();
  } else {
    fit_camera();
  }
}

// [SECTION] One frame
namespace {
/// The state the render phase draws, copied from the world while no step is in flight.
void copy_shown(App& app) {
  const sim::CrowdSim& sim = app.world.sim();
  app.shown_positions = sim.positions();
  app.shown_velocities = sim.velocities();
  app.shown_squads = sim.squads();
  if (app.nav_overlay) app.shown_targets = sim.targets();
}
}  // namespace

/// Runs one frame of `dt` seconds of game time.
void run_frame(App& app, double dt) {
  auto t0 = std::chrono::steady_clock::now();
  // The previous frame's step (on the worker) must be done before input reads the world.
  app.sync_sim();
  auto ts = std::chrono::steady_clock::now();
  // --- input ---
  if (app.replay.loaded()) app.replay.push_due(app.clock, app.cam.width, app.cam.height);
  ImGuiIO& io = ImGui::GetIO();
  std::vector<control::TouchEvent> touches;
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    const bool finger =
        e.type == SDL_FINGERDOWN || e.type == SDL_FINGERMOTION || e.type == SDL_FINGERUP;
    if (!finger) ImGui_ImplSDL2_ProcessEvent(&e);  // ImGui 1.86 reads the mouse, not fingers
    if (e.type == SDL_QUIT) app.quit = true;
    if (e.type == SDL_WINDOWEVENT && e.window.event == SDL_WINDOWEVENT_SIZE_CHANGED) {
      SDL_GL_GetDrawableSize(app.window, &app.cam.width, &app.cam.height);
      app.fit_camera();  // the panels' columns moved: keep the crowd and the zones clear
    }
    if (e.type == SDL_KEYDOWN && !io.WantCaptureKeyboard) {
      switch (e.key.keysym.sym) {
        case SDLK_F1:
          app.show_help = !app.show_help;
          break;
        case SDLK_F2:
          app.set_compact(!app.compact_panels);
          break;
        case SDLK_n:
          app.nav_overlay = !app.nav_overlay;
          break;
        case SDLK_F12: {  // a screenshot of this frame, next to --screenshot's file
          std::string base = app.opt.screenshot.empty() ? "crowdctl" : app.opt.screenshot;
          if (base.size() > 4 && base.compare(base.size() - 4, 4, ".png") == 0)
            base.resize(base.size() - 4);
          app.screenshot_now = base + "_f" + std::to_string(app.frame) + ".png";
          break;
        }
        case SDLK_TAB:
          app.set_mode(app.mode == Mode::Play ? Mode::Designer : Mode::Play);
          break;
        case SDLK_SPACE:
          app.paused = !app.paused;
          break;
        case SDLK_r:
          if (app.mode == Mode::Play) app.load_scene(app.scene_setting, app.agents_setting);
          break;
        default:
          break;
      }
    }
    app.input.handle(e, app.clock, io.WantCaptureMouse, app.ui_rects, &app.cam, &touches);
  }
  app.input.update_keys(dt, io.WantCaptureKeyboard, &app.cam);
  GestureCapture& cap = app.mode == Mode::Play ? app.play->capture() : app.designer->capture();
  for (const control::TouchEvent& t : touches) {
    if (app.recording) app.session.events.push_back(t);
    cap.feed(t);
  }
  if (app.replay.finished() && app.clock > app.replay.end_time() + 0.5 && cap.active())
    cap.finish();
  auto t1 = std::chrono::steady_clock::now();

  // --- control: finished gestures are answered, the live preview refreshed ---
  if (app.mode == Mode::Play)
    app.play->update(app.clock, app.frame);
  else
    app.designer->update(app.clock, dt);
  auto t2 = std::chrono::steady_clock::now();

  // --- sim: a gesture that ended in this frame's input phase is executed now (so the crowd
  // moves in this frame's step), then the crowd steps: on the worker, overlapped with the
  // rendering of the previous step's positions, or here ---
  app.shown_step_frame = app.last_step_frame;
  if (app.mode == Mode::Play && !app.paused) {
    app.play->apply_pending(app.frame);
    if (app.threaded_sim) {
      copy_shown(app);  // what this frame draws
      app.step_dt = dt;
      app.step_in_flight = true;
      App* a = &app;
      app.sim_worker.start([a, dt] {
        auto s0 = std::chrono::steady_clock::now();
        a->world.step_crowd(dt);
        a->step_ms = ms(s0, std::chrono::steady_clock::now());
      });
    } else {
      auto s0 = std::chrono::steady_clock::now();
      app.world.step(dt);
      app.step_ms = ms(s0, std::chrono::steady_clock::now());
      app.shown_step_frame = app.frame;
    }
    app.last_step_frame = app.frame;
  }
  if (!app.step_in_flight) copy_shown(app);
  auto t3 = std::chrono::steady_clock::now();

  // --- render ---
  draw_world(app);
  auto t3w = std::chrono::steady_clock::now();
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplSDL2_NewFrame();
  ImGui::NewFrame();
  app.ui_rects.clear();
  draw_panels(app);
  ImGui::Render();
  // Every window drawn this frame (the report lists them; tests check what they cover).
  app.panels_drawn.clear();
  for (ImGuiWindow* w : ImGui::GetCurrentContext()->Windows) {
    if (!w->Active || w->Hidden || (w->Flags & ImGuiWindowFlags_ChildWindow)) continue;
    app.panels_drawn.push_back({w->Name,
                                {w->Pos.x, w->Pos.y, w->Pos.x + w->Size.x, w->Pos.y + w->Size.y},
                                (w->Flags & ImGuiWindowFlags_NoInputs) == 0});
  }
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  auto t3u = std::chrono::steady_clock::now();
  if (!app.screenshot_now.empty()) {
    sim::Status s = write_screenshot(app.screenshot_now, app.cam.width, app.cam.height);
    if (!s) {  // said at once, and the run stops with exit code 1
      std::fprintf(stderr, "crowdctl-game: %s\n", s.message().c_str());
      app.output_failed = true;
      app.quit = true;
    }
    app.screenshot_now.clear();
  }
  if (app.benchmarking) glFinish();
  // SDL's offscreen driver draws into an EGL pbuffer, where a swap does nothing (EGL 1.5,
  // eglSwapBuffers): without a flush the driver keeps every frame's commands and the vertex
  // buffers they reference (ImGui's and the overlays' re-specified each frame), and memory grows
  // by a few hundred KB per frame. A window's swap flushes by itself.
  if (app.video_driver == "offscreen") glFlush();
  auto t3g = std::chrono::steady_clock::now();
  SDL_GL_SwapWindow(app.window);
  auto t4 = std::chrono::steady_clock::now();

  app.last = {ms(ts, t1), ms(t1, t2), ms(t0, ts) + ms(t2, t3), ms(t3, t4), ms(t0, t4), app.step_ms};
  app.last_render = {ms(t3, t3w), ms(t3w, t3u), ms(t3u, t3g), ms(t3g, t4)};
  const double a = app.frame == 0 ? 1.0 : 0.05;
  app.avg.input += a * (app.last.input - app.avg.input);
  app.avg.control += a * (app.last.control - app.avg.control);
  app.avg.sim += a * (app.last.sim - app.avg.sim);
  app.avg.render += a * (app.last.render - app.avg.render);
  app.avg.total += a * (app.last.total - app.avg.total);
  app.avg.sim_step += a * (app.last.sim_step - app.avg.sim_step);
  app.clock += dt;
  ++app.frame;
}

// [SECTION] World drawing
void draw_world(App& app) {
  Renderer& r = app.renderer;
  r.begin(app.cam);
  static std::vector<Rgba> colors;
  const double radius = std::max(app.world.sim().def().radius, 1.6 * app.cam.world_per_px());
  if (app.mode == Mode::Designer) {
    r.grid(app.cam.to_world({0, double(app.cam.height)}),
           app.cam.to_world({double(app.cam.width), 0}), 5.0, Rgba{255, 255, 255, 18});
    app.designer->draw(r, app.clock);
    r.flush();
    std::vector<sim::Vec2> pos = app.designer->positions_now();
    colors.assign(pos.size(), squad_color(0));
    r.agents(pos, colors, radius);
    return;
  }
  const content::Scene& s = app.world.scene();
  // The scene's ground, grid, zones and obstacles change only with the scene or the zoom:
  // one static buffer, rebuilt then (ear clipping and line quads are not redone per frame).
  char key[160];
  std::snprintf(key, sizeof key, "%s|%p|%.9g|%g,%g,%g,%g|%zu", s.name.c_str(),
                static_cast<const void*>(&s), app.cam.world_per_px(), s.world_min.x, s.world_min.y,
                s.world_max.x, s.world_max.y, s.obstacles.size());
  // The ground (opaque, axis-aligned) is a scissored clear: no blended full-screen pass.
  r.clear_rect(app.cam.to_screen(s.world_min), app.cam.to_screen(s.world_max),
               Rgba{38, 44, 40, 255});
  if (r.static_key() != key)
    r.build_static(key, [&] {
      r.grid(s.world_min, s.world_max, 10.0, Rgba{255, 255, 255, 14});
      for (size_t z = 0; z < s.zones.size(); ++z) {
        static const Rgba kZone[] = {
            {80, 200, 120, 60}, {90, 160, 255, 60}, {230, 200, 60, 60}, {200, 110, 230, 60}};
        Rgba zc = kZone[z % 4];
        r.polygon(s.zones[z].polygon, zc);
        r.polyline(s.zones[z].polygon, 2.0f, with_alpha(zc, 200), true);
      }
      for (const sim::Obstacle& o : s.obstacles) {
        r.polygon(o.vertices, Rgba{95, 90, 85, 255});
        r.polyline(o.vertices, 1.5f, Rgba{150, 140, 130, 255}, true);
      }
    });
  r.draw_static();
  if (app.nav_overlay && app.world.navmesh()) {
    // The mesh under the crowd: read once per mesh (a new scene builds a new one).
    if (app.overlay_mesh_build != app.world.nav_builds()) {
      app.overlay_mesh_build = app.world.nav_builds();
      app.overlay_polys = app.world.navmesh()->polygons();
    }
    for (const auto& p : app.overlay_polys) {
      r.polygon(p, Rgba{90, 130, 230, 40});
      r.polyline(p, 1.0f, Rgba{110, 150, 255, 150}, true);
    }
    r.flush();
  }
  const std::vector<int>& squads = app.shown_squads;  // with the positions: not the world's
  colors.resize(squads.size());
  for (size_t i = 0; i < squads.size(); ++i) colors[i] = squad_color(squads[i]);
  // One instanced draw call for the whole crowd, from the copy of the last finished step.
  if (app.shown_positions.size() == colors.size())
    r.agents(app.shown_positions, colors, radius, &app.shown_velocities);
  app.play->mark_shown(app.shown_step_frame, app.frame);
  if (app.nav_overlay) app.play->draw_routes(r, app.shown_targets);
  app.play->draw(r, app.clock);
  r.flush();
}

}  // namespace game

// [SECTION] main
int main(int argc, char** argv) {
  using namespace game;
  App app;
  int code = 0;
  if (!parse_options(argc, argv, &app.opt, &code)) return code;
  app.threaded_sim = app.opt.sim_thread;
  app.nav_overlay = app.opt.nav_overlay;
  if (!create_window(app)) return 2;
  SDL_GL_GetDrawableSize(app.window, &app.cam.width, &app.cam.height);
  std::string err;
  if (!app.renderer.init(&err)) {
    std::fprintf(stderr, "crowdctl-game: %s\n", err.c_str());
    return 2;
  }
  init_imgui(app);

  control::QueryParams qp;
  qp.k = app.opt.k;
  qp.threshold_factor = app.opt.threshold_factor;
  sim::Status db = app.store.open(app.opt.db, qp, app.opt.create_db);
  if (!db && !app.opt.db.empty()) {  // the database asked for is unusable: said, and stop
    const bool named = db.message().find(app.opt.db) != std::string::npos;
    std::fprintf(stderr, "crowdctl-game: %s%s%s\n", named ? "" : app.opt.db.c_str(),
                 named ? "" : ": ", db.message().c_str());
    return 1;
  }
  if (!db)
    std::fprintf(stderr, "crowdctl-game: %s (gestures will be answered 'unknown')\n",
                 db.message().c_str());
  app.play = std::make_unique<PlayTool>(&app.world, &app.store, &app.cam);
  app.designer = std::make_unique<DesignerTool>(&app.store, &app.cam);
  app.designer->autosave = app.opt.autosave;
  if (!app.opt.designer.empty()) app.designer->designer = app.opt.designer;

  if (app.opt.bench)
    code = run_bench(app);
  else if (!app.opt.demo.empty())
    code = run_demo(app);
  else
    code = run_session(app);

  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplSDL2_Shutdown();
  ImGui::DestroyContext();
  app.renderer.shutdown();
  SDL_GL_DeleteContext(app.gl);
  SDL_DestroyWindow(app.window);
  SDL_Quit();
  return code;
}
