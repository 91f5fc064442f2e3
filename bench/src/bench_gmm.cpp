// bench_gmm.cpp - `crowdctl bench gmm`: our EM (sim/gmm.h) against scikit-learn 1.2's
// GaussianMixture on the same synthetic 2-D data, same settings and same initial parameters,
// side by side in one run. Reports time ratios and mean log-likelihoods for one fit (K = 4)
// and for a BIC sweep (K = 1..6).
//
// [SECTION] Synthetic data
// [SECTION] Running the reference (bench/gmm_sklearn.py under /usr/bin/python3)
// [SECTION] The benchmark
// [SECTION] Registration
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "bench.h"
#include "sim/file_io.h"
#include "sim/gmm.h"
#include "sim/motion.h"

namespace crowdctl {
namespace {

struct GmmBenchOptions {
  int points = 10000;
  int repeats = 15;
  int k = 4;
  int k_max = 6;
  std::uint64_t seed = 1;
  std::string python = "/usr/bin/python3";
  std::string script;  // empty: located next to the source tree
  bool json = false;
  bool quiet = false;
};

// [SECTION] Synthetic data

/// `n` 2-D points from 4 overlapping Gaussian clusters (synthetic; deterministic for `seed`).
Eigen::MatrixXd synthetic_points(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0, 1);
  const double w[4] = {0.4, 0.3, 0.2, 0.1};
  const double mean[4][2] = {{0, 0}, {4, 1}, {1, 5}, {6, 6}};
  const double L[4][3] = {{1.0, 0.3, 0.8}, {0.7, -0.4, 1.2}, {1.5, 0.0, 0.5}, {0.6, 0.2, 0.6}};
  Eigen::MatrixXd X(n, 2);
  std::discrete_distribution<int> pick(w, w + 4);
  for (int i = 0; i < n; ++i) {
    const int j = pick(rng);
    const double z0 = nd(rng), z1 = nd(rng);
    X(i, 0) = mean[j][0] + L[j][0] * z0;
    X(i, 1) = mean[j][1] + L[j][1] * z0 + L[j][2] * z1;
  }
  return X;
}

nlohmann::json model_json(const sim::Gmm& g) {
  nlohmann::json j;
  j["k"] = g.k();
  j["weights"] = g.weights;
  nlohmann::json means = nlohmann::json::array(), covs = nlohmann::json::array();
  for (int c = 0; c < g.k(); ++c) {  // any dimension (2-D points, 4-D phase points)
    nlohmann::json m = nlohmann::json::array(), cv = nlohmann::json::array();
    for (int r = 0; r < g.dim; ++r) {
      m.push_back(g.means[c](r));
      nlohmann::json row = nlohmann::json::array();
      for (int q = 0; q < g.dim; ++q) row.push_back(g.covs[c](r, q));
      cv.push_back(row);
    }
    means.push_back(m);
    covs.push_back(cv);
  }
  j["means"] = means;
  j["covariances"] = covs;
  return j;
}

// [SECTION] Running the reference

std::string locate_script(const std::string& override_path) {
  if (!override_path.empty()) return override_path;
  std::error_code ec;
  std::vector<std::filesystem::path> candidates;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // The binary is <source>/build*/tools/crowdctl: <exe dir>/../../bench.
    candidates.push_back(exe.parent_path().parent_path().parent_path() / "bench" /
                         "gmm_sklearn.py");
    candidates.push_back(exe.parent_path().parent_path() / "bench" / "gmm_sklearn.py");
  }
  candidates.push_back(std::filesystem::current_path(ec) / "bench" / "gmm_sklearn.py");
  for (const auto& c : candidates)
    if (std::filesystem::is_regular_file(c, ec)) return c.string();
  return "";
}

/// Runs `python script a b`, capturing stdout (stderr passes through). Returns the exit code
/// (-1 if it could not be started).
int run_capture(const std::vector<std::string>& argv, std::string* out) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  char buf[4096];
  ssize_t r;
  while ((r = read(fds[0], buf, sizeof buf)) > 0) out->append(buf, static_cast<size_t>(r));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// [SECTION] The benchmark

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
std::vector<double> time_ms(int repeats, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return t;
}

/// Thread CPU time of each of `repeats` runs of f, ms (the machine is shared: wall time includes
/// waiting for a core, this does not).
template <class F>
std::vector<double> cpu_ms(int repeats, F&& f) {
  auto now = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now();
    f();
    t.push_back(now() - t0);
  }
  return t;
}

[[noreturn]] void bench_fail(const std::string& m) {
  std::cerr << "crowdctl bench gmm: " << m << "\n";
  throw CLI::RuntimeError(1);
}

/// Runs the reference (bench/gmm_sklearn.py) on X: one fit of K = k_fit and a sweep
/// K = 1..k_max, each from our initial model of restart 0. Returns its JSON, or sets *error.
nlohmann::json run_reference(const GmmBenchOptions& o, const Eigen::MatrixXd& X,
                             const sim::GmmParams& gp, int k_fit, int k_max,
                             const std::function<void(const std::string&)>& progress,
                             std::string* error, std::string* script_out) {
  nlohmann::json ref;
  std::string& ref_error = *error;
  const std::string script = locate_script(o.script);
  *script_out = script;
  std::error_code ec;
  const auto dir =
      std::filesystem::temp_directory_path(ec) / ("crowdctl-bench-gmm-" + std::to_string(getpid()));
  if (script.empty()) {
    ref_error = "reference script bench/gmm_sklearn.py not found (use --reference-script)";
  } else if (!std::filesystem::exists(o.python, ec)) {
    ref_error = "python interpreter " + o.python +
                " not found (scikit-learn 1.2.1 needs "
                "Debian's python3-sklearn under /usr/bin/python3)";
  } else {
    std::filesystem::create_directories(dir, ec);
    const auto pts = dir / "points.csv", init = dir / "init.json";
    std::string points_text;
    char num[32];
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      for (Eigen::Index c = 0; c < X.cols(); ++c) {
        std::snprintf(num, sizeof num, c + 1 < X.cols() ? "%.17g " : "%.17g\n", X(i, c));
        points_text += num;
      }
    }
    nlohmann::json cfg;
    cfg["tol"] = gp.tol;
    cfg["reg_covar"] = gp.reg_covar;
    cfg["max_iter"] = gp.max_iter;
    cfg["repeats"] = o.repeats;
    sim::Gmm g0;
    sim::GmmParams pf = gp;
    pf.k = k_fit;
    (void)sim::gmm_initial_model(X, {}, pf, 0, &g0);
    cfg["fit"] = model_json(g0);
    cfg["sweep"] = nlohmann::json::array();
    for (int k = 1; k <= k_max; ++k) {
      sim::GmmParams p = gp;
      p.k = k;
      (void)sim::gmm_initial_model(X, {}, p, 0, &g0);
      cfg["sweep"].push_back(model_json(g0));
    }
    // The reference's inputs: a cut file (full disk) would give it other points, so a failed
    // write is the reference's error, not a silent difference.
    sim::Status ws = sim::write_file_atomic(pts.string(), points_text);
    if (ws) ws = sim::write_file_atomic(init.string(), cfg.dump());
    if (!ws) {
      ref_error = ws.message();
    } else {
      progress("reference: " + o.python + " " + script);
      std::string out;
      const int rc = run_capture({o.python, script, pts.string(), init.string()}, &out);
      try {
        ref = nlohmann::json::parse(out);
        if (ref.contains("error")) ref_error = ref["error"].get<std::string>();
      } catch (const std::exception&) {
        ref_error = "reference script failed (exit " + std::to_string(rc) + "), output: " + out;
      }
      if (rc != 0 && ref_error.empty()) ref_error = "reference exited with " + std::to_string(rc);
    }
    std::filesystem::remove_all(dir, ec);
  }
  return ref;
}

/// Phase-space points of a synthetic dense crowd: 50 people on an interleaved lattice 0.8 m
/// apart walking in four headings (east, west, north, south; 1.2-1.4 m/s, deterministic
/// wobble) for 8 s sampled every 0.4 s, as the phase-space grouping builds them
/// (velocity_time 8 s, 8 key frames: 400 4-D points). Also returns the clip.
Eigen::MatrixXd phase_bench_points(sim::CrowdClip* clip, const sim::MotionFitParams& fp) {
  clip->name = clip->label = "synthetic_four_flows";
  clip->duration = 8;
  for (int k = 0; k < 50; ++k) {
    sim::Track tr;
    tr.id = k;
    const double x0 = 0.8 * (k % 7), y0 = 0.8 * (k / 7);
    const double sp = 1.3 + 0.1 * std::sin(2.3 * k);
    const double hx[4] = {1, -1, 0, 0}, hy[4] = {0, 0, 1, -1};
    for (int i = 0; i <= 20; ++i) {
      const double t = 0.4 * i;
      tr.t.push_back(t);
      tr.p.push_back({x0 + sp * hx[k % 4] * t + 0.05 * std::sin(0.9 * t + k),
                      y0 + sp * hy[k % 4] * t + 0.05 * std::cos(0.7 * t + k)});
    }
    clip->tracks.push_back(tr);
  }
  std::vector<double> rows;
  if (sim::Status s = sim::phase_space_points(*clip, fp, &rows); !s) bench_fail(s.message());
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size() / 4);
  Eigen::MatrixXd X(n, 4);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c) X(i, c) = rows[static_cast<size_t>(i) * 4 + c];
  return X;
}

void run_gmm_bench(const GmmBenchOptions& o) {
  auto progress = [&](const std::string& s) {
    if (!o.quiet) std::cerr << "[bench gmm] " << s << "\n";
  };
  const Eigen::MatrixXd X = synthetic_points(o.points, o.seed);
  sim::GmmParams gp;
  gp.k = o.k;
  gp.tol = 1e-3;
  gp.reg_covar = 1e-6;
  gp.max_iter = 100;
  gp.restarts = 1;
  gp.seed = o.seed;

  // Ours: one fit and the sweep, timed over repeats (after one warm-up run each).
  progress("ours: fit K=" + std::to_string(o.k) + " x " + std::to_string(o.repeats));
  sim::Gmm fit;
  if (sim::Status s = sim::fit_gmm(X, {}, gp, &fit); !s) bench_fail(s.message());
  auto fit_t = time_ms(o.repeats, [&] { (void)sim::fit_gmm(X, {}, gp, &fit); });
  progress("ours: BIC sweep K=1.." + std::to_string(o.k_max) + " x " + std::to_string(o.repeats));
  sim::GmmSelection sel;
  if (sim::Status s = sim::select_gmm(X, {}, 1, o.k_max, gp, sim::Criterion::BIC, &sel); !s)
    bench_fail(s.message());
  auto sweep_t = time_ms(
      o.repeats, [&] { (void)sim::select_gmm(X, {}, 1, o.k_max, gp, sim::Criterion::BIC, &sel); });
  // Our per-k models of the sweep (same seeds as select_gmm uses) for the per-k table.
  std::vector<sim::Gmm> per_k;
  for (int k = 1; k <= o.k_max; ++k) {
    sim::GmmParams p = gp;
    p.k = k;
    sim::Gmm g;
    (void)sim::fit_gmm(X, {}, p, &g);
    per_k.push_back(g);
  }

  nlohmann::json ref;
  std::string ref_error, script;
  ref = run_reference(o, X, gp, o.k, o.k_max, progress, &ref_error, &script);
  const bool have_ref = ref_error.empty();

  const double ours_fit = median(fit_t), ours_sweep = median(sweep_t);
  nlohmann::json j;
  j["data"] = "synthetic: " + std::to_string(o.points) +
              " 2-D points from 4 overlapping Gaussian clusters (seed " + std::to_string(o.seed) +
              ")";
  j["settings"] = {{"k", o.k},
                   {"covariance", "full"},
                   {"tol", gp.tol},
                   {"reg_covar", gp.reg_covar},
                   {"max_iter", gp.max_iter},
                   {"n_init", 1},
                   {"init",
                    "crowdctl k-means++ (+Lloyd) initial model, passed to scikit-learn "
                    "via weights_init/means_init/precisions_init"}};
  j["points"] = o.points;
  j["repeats"] = o.repeats;
  j["timing"] =
      "median over repeats; ours steady_clock around fit_gmm/select_gmm (including "
      "initialisation); reference time.perf_counter around GaussianMixture.fit()";
  auto section = [&](double ours_ms, double ours_ll, int ours_iter, const char* key) {
    nlohmann::json s;
    s["ours_ms"] = ours_ms;
    s["ours_loglik"] = ours_ll;
    s["ours_iterations"] = ours_iter;
    s["target_ratio"] = 0.2;
    if (have_ref) {
      const auto& r = ref[key];
      const double rms = r["ms_median"].get<double>();
      const double rll =
          r.contains("best_loglik") ? r["best_loglik"].get<double>() : r["loglik"].get<double>();
      s["reference_ms"] = rms;
      s["reference_loglik"] = rll;
      s["ratio"] = ours_ms / rms;
      s["loglik_diff"] = std::abs(ours_ll - rll);
      s["pass"] = ours_ms / rms <= 0.2 && std::abs(ours_ll - rll) <= 1e-3;
    } else {
      s["reference_ms"] = nullptr;
      s["reference_loglik"] = nullptr;
      s["ratio"] = nullptr;
      s["pass"] = nullptr;
    }
    return s;
  };
  j["fit"] = section(ours_fit, fit.mean_log_likelihood, fit.iterations, "fit");
  if (have_ref) j["fit"]["reference_iterations"] = ref["fit"]["n_iter"];
  j["sweep"] = section(ours_sweep, sel.best.mean_log_likelihood, 0, "sweep");
  j["sweep"].erase("ours_iterations");
  j["sweep"]["ks"] = sel.ks;
  j["sweep"]["ours_bic"] = sel.scores;
  j["sweep"]["ours_best_k"] = sel.best.k();
  std::vector<double> lls;
  std::vector<int> its;
  for (const auto& g : per_k) {
    lls.push_back(g.mean_log_likelihood);
    its.push_back(g.iterations);
  }
  j["sweep"]["ours_loglik_per_k"] = lls;
  j["sweep"]["ours_iterations_per_k"] = its;
  if (have_ref) {
    j["sweep"]["reference_best_k"] = ref["sweep"]["best_k"];
    j["sweep"]["reference_bic"] = ref["sweep"]["bic"];
    j["sweep"]["reference_loglik_per_k"] = ref["sweep"]["loglik"];
    j["sweep"]["reference_iterations_per_k"] = ref["sweep"]["n_iter"];
  }
  j["reference"] = {{"available", have_ref}, {"script", script}, {"python", o.python}};
  if (have_ref) {
    j["reference"]["implementation"] =
        "scikit-learn " + ref["sklearn_version"].get<std::string>() + " GaussianMixture";
  } else {
    j["reference"]["error"] = ref_error;
  }

  // The phase-space grouping's mixture work (4-D, 400 points) and the whole motion fit.
  sim::MotionFitParams fp;
  fp.grouping = sim::MotionGrouping::kPhaseSpace;
  fp.steps = 21;
  fp.max_groups = 12;
  fp.velocity_time = 8;
  fp.key_frames = 8;
  sim::CrowdClip pclip;
  const Eigen::MatrixXd P = phase_bench_points(&pclip, fp);
  sim::GmmParams pg;
  pg.k = 4;
  pg.tol = 1e-3;
  pg.reg_covar = fp.group_noise * fp.group_noise;
  pg.max_iter = 200;
  pg.restarts = 1;
  pg.seed = o.seed;
  progress("ours: phase-space fit K=4 and BIC sweep K=1..12 x " + std::to_string(o.repeats));
  sim::Gmm pfit;
  if (sim::Status s = sim::fit_gmm(P, {}, pg, &pfit); !s) bench_fail(s.message());
  const double p_fit_ms = median(time_ms(o.repeats, [&] { (void)sim::fit_gmm(P, {}, pg, &pfit); }));
  sim::GmmSelection psel;
  if (sim::Status s = sim::select_gmm(P, {}, 1, 12, pg, sim::Criterion::BIC, &psel); !s)
    bench_fail(s.message());
  const double p_sweep_ms = median(time_ms(
      o.repeats, [&] { (void)sim::select_gmm(P, {}, 1, 12, pg, sim::Criterion::BIC, &psel); }));
  // The grouping's own sweep (what fit_crowd_motion runs): k = 1 from k-means++, each larger k
  // warm-started from the previous one with its widest component split, stopped 3 k after the
  // lowest BIC; the grouping's settings (max_iter 100).
  sim::GmmParams gs = pg;
  gs.max_iter = 100;
  sim::GmmSelection gsel;
  auto grouping_sweep = [&] {
    return sim::select_gmm_split(P, {}, fp.max_groups, gs, sim::Criterion::BIC, 3, &gsel);
  };
  if (sim::Status s = grouping_sweep(); !s) bench_fail(s.message());
  const double p_group_ms = median(time_ms(o.repeats, [&] { (void)grouping_sweep(); }));
  const double p_group_cpu = median(cpu_ms(o.repeats, [&] { (void)grouping_sweep(); }));
  sim::CrowdMotion pm;
  if (sim::Status s = sim::fit_crowd_motion(pclip, fp, &pm); !s) bench_fail(s.message());
  // Interleaved: wall and thread-CPU runs alternate, so both see the same load.
  std::vector<double> motion_wall, motion_cpu;
  for (int r = 0; r < o.repeats; ++r) {
    motion_wall.push_back(time_ms(1, [&] { (void)sim::fit_crowd_motion(pclip, fp, &pm); })[0]);
    motion_cpu.push_back(cpu_ms(1, [&] { (void)sim::fit_crowd_motion(pclip, fp, &pm); })[0]);
  }
  const double p_motion_ms = median(motion_wall), p_motion_cpu = median(motion_cpu);
  std::string perr, pscript;
  const nlohmann::json pref = run_reference(o, P, pg, 4, 12, progress, &perr, &pscript);
  const bool have_pref = perr.empty();
  nlohmann::json ph;
  ph["data"] = "synthetic: 50 people in four interleaved flows, 8 s, 400 4-D phase-space points";
  ph["settings"] = {{"covariance", "full"},
                    {"tol", pg.tol},
                    {"reg_covar", pg.reg_covar},
                    {"max_iter", pg.max_iter},
                    {"n_init", 1}};
  ph["motion_fit_ms"] = p_motion_ms;
  ph["motion_fit_thread_cpu_ms"] = p_motion_cpu;
  ph["motion_fit_groups"] = pm.num_groups();
  ph["motion_fit_target_ms"] = 20;
  ph["fit"] = {{"ours_ms", p_fit_ms}, {"ours_loglik", pfit.mean_log_likelihood}};
  ph["sweep"] = {{"ours_ms", p_sweep_ms},
                 {"ours_loglik", psel.best.mean_log_likelihood},
                 {"ours_best_k", psel.best.k()}};
  ph["grouping_sweep"] = {{"ours_ms", p_group_ms},
                          {"ours_thread_cpu_ms", p_group_cpu},
                          {"ours_ks", gsel.ks},
                          {"ours_bic", gsel.scores},
                          {"ours_best_k", gsel.best.k()},
                          {"ours_best_bic", gsel.best.bic()},
                          {"ours_loglik", gsel.best.mean_log_likelihood}};
  if (have_pref) {
    // Reference: scikit-learn's sweep k = 1..12 on the same points (the sweep line's run).
    const auto& bics = pref["sweep"]["bic"];
    double best_bic = std::numeric_limits<double>::infinity();
    for (const auto& b : bics) best_bic = std::min(best_bic, b.get<double>());
    const double rms = pref["sweep"]["ms_median"].get<double>();
    ph["grouping_sweep"]["reference_ms"] = rms;
    ph["grouping_sweep"]["reference"] =
        "scikit-learn GaussianMixture k = 1..12 from our k-means++ initial models (the sweep "
        "line's run), lowest BIC";
    ph["grouping_sweep"]["ratio"] = p_group_ms / rms;
    ph["grouping_sweep"]["reference_best_k"] = pref["sweep"]["best_k"];
    ph["grouping_sweep"]["reference_best_bic"] = best_bic;
  }
  if (have_pref) {
    for (const char* key : {"fit", "sweep"}) {
      const auto& r = pref[key];
      const double rms = r["ms_median"].get<double>();
      const double rll =
          r.contains("best_loglik") ? r["best_loglik"].get<double>() : r["loglik"].get<double>();
      ph[key]["reference_ms"] = rms;
      ph[key]["reference_loglik"] = rll;
      ph[key]["ratio"] = ph[key]["ours_ms"].get<double>() / rms;
      ph[key]["loglik_diff"] = std::abs(ph[key]["ours_loglik"].get<double>() - rll);
    }
    ph["sweep"]["reference_best_k"] = pref["sweep"]["best_k"];
  } else {
    ph["reference_error"] = perr;
  }
  j["phase_space"] = ph;

  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("crowdctl bench gmm - %s\n", j["data"].get<std::string>().c_str());
  std::printf(
      "settings: K=%d full, tol %g, reg_covar %g, max_iter %d, n_init 1, same initial "
      "model for both; median of %d runs\n",
      o.k, gp.tol, gp.reg_covar, gp.max_iter, o.repeats);
  if (!have_ref) std::printf("REFERENCE UNAVAILABLE: %s\n", ref_error.c_str());
  auto row = [&](const char* name, const nlohmann::json& s) {
    if (have_ref)
      std::printf(
          "%-16s ours %8.3f ms  reference %8.3f ms  ratio %.3f (target <= 0.2)  "
          "loglik ours %.6f ref %.6f (|diff| %.2g, target <= 1e-3)  %s\n",
          name, s["ours_ms"].get<double>(), s["reference_ms"].get<double>(),
          s["ratio"].get<double>(), s["ours_loglik"].get<double>(),
          s["reference_loglik"].get<double>(), s["loglik_diff"].get<double>(),
          s["pass"].get<bool>() ? "PASS" : "FAIL");
    else
      std::printf("%-16s ours %8.3f ms  loglik %.6f\n", name, s["ours_ms"].get<double>(),
                  s["ours_loglik"].get<double>());
  };
  row(("fit K=" + std::to_string(o.k)).c_str(), j["fit"]);
  std::printf("                 EM iterations: ours %d", fit.iterations);
  if (have_ref) std::printf(", reference %d", ref["fit"]["n_iter"].get<int>());
  std::printf("\n");
  row(("BIC sweep 1.." + std::to_string(o.k_max)).c_str(), j["sweep"]);
  std::printf("                 best K by BIC: ours %d", sel.best.k());
  if (have_ref) std::printf(", reference %d", ref["sweep"]["best_k"].get<int>());
  std::printf("\n");
  std::printf("phase space (%s):\n", ph["data"].get<std::string>().c_str());
  for (const char* key : {"fit", "sweep"}) {
    const auto& r = ph[key];
    std::printf("%-16s ours %8.3f ms", key[0] == 'f' ? "fit K=4" : "BIC sweep 1..12",
                r["ours_ms"].get<double>());
    if (have_pref)
      std::printf("  reference %8.3f ms  ratio %.3f  loglik ours %.6f ref %.6f (|diff| %.2g)",
                  r["reference_ms"].get<double>(), r["ratio"].get<double>(),
                  r["ours_loglik"].get<double>(), r["reference_loglik"].get<double>(),
                  r["loglik_diff"].get<double>());
    std::printf("\n");
  }
  std::printf("                 best K by BIC: ours %d", psel.best.k());
  if (have_pref) std::printf(", reference %d", pref["sweep"]["best_k"].get<int>());
  std::printf("\n%-16s ours %8.3f ms (thread CPU %.3f ms)", "grouping sweep", p_group_ms,
              p_group_cpu);
  if (have_pref)
    std::printf("  reference (sweep 1..12) %8.3f ms  ratio %.3f",
                pref["sweep"]["ms_median"].get<double>(),
                ph["grouping_sweep"]["ratio"].get<double>());
  std::printf("\n                 split warm starts, k = 1..%d: best K %d, BIC %.2f",
              gsel.ks.empty() ? 0 : gsel.ks.back(), gsel.best.k(), gsel.best.bic());
  if (have_pref)
    std::printf(" (reference best K %d, BIC %.2f)", pref["sweep"]["best_k"].get<int>(),
                ph["grouping_sweep"]["reference_best_bic"].get<double>());
  std::printf(
      "\nfit_crowd_motion (phase space, the whole feature): %.3f ms wall, %.3f ms thread CPU, %d "
      "groups (target < 20 ms)\n",
      p_motion_ms, p_motion_cpu, pm.num_groups());
  if (!have_pref) std::printf("phase-space reference unavailable: %s\n", perr.c_str());
  if (have_ref)
    std::printf("reference: %s\n", j["reference"]["implementation"].get<std::string>().c_str());
}

}  // namespace

// [SECTION] Registration

void register_bench_gmm(CLI::App& bench) {
  auto o = std::make_shared<GmmBenchOptions>();
  CLI::App* cmd = bench.add_subcommand(
      "gmm",
      "EM fit of 2-D points (K=4, full) and BIC sweep K=1..6 vs scikit-learn 1.2 "
      "GaussianMixture, same data, settings and initial model (synthetic data)");
  cmd->add_option("--points", o->points, "number of synthetic 2-D points (default 10000)")
      ->check(cli::Integer(10, 10000000));
  cmd->add_option("--repeats", o->repeats,
                  "timed runs per side; the median is reported (default 15)")
      ->check(cli::Integer(1, 1000));
  cmd->add_option("--seed", o->seed, "seed of the synthetic data and of k-means++ (default 1)")
      ->check(cli::Integer<std::uint64_t>());
  cmd->add_option("--python", o->python,
                  "python interpreter with scikit-learn (default /usr/bin/python3)");
  cmd->add_option("--reference-script", o->script,
                  "path of gmm_sklearn.py (default: <exe>/../../bench/gmm_sklearn.py)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->add_flag("--quiet", o->quiet, "no progress on stderr");
  cmd->callback([o]() { run_gmm_bench(*o); });
}

}  // namespace crowdctl
