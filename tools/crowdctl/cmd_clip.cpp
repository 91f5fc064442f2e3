// cmd_clip.cpp - `crowdctl clip`: list, generate, fit, draw, evaluate and play crowd clips.
//
// [SECTION] Loading a clip from a file or the library
// [SECTION] clip list / generate
// [SECTION] clip fit
// [SECTION] clip evaluate (the real-data check)
// [SECTION] Registration
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "content/library.h"
#include "sim/clip.h"
#include "sim/clip_eval.h"
#include "sim/motion.h"

namespace crowdctl {

// Shared with cmd_clip_draw.cpp (figures and the headless demo).
void register_clip_figures(CLI::App& clip);

// [SECTION] Loading a clip from a file or the library

bool is_library_name(const std::string& s) {
  for (const auto& spec : content::clip_library())
    if (spec.name == s) return true;
  return false;
}

sim::Status load_any_clip(const std::string& what, int agents, std::uint64_t seed,
                          sim::CrowdClip* out) {
  if (is_library_name(what)) {
    if (agents < 1 || agents > 100000)
      return sim::Status::Error("--agents must be in [1, 100000], got " + std::to_string(agents));
    content::make_clip(what, agents, seed, out);
    return sim::Status::Ok();
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(what, ec))
    return sim::Status::Error("'" + what +
                              "' is neither a library clip (see `crowdctl clip list`) nor a file");
  const std::string ext = std::filesystem::path(what).extension().string();
  if (ext == ".json") return sim::load_clip(what, out);
  std::vector<std::string> warnings;
  sim::Status s = sim::load_eth_ucy(what, {}, out, &warnings);
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
  return s;
}

[[noreturn]] void fail(const std::string& message) {
  std::cerr << "crowdctl clip: " << message << "\n";
  throw CLI::RuntimeError(1);
}

namespace {

// [SECTION] clip list / generate

void run_list(bool json) {
  const auto& lib = content::clip_library();
  if (json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& s : lib)
      j.push_back({{"name", s.name},
                   {"label", s.label},
                   {"motion_type", s.motion_type},
                   {"description", s.description}});
    std::cout << j.dump(1) << "\n";
    return;
  }
  std::printf("%-16s %-12s %-10s %s\n", "NAME", "LABEL", "TYPE", "DESCRIPTION");
  for (const auto& s : lib)
    std::printf("%-16s %-12s %-10s %s\n", s.name.c_str(), s.label.c_str(), s.motion_type.c_str(),
                s.description.c_str());
  std::printf("%zu clips, %zu motion types\n", lib.size(), content::motion_types().size());
}

void run_generate(const std::string& name, int agents, std::uint64_t seed, const std::string& out) {
  if (!is_library_name(name)) fail("unknown clip '" + name + "' (see `crowdctl clip list`)");
  sim::CrowdClip clip;
  if (sim::Status s = load_any_clip(name, agents, seed, &clip); !s) fail(s.message());
  const std::string ext = std::filesystem::path(out).extension().string();
  sim::Status s;
  if (ext == ".json") {
    s = sim::save_clip(out, clip);
  } else if (ext == ".txt") {
    // ETH/UCY frames are 0.4 s apart (frame ids step by 10): resample the clip onto them.
    sim::CrowdClip coarse = clip;
    for (auto& tr : coarse.tracks) {
      sim::Track t2;
      t2.id = tr.id;
      for (double t = 0; t <= clip.duration + 1e-9; t += 0.4) {
        const auto it = std::lower_bound(tr.t.begin(), tr.t.end(), t - 1e-9);
        if (it == tr.t.end()) break;
        const size_t k = static_cast<size_t>(it - tr.t.begin());
        sim::Vec2 p = tr.p[k];
        if (k > 0 && tr.t[k] > t) {
          const double a = (t - tr.t[k - 1]) / (tr.t[k] - tr.t[k - 1]);
          p = tr.p[k - 1] * (1 - a) + tr.p[k] * a;
        }
        t2.t.push_back(t);
        t2.p.push_back(p);
      }
      tr = std::move(t2);
    }
    if (!clip.obstacles.empty())
      std::cerr << "warning: the ETH/UCY format has no obstacles; " << clip.obstacles.size()
                << " obstacle(s) not written (use .json to keep them)\n";
    s = sim::save_eth_ucy(out, coarse, {});
  } else {
    fail("--out must end in .json (project format) or .txt (ETH/UCY), got '" + out + "'");
  }
  if (!s) fail(s.message());
  std::printf("wrote %s: clip %s, %d agents, %.1f s\n", out.c_str(), clip.name.c_str(),
              static_cast<int>(clip.tracks.size()), clip.duration);
}

// [SECTION] clip fit

void run_fit(const std::string& what, int agents, std::uint64_t seed, int steps, bool json) {
  sim::CrowdClip clip;
  if (sim::Status s = load_any_clip(what, agents, seed, &clip); !s) fail(s.message());
  sim::MotionFitParams fp;
  fp.steps = steps;
  fp.trajectory_samples = std::min(fp.trajectory_samples, steps);
  sim::CrowdMotion m;
  std::vector<int> assignment;
  if (sim::Status s = sim::fit_crowd_motion(clip, fp, &m, &assignment); !s) fail(s.message());
  const sim::CrowdFrame frame = sim::start_frame(clip);
  if (json) {
    nlohmann::json j;
    j["clip"] = clip.name;
    j["label"] = clip.label;
    j["agents"] = clip.tracks.size();
    j["duration"] = clip.duration;
    j["frame"] = {{"centroid", {frame.centroid.x, frame.centroid.y}}, {"spread", frame.spread}};
    j["groups"] = m.num_groups();
    j["motion"] = nlohmann::json::parse(sim::motion_to_json(m));
    std::vector<int> counts(m.num_groups(), 0);
    for (int g : assignment)
      if (g >= 0 && g < m.num_groups()) ++counts[g];
    j["group_sizes"] = counts;
    std::cout << j.dump(1) << "\n";
    return;
  }
  std::printf("clip %s (%s): %zu characters, %.1f s, %d steps\n", clip.name.c_str(),
              clip.label.empty() ? "-" : clip.label.c_str(), clip.tracks.size(), clip.duration,
              m.steps);
  std::printf("crowd frame: centroid (%.2f, %.2f) m, spread %.2f m\n", frame.centroid.x,
              frame.centroid.y, frame.spread);
  std::printf("%d group(s) (BIC over trajectories):\n", m.num_groups());
  for (int g = 0; g < m.num_groups(); ++g) {
    const auto& gr = m.groups[g];
    int count = 0;
    for (int a : assignment) count += a == g;
    const auto& a = gr.steps.front();
    const auto& b = gr.steps.back();
    auto sd = [](const sim::Mat2& c) {
      const double tr = c.trace(), det = c.det();
      const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
      return std::make_pair(std::sqrt(std::max(0.0, tr / 2 + disc)),
                            std::sqrt(std::max(0.0, tr / 2 - disc)));
    };
    const auto [a1, a2] = sd(a.cov);
    const auto [b1, b2] = sd(b.cov);
    std::printf(
        "  group %d: weight %.3f (%d chars)\n"
        "    start mean (%+.2f, %+.2f) sd %.2f x %.2f  [local units; world (%.1f, %.1f) m]\n"
        "    end   mean (%+.2f, %+.2f) sd %.2f x %.2f  [local units; world (%.1f, %.1f) m]\n",
        g, gr.weight, count, a.mean.x, a.mean.y, a1, a2, frame.to_world(a.mean).x,
        frame.to_world(a.mean).y, b.mean.x, b.mean.y, b1, b2, frame.to_world(b.mean).x,
        frame.to_world(b.mean).y);
  }
}

// [SECTION] clip evaluate (the real-data check)

nlohmann::json eval_json(const sim::RealEvalParams& p, const sim::RealEvalResult& r) {
  const double ratio =
      r.constant_velocity_error > 0 ? r.representation_error / r.constant_velocity_error : 0;
  nlohmann::json j;
  j["window"] = r.window;
  j["window_fallback"] = r.fallback;
  if (r.fallback) {
    j["window_requested"] = p.window;
    j["windows_skipped_requested"] = r.windows_skipped_requested;
  }
  j["windows"] = r.windows.size();
  j["windows_skipped"] = r.windows_skipped;
  j["representation_error"] = r.representation_error;
  j["constant_velocity_error"] = r.constant_velocity_error;
  j["ratio"] = ratio;
  j["representation_median"] = r.representation_median;
  j["constant_velocity_median"] = r.constant_velocity_median;
  j["representation_final"] = r.representation_final;
  j["constant_velocity_final"] = r.constant_velocity_final;
  j["wins"] = r.wins;
  j["beats_baseline"] = r.representation_error < r.constant_velocity_error;
  if (p.mode == sim::RealEvalMode::kForecast) {
    j["orca_goal_error"] = r.orca_error;
    j["wins_orca"] = r.wins_orca;
  }
  nlohmann::json per = nlohmann::json::array();
  for (const auto& w : r.windows) {
    nlohmann::json e = {{"t0", w.t0},
                        {"agents", w.agents},
                        {"groups", w.groups},
                        {"spread_end_m", w.spread_end},
                        {"representation_error", w.representation_error},
                        {"constant_velocity_error", w.constant_velocity_error},
                        {"representation_final", w.representation_final},
                        {"constant_velocity_final", w.constant_velocity_final},
                        {"representation_error_m", w.representation_error_m},
                        {"constant_velocity_error_m", w.constant_velocity_error_m}};
    if (p.mode == sim::RealEvalMode::kForecast) e["orca_goal_error"] = w.orca_error;
    per.push_back(e);
  }
  j["per_window"] = per;
  return j;
}

void print_eval(const std::string& file, const sim::RealEvalParams& p,
                const sim::RealEvalResult& r) {
  const bool fc = p.mode == sim::RealEvalMode::kForecast;
  const double ratio =
      r.constant_velocity_error > 0 ? r.representation_error / r.constant_velocity_error : 0;
  std::printf(
      "%s [%s]: %zu windows of %.1f s (%d skipped: fewer than %d characters present "
      "throughout)\n",
      file.c_str(), fc ? "forecast" : "reconstruct", r.windows.size(), r.window, r.windows_skipped,
      p.min_agents);
  if (r.fallback)
    std::printf(
        "  SHORTER WINDOWS: none of the %d windows of %.1f s has %d characters present "
        "throughout, so windows of %.1f s are evaluated (--fallback-window)\n",
        r.windows_skipped_requested, p.window, p.min_agents, r.window);
  std::printf("%8s %6s %6s %8s %10s %10s %10s %10s%s\n", "t0 [s]", "chars", "groups", "spread",
              "ours", "const-vel", "ours[m]", "cv[m]", fc ? "  orca-goal" : "");
  for (const auto& w : r.windows) {
    std::printf("%8.1f %6d %6d %8.2f %10.3f %10.3f %10.3f %10.3f", w.t0, w.agents, w.groups,
                w.spread_end, w.representation_error, w.constant_velocity_error,
                w.representation_error_m, w.constant_velocity_error_m);
    if (fc) std::printf(" %10.3f", w.orca_error);
    std::printf("\n");
  }
  std::printf(
      "mean error / spread at window end:  ours %.3f  constant velocity %.3f  (ratio %.2f)\n"
      "median:                             ours %.3f  constant velocity %.3f\n"
      "at the window's last frame:         ours %.3f  constant velocity %.3f\n"
      "ours better in %d of %zu windows\n",
      r.representation_error, r.constant_velocity_error, ratio, r.representation_median,
      r.constant_velocity_median, r.representation_final, r.constant_velocity_final, r.wins,
      r.windows.size());
  if (fc)
    std::printf("ORCA toward the true end point: %.3f (ours better in %d of %zu windows)\n",
                r.orca_error, r.wins_orca, r.windows.size());
}

void run_evaluate(const std::string& file, double window_s, double fallback_s, double stride,
                  int max_windows, int max_groups, const std::string& mode,
                  const std::string& forecast, const std::string& grouping, bool json) {
  sim::CrowdClip clip;
  if (sim::Status s = load_any_clip(file, 100, 1, &clip); !s) fail(s.message());
  sim::RealEvalParams p = sim::default_real_eval_params();
  p.window = window_s;
  p.fallback_window = fallback_s;
  p.forecast = forecast == "replay" ? sim::ForecastRule::kReplay : sim::ForecastRule::kContinue;
  p.stride = stride;
  p.max_windows = max_windows;
  p.fit.max_groups = max_groups;
  p.fit.grouping = grouping == "trajectory" ? sim::MotionGrouping::kTrajectory
                                            : sim::MotionGrouping::kPhaseSpace;
  std::vector<sim::RealEvalMode> modes;
  if (mode != "forecast") modes.push_back(sim::RealEvalMode::kReconstruct);
  if (mode != "reconstruct") modes.push_back(sim::RealEvalMode::kForecast);
  nlohmann::json j;
  j["file"] = file;
  j["window"] = p.window;
  j["fallback_window"] = p.fallback_window;
  j["stride"] = p.stride > 0 ? p.stride : p.window;
  j["cv_fit_time"] = p.cv_fit_time;
  j["max_groups"] = p.fit.max_groups;
  j["grouping"] = grouping;
  j["forecast_rule"] = forecast;
  j["velocity_time"] = p.fit.velocity_time;
  for (sim::RealEvalMode m : modes) {
    p.mode = m;
    const char* name = m == sim::RealEvalMode::kForecast ? "forecast" : "reconstruct";
    sim::RealEvalResult r;
    auto progress = [&](int done, int total) {
      std::fprintf(stderr, "\r  %s: windows %d/%d", name, done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
    if (sim::Status s = sim::evaluate_real(clip, p, &r, progress); !s) fail(s.message());
    if (json)
      j[name] = eval_json(p, r);
    else
      print_eval(file, p, r);
  }
  if (json) std::cout << j.dump(1) << "\n";
}

}  // namespace

// [SECTION] Registration

void register_clip(CLI::App& app) {
  CLI::App* clip = app.add_subcommand("clip",
                                      "Crowd clips: the library, fitting, figures, the "
                                      "real-data check and a headless demo");
  clip->require_subcommand(1);

  {
    auto* c = clip->add_subcommand("list", "List the library's clips: name, label, motion type");
    static bool json = false;
    c->add_flag("--json", json, "Print JSON");
    c->callback([] { run_list(json); });
  }
  {
    auto* c = clip->add_subcommand("generate", "Generate a library clip and write it to a file");
    static std::string name, out;
    static int agents = 60;
    static std::uint64_t seed = 1;
    c->add_option("name", name, "Library clip name (see `clip list`)")->required();
    c->add_option("--agents", agents, "Number of characters [1, 100000]")
        ->check(cli::Integer(1, 100000));
    c->add_option("--seed", seed, "Random seed (deterministic)")
        ->check(cli::Integer<std::uint64_t>());
    c->add_option("--out", out, "Output file: .json (project format) or .txt (ETH/UCY)")
        ->required();
    c->callback([] { run_generate(name, agents, seed, out); });
  }
  {
    auto* c = clip->add_subcommand("fit", "Fit and print a clip's crowd-motion feature");
    static std::string what;
    static int agents = 60, steps = 16;
    static std::uint64_t seed = 1;
    static bool json = false;
    c->add_option("clip", what, "A clip file (.json or ETH/UCY .txt) or a library clip name")
        ->required();
    c->add_option("--agents", agents, "Characters for a library clip [1, 100000]")
        ->check(cli::Integer(1, 100000));
    c->add_option("--seed", seed, "Seed for a library clip")->check(cli::Integer<std::uint64_t>());
    c->add_option("--steps", steps, "Normalised time steps of the feature [2, 256]")
        ->check(cli::Integer(2, 256));
    c->add_flag("--json", json, "Print JSON (the feature in its `crowdmotion` format)");
    c->callback([] { run_fit(what, agents, seed, steps, json); });
  }
  {
    auto* c = clip->add_subcommand(
        "evaluate",
        "Real-data check on an ETH/UCY file: the fitted feature played by the simulator vs a "
        "constant-velocity baseline, on windows; errors are mean distance / crowd spread at "
        "the window end");
    static std::string file;
    static double window_s = 8, fallback_s = 4, stride = 0;
    static int max_windows = 0, max_groups = 12;
    static std::string mode = "reconstruct", grouping = "phase", forecast = "continue";
    static bool json = false;
    c->add_option("file", file, "ETH/UCY text file (frame_id ped_id x y) or .json clip")
        ->required();
    c->add_option("--window", window_s, "Window length in seconds")
        ->check(cli::Real(0, 3600, "s", true));
    c->add_option("--fallback-window", fallback_s,
                  "If no window of --window s has 5 characters present throughout (biwi_eth), "
                  "evaluate windows of this length instead (said in the output); 0 = never")
        ->check(cli::Real(0, 3600, "s"));
    c->add_option("--stride", stride, "Seconds between window starts; 0 = --window")
        ->check(cli::Real(0, 3600, "s"));
    c->add_option("--max-windows", max_windows, "Evaluate at most N windows; 0 = all")
        ->check(cli::Integer<int>(0));
    c->add_option("--max-groups", max_groups,
                  "Largest group count of the fitted motion [1, 16]; BIC picks the count")
        ->check(cli::Integer(1, sim::kMaxFitGroups));
    c->add_option("--mode", mode,
                  "reconstruct (fit the whole window), forecast (fit the first half, predict "
                  "the second) or both")
        ->check(CLI::IsMember({"reconstruct", "forecast", "both"}));
    c->add_option("--forecast", forecast,
                  "forecast mode: continue (each group of the first half's motion goes on at "
                  "its velocity at the middle frame, the default) or replay (the first half's "
                  "motion played again)")
        ->check(CLI::IsMember({"continue", "replay"}));
    c->add_option("--grouping", grouping,
                  "phase (position and velocity, the default) or trajectory (the authored "
                  "clips' rule)")
        ->check(CLI::IsMember({"phase", "trajectory"}));
    c->add_flag("--json", json,
                "Print JSON: per mode (reconstruct / forecast) windows, representation_error, "
                "constant_velocity_error, orca_goal_error (forecast), per-window figures");
    c->callback([] {
      run_evaluate(file, window_s, fallback_s, stride, max_windows, max_groups, mode, forecast,
                   grouping, json);
    });
  }
  register_clip_figures(*clip);
}

}  // namespace crowdctl
