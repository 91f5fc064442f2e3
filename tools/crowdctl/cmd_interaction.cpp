// cmd_interaction.cpp - `crowdctl interaction ...`: two-person interaction retrieval with
// interaction meshes and the Earth Mover's Distance (mocap/retrieval.h, issue 6).
//   eval     leave-one-out (or query-set) retrieval scores, ours vs two baselines
//   query    top-k clips of a data set nearest to one annotated segment, with constraints
//   explain  per-body-part breakdown of a distance + heat-map PNG
//   map      distance matrix + 2-D MDS map PNG of a data set
//   find     find a segment inside a (long) recording
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "mocap/butepage.h"
#include "mocap/interaction_eval.h"
#include "mocap/interaction_plot.h"
#include "mocap/mds.h"

namespace crowdctl {
namespace mi = mocap::interaction;
namespace {

struct Common {
  std::string data;
  double fps = 10.0;
  double band = 0.2;
  int samples = 1;
  std::string weights = "inverse_length";
  double length_scale = 0.1;
  double position_weight = 1.0;
  double direction_weight = 0.5;
  std::string parts = "all";
  std::string order = "min";
  int threads = 0;
};

void add_common(CLI::App* c, Common& o) {
  c->add_option("--data", o.data, "Butepage-layout directory (class folders, annotation.txt); "
                                  "default $CROWDCTL_REAL_DATA/interaction/butepage_hh");
  c->add_option("--fps", o.fps, "resample clips to this rate, Hz (0 < fps <= 120)")
      ->check(CLI::Range(0.5, 120.0));
  c->add_option("--band", o.band, "DTW Sakoe-Chiba half-width, fraction of length [0,1]")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--samples-per-bone", o.samples, "points sampled inside each bone [0,16]")
      ->check(CLI::Range(0, 16));
  c->add_option("--weights", o.weights, "edge weights: uniform | inverse_length")
      ->check(CLI::IsMember({"uniform", "inverse_length"}));
  c->add_option("--length-scale", o.length_scale, "m, inverse_length weight 1/(len+scale) (>0)")
      ->check(CLI::Range(1e-4, 10.0));
  c->add_option("--position-weight", o.position_weight, "ground distance: per m of endpoint "
                                                        "distance (>=0)")
      ->check(CLI::Range(0.0, 1e6));
  c->add_option("--direction-weight", o.direction_weight,
                "ground distance: times (1-cos)/2 of the edge angle (>=0)")
      ->check(CLI::Range(0.0, 1e6));
  c->add_option("--parts", o.parts, "only edges touching these parts: comma list of torso, head, "
                                    "right_arm, left_arm, right_hand, left_hand, hands, arms, all");
  c->add_option("--order", o.order, "people order: min (order-invariant) | recorded | leader")
      ->check(CLI::IsMember({"min", "recorded", "leader"}));
  c->add_option("--threads", o.threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));
}

bool to_options(const Common& c, mi::ClipOptions& clip, mi::ClipDistanceOptions& dist,
                int& threads) {
  clip.fps = c.fps;
  clip.mesh.samples_per_bone = c.samples;
  dist.dtw.band = c.band;
  dist.frame.weights = c.weights == "uniform" ? mi::FrameDistanceOptions::Weights::Uniform
                                              : mi::FrameDistanceOptions::Weights::InverseLength;
  dist.frame.length_scale = c.length_scale;
  dist.frame.position_weight = c.position_weight;
  dist.frame.direction_weight = c.direction_weight;
  std::string err;
  if (!mi::parse_part_mask(c.parts, dist.frame.part_mask, err)) {
    std::cerr << "crowdctl interaction: --parts: " << err << "\n";
    return false;
  }
  dist.order = c.order == "recorded" ? mi::PersonOrder::AsRecorded
               : c.order == "leader" ? mi::PersonOrder::MatchLeader
                                     : mi::PersonOrder::MinOverOrder;
  threads = c.threads > 0 ? c.threads : std::max(1u, std::thread::hardware_concurrency());
  return true;
}

std::string data_dir(const Common& c) {
  if (!c.data.empty()) return c.data;
  const std::string root = default_real_data_dir();
  return root.empty() ? "" : root + "/interaction/butepage_hh";
}

bool load(const std::string& dir, std::vector<mi::ButepageSegment>& segs, bool verbose = true) {
  if (dir.empty()) {
    std::cerr << "crowdctl interaction: no data directory (pass --data DIR or set "
                 "CROWDCTL_REAL_DATA)\n";
    return false;
  }
  std::vector<std::string> warnings;
  mocap::Status s = mi::load_butepage_dataset(dir, segs, warnings);
  for (const auto& w : warnings)
    if (verbose) std::cerr << "warning: " << w << "\n";
  if (!s) {
    std::cerr << "crowdctl interaction: " << s.message() << "\n";
    return false;
  }
  return true;
}

nlohmann::json scores_json(const mi::RetrievalScores& s) {
  return {{"precision_at_1", s.precision_at_1},
          {"precision_at_5", s.precision_at_5},
          {"map", s.map}};
}

int run_eval(const Common& c, const std::string& queries, bool json) {
  mi::EvalOptions eo;
  if (!to_options(c, eo.clip, eo.distance, eo.threads)) return 2;
  std::vector<mi::ButepageSegment> db, qs;
  if (!load(data_dir(c), db)) return 1;
  if (!queries.empty() && !load(queries, qs)) return 1;
  mi::EvalReport r;
  mocap::Status s = mi::evaluate_retrieval(db, queries.empty() ? nullptr : &qs, eo, r);
  if (!s) {
    std::cerr << "crowdctl interaction eval: " << s.message() << "\n";
    return 1;
  }
  if (json) {
    nlohmann::json j = scores_json(r.ours);
    j["method"] = r.ours.name;
    j["queries"] = r.query_ids.size();
    j["database"] = r.db_ids.size();
    j["leave_one_out"] = queries.empty();
    j["seconds"] = r.seconds;
    j["baselines"] = nlohmann::json::object();
    for (const auto& b : r.baselines) j["baselines"][b.name] = scores_json(b);
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%zu queries against %zu segments (%s), %.1f s\n", r.query_ids.size(),
                r.db_ids.size(), queries.empty() ? "leave-one-out" : "query set", r.seconds);
    std::printf("%-24s %8s %8s %8s\n", "method", "P@1", "P@5", "mAP");
    std::printf("%-24s %8.3f %8.3f %8.3f\n", r.ours.name.c_str(), r.ours.precision_at_1,
                r.ours.precision_at_5, r.ours.map);
    for (const auto& b : r.baselines)
      std::printf("%-24s %8.3f %8.3f %8.3f\n", b.name.c_str(), b.precision_at_1,
                  b.precision_at_5, b.map);
  }
  return 0;
}

}  // namespace

void register_interaction(CLI::App& app) {
  CLI::App* ia = app.add_subcommand(
      "interaction", "Two-person interaction retrieval: interaction meshes compared with EMD");
  ia->require_subcommand(1);

  static Common eval_c;
  static std::string eval_queries;
  static bool eval_json = false;
  CLI::App* ev = ia->add_subcommand("eval", "Leave-one-out (or --queries) retrieval: P@1, P@5, "
                                            "mAP for ours and two baselines");
  add_common(ev, eval_c);
  ev->add_option("--queries", eval_queries, "query set in the Butepage layout (searched "
                                            "against --data)");
  ev->add_flag("--json", eval_json, "print JSON (precision_at_1, precision_at_5, map, baselines)");
  ev->callback([] { std::exit(run_eval(eval_c, eval_queries, eval_json)); });
}

}  // namespace crowdctl
