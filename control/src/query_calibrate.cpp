// query_calibrate.cpp - tuning the unknown-gesture rule on synthetic data only: held-out
// synthetic command gestures (positives) against synthetic doodles (negatives).
#include <cmath>
#include <random>

#include "control/query.h"

namespace control {

std::vector<Recording> synthetic_doodles(int count, std::uint64_t seed) {
  std::vector<Recording> out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 1);
  const double kPi = 3.14159265358979323846;
  for (int d = 0; d < count; ++d) {
    Recording r;
    RecordingMeta& m = r.meta;
    m.designer = "synthetic:doodler";
    m.source = "synthetic-doodle";
    m.screen_w = 1280;
    m.screen_h = 720;
    m.screen_dpi = 96;
    const double spread_px = 96;  // the crowd's spread shown as ~1 inch, as synth.cpp does
    m.crowd.centroid = {0, 0};
    m.crowd.spread = 2.5;
    m.world_per_px = m.crowd.spread / spread_px;
    const double cx = 640, cy = 360;
    m.world_origin = {-cx * m.world_per_px, cy * m.world_per_px};
    const double size = 1 + 4 * U(rng);  // local units (crowd spreads)
    const Vec2 centre{1.5 * (2 * U(rng) - 1), 1.5 * (2 * U(rng) - 1)};
    const int strokes = 1 + static_cast<int>(rng() % 4);
    const double speed = (300 + 900 * U(rng)) / spread_px;  // local units per second
    double t = 0;
    for (int s = 0; s < strokes; ++s) {
      std::vector<Vec2> path;
      int kind = static_cast<int>(rng() % 3);
      if (kind == 0) {  // polyline through 2-6 random points
        int n = 2 + static_cast<int>(rng() % 5);
        for (int i = 0; i < n; ++i)
          path.push_back(centre + Vec2(size * (U(rng) - 0.5), size * (U(rng) - 0.5)));
      } else if (kind == 1) {  // arc or loop
        double rad = size * (0.15 + 0.35 * U(rng));
        double a0 = 2 * kPi * U(rng), sweep = (U(rng) < 0.5 ? -1 : 1) * kPi * (0.5 + 1.7 * U(rng));
        Vec2 c = centre + Vec2(size * 0.3 * N(rng), size * 0.3 * N(rng));
        for (int i = 0; i <= 24; ++i) {
          double a = a0 + sweep * i / 24.0;
          path.push_back(c + Vec2(rad * std::cos(a), rad * std::sin(a)));
        }
      } else {  // zigzag
        int n = 3 + static_cast<int>(rng() % 5);
        double ang = 2 * kPi * U(rng);
        Vec2 dir{std::cos(ang), std::sin(ang)}, nrm{-dir.y, dir.x};
        for (int i = 0; i < n; ++i)
          path.push_back(centre + dir * (size * (i / (n - 1.0) - 0.5)) +
                         nrm * (size * 0.2 * (i % 2 ? 1 : -1)));
      }
      // Sample the path at 60 Hz at the drawing speed.
      auto to_px = [&](Vec2 l) { return Vec2(cx + l.x * spread_px, cy - l.y * spread_px); };
      Vec2 p0 = to_px(path[0]);
      r.events.push_back({TouchType::Down, 0, t, p0.x, p0.y});
      for (std::size_t i = 1; i < path.size(); ++i) {
        double len = length(path[i] - path[i - 1]);
        int steps = std::max(1, static_cast<int>(std::ceil(len / speed * 60)));
        for (int k = 1; k <= steps; ++k) {
          t += 1.0 / 60;
          Vec2 l = path[i - 1] + (path[i] - path[i - 1]) * (k / static_cast<double>(steps));
          Vec2 p = to_px(l + Vec2(0.01 * N(rng), 0.01 * N(rng)));
          r.events.push_back({TouchType::Move, 0, t, p.x, p.y});
        }
      }
      Vec2 pe = to_px(path.back());
      r.events.push_back({TouchType::Up, 0, t, pe.x, pe.y});
      t += 0.1 + 0.3 * U(rng);
    }
    out.push_back(std::move(r));
  }
  return out;
}

Status calibrate_unknown_rule(const QueryEngine& engine, const std::vector<Recording>& positives,
                              const std::vector<std::string>& positive_labels,
                              const std::vector<Recording>& negatives, Calibration* out,
                              double min_accept) {
  *out = Calibration();
  out->min_accept = min_accept;
  if (engine.size() < 2 || !(engine.base_distance() > 0))
    return Status::Error("calibration needs a database with at least 2 distinct examples");
  if (positive_labels.size() != positives.size())
    return Status::Error("calibrate_unknown_rule: one label per positive expected");
  const double base = engine.base_distance();
  // Ratio d1 / base and whether the guess is right; accepted at factor f iff ratio <= f.
  std::vector<std::pair<double, bool>> pos;
  std::vector<double> neg;
  for (std::size_t i = 0; i < positives.size(); ++i) {
    QueryAnswer a;
    if (Status s = engine.answer_recording(positives[i], &a); !s) continue;
    pos.emplace_back(a.nearest_distance / base, a.guess == positive_labels[i]);
  }
  for (const Recording& r : negatives) {
    QueryAnswer a;
    if (Status s = engine.answer_recording(r, &a); !s) continue;
    neg.push_back(a.nearest_distance / base);
  }
  if (pos.empty() || neg.empty())
    return Status::Error("calibration: no usable positives or negatives");
  if (std::isfinite(min_accept) == false)
    return Status::Error("calibration: min_accept must be finite");
  out->positives = static_cast<int>(pos.size());
  out->negatives = static_cast<int>(neg.size());
  double best = -1;
  for (double f = 0.25; f <= 4.0 + 1e-9; f += 0.125) {
    CalibrationRow row;
    row.factor = f;
    for (const auto& [r, ok] : pos) {
      if (r <= f) {
        row.accept_positive += 1;
        if (ok) row.correct_positive += 1;
      }
    }
    for (double r : neg) row.reject_negative += r > f ? 1 : 0;
    row.accept_positive /= pos.size();
    row.correct_positive /= pos.size();
    row.reject_negative /= neg.size();
    if (row.accept_positive >= min_accept && row.reject_negative > best + 1e-12)
      best = row.reject_negative, out->best_factor = f;
    out->rows.push_back(row);
  }
  return Status::Ok();
}

}  // namespace control
