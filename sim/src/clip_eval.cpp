// clip_eval.cpp - the real-data check (see clip_eval.h): crowd-motion feature + simulator vs
// a constant-velocity baseline, on windows of a real recording.
#include "sim/clip_eval.h"

#include <algorithm>
#include <cmath>

namespace sim {

RealEvalParams default_real_eval_params() {
  RealEvalParams p;
  // People in ETH/UCY walk in couples closer than 0.6 m and some run: a slightly smaller
  // radius and a higher speed cap than the game's defaults, so the simulator is not what
  // limits the reproduction.
  p.sim.radius = 0.25;
  p.sim.max_speed = 2.5;
  p.sim.max_accel = 5.0;
  p.command.blend_time = 0;  // the crowd already stands where the motion starts
  // Real crowds cross in many directions: group by phase space (docs/sim-clips.md).
  p.fit.grouping = MotionGrouping::kPhaseSpace;
  p.fit.max_groups = 12;
  p.fit.velocity_time = 8.0;
  p.fit.key_frames = 8;
  // biwi_eth: people cross the view in 5.6 s (median; 90 % within 7.6 s), so no 8-s window has
  // 5 people present throughout; 4-s windows have (docs/sim-clips.md).
  p.fallback_window = 4.0;
  return p;
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Median time between consecutive samples over all tracks (the recording's frame step).
double frame_step(const CrowdClip& clip) {
  std::vector<double> dts;
  for (const auto& tr : clip.tracks)
    for (size_t i = 1; i < tr.t.size() && dts.size() < 20000; ++i)
      dts.push_back(tr.t[i] - tr.t[i - 1]);
  const double m = median(dts);
  return m > 0 ? m : 0.4;
}

bool present_throughout(const Track& tr, double t0, double t1, double max_gap) {
  const double eps = 1e-6;
  if (tr.t.empty() || tr.t.front() > t0 + eps || tr.t.back() < t1 - eps) return false;
  for (size_t i = 1; i < tr.t.size(); ++i) {
    if (tr.t[i] < t0 || tr.t[i - 1] > t1) continue;
    if (tr.t[i] - tr.t[i - 1] > max_gap + eps) return false;
  }
  return true;
}

double rms_spread(const std::vector<Vec2>& p) {
  Vec2 c;
  for (const auto& q : p) c += q;
  c = c / static_cast<double>(p.size());
  double s = 0;
  for (const auto& q : p) s += length_sq(q - c);
  return std::sqrt(s / p.size());
}

}  // namespace

CrowdClip present_window(const CrowdClip& clip, double t0, double t1, double max_gap) {
  CrowdClip kept;
  kept.duration = clip.duration;
  kept.name = clip.name;
  kept.label = clip.label;
  kept.provenance = clip.provenance;
  for (const auto& tr : clip.tracks)
    if (present_throughout(tr, t0, t1, max_gap)) kept.tracks.push_back(tr);
  if (kept.tracks.empty()) {
    kept.duration = t1 - t0;
    return kept;
  }
  return window(kept, t0, t1);
}

Status play_motion_on(const ResampledClip& real, const std::vector<Vec2>& vel0,
                      const CrowdMotion& motion, const RealEvalParams& params,
                      std::vector<std::vector<Vec2>>* paths) {
  const int n = static_cast<int>(real.pos.size());
  if (static_cast<int>(vel0.size()) != n || real.steps < 2 || !(params.dt > 0))
    return Status::Error("play_motion_on: one velocity per character and >= 2 steps expected");
  const double edt = real.duration / (real.steps - 1);
  const int sub = std::max(1, static_cast<int>(std::ceil(edt / params.dt - 1e-9)));
  CrowdSim simu(params.sim);
  std::vector<int> agents(n);
  for (int c = 0; c < n; ++c) {
    agents[c] = simu.add_agent(real.pos[c][0]);
    simu.set_velocity(agents[c], vel0[c]);
  }
  if (Status s = simu.command(agents, motion, params.command); !s) return s;
  paths->assign(n, std::vector<Vec2>(real.steps));
  for (int c = 0; c < n; ++c) (*paths)[c][0] = real.pos[c][0];
  for (int k = 1; k < real.steps; ++k) {
    for (int s = 0; s < sub; ++s) simu.step(edt / sub);
    for (int c = 0; c < n; ++c) (*paths)[c][k] = simu.positions()[agents[c]];
  }
  return Status::Ok();
}

namespace {

/// The forecast rule kContinue: each group of `fitted` (in `fit_frame`, the first half's start
/// frame) continues from its state at the last step, its mean at its velocity over the last
/// `kv` steps, its covariance held, for `duration` s in `steps` steps, expressed in the frame the
/// simulator gives the crowd standing at `at_mid` (centroid, RMS spread floored at min_spread).
CrowdMotion continue_motion(const CrowdMotion& fitted, const CrowdFrame& fit_frame,
                            const std::vector<Vec2>& at_mid, double min_spread, int kv,
                            double duration, int steps) {
  Vec2 c;
  for (const Vec2& p : at_mid) c += p;
  c = c / static_cast<double>(at_mid.size());
  double ss = 0;
  for (const Vec2& p : at_mid) ss += length_sq(p - c);
  CrowdFrame mid;
  mid.centroid = c;
  mid.spread = std::max(std::sqrt(ss / at_mid.size()), min_spread);
  const int last = fitted.steps - 1, back = std::clamp(kv, 1, last);
  const double step_dt = fitted.duration / last;
  CrowdMotion o;
  o.steps = steps;
  o.duration = duration;
  o.label = fitted.label;
  const double r = fit_frame.spread / mid.spread;
  for (const MotionGroup& g : fitted.groups) {
    const Vec2 m = fit_frame.to_world(g.steps[last].mean);
    const Vec2 v = (g.steps[last].mean - g.steps[last - back].mean) *
                   (fit_frame.spread / (back * step_dt));  // world m/s
    MotionGroup h;
    h.weight = g.weight;
    const Mat2& gc = g.steps[last].cov;
    const Mat2 cov{gc.xx * r * r, gc.xy * r * r, gc.yy * r * r};
    for (int i = 0; i < steps; ++i) {
      const double t = duration * i / (steps - 1);
      h.steps.push_back(Gaussian2{mid.to_local(m + v * t), cov});
    }
    o.groups.push_back(std::move(h));
  }
  return o;
}

/// evaluate_real for windows of params.window s (validated by the caller).
Status evaluate_windows(const CrowdClip& clip, const RealEvalParams& params, RealEvalResult* out,
                        const std::function<void(int, int)>& progress) {
  *out = RealEvalResult{};
  out->window = params.window;
  const double stride = params.stride > 0 ? params.stride : params.window;
  const double fdt = frame_step(clip);
  const int E = std::clamp(static_cast<int>(std::lround(params.window / fdt)) + 1, 2, 256);
  const double edt = params.window / (E - 1);  // evaluation interval (one recording frame)
  const int cv_k = std::clamp(static_cast<int>(std::lround(params.cv_fit_time / edt)), 1, E - 1);
  const int sub = std::max(1, static_cast<int>(std::ceil(edt / params.dt - 1e-9)));
  const double dt = edt / sub;

  std::vector<double> starts;
  for (double t0 = 0; t0 + params.window <= clip.duration + 1e-9; t0 += stride)
    starts.push_back(t0);
  if (params.max_windows > 0 && static_cast<int>(starts.size()) > params.max_windows)
    starts.resize(params.max_windows);

  int done = 0;
  for (double t0 : starts) {
    const double t1 = t0 + params.window;
    CrowdClip kept;
    kept.duration = clip.duration;
    kept.name = clip.name;
    for (const auto& tr : clip.tracks)
      if (present_throughout(tr, t0, t1, params.max_gap)) kept.tracks.push_back(tr);
    if (static_cast<int>(kept.tracks.size()) < params.min_agents) {
      ++out->windows_skipped;
      if (progress) progress(++done, static_cast<int>(starts.size()));
      continue;
    }
    const CrowdClip w = window(kept, t0, t1);
    const ResampledClip real = resample(w, E);
    const int n = static_cast<int>(real.pos.size());
    const bool forecast = params.mode == RealEvalMode::kForecast;
    // Forecast: fit on frames 0..mid, predict frames mid+1..E-1 from the frame `mid`.
    const int mid = forecast ? (E - 1) / 2 : 0;
    if (forecast && mid < 1)
      return Status::Error("evaluate_real: the window has too few frames for a forecast");
    const int kv = forecast ? std::min(cv_k, mid) : cv_k;  // frames of the velocity estimate
    // Each person's velocity as the baseline sees it (from frames [k0 - kv, k0] or [0, kv]).
    std::vector<Vec2> vel0(n);
    for (int c = 0; c < n; ++c)
      vel0[c] = forecast ? (real.pos[c][mid] - real.pos[c][mid - kv]) / (kv * edt)
                         : (real.pos[c][kv] - real.pos[c][0]) / (kv * edt);

    MotionFitParams fp = params.fit;
    CrowdClip fit_clip = forecast ? window(w, 0, mid * edt) : w;
    fp.steps = mid > 0 ? mid + 1 : E;
    fp.trajectory_samples = std::min(fp.trajectory_samples, fp.steps);
    CrowdMotion motion;
    if (Status s = fit_crowd_motion(fit_clip, fp, &motion); !s)
      return Status::Error("evaluate_real: window at " + std::to_string(t0) + " s: " + s.message());
    if (forecast && params.forecast == ForecastRule::kContinue) {
      std::vector<Vec2> at_mid(n);
      for (int c = 0; c < n; ++c) at_mid[c] = real.pos[c][mid];
      motion = continue_motion(motion, start_frame(fit_clip), at_mid, params.sim.min_spread, kv,
                               (E - 1 - mid) * edt, E - mid);
    }

    CrowdSim simu(params.sim);
    std::vector<int> agents(n);
    for (int c = 0; c < n; ++c) {
      agents[c] = simu.add_agent(real.pos[c][mid]);
      simu.set_velocity(agents[c], vel0[c]);
    }
    if (Status s = simu.command(agents, motion, params.command); !s)
      return Status::Error("evaluate_real: window at " + std::to_string(t0) + " s: " + s.message());
    // Forecast's second baseline: plain ORCA, each person walking to its true end point at the
    // crowd's median observed speed.
    std::vector<double> speeds;
    for (const Vec2& v : vel0) speeds.push_back(length(v));
    CrowdSimDef od = params.sim;
    od.goal_speed = std::clamp(median(speeds), 0.0, od.max_speed);
    CrowdSim orca(od);
    if (forecast)
      for (int c = 0; c < n; ++c) {
        orca.add_agent(real.pos[c][mid]);
        orca.set_velocity(c, vel0[c]);
        orca.set_goal(c, real.pos[c][E - 1]);
      }

    std::vector<Vec2> final_real(n);
    for (int c = 0; c < n; ++c) final_real[c] = real.pos[c][E - 1];
    const double spread = std::max(0.3, rms_spread(final_real));  // floored: see docs

    double ours = 0, cv = 0, orca_err = 0, ours_final = 0, cv_final = 0;
    for (int k = mid + 1; k < E; ++k) {
      for (int s = 0; s < sub; ++s) simu.step(dt);
      if (forecast)
        for (int s = 0; s < sub; ++s) orca.step(dt);
      const auto& pos = simu.positions();
      const double tau = (k - mid) * edt;
      double e_ours = 0, e_cv = 0, e_orca = 0;
      for (int c = 0; c < n; ++c) {
        const Vec2 pred = real.pos[c][mid] + vel0[c] * tau;
        e_ours += length(pos[agents[c]] - real.pos[c][k]);
        e_cv += length(pred - real.pos[c][k]);
        if (forecast) e_orca += length(orca.positions()[c] - real.pos[c][k]);
      }
      e_ours /= n;
      e_cv /= n;
      ours += e_ours;
      cv += e_cv;
      orca_err += e_orca / n;
      if (k == E - 1) ours_final = e_ours, cv_final = e_cv;
    }
    const int frames = E - 1 - mid;
    ours /= frames;
    cv /= frames;
    orca_err /= frames;
    RealEvalWindow rw;
    rw.t0 = t0;
    rw.agents = n;
    rw.groups = motion.num_groups();
    rw.spread_end = spread;
    rw.representation_error_m = ours;
    rw.constant_velocity_error_m = cv;
    rw.representation_error = ours / spread;
    rw.constant_velocity_error = cv / spread;
    rw.representation_final = ours_final / spread;
    rw.constant_velocity_final = cv_final / spread;
    rw.orca_error = forecast ? orca_err / spread : -1;
    if (!std::isfinite(rw.representation_error) || !std::isfinite(rw.constant_velocity_error))
      return Status::Error("evaluate_real: non-finite error in window at " + std::to_string(t0) +
                           " s (a bug: please report)");
    out->windows.push_back(rw);
    if (progress) progress(++done, static_cast<int>(starts.size()));
  }
  if (out->windows.empty()) return Status::Ok();
  std::vector<double> a, b;
  for (const auto& rw : out->windows) {
    out->representation_error += rw.representation_error;
    out->constant_velocity_error += rw.constant_velocity_error;
    out->representation_final += rw.representation_final;
    out->constant_velocity_final += rw.constant_velocity_final;
    out->wins += rw.representation_error < rw.constant_velocity_error;
    if (rw.orca_error >= 0) {
      out->orca_error = (out->orca_error < 0 ? 0 : out->orca_error) + rw.orca_error;
      out->wins_orca += rw.representation_error < rw.orca_error;
    }
    a.push_back(rw.representation_error);
    b.push_back(rw.constant_velocity_error);
  }
  const double m = static_cast<double>(out->windows.size());
  out->representation_error /= m;
  out->constant_velocity_error /= m;
  out->representation_final /= m;
  out->constant_velocity_final /= m;
  if (out->orca_error >= 0) out->orca_error /= m;
  out->representation_median = median(a);
  out->constant_velocity_median = median(b);
  return Status::Ok();
}

}  // namespace

Status evaluate_real(const CrowdClip& clip, const RealEvalParams& params, RealEvalResult* out,
                     const std::function<void(int, int)>& progress) {
  if (!std::isfinite(params.window) || !(params.window > 0))
    return Status::Error("evaluate_real: window must be > 0 s, got " +
                         std::to_string(params.window));
  if (!std::isfinite(params.stride) || params.stride < 0)
    return Status::Error("evaluate_real: stride must be >= 0 s");
  if (!std::isfinite(params.cv_fit_time) || !(params.cv_fit_time > 0) ||
      !(params.cv_fit_time < params.window))
    return Status::Error("evaluate_real: cv_fit_time must be in (0, window) s");
  // The fallback applies only to windows shorter than the requested ones.
  const bool fallback = params.fallback_window > 0 && params.fallback_window < params.window;
  if (!std::isfinite(params.fallback_window) || params.fallback_window < 0 ||
      (fallback && !(params.fallback_window > params.cv_fit_time)))
    return Status::Error("evaluate_real: fallback_window must be 0 or > cv_fit_time s");
  if (!std::isfinite(params.dt) || !(params.dt > 0) || params.dt > 0.2)
    return Status::Error("evaluate_real: dt must be in (0, 0.2] s");
  if (!(params.max_gap >= 0) || params.min_agents < 1 || params.max_windows < 0)
    return Status::Error("evaluate_real: max_gap >= 0, min_agents >= 1, max_windows >= 0");
  if (params.window > clip.duration + 1e-9)
    return Status::Error("evaluate_real: the clip (" + std::to_string(clip.duration) +
                         " s) is shorter than one window (" + std::to_string(params.window) +
                         " s)");
  if (Status s = evaluate_windows(clip, params, out, progress); !s) return s;
  if (out->windows.empty() && fallback) {
    const int skipped = out->windows_skipped;
    RealEvalParams q = params;
    q.window = params.fallback_window;
    if (Status s = evaluate_windows(clip, q, out, progress); !s) return s;
    out->fallback = true;
    out->windows_skipped_requested = skipped;
  }
  if (out->windows.empty())
    return Status::Error(
        "evaluate_real: no window has at least " + std::to_string(params.min_agents) +
        " characters present throughout (windows of " + std::to_string(params.window) + " s" +
        (fallback ? " and of " + std::to_string(params.fallback_window) + " s" : std::string()) +
        ")");
  return Status::Ok();
}

}  // namespace sim
