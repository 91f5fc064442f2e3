// cmd_interaction_adapt.cpp - `crowdctl interaction adapt` (retarget a two-person interaction
// to new body sizes by interaction-mesh deformation, mocap/adapt.h) and `crowdctl interaction
// adapt-eval` (the goal table on every annotated real segment, mocap/adapt_eval.h).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "commands.h"
#include "mocap/adapt_eval.h"
#include "mocap_lab/adapt_plot.h"
#include "sim/file_io.h"
#include "sim/parallel.h"

namespace crowdctl {
namespace mi = mocap::interaction;
namespace {

struct AdaptArgs {
  std::string data, pair, out, target_a, target_b;
  std::vector<std::string> bvh;
  double scale_a = 1, scale_b = 1;
  int samples = 1, max_iterations = 100;
  bool json = false;
};

nlohmann::json metrics_json(const mi::AdaptMetrics& mt, const mi::Skeleton& sk) {
  nlohmann::json c = nlohmann::json::array();
  for (const auto& t : mt.contacts)
    c.push_back(
        {{"joint_a", sk.joints[t.joint_a]},
         {"joint_b", sk.joints[t.joint_b]},
         {"mean_reference_m",
          t.reference.empty()
              ? 0.0
              : std::accumulate(t.reference.begin(), t.reference.end(), 0.0) / t.reference.size()},
         {"baseline_error", t.baseline_error},
         {"adapted_error", t.adapted_error}});
  return {
      {"bone_error_max_mm", {{"baseline", mt.bone_error_mm[0]}, {"adapted", mt.bone_error_mm[1]}}},
      {"contacts", c},
      {"penetration_frames",
       {{"original", mt.penetration_frames[0]},
        {"baseline", mt.penetration_frames[1]},
        {"adapted", mt.penetration_frames[2]}}},
      {"new_penetration_frames",
       {{"baseline", mt.new_penetration_frames[0]}, {"adapted", mt.new_penetration_frames[1]}}},
      {"jerk_m_s3", {{"original", mt.jerk[0]}, {"baseline", mt.jerk[1]}, {"adapted", mt.jerk[2]}}}};
}

// One person of a pair motion in the Butepage text format (dt, 8, positions in mm).
std::string butepage_text(const std::vector<mi::Pose>& poses, double fps) {
  std::string s;
  char buf[64];
  for (const mi::Pose& p : poses) {
    std::snprintf(buf, sizeof buf, "%.6f %zu", 1.0 / fps, p.size());
    s += buf;
    for (const mi::Vec3& v : p) {
      std::snprintf(buf, sizeof buf, " %.3f %.3f %.3f", 1000 * v.x(), 1000 * v.y(), 1000 * v.z());
      s += buf;
    }
    s += '\n';
  }
  return s;
}

int fail(const std::string& msg) {
  std::cerr << "crowdctl interaction adapt: " << msg << "\n";
  return 1;
}

int run_adapt(const AdaptArgs& a) {
  if (a.pair.empty() == a.bvh.empty()) {
    std::cerr << "crowdctl interaction adapt: give --pair ID or --pair-bvh A.bvh B.bvh\n";
    return 2;
  }
  if (a.bvh.empty() && (!a.target_a.empty() || !a.target_b.empty())) {
    std::cerr << "crowdctl interaction adapt: --target-skeleton-a/-b need a BVH pair input "
                 "(--pair-bvh)\n";
    return 2;
  }
  mi::AdaptOptions ao;
  ao.a.scale = a.scale_a;
  ao.b.scale = a.scale_b;
  ao.mesh.samples_per_bone = a.samples;
  ao.max_iterations = a.max_iterations;
  mi::PairMotion motion;
  mi::BvhPairInput in;
  std::string name;
  std::vector<std::string> warnings;
  if (!a.bvh.empty()) {
    sim::Status s = mi::load_bvh_pair_for_adapt(a.bvh[0], a.bvh[1], &in, &warnings);
    for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
    if (!s) return fail(s.message());
    for (int who = 0; who < 2; ++who) {
      const std::string& file = who ? a.target_b : a.target_a;
      if (file.empty()) continue;
      mocap::Motion t;
      s = mocap::load_bvh(file, &t);
      if (!s) return fail(s.message());
      s = mi::target_skeleton_scales(in, who == 1, t, who ? &ao.b.bone_scale : &ao.a.bone_scale);
      if (!s) return fail(s.message());
    }
    ao.rigid_pairs = mi::bvh_rigid_pairs(in.a.skeleton, in.pair.skeleton, in.joints_a);
    for (const auto& rp : mi::bvh_rigid_pairs(in.b.skeleton, in.pair.skeleton, in.joints_b))
      if (std::find(ao.rigid_pairs.begin(), ao.rigid_pairs.end(), rp) == ao.rigid_pairs.end())
        ao.rigid_pairs.push_back(rp);
    motion = in.pair;
    name = std::filesystem::path(a.bvh[0]).stem().string() + "+" +
           std::filesystem::path(a.bvh[1]).stem().string();
  } else {
    std::string dir = a.data;
    if (dir.empty()) {
      const std::string root = default_real_data_dir();
      if (!root.empty()) dir = root + "/interaction/butepage_hh";
    }
    if (dir.empty()) return fail("no data directory (pass --data DIR or set CROWDCTL_REAL_DATA)");
    std::vector<mi::ButepageSegment> segs;
    sim::Status s = mi::load_butepage_dataset(dir, &segs, &warnings);
    if (!s) return fail(s.message());
    int idx = -1;
    for (size_t i = 0; i < segs.size(); ++i)
      if (segs[i].id == a.pair || std::to_string(i) == a.pair) idx = static_cast<int>(i);
    if (idx < 0)
      return fail("no segment '" + a.pair + "' in " + dir + " (use an id like " +
                  (segs.empty() ? std::string("shaking/pair_1_rec_0") : segs[0].id) +
                  " or an index)");
    motion = segs[idx].motion;
    name = segs[idx].id;
    for (char& c : name)
      if (c == '/') c = '_';
  }
  sim::Status s = mi::validate(ao, motion.skeleton);
  if (!s) return fail(s.message());
  mi::AdaptResult r;
  s = mi::adapt_interaction(motion, ao, &r);
  if (!s) return fail(s.message());
  if (!r.message.empty()) std::cerr << "warning: " << r.message << "\n";
  const mi::AdaptMetrics mt = mi::adapt_metrics(motion, r, ao);
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return fail(a.out + ": cannot create the output directory: " + ec.message());
  const std::filesystem::path out(a.out);
  std::vector<std::string> written;
  double bvh_error = -1;
  if (!a.bvh.empty()) {
    for (int who = 0; who < 2; ++who) {
      const mocap::Motion& src = who ? in.b : in.a;
      std::vector<double> scales = who ? ao.b.bone_scale : ao.a.bone_scale;
      if (scales.empty())
        scales.assign(motion.skeleton.bones.size(), who ? ao.b.scale : ao.a.scale);
      mocap::Motion bm;
      double err = 0;
      s = mi::adapted_bvh(src, motion.skeleton, who ? in.joints_b : in.joints_a,
                          who ? r.motion.b : r.motion.a, scales, &bm, &err);
      if (!s) return fail(s.message());
      bvh_error = std::max(bvh_error, err);
      const std::string file =
          (out / ("adapted_" + std::filesystem::path(a.bvh[who]).filename().string())).string();
      const sim::Status ws = sim::write_file_atomic(file, mocap::write_bvh(bm));
      if (!ws) return fail(ws.message());
      written.push_back(file);
    }
  } else {
    for (int who = 0; who < 2; ++who) {
      const std::string file =
          (out / (name + "_user_" + std::to_string(who + 1) + ".txt")).string();
      const sim::Status ws =
          sim::write_file_atomic(file, butepage_text(who ? r.motion.b : r.motion.a, motion.fps));
      if (!ws) return fail(ws.message());
      written.push_back(file);
    }
  }
  char title[200];
  std::snprintf(title, sizeof title, "%s adapted: person A x%.2f, person B x%.2f", name.c_str(),
                r.size[0], r.size[1]);
  const std::string png = (out / "adapt.png").string();
  s = mi::write_adapt_png(png, motion, r, mt, title);
  if (!s) return fail(s.message());
  written.push_back(png);
  nlohmann::json j = metrics_json(mt, motion.skeleton);
  j["input"] = motion.source;
  j["frames"] = motion.frames();
  j["size_a"] = r.size[0];
  j["size_b"] = r.size[1];
  j["solve_s"] = r.seconds;
  j["ms_per_frame"] = 1e3 * r.seconds / std::max(motion.frames(), 1);
  j["remeshes"] = r.remeshes;
  j["non_converged_frames"] = r.non_converged;
  if (bvh_error >= 0) j["bvh_max_position_error_mm"] = 1000 * bvh_error;
  j["files"] = written;
  const std::string mfile = (out / "metrics.json").string();
  const sim::Status ws = sim::write_file_atomic(mfile, j.dump(2) + "\n");
  if (!ws) return fail(ws.message());
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf(
        "%s: %d frames, sizes A x%.3f B x%.3f, %.3f s (%.2f ms/frame), %d remeshes, %zu "
        "non-converged frames\n",
        motion.source.c_str(), motion.frames(), r.size[0], r.size[1], r.seconds,
        1e3 * r.seconds / std::max(motion.frames(), 1), r.remeshes, r.non_converged.size());
    std::printf("bone-length error max: baseline %.4f mm, adapted %.4f mm\n", mt.bone_error_mm[0],
                mt.bone_error_mm[1]);
    for (const auto& c : mt.contacts)
      std::printf(
          "critical pair A %-10s B %-10s: error vs reference baseline %6.1f%%, adapted "
          "%6.1f%%\n",
          motion.skeleton.joints[c.joint_a].c_str(), motion.skeleton.joints[c.joint_b].c_str(),
          100 * c.baseline_error, 100 * c.adapted_error);
    std::printf("penetration frames: original %d, baseline %d (new %d), adapted %d (new %d)\n",
                mt.penetration_frames[0], mt.penetration_frames[1], mt.new_penetration_frames[0],
                mt.penetration_frames[2], mt.new_penetration_frames[1]);
    std::printf("jerk (m/s^3): original %.1f, baseline %.1f, adapted %.1f\n", mt.jerk[0],
                mt.jerk[1], mt.jerk[2]);
    if (bvh_error >= 0)
      std::printf("BVH output: largest mapped-joint distance from the solved positions %.3f mm\n",
                  1000 * bvh_error);
    for (const auto& w : written) std::printf("wrote %s\n", w.c_str());
  }
  return 0;
}

int run_adapt_eval(const std::string& data, const std::vector<double>& scales, bool person_b,
                   bool json) {
  std::string dir = data;
  if (dir.empty()) {
    const std::string root = default_real_data_dir();
    if (!root.empty()) dir = root + "/interaction/butepage_hh";
  }
  if (dir.empty()) {
    std::cerr << "crowdctl interaction adapt-eval: no data directory (pass DIR or set "
                 "CROWDCTL_REAL_DATA)\n";
    return 1;
  }
  std::vector<mi::ButepageSegment> segs;
  std::vector<std::string> warnings;
  sim::Status s = mi::load_butepage_dataset(dir, &segs, &warnings);
  if (!s) {
    std::cerr << "crowdctl interaction adapt-eval: " << s.message() << "\n";
    return 1;
  }
  mi::AdaptEvalOptions o;
  o.scales = scales;
  o.scale_person_b = person_b;
  o.threads = static_cast<int>(std::min<std::size_t>(2, sim::hardware_threads()));
  for (double v : scales)
    if (!(v > 0 && v <= 5)) {
      std::cerr << "crowdctl interaction adapt-eval: scale " << v << " is out of range (0, 5]\n";
      return 2;
    }
  mi::AdaptEvalReport rep;
  s = mi::evaluate_adaptation(segs, o, &rep);
  if (!s) {
    std::cerr << "crowdctl interaction adapt-eval: " << s.message() << "\n";
    return 1;
  }
  if (json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : rep.rows) {
      nlohmann::json j = metrics_json(r.metrics, segs[0].motion.skeleton);
      j["id"] = r.id;
      j["class"] = r.cls;
      j["scale"] = r.scale;
      j["frames"] = r.frames;
      j["non_converged_frames"] = r.non_converged;
      j["solve_s"] = r.seconds;
      j["retrieved"] = r.retrieved_id;
      j["retrieved_class"] = r.retrieved_cls;
      j["contact_goal_applies"] = r.contact_goal_applies;
      j["contact_goal_met"] = r.contact_goal_met;
      rows.push_back(j);
    }
    nlohmann::json j = {{"rows", rows},
                        {"precision_at_1", rep.precision_at_1},
                        {"max_bone_error_mm", rep.max_bone_error_mm},
                        {"contact_rows", rep.contact_rows},
                        {"contact_rows_met", rep.contact_rows_met},
                        {"non_converged_frames", rep.non_converged_frames},
                        {"frames", rep.frames},
                        {"solve_s", rep.solve_seconds},
                        {"seconds", rep.seconds},
                        {"goals_met", rep.goals_met()}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%-26s %5s %7s %7s %-30s %8s %8s %5s %9s %-10s\n", "segment", "scale", "bone mm",
                "", "worst critical pair error", "pen new", "", "jerk", "", "rank-1");
    std::printf("%-26s %5s %7s %7s %9s %9s %10s %4s %4s %9s %9s %-10s\n", "", "", "base", "ours",
                "base", "ours", "goal", "base", "ours", "base", "ours", "class");
    for (const auto& r : rep.rows) {
      const char* goal = !r.contact_goal_applies ? "n/a" : r.contact_goal_met ? "met" : "MISSED";
      std::printf("%-26s %5.2f %7.3f %7.4f %8.1f%% %8.1f%% %10s %4d %4d %9.1f %9.1f %-10s\n",
                  r.id.c_str(), r.scale, r.metrics.bone_error_mm[0], r.metrics.bone_error_mm[1],
                  100 * r.metrics.worst_baseline_error(), 100 * r.metrics.worst_adapted_error(),
                  goal, r.metrics.new_penetration_frames[0], r.metrics.new_penetration_frames[1],
                  r.metrics.jerk[1], r.metrics.jerk[2], r.retrieved_cls.c_str());
    }
    std::printf(
        "%zu adapted segments (%d frames, %d non-converged): precision@1 %.3f (goal >= %.2f), "
        "max bone error %.4f mm (goal <= %.1f), contact goal met in %d of %d rows where the "
        "baseline is off > %.0f%%; solve %.2f s, total %.1f s: goals %s\n",
        rep.rows.size(), rep.frames, rep.non_converged_frames, rep.precision_at_1, o.precision_goal,
        rep.max_bone_error_mm, o.bone_goal_mm, rep.contact_rows_met, rep.contact_rows,
        100 * o.baseline_off, rep.solve_seconds, rep.seconds, rep.goals_met() ? "MET" : "NOT MET");
  }
  return rep.goals_met() ? 0 : 3;
}

}  // namespace

void register_interaction_adapt(CLI::App* ia) {
  static AdaptArgs a;
  CLI::App* ad = ia->add_subcommand(
      "adapt",
      "Retarget a two-person interaction to new body sizes, keeping its spatial relations "
      "(interaction-mesh deformation); writes the motion, adapt.png and metrics.json");
  ad->add_option("--data", a.data,
                 "Butepage-layout directory; default $CROWDCTL_REAL_DATA/interaction/butepage_hh");
  ad->add_option("--pair", a.pair, "annotated segment id (e.g. shaking/pair_1_rec_0) or index");
  ad->add_option("--pair-bvh", a.bvh, "a BVH pair: PERSON_A.bvh PERSON_B.bvh")->expected(2);
  ad->add_option("--scale-a", a.scale_a, "uniform body scale of person A (0, 5]")
      ->check(cli::Real(1e-9, 5.0));
  ad->add_option("--scale-b", a.scale_b, "uniform body scale of person B (0, 5]")
      ->check(cli::Real(1e-9, 5.0));
  ad->add_option("--target-skeleton-a", a.target_a,
                 "BVH whose rest-pose bone lengths person A gets (BVH pair input)");
  ad->add_option("--target-skeleton-b", a.target_b,
                 "BVH whose rest-pose bone lengths person B gets (BVH pair input)");
  ad->add_option("--samples-per-bone", a.samples, "mesh points inside each bone [0, 16]")
      ->check(cli::Integer(0, 16));
  ad->add_option("--max-iterations", a.max_iterations,
                 "Gauss-Newton iterations per frame [1, 1000]")
      ->check(cli::Integer(1, 1000));
  ad->add_option("--out", a.out, "output directory")->required();
  ad->add_flag("--json", a.json, "print the metrics as JSON");
  ad->callback([] { std::exit(run_adapt(a)); });

  static std::string data;
  static std::vector<double> scales = {0.7, 0.85, 1.2};
  static bool person_b = false, json = false;
  CLI::App* ev = ia->add_subcommand(
      "adapt-eval",
      "Adapt every annotated segment with one person rescaled; table of bone, contact, "
      "penetration, jerk and rank-1 class against the baseline; exit 3 if a goal is missed");
  ev->add_option("dir", data,
                 "Butepage-layout directory; default $CROWDCTL_REAL_DATA/interaction/butepage_hh");
  ev->add_option("--scales", scales, "scales applied to one person (each (0, 5])")->delimiter(',');
  ev->add_flag("--person-b", person_b, "rescale person B instead of person A");
  ev->add_flag("--json", json, "print JSON");
  ev->callback([] { std::exit(run_adapt_eval(data, scales, person_b, json)); });
}

}  // namespace crowdctl
