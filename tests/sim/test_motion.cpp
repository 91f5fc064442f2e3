// test_motion.cpp - the crowd-motion feature: grouping (split, line, move, expand, noise),
// partial presence, degenerate crowds, W2, distance, interpolation, resampling, JSON.
#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>

#include "real_data.h"
#include "sim/crowd.h"
#include "sim/motion.h"

using sim::CrowdClip;
using sim::CrowdMotion;
using sim::Vec2;

namespace {

/// Deterministic start positions in a disc of radius `r` around (cx, cy).
std::vector<Vec2> disc(int n, double r, double cx, double cy, unsigned seed = 5) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec2> out;
  while (static_cast<int>(out.size()) < n) {
    Vec2 p{u(rng), u(rng)};
    if (sim::length(p) <= 1) out.push_back(Vec2{cx, cy} + p * r);
  }
  return out;
}

/// A clip whose character c is at f(c, start_c, s) for s in [0, 1] (normalised time).
CrowdClip make_clip(const std::vector<Vec2>& start, double duration,
                    const std::function<Vec2(int, Vec2, double)>& f,
                    const std::string& label = "test") {
  CrowdClip clip;
  clip.name = label;
  clip.label = label;
  clip.motion_type = label;
  clip.duration = duration;
  for (int c = 0; c < static_cast<int>(start.size()); ++c) {
    sim::Track t;
    t.id = c + 1;
    for (int i = 0; i <= 40; ++i) {
      const double s = i / 40.0;
      t.t.push_back(s * duration);
      t.p.push_back(f(c, start[c], s));
    }
    clip.tracks.push_back(std::move(t));
  }
  return clip;
}

double ratio(const sim::Mat2& m) {
  const double h = 0.5 * m.trace(),
               r = std::sqrt(0.25 * (m.xx - m.yy) * (m.xx - m.yy) + m.xy * m.xy);
  return (h + r) / (h - r);
}

CrowdMotion fit(const CrowdClip& clip, std::vector<int>* assignment = nullptr) {
  CrowdMotion m;
  sim::Status s = sim::fit_crowd_motion(clip, sim::MotionFitParams(), &m, assignment);
  INFO(s.message());
  REQUIRE(s);
  REQUIRE(m.valid());
  return m;
}

CrowdClip split_clip() {
  auto start = disc(40, 2.0, 10, 5);
  return make_clip(
      start, 4.0,
      [](int, Vec2 p, double s) {
        return p + Vec2{(p.x < 10 ? -6.0 : 6.0) * s, 0};
      },
      "split2");
}
CrowdClip move_clip(double dx = 8) {
  return make_clip(
      disc(30, 2.0, 0, 0, 9), 5.0,
      [dx](int, Vec2 p, double s) {
        return p + Vec2{dx * s, 0};
      },
      "move");
}

sim::Gaussian2 g2(double mx, double my, double a, double b, double c) {
  return sim::Gaussian2{Vec2{mx, my}, sim::Mat2{a, b, c}};
}

/// W2^2 by the matrix formula with Eigen square roots (reference for the closed form).
double w2_reference(const sim::Gaussian2& a, const sim::Gaussian2& b) {
  Eigen::Matrix2d s1, s2;
  s1 << a.cov.xx, a.cov.xy, a.cov.xy, a.cov.yy;
  s2 << b.cov.xx, b.cov.xy, b.cov.xy, b.cov.yy;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e2(s2);
  Eigen::Matrix2d r2 = e2.operatorSqrt();
  Eigen::Matrix2d m = r2 * s1 * r2;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> em(m);
  const double dm = sim::length_sq(a.mean - b.mean);
  return dm + s1.trace() + s2.trace() - 2 * em.operatorSqrt().trace();
}

}  // namespace

TEST_CASE("Crowd-motion fitting groups characters by how they move", "[motion]") {
  SECTION("Should find 2 groups for a split, starting together and ending apart") {
    std::vector<int> asg;
    CrowdMotion m = fit(split_clip(), &asg);
    REQUIRE(m.num_groups() == 2);
    CHECK(m.groups[0].weight + m.groups[1].weight == Approx(1.0));
    const double start_sep =
        sim::length(m.groups[0].steps.front().mean - m.groups[1].steps.front().mean);
    const double end_sep =
        sim::length(m.groups[0].steps.back().mean - m.groups[1].steps.back().mean);
    CHECK(end_sep > 4 * start_sep);
    CHECK(start_sep < 1.5);  // local units: the halves of one crowd are adjacent
    // Every character on the left went with the left group.
    CrowdClip clip = split_clip();
    REQUIRE(asg.size() == clip.tracks.size());
    for (size_t c = 0; c < asg.size(); ++c)
      for (size_t d = 0; d < asg.size(); ++d)
        if ((clip.tracks[c].p[0].x < 10) == (clip.tracks[d].p[0].x < 10)) CHECK(asg[c] == asg[d]);
  }
  SECTION("Should find 1 group whose covariance stretches for a line formation") {
    auto start = disc(40, 2.0, 0, 0, 3);
    // Characters go to evenly spaced slots on a horizontal line, in the order of their x.
    std::vector<int> order(start.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return start[a].x < start[b].x; });
    std::vector<Vec2> slot(start.size());
    for (size_t r = 0; r < order.size(); ++r) slot[order[r]] = Vec2{-6.0 + 12.0 * r / 39.0, 0};
    CrowdMotion m = fit(make_clip(
        start, 6.0, [&](int c, Vec2 p, double s) { return p * (1 - s) + slot[c] * s; }, "line"));
    REQUIRE(m.num_groups() == 1);
    CHECK(ratio(m.groups[0].steps.front().cov) < 2.0);
    CHECK(ratio(m.groups[0].steps.back().cov) > 50.0);
    CHECK(m.groups[0].steps.back().cov.xx > 4 * m.groups[0].steps.front().cov.xx);
  }
  SECTION("Should find 1 group for a move, with the mean moving by distance / spread") {
    CrowdClip clip = move_clip(8);
    CrowdMotion m = fit(clip);
    REQUIRE(m.num_groups() == 1);
    const sim::CrowdFrame f = sim::start_frame(clip);
    CHECK(f.spread > 1.0);
    const Vec2 d = m.groups[0].steps.back().mean - m.groups[0].steps.front().mean;
    CHECK(d.x * f.spread == Approx(8.0).epsilon(1e-9));
    CHECK(d.y == Approx(0).margin(1e-9));
    CHECK(m.groups[0].steps.front().mean.x == Approx(0).margin(1e-9));
    CHECK(m.steps == 16);
    CHECK(m.duration == 5.0);
    CHECK(m.label == "move");
  }
  SECTION("Should keep expansion and rotation (continuous motion fields) as one group") {
    auto start = disc(60, 2.0, 0, 0, 4);
    CrowdMotion e =
        fit(make_clip(start, 4.0, [](int, Vec2 p, double s) { return p * (1 + 2 * s); }));
    CHECK(e.num_groups() == 1);
    CrowdMotion r = fit(make_clip(start, 4.0, [](int, Vec2 p, double s) {
      const double a = 1.5 * s;
      return Vec2{std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y};
    }));
    CHECK(r.num_groups() == 1);
  }
  SECTION("Should not create groups from small noise") {
    auto start = disc(50, 2.0, 0, 0, 8);
    std::mt19937_64 rng(1);
    std::normal_distribution<double> nd(0, 0.05);
    std::vector<Vec2> jitter;
    for (int i = 0; i < 50 * 41; ++i) jitter.push_back(Vec2{nd(rng), nd(rng)});
    int calls = 0;
    CrowdMotion m = fit(make_clip(start, 4.0, [&](int, Vec2 p, double s) {
      return p + Vec2{3 * s, 0} + jitter[calls++ % jitter.size()];
    }));
    CHECK(m.num_groups() == 1);
  }
  SECTION("Should find 3 groups for a 3-way split") {
    auto start = disc(60, 2.0, 0, 0, 12);
    CrowdMotion m = fit(make_clip(start, 4.0, [](int, Vec2 p, double s) {
      const double a = std::atan2(p.y, p.x);
      const int sector = static_cast<int>(std::floor((a + M_PI) / (2 * M_PI / 3))) % 3;
      const double dir = -M_PI + (sector + 0.5) * 2 * M_PI / 3;
      return p + Vec2{std::cos(dir), std::sin(dir)} * (6 * s);
    }));
    CHECK(m.num_groups() == 3);
  }
  SECTION("Should be deterministic") {
    CrowdMotion a = fit(split_clip()), b = fit(split_clip());
    CHECK(sim::motion_to_json(a) == sim::motion_to_json(b));
  }
}

TEST_CASE("Crowd-motion fitting handles partial presence and degenerate crowds", "[motion]") {
  SECTION("Should use characters present at the start and continue those that leave") {
    CrowdClip clip = move_clip(6);
    // Character 0 leaves halfway; a new character enters late.
    auto& t0 = clip.tracks[0];
    t0.t.resize(21);
    t0.p.resize(21);
    sim::Track late;
    late.id = 999;
    late.t = {3.0, 4.0, 5.0};
    late.p = {{50, 50}, {51, 50}, {52, 50}};
    clip.tracks.push_back(late);
    std::vector<int> asg;
    CrowdMotion m = fit(clip, &asg);
    REQUIRE(asg.size() == clip.tracks.size());
    CHECK(asg.back() == -1);
    CHECK(asg[0] == 0);
    REQUIRE(m.num_groups() == 1);
    // The leaver is continued at its velocity, so the group still moves as one.
    const sim::CrowdFrame f = sim::start_frame(clip);
    const Vec2 d = m.groups[0].steps.back().mean - m.groups[0].steps.front().mean;
    CHECK(d.x * f.spread == Approx(6.0).epsilon(1e-6));
  }
  SECTION("Should give a valid motion for one agent, a point crowd and a collinear crowd") {
    CrowdMotion one = fit(make_clip({Vec2{3, 3}}, 2.0, [](int, Vec2 p, double s) {
      return p + Vec2{0, 4 * s};
    }));
    CHECK(one.num_groups() == 1);
    CHECK(sim::start_frame(make_clip({Vec2{3, 3}}, 2.0, [](int, Vec2 p, double) {
            return p;
          })).spread == sim::kMinCrowdSpread);
    std::vector<Vec2> point(20, Vec2{1, 1});
    CrowdMotion pt = fit(make_clip(point, 2.0, [](int, Vec2 p, double) { return p; }));
    CHECK(pt.num_groups() == 1);
    std::vector<Vec2> line;
    for (int i = 0; i < 20; ++i) line.push_back(Vec2{i * 0.5, 0});
    CrowdMotion col = fit(make_clip(line, 2.0, [](int, Vec2 p, double s) {
      return p + Vec2{s, 0};
    }));
    for (const auto& g : col.groups)
      for (const auto& st : g.steps) CHECK(st.cov.det() > 0);
    // All agents stacked and moving apart in opposite directions.
    CrowdMotion sp = fit(make_clip(point, 2.0, [](int c, Vec2 p, double s) {
      return p + Vec2{(c % 2 ? 5.0 : -5.0) * s, 0};
    }));
    CHECK(sp.num_groups() == 2);
  }
  SECTION("Should reject NaN positions, bad durations and bad parameters") {
    CrowdClip clip = move_clip();
    clip.tracks[3].p[5].y = std::nan("");
    CrowdMotion m;
    sim::Status s = sim::fit_crowd_motion(clip, sim::MotionFitParams(), &m);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("track 4"));
    clip = move_clip();
    clip.duration = 0;
    CHECK_FALSE(sim::fit_crowd_motion(clip, sim::MotionFitParams(), &m));
    clip = move_clip();
    sim::MotionFitParams p;
    p.steps = 1;
    CHECK_FALSE(sim::fit_crowd_motion(clip, p, &m));
    p = sim::MotionFitParams();
    p.max_groups = 0;
    CHECK_FALSE(sim::fit_crowd_motion(clip, p, &m));
    CrowdClip empty;
    empty.duration = 1;
    CHECK_FALSE(sim::fit_crowd_motion(empty, sim::MotionFitParams(), &m));
  }
}

TEST_CASE("Wasserstein-2 between Gaussians", "[motion]") {
  SECTION("Should match the known value for commuting covariances") {
    // |m|^2 = 25, tr I + tr 4I - 2 tr sqrt(4I) = 2 + 8 - 8 = 2.
    CHECK(sim::wasserstein2_sq(g2(0, 0, 1, 0, 1), g2(3, 4, 4, 0, 4)) == Approx(27.0));
    CHECK(sim::wasserstein2_sq(g2(1, 2, 2, 0.5, 1), g2(1, 2, 2, 0.5, 1)) ==
          Approx(0).margin(1e-12));
  }
  SECTION("Should match the matrix formula for non-commuting covariances") {
    auto a = g2(0.3, -1, 2.0, 0.7, 0.5), b = g2(-1, 0.5, 0.2, -0.1, 3.0);
    CHECK(sim::wasserstein2_sq(a, b) == Approx(w2_reference(a, b)).epsilon(1e-12));
    CHECK(sim::wasserstein2_sq(a, b) == Approx(sim::wasserstein2_sq(b, a)).epsilon(1e-12));
  }
}

TEST_CASE("Crowd-motion distance", "[motion]") {
  CrowdMotion split = fit(split_clip()), move = fit(move_clip());
  SECTION("Should be zero on identical motions and symmetric") {
    CHECK(sim::motion_distance(split, split) == Approx(0).margin(1e-6));
    CHECK(sim::motion_distance(move, move) == Approx(0).margin(1e-6));
    const double ab = sim::motion_distance(split, move), ba = sim::motion_distance(move, split);
    CHECK(ab > 0.5);
    CHECK(ab == Approx(ba).epsilon(1e-9));
  }
  SECTION("Should ignore how a group is cut into equal pieces and the step count") {
    CrowdMotion halves = move;
    halves.groups = {move.groups[0], move.groups[0]};
    halves.groups[0].weight = halves.groups[1].weight = 0.5;
    CHECK(sim::motion_distance(move, halves) == Approx(0).margin(1e-6));
    CHECK(sim::motion_distance(move, sim::resample_motion(move, 31)) < 0.02);
  }
  SECTION("Should grow with the difference in displacement") {
    CrowdMotion m4 = fit(move_clip(4)), m8 = fit(move_clip(8)), m12 = fit(move_clip(12));
    CHECK(sim::motion_distance(m4, m8) < sim::motion_distance(m4, m12));
  }
}

TEST_CASE("Crowd-motion interpolation", "[motion]") {
  CrowdMotion a = fit(move_clip()), b = fit(split_clip());
  SECTION("Should give the endpoints at weights 0 and 1") {
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&a, &b}, {1, 0}, &o));
    CHECK(sim::motion_to_json(o) == sim::motion_to_json(a));
    REQUIRE(sim::interpolate_motions({&a, &b}, {0, 1}, &o));
    CHECK(sim::motion_to_json(o) == sim::motion_to_json(b));
    REQUIRE(sim::interpolate_motions({&a, &b}, {1e-9, 1}, &o));
    CHECK(sim::motion_distance(o, b) < 1e-4);
  }
  SECTION("Should lie in between at 0.5, with positive definite covariances") {
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&a, &b}, {0.5, 0.5}, &o));
    REQUIRE(o.valid());
    const double dab = sim::motion_distance(a, b);
    const double da = sim::motion_distance(o, a), db = sim::motion_distance(o, b);
    CHECK(da < dab);
    CHECK(db < dab);
    CHECK(da > 0.2 * dab);
    CHECK(db > 0.2 * dab);
    for (const auto& g : o.groups)
      for (const auto& s : g.steps) CHECK((s.cov.xx > 0 && s.cov.det() > 0));
  }
  SECTION("Should interpolate covariances log-Euclidean (log det is linear in the weights)") {
    CrowdMotion p = a, q = a;
    for (auto& s : p.groups[0].steps) s.cov = sim::Mat2{4, 1, 1};
    for (auto& s : q.groups[0].steps) s.cov = sim::Mat2{0.25, -0.1, 2};
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&p, &q}, {0.3, 0.7}, &o));
    REQUIRE(o.num_groups() == 1);
    const double want = 0.3 * std::log(p.groups[0].steps[0].cov.det()) +
                        0.7 * std::log(q.groups[0].steps[0].cov.det());
    CHECK(std::log(o.groups[0].steps[0].cov.det()) == Approx(want).epsilon(1e-9));
  }
  SECTION("Should take the reference's structure and split/merge with 3 motions") {
    CrowdMotion c = fit(move_clip(-5));
    CrowdMotion o;
    REQUIRE(sim::interpolate_motions({&a, &b, &c}, {0.2, 0.5, 0.3}, &o));
    REQUIRE(o.valid());
    CHECK(o.num_groups() >= 2);
    CHECK(o.label == b.label);
  }
  SECTION("Should reject bad weights and invalid motions") {
    CrowdMotion o, bad = a;
    CHECK_FALSE(sim::interpolate_motions({&a, &b}, {0, 0}, &o));
    CHECK_FALSE(sim::interpolate_motions({&a, &b}, {1, -1}, &o));
    CHECK_FALSE(sim::interpolate_motions({&a}, {1, 1}, &o));
    bad.groups[0].steps[3].mean.x = std::nan("");
    CHECK_FALSE(bad.valid());
    CHECK_FALSE(sim::interpolate_motions({&a, &bad}, {0.5, 0.5}, &o));
  }
}

TEST_CASE("Crowd-motion resampling and serialisation", "[motion]") {
  CrowdMotion m = fit(split_clip());
  SECTION("Should keep the endpoints when resampling") {
    CrowdMotion r = sim::resample_motion(m, 7);
    REQUIRE(r.steps == 7);
    REQUIRE(r.valid());
    CHECK(r.groups[1].steps.back().mean == m.groups[1].steps.back().mean);
    CHECK(r.groups[0].steps.front().cov == m.groups[0].steps.front().cov);
  }
  SECTION("Should round-trip through JSON exactly") {
    CrowdMotion back;
    REQUIRE(sim::motion_from_json(sim::motion_to_json(m), &back));
    REQUIRE(back.num_groups() == m.num_groups());
    CHECK(back.steps == m.steps);
    CHECK(back.duration == m.duration);
    CHECK(back.label == m.label);
    for (int g = 0; g < m.num_groups(); ++g) {
      CHECK(back.groups[g].weight == m.groups[g].weight);
      for (int i = 0; i < m.steps; ++i) {
        CHECK(back.groups[g].steps[i].mean == m.groups[g].steps[i].mean);
        CHECK(back.groups[g].steps[i].cov == m.groups[g].steps[i].cov);
      }
    }
  }
  SECTION("Should reject NaN, malformed JSON and invalid structure with a message") {
    CrowdMotion bad = m, out;
    bad.groups[0].steps[2].cov.xx = std::nan("");
    sim::Status s = sim::motion_from_json(sim::motion_to_json(bad), &out);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("groups[0].steps[2]"));
    CHECK_FALSE(sim::motion_from_json("{not json", &out));
    CHECK_FALSE(sim::motion_from_json("[]", &out));
    // Numbers out of double range (fuzz_motion_json found 3e871): an error, not a crash.
    s = sim::motion_from_json("3e871", &out);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("crowdmotion JSON"));
    std::string huge = sim::motion_to_json(m);
    const size_t at = huge.find("\"duration\":");
    REQUIRE(at != std::string::npos);
    huge.insert(at + 11, "1e999,\"x\":");
    CHECK_FALSE(sim::motion_from_json(huge, &out));
    bad = m;
    bad.groups[0].weight = 0.9;  // weights no longer sum to 1
    CHECK_FALSE(sim::motion_from_json(sim::motion_to_json(bad), &out));
    bad = m;
    bad.groups[0].steps[0].cov = sim::Mat2{1, 2, 1};  // not positive definite
    CHECK_FALSE(sim::motion_from_json(sim::motion_to_json(bad), &out));
  }
}

TEST_CASE("Crowd-motion fitting on real ETH/UCY windows", "[motion][real]") {
  REQUIRE_REAL_DATA(dir);
  SECTION("Should give valid motions for every 8-second window of every ETH/UCY file") {
    int windows = 0, multi = 0;
    for (const char* name : {"students001.txt", "crowds_zara01.txt", "crowds_zara02.txt",
                             "biwi_eth.txt", "biwi_hotel.txt", "uni_examples.txt"}) {
      CrowdClip clip;
      std::vector<std::string> warnings;
      const std::string path = dir + "/crowd/eth_ucy/" + name;
      sim::Status s = sim::load_eth_ucy(path, {}, &clip, &warnings);
      INFO(path << ": " << s.message());
      REQUIRE(s);
      for (double t0 = 0; t0 + 8 <= clip.duration; t0 += 8) {
        CrowdClip win = sim::window(clip, t0, t0 + 8);
        if (win.tracks.empty()) continue;
        CrowdMotion m;
        std::vector<int> asg;
        s = sim::fit_crowd_motion(win, sim::MotionFitParams(), &m, &asg);
        INFO(name << " window at " << t0 << " s: " << s.message());
        REQUIRE(s);
        REQUIRE(m.valid());
        REQUIRE(asg.size() == win.tracks.size());
        ++windows;
        multi += m.num_groups() > 1;
      }
    }
    CHECK(windows > 50);
    // Dense scenes with several walking directions give several groups in some windows.
    CHECK(multi > 0);
  }
}

namespace {
// Independent reference for motion_distance: the same definition solved with LEMON's network
// simplex on integer masses (largest remainder) and the exact double costs of its plan.
double lemon_motion_distance(const CrowdMotion& a, const CrowdMotion& b) {
  const int steps = std::max({a.steps, b.steps, 2});
  const CrowdMotion ra = sim::resample_motion(a, steps), rb = sim::resample_motion(b, steps);
  const size_t na = ra.groups.size(), nb = rb.groups.size();
  std::vector<std::vector<double>> C(na, std::vector<double>(nb, 0.0));
  double cmax = 0;
  for (size_t i = 0; i < na; ++i)
    for (size_t j = 0; j < nb; ++j) {
      double s = 0;
      for (int q = 0; q < steps; ++q)
        s += sim::wasserstein2_sq(ra.groups[i].steps[q], rb.groups[j].steps[q]);
      C[i][j] = s / steps;
      cmax = std::max(cmax, C[i][j]);
    }
  constexpr std::int64_t kMass = 1000000000;
  auto masses = [&](const CrowdMotion& m) {
    double tot = 0;
    for (const auto& g : m.groups) tot += g.weight;
    std::vector<std::int64_t> out;
    std::vector<std::pair<double, size_t>> rem;
    std::int64_t used = 0;
    for (size_t i = 0; i < m.groups.size(); ++i) {
      const double x = m.groups[i].weight / tot * kMass;
      out.push_back(static_cast<std::int64_t>(std::floor(x)));
      used += out.back();
      rem.emplace_back(x - std::floor(x), i);
    }
    std::sort(rem.rbegin(), rem.rend());
    for (size_t k = 0; used < kMass; ++k, ++used) ++out[rem[k % rem.size()].second];
    return out;
  };
  const auto ma = masses(ra), mb = masses(rb);
  lemon::SmartDigraph g;
  std::vector<lemon::SmartDigraph::Node> A, B;
  for (size_t i = 0; i < na; ++i) A.push_back(g.addNode());
  for (size_t j = 0; j < nb; ++j) B.push_back(g.addNode());
  lemon::SmartDigraph::ArcMap<std::int64_t> cost(g);
  lemon::SmartDigraph::NodeMap<std::int64_t> supply(g);
  const double cscale = cmax > 0 ? 1e12 / cmax : 1.0;
  std::vector<std::vector<lemon::SmartDigraph::Arc>> arcs(na);
  for (size_t i = 0; i < na; ++i) {
    supply[A[i]] = ma[i];
    for (size_t j = 0; j < nb; ++j) {
      arcs[i].push_back(g.addArc(A[i], B[j]));
      cost[arcs[i][j]] = static_cast<std::int64_t>(std::llround(C[i][j] * cscale));
    }
  }
  for (size_t j = 0; j < nb; ++j) supply[B[j]] = -mb[j];
  lemon::NetworkSimplex<lemon::SmartDigraph, std::int64_t, std::int64_t> ns(g);
  ns.costMap(cost).supplyMap(supply);
  REQUIRE(ns.run() == decltype(ns)::OPTIMAL);
  double total = 0;
  for (size_t i = 0; i < na; ++i)
    for (size_t j = 0; j < nb; ++j)
      total += static_cast<double>(ns.flow(arcs[i][j])) / kMass * C[i][j];
  return std::sqrt(std::max(0.0, total));
}

CrowdMotion random_motion(std::mt19937& rng, int groups, int steps, bool ties) {
  std::uniform_real_distribution<double> u(-2, 2), w(0.05, 1);
  CrowdMotion m;
  m.steps = steps;
  m.duration = 4;
  double tot = 0;
  for (int g = 0; g < groups; ++g) {
    sim::MotionGroup grp;
    grp.weight = ties ? 1.0 : w(rng);
    tot += grp.weight;
    // With ties, groups repeat (same path) so many transport plans share the optimal cost.
    std::mt19937 path_rng(ties ? static_cast<unsigned>(g % 2) : rng());
    Vec2 p{u(path_rng), u(path_rng)}, v{u(path_rng) * 0.2, u(path_rng) * 0.2};
    for (int q = 0; q < steps; ++q) {
      sim::Gaussian2 gs;
      gs.mean = p + v * q;
      gs.cov = {0.1 + 0.01 * q, 0.0, 0.1};
      grp.steps.push_back(gs);
    }
    m.groups.push_back(grp);
  }
  for (auto& g : m.groups) g.weight /= tot;
  return m;
}
}  // namespace

TEST_CASE("Crowd-motion distance is exact and terminates on random and tie-heavy problems",
          "[motion]") {
  std::mt19937 rng(7);
  SECTION("Should match LEMON's network simplex on random group weights and paths") {
    for (int trial = 0; trial < 200; ++trial) {
      const CrowdMotion a = random_motion(rng, 1 + trial % 8, 8, false);
      const CrowdMotion b = random_motion(rng, 1 + (trial / 8) % 8, 12, false);
      const double d = sim::motion_distance(a, b);
      REQUIRE(std::isfinite(d));
      CHECK(d == Approx(lemon_motion_distance(a, b)).epsilon(1e-6).margin(1e-9));
      CHECK(d == Approx(sim::motion_distance(b, a)).epsilon(1e-9).margin(1e-12));
    }
  }
  SECTION("Should terminate with the optimal cost when many plans tie") {
    for (int trial = 0; trial < 200; ++trial) {
      const CrowdMotion a = random_motion(rng, 2 + trial % 7, 8, true);
      const CrowdMotion b = random_motion(rng, 2 + (trial / 7) % 7, 8, true);
      const double d = sim::motion_distance(a, b);
      REQUIRE(std::isfinite(d));
      CHECK(d == Approx(lemon_motion_distance(a, b)).epsilon(1e-6).margin(1e-9));
      CrowdMotion out;
      REQUIRE(sim::interpolate_motions({&a, &b}, {0.5, 0.5}, &out));
      CHECK(out.valid());
    }
  }
}

TEST_CASE("A round crowd turning keeps its turn, which a Gaussian alone cannot say",
          "[motion][turn]") {
  const std::vector<Vec2> start = disc(40, 3.0, 5, -2);
  const Vec2 c0{5, -2};
  // The whole crowd turns 135 degrees clockwise about its centre (rigid).
  const double total = -0.75 * M_PI;
  CrowdClip clip = make_clip(start, 6.0, [&](int, Vec2 p, double s) {
    const double a = total * s;
    const Vec2 d = p - c0;
    return c0 + Vec2(std::cos(a) * d.x - std::sin(a) * d.y, std::sin(a) * d.x + std::cos(a) * d.y);
  });
  CrowdMotion m;
  REQUIRE(sim::fit_crowd_motion(clip, sim::MotionFitParams(), &m));
  REQUIRE(m.num_groups() == 1);
  REQUIRE(m.groups[0].turn.size() == static_cast<size_t>(m.steps));
  CHECK(m.groups[0].turn.front() == 0);
  CHECK(m.groups[0].turn.back() == Approx(total).margin(0.02));
  // A stretch with no turn reads no turn.
  CrowdClip stretch = make_clip(start, 6.0, [&](int, Vec2 p, double s) {
    return c0 + Vec2((p - c0).x * (1 + s), (p - c0).y / (1 + s));
  });
  CrowdMotion ms;
  REQUIRE(sim::fit_crowd_motion(stretch, sim::MotionFitParams(), &ms));
  for (const auto& g : ms.groups)
    for (double a : g.turn) CHECK(std::fabs(a) < 0.02);
  // Serialisation, resampling and interpolation keep it.
  CrowdMotion back;
  REQUIRE(sim::motion_from_json(sim::motion_to_json(m), &back));
  REQUIRE(back.groups[0].turn.size() == m.groups[0].turn.size());
  CHECK(back.groups[0].turn.back() == Approx(m.groups[0].turn.back()));
  const CrowdMotion r = sim::resample_motion(m, 33);
  CHECK(r.groups[0].turn.back() == Approx(m.groups[0].turn.back()));
  CHECK(r.groups[0].turn[16] == Approx(m.groups[0].turn[m.steps / 2]).margin(0.1));
  CrowdMotion still = m;
  still.groups[0].turn.clear();
  CrowdMotion half;
  REQUIRE(sim::interpolate_motions({&m, &still}, {0.5, 0.5}, &half));
  CHECK(half.groups[0].turn.back() == Approx(0.5 * total).margin(0.02));
  // Bad turns are refused.
  std::string js = sim::motion_to_json(m);
  const size_t at = js.find("\"turn\":[");
  REQUIRE(at != std::string::npos);
  js.insert(at + 8, "\"x\",");
  CHECK_FALSE(sim::motion_from_json(js, &back));
}

TEST_CASE("Playing a turn on a round crowd turns the crowd", "[motion][turn]") {
  // One group, round throughout, turning 90 degrees counter-clockwise.
  CrowdMotion m;
  m.steps = 9;
  m.duration = 6;
  sim::MotionGroup g;
  for (int i = 0; i < m.steps; ++i) {
    g.steps.push_back(sim::Gaussian2{Vec2{0, 0}, sim::Mat2{0.5, 0, 0.5}});
    g.turn.push_back(0.5 * M_PI * i / (m.steps - 1));
  }
  m.groups.push_back(g);
  REQUIRE(m.valid());
  sim::CrowdSim cs;
  const std::vector<Vec2> start = disc(30, 3.0, 0, 0, 9);
  std::vector<int> ids;
  for (const Vec2& p : start) ids.push_back(cs.add_agent(p));
  REQUIRE(cs.command(ids, m, sim::CommandParams()));
  for (int i = 0; i < 60 * 12 && cs.busy(); ++i) cs.step(1.0 / 60);
  // Mean angle change of the agents about the centroid (Procrustes).
  Vec2 c0, c1;
  for (size_t k = 0; k < start.size(); ++k) {
    c0 += start[k];
    c1 += cs.positions()[k];
  }
  c0 = c0 / start.size();
  c1 = c1 / start.size();
  double sc = 0, sd = 0;
  for (size_t k = 0; k < start.size(); ++k) {
    const Vec2 a = start[k] - c0, b = cs.positions()[k] - c1;
    sc += a.x * b.y - a.y * b.x;
    sd += a.x * b.x + a.y * b.y;
  }
  CHECK(std::atan2(sc, sd) == Approx(0.5 * M_PI).margin(0.15));
}
