// test_boxing.cpp - boxing skill analysis: planted actions in synthetic takes are recovered;
// CI / ASI / entropy on hand-built graphs; clustering rules; the real takes run end to end.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "mocap/boxing.h"
#include "mocap/synth_bvh.h"
#include "mocap_lab/figures.h"
#include "real_data.h"

using mocap::SynthKind;

namespace {
std::vector<std::string> names(const mocap::Skeleton& sk, const std::vector<int>& js) {
  std::vector<std::string> r;
  for (int j : js) r.push_back(sk.joints[j].name);
  return r;
}
const std::vector<SynthKind> kScript = {
    SynthKind::kJabLeft, SynthKind::kStep,  SynthKind::kJabLeft,   SynthKind::kCombo,
    SynthKind::kJabLeft, SynthKind::kStep,  SynthKind::kCombo,     SynthKind::kJabLeft,
    SynthKind::kStep,    SynthKind::kCombo, SynthKind::kCrossRight};
}  // namespace

TEST_CASE("Boxing: planted actions are segmented with their effective joints", "[boxing]") {
  for (double fps : {30.0, 60.0, 120.0}) {
    mocap::SynthOptions so;
    so.fps = fps;
    so.seed = 7;
    const mocap::SynthTake take = mocap::make_synthetic_take(kScript, so);
    mocap::BoxingAnalysis a;
    REQUIRE(mocap::analyze_boxing(take.motion, {}, &a));
    INFO("fps " << fps);
    REQUIRE(a.actions.size() == take.planted.size());
    for (size_t k = 0; k < take.planted.size(); ++k) {
      const auto& p = take.planted[k];
      const auto& got = a.actions[k];
      INFO("action " << k << " " << mocap::synth_kind_name(p.kind));
      // The detected action covers the planted movement's core (+- 0.1 s at the ends).
      const int tol = static_cast<int>(0.12 * fps) + 1;
      CHECK(got.start <= p.start + (p.end - p.start) / 3 + tol);
      CHECK(got.end >= p.end - (p.end - p.start) / 3 - tol);
      CHECK(got.start >= p.start - tol);
      CHECK(got.end <= p.end + tol);
      CHECK(names(take.motion.skeleton, got.effective_joints) == p.effective_joints);
      CHECK(got.kind == (p.kind == SynthKind::kStep ? 1 : p.kind == SynthKind::kCombo ? 3 : 2));
    }
  }
}

TEST_CASE("Boxing: planted take gives the known Fat Graph and action graph", "[boxing]") {
  const mocap::SynthTake take = mocap::make_synthetic_take(kScript);
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(take.motion, {}, &a));
  // Every action starts and ends in the same guard posture: one Fat Node.
  REQUIRE(a.nodes.size() == 1);
  CHECK(a.nodes[0].actions == 11);
  // Fat Edges: jabs (4), steps (3), combos (3), cross (1) - all self-loops on node 0.
  std::multiset<size_t> sizes;
  for (const auto& e : a.edges) {
    CHECK(e.from == 0);
    CHECK(e.to == 0);
    sizes.insert(e.actions.size());
  }
  CHECK(sizes == std::multiset<size_t>{1, 3, 3, 4});
  // CI = edges with >= 3 members / intentional nodes = 3 / 1.
  CHECK(a.ci.value == Approx(3.0));
  // Action groups = the four kinds; transitions follow the script.
  REQUIRE(a.groups.size() == 4);
  std::map<SynthKind, int> group_of;
  for (size_t k = 0; k < take.planted.size(); ++k) {
    const auto it = group_of.find(take.planted[k].kind);
    if (it == group_of.end())
      group_of[take.planted[k].kind] = a.actions[k].group;
    else
      CHECK(it->second == a.actions[k].group);
  }
  const int J = group_of[SynthKind::kJabLeft], S = group_of[SynthKind::kStep],
            C = group_of[SynthKind::kCombo], X = group_of[SynthKind::kCrossRight];
  CHECK(a.counts(J, S) == 3);
  CHECK(a.counts(S, J) == 1);
  CHECK(a.counts(J, C) == 1);
  CHECK(a.counts(C, J) == 2);
  CHECK(a.counts(S, C) == 2);
  CHECK(a.counts(C, X) == 1);
  CHECK(a.counts.sum() == 10);
  CHECK(a.strategy.transitions(J, S) == Approx(0.3));
  // Out-degrees: J -> {S, C} = 2, S -> {J, C} = 2, C -> {J, X} = 2, X -> {} = 0.
  CHECK(a.strategy.out_degree[J] == 2);
  CHECK(a.strategy.out_degree[X] == 0);
  // std of {2,2,2,0} = sqrt(0.75); ASI = 1/0.866.
  CHECK(a.strategy.asi == Approx(1.0 / std::sqrt(0.75)));
}

TEST_CASE("Boxing: thresholds resolve from frame rate and body height", "[boxing]") {
  const mocap::SynthTake take = mocap::make_synthetic_take({SynthKind::kJabLeft});
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(take.motion, {}, &a));
  CHECK(a.options.span_m == Approx(1.86).margin(0.05));
  CHECK(a.options.foot_height == Approx(0.06 * a.options.span_m));
  mocap::BoxingOptions o;
  o.foot_height = 0.05;
  o.action_threshold = 0.3;
  REQUIRE(mocap::analyze_boxing(take.motion, o, &a));
  CHECK(a.options.foot_height == 0.05);
  CHECK(a.options.action_threshold == 0.3);
}

TEST_CASE("Boxing: short-action filter drops brief transitions", "[boxing]") {
  const mocap::SynthTake take = mocap::make_synthetic_take(kScript);
  mocap::BoxingOptions o;
  o.min_action = 5.0;  // s: longer than any step, so every pure transition goes
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(take.motion, o, &a));
  CHECK(a.dropped_short_actions == 3);
  REQUIRE(a.actions.size() == 8);
  for (const auto& ac : a.actions) CHECK(ac.kind != 1);
}

TEST_CASE("Boxing: CI on a hand-built graph leaves out unintentional nodes", "[boxing]") {
  std::vector<mocap::FatNode> nodes(4);
  nodes[0].actions = 10;
  nodes[1].actions = 6;
  nodes[2].actions = 3;
  nodes[3].actions = 1;  // reached by one action (a fall): not intentional
  nodes[3].intentional = false;
  std::vector<mocap::FatEdge> edges(5);
  edges[0].actions = {0, 1, 2, 3};
  edges[1].actions = {4, 5, 6};
  edges[2].actions = {7, 8};  // 2 members: not counted
  edges[3].actions = {9, 10, 11};
  edges[4].actions = {12};
  const auto ci = mocap::connectivity_index(nodes, edges);
  CHECK(ci.counted_edges == 3);
  CHECK(ci.counted_nodes == 3);
  CHECK(ci.value == Approx(1.0));
  CHECK(mocap::connectivity_index({}, edges).value == 0.0);
}

TEST_CASE("Boxing: ASI and entropy on hand-built transition counts", "[boxing]") {
  SECTION("unequal out-degrees") {
    Eigen::MatrixXi c(3, 3);
    c << 1, 1, 2,  // node 0 -> 3 successors
        0, 0, 4,   // node 1 -> 1 successor
        2, 0, 0;   // node 2 -> 1 successor
    const auto s = mocap::strategy_index(c);
    CHECK(s.out_degree == std::vector<int>{3, 1, 1});
    const double mean = 5.0 / 3, var = ((3 - mean) * (3 - mean) + 2 * (1 - mean) * (1 - mean)) / 3;
    CHECK(s.asi == Approx(1 / std::sqrt(var)));
    CHECK(!s.asi_infinite);
    CHECK(s.entropy[0] == Approx(1.5));  // p = 1/4, 1/4, 1/2
    CHECK(s.entropy[1] == Approx(0.0));
    CHECK(s.transitions(1, 2) == Approx(4.0 / 10));
    CHECK(s.transitions.sum() == Approx(1.0));
  }
  SECTION("equal out-degrees make ASI infinite") {
    Eigen::MatrixXi c(2, 2);
    c << 0, 3, 5, 0;
    const auto s = mocap::strategy_index(c);
    CHECK(s.asi_infinite);
    CHECK(std::isinf(s.asi));
    CHECK(s.out_degree_std == 0.0);
  }
  SECTION("no nodes") {
    const auto s = mocap::strategy_index(Eigen::MatrixXi(0, 0));
    CHECK(!s.asi_infinite);
    CHECK(s.asi == 0.0);
  }
}

TEST_CASE("Boxing: k grown until the threshold holds", "[boxing]") {
  // Three tight clusters on a line; +inf separates item 6 from everything.
  const std::vector<double> x = {0, 0.1, 5, 5.1, 10, 10.2, 20};
  Eigen::MatrixXd d(7, 7);
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j) d(i, j) = std::abs(x[i] - x[j]);
  for (int i = 0; i < 6; ++i) d(i, 6) = d(6, i) = std::numeric_limits<double>::infinity();
  std::vector<int> med;
  const auto as = mocap::grow_kmedoids(d, 0.5, &med);
  CHECK(med.size() == 4);
  CHECK(as[0] == as[1]);
  CHECK(as[2] == as[3]);
  CHECK(as[4] == as[5]);
  CHECK(as[0] != as[2]);
  CHECK(as[6] != as[4]);
  // A huge threshold gives one cluster where distances are finite.
  Eigen::MatrixXd d2 = d.topLeftCorner(6, 6);
  CHECK(mocap::grow_kmedoids(d2, 100.0).size() == 6);
  const auto one = mocap::grow_kmedoids(d2, 100.0);
  CHECK(std::set<int>(one.begin(), one.end()).size() == 1);
}

TEST_CASE("Boxing: posture and action distances", "[boxing]") {
  mocap::Posture a(3, Eigen::Quaterniond::Identity()), b = a;
  b[1] = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  b[2] = Eigen::Quaterniond(Eigen::AngleAxisd(-0.25, Eigen::Vector3d::UnitY()));
  CHECK(mocap::posture_distance(a, b) == Approx(0.75));
  CHECK(mocap::posture_distance(a, a) == Approx(0.0).margin(1e-9));
  mocap::ActionTrajectory t1, t2;
  t1.effective_joints = t2.effective_joints = {5};
  t1.distinct = t2.distinct = {5};
  t1.frames = 3;
  t1.p = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)};
  t2.frames = 2;  // scaled onto 3 frames: 0, 1, 2 -> distance 0 everywhere
  t2.p = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 0, 0)};
  CHECK(mocap::action_distance(t1, t2) == Approx(0.0).margin(1e-12));
  t2.p[1] = Eigen::Vector3d(2, 1, 0);  // offsets 0, 0.5, 1 -> mean 0.5
  CHECK(mocap::action_distance(t1, t2) == Approx(0.5));
  t2.effective_joints = {6};
  CHECK(std::isinf(mocap::action_distance(t1, t2)));
}

TEST_CASE("Boxing: figures are written as PNG and SVG", "[boxing]") {
  const mocap::SynthTake take = mocap::make_synthetic_take(kScript);
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(take.motion, {}, &a));
  const std::string dir = std::string(CROWDCTL_BINARY_DIR) + "/test_boxing_figures";
  std::filesystem::create_directories(dir);
  std::vector<mocap::FigurePaths> f;
  REQUIRE(mocap::write_boxing_figures({&take.motion}, {&a}, {dir + "/synth"}, &f));
  REQUIRE(f.size() == 1);
  for (const auto& p :
       {f[0].fat_graph_png, f[0].fat_graph_svg, f[0].action_graph_png, f[0].signals_png})
    CHECK(std::filesystem::file_size(p) > 1000);
  CHECK(!mocap::write_boxing_figures({&take.motion}, {&a}, {"/nonexistent/dir/x"}, &f));
}

TEST_CASE("Boxing real data: the kick and punch takes' activities are driven by their limb",
          "[boxing][real]") {
  REQUIRE_REAL_DATA(dir);
  REQUIRE_REAL_FILE(dir + "/boxing/bandai_namco_ds1/dataset-1_kick_normal_001.bvh");
  REQUIRE_REAL_FILE(dir + "/boxing/bandai_namco_ds1/dataset-1_punch_normal_001.bvh");
  // The Bandai kick take: the activity segments are driven by the right foot (the kick).
  mocap::Motion m;
  REQUIRE(mocap::load_bvh(dir + "/boxing/bandai_namco_ds1/dataset-1_kick_normal_001.bvh", &m));
  mocap::BoxingAnalysis a;
  REQUIRE(mocap::analyze_boxing(m, {}, &a));
  REQUIRE(a.activities.size() >= 3);
  for (const auto& s : a.activities) CHECK(m.skeleton.joints[s.effective_joint].name == "Foot_R");
  // The punch takes: the punching hand.
  REQUIRE(mocap::load_bvh(dir + "/boxing/bandai_namco_ds1/dataset-1_punch_normal_001.bvh", &m));
  REQUIRE(mocap::analyze_boxing(m, {}, &a));
  REQUIRE(a.activities.size() >= 4);
  for (const auto& s : a.activities) CHECK(m.skeleton.joints[s.effective_joint].name == "Hand_L");
}

TEST_CASE("Boxing: two stances with repeated punches give the planted graphs exactly", "[boxing]") {
  // Jabs and crosses in an upright and a low stance; crouch / rise are steps on the spot that
  // change the stance. Planted: Fat Nodes = stances, Fat Edges = (stance before, stance after,
  // movement), action groups = movements (jab, cross, stance change), transitions = the script.
  using K = SynthKind;
  const std::vector<K> script = {K::kJabLeft, K::kCrossRight, K::kJabLeft,    K::kCrouch,
                                 K::kJabLeft, K::kCrossRight, K::kJabLeft,    K::kCrossRight,
                                 K::kRise,    K::kJabLeft,    K::kCrossRight, K::kCrouch,
                                 K::kJabLeft, K::kCrossRight, K::kRise,       K::kJabLeft};
  for (double fps : {30.0, 60.0, 120.0}) {
    mocap::SynthOptions so;
    so.fps = fps;
    const mocap::SynthTake take = mocap::make_synthetic_take(script, so);
    INFO("fps " << fps);
    REQUIRE(take.planted.size() == script.size());
    mocap::BoxingOptions o;
    // rad: the stances differ by 2 x (40 + 80 + 40) degrees = 5.6 rad of joint rotation, so one
    // mean sits ~2.8 rad from every posture, within the default 0.3 rad x 21 joints = 6.3 rad:
    // the default keeps one Fat Node. 1.5 rad (about half of 2.8) separates the stances.
    o.posture_threshold = 1.5;
    mocap::BoxingAnalysis a;
    REQUIRE(mocap::analyze_boxing(take.motion, o, &a));
    REQUIRE(a.actions.size() == script.size());
    if (fps == 60.0) {  // figures to look at: build/test_boxing_figures/two_stances_*.png
      const std::string dir = std::string(CROWDCTL_BINARY_DIR) + "/test_boxing_figures";
      std::filesystem::create_directories(dir);
      std::vector<mocap::FigurePaths> f;
      CHECK(mocap::write_boxing_figures({&take.motion}, {&a}, {dir + "/two_stances"}, &f));
    }

    // What was planted, derived from the script.
    auto movement = [](K k) { return k == K::kJabLeft ? 0 : k == K::kCrossRight ? 1 : 2; };
    std::vector<int> stance_before, stance_after;  // 0 upright, 1 low
    int stance = 0;
    for (K k : script) {
      stance_before.push_back(stance);
      if (k == K::kCrouch) stance = 1;
      if (k == K::kRise) stance = 0;
      stance_after.push_back(stance);
    }
    std::map<std::tuple<int, int, int>, int> planted_edges;  // (before, after, movement) -> count
    for (size_t k = 0; k < script.size(); ++k)
      ++planted_edges[{stance_before[k], stance_after[k], movement(script[k])}];
    Eigen::MatrixXi planted_counts = Eigen::MatrixXi::Zero(3, 3);
    for (size_t k = 0; k + 1 < script.size(); ++k)
      ++planted_counts(movement(script[k]), movement(script[k + 1]));

    {  // One Fat Node per stance and one Fat Edge per planted edge.
      REQUIRE(a.nodes.size() == 2);
      // Node of each stance: consistent over every action's start and end.
      std::map<int, int> node_of_stance;
      for (size_t k = 0; k < a.actions.size(); ++k) {
        INFO("action " << k);
        for (auto [st, nd] : {std::pair{stance_before[k], a.actions[k].start_node},
                              std::pair{stance_after[k], a.actions[k].end_node}}) {
          const auto it = node_of_stance.emplace(st, nd).first;
          CHECK(it->second == nd);
        }
      }
      REQUIRE(node_of_stance.size() == 2);
      CHECK(node_of_stance[0] != node_of_stance[1]);
      for (const auto& nd : a.nodes) {
        CHECK(nd.actions == 10);  // 8 punches + 2 stance changes touch each stance
        CHECK(nd.intentional);
      }
      // Fat Edges: (upright, upright, jab) x4, (upright, upright, cross) x2, (low, low, jab) x3,
      // (low, low, cross) x3, (upright, low, step) x2, (low, upright, step) x2.
      CHECK(planted_edges.size() == 6);
      REQUIRE(a.edges.size() == planted_edges.size());
      std::map<std::tuple<int, int, int>, int> found;
      for (const auto& e : a.edges) {
        REQUIRE(!e.actions.empty());
        const int m0 = movement(script[e.actions[0]]);
        for (int k : e.actions) CHECK(movement(script[k]) == m0);  // one movement per edge
        const int from = e.from == node_of_stance[0] ? 0 : 1,
                  to = e.to == node_of_stance[0] ? 0 : 1;
        found[{from, to, m0}] += static_cast<int>(e.actions.size());
      }
      CHECK(found == planted_edges);
      // CI: edges with >= 3 members (upright jab, low jab, low cross) over 2 intentional nodes.
      CHECK(a.ci.counted_edges == 3);
      CHECK(a.ci.counted_nodes == 2);
      CHECK(a.ci.value == Approx(1.5));
      // The stance changes are driven by the lifted foot.
      for (size_t k = 0; k < a.actions.size(); ++k)
        CHECK(names(take.motion.skeleton, a.actions[k].effective_joints) ==
              take.planted[k].effective_joints);
    }
    {  // One action group per movement and the script's transitions.
      REQUIRE(a.groups.size() == 3);
      std::map<int, int> group_of;  // movement -> group
      for (size_t k = 0; k < script.size(); ++k) {
        const auto it = group_of.emplace(movement(script[k]), a.actions[k].group).first;
        CHECK(it->second == a.actions[k].group);
      }
      REQUIRE(group_of.size() == 3);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          INFO("movement " << i << " -> " << j);
          CHECK(a.counts(group_of[i], group_of[j]) == planted_counts(i, j));
        }
      // By hand: J->C 5, C->J 2, J->S 1, S->J 4, C->S 3 (15 transitions).
      CHECK(planted_counts(0, 1) == 5);
      CHECK(planted_counts(2, 0) == 4);
      CHECK(a.counts.sum() == 15);
      CHECK(a.strategy.transitions(group_of[0], group_of[1]) == Approx(5.0 / 15));
      // Out-degrees J 2, C 2, S 1: std = sqrt(2/9), ASI = 1 / sqrt(2/9).
      CHECK(a.strategy.out_degree[group_of[0]] == 2);
      CHECK(a.strategy.out_degree[group_of[1]] == 2);
      CHECK(a.strategy.out_degree[group_of[2]] == 1);
      CHECK(!a.strategy.asi_infinite);
      CHECK(a.strategy.asi == Approx(1.0 / std::sqrt(2.0 / 9.0)));
      // Entropy of J's successors (5/6, 1/6) and C's (2/5, 3/5), bits.
      CHECK(a.strategy.entropy[group_of[0]] ==
            Approx(-(5.0 / 6) * std::log2(5.0 / 6) - (1.0 / 6) * std::log2(1.0 / 6)));
      CHECK(a.strategy.entropy[group_of[1]] ==
            Approx(-(0.4) * std::log2(0.4) - (0.6) * std::log2(0.6)));
      CHECK(a.strategy.entropy[group_of[2]] == Approx(0.0).margin(1e-12));
    }
  }
}

// The real takes' figures as docs/boxing.md reports them ("Results on the real takes"), at the
// default options: a change to the method or a default that alters any of them fails here and
// the docs' table must be updated with it. Counts are exact; CI and ASI are ratios of small
// integers, compared to 1e-9.
TEST_CASE("Boxing real data: the real takes' graphs are the ones the docs report",
          "[boxing][real]") {
  REQUIRE_REAL_DATA(dir);
  struct Pinned {
    const char* path;
    size_t actions, nodes, intentional;
    std::vector<size_t> edge_members;  // descending
    double ci;
    size_t groups;
    double asi;  // < 0: infinite (every node has the same out-degree)
  };
  const std::vector<Pinned> takes = {
      {"/boxing/assimp_boxing_toes/Boxing_Toes.bvh",
       19,
       5,
       3,
       {6, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 1},
       1.0 / 3.0,
       10,
       2.0 / 3.0},
      {"/boxing/bandai_namco_ds1/dataset-1_kick_normal_001.bvh", 5, 1, 1, {3, 2}, 1.0, 2, -1},
      {"/boxing/bandai_namco_ds1/dataset-1_punch_normal_001.bvh", 5, 1, 1, {5}, 1.0, 1, -1},
      {"/boxing/bandai_namco_ds1/dataset-1_punch_normal_002.bvh", 5, 2, 2, {3, 2}, 0.5, 2, 2.0},
  };
  for (const Pinned& t : takes) {
    INFO(t.path);
    REQUIRE_REAL_FILE(dir + t.path);
    mocap::Motion m;
    REQUIRE(mocap::load_bvh(dir + t.path, &m));
    mocap::BoxingAnalysis a;
    REQUIRE(mocap::analyze_boxing(m, {}, &a));
    CHECK(a.actions.size() == t.actions);
    for (const auto& ac : a.actions) {
      CHECK(ac.start < ac.end);
      CHECK(!ac.effective_joints.empty());
    }
    CHECK(a.nodes.size() == t.nodes);
    size_t intentional = 0;
    for (const auto& n : a.nodes) intentional += n.intentional ? 1 : 0;
    CHECK(intentional == t.intentional);
    std::vector<size_t> members;
    for (const auto& e : a.edges) members.push_back(e.actions.size());
    std::sort(members.rbegin(), members.rend());
    CHECK(members == t.edge_members);
    CHECK(std::abs(a.ci.value - t.ci) < 1e-9);
    CHECK(a.groups.size() == t.groups);
    if (t.asi < 0) {
      CHECK(a.strategy.asi_infinite);
    } else {
      CHECK(!a.strategy.asi_infinite);
      CHECK(std::abs(a.strategy.asi - t.asi) < 1e-9);
    }
  }
}
