// cmd_interaction.cpp - `crowdctl interaction ...`: two-person interaction retrieval with
// interaction meshes and the Earth Mover's Distance (mocap/retrieval.h, issue 6).
//   eval     leave-one-out (or query-set) retrieval scores, ours vs two baselines
//   query    top-k clips of a data set nearest to one annotated segment, with constraints
//   explain  per-body-part breakdown of a distance + heat-map PNG
//   (eval --map-png / --matrix-png: distance matrix + 2-D MDS map PNG of a data set)
//   find     find a segment inside a (long) recording
// A clip can also come from a pair of BVH files (one per person): --query-bvh A.bvh B.bvh,
// --target-bvh, --recording-bvh (mocap/interaction.h: load_bvh_pair).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "mocap/butepage.h"
#include "mocap/interaction_eval.h"
#include "mocap/mds.h"
#include "mocap_lab/interaction_plot.h"
#include "sim/parallel.h"

namespace crowdctl {
namespace mi = mocap::interaction;
namespace {

struct Common {
  std::string data;
  double fps = 3.0;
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
  c->add_option("--data", o.data,
                "Butepage-layout directory (class folders, annotation.txt); "
                "default $CROWDCTL_REAL_DATA/interaction/butepage_hh");
  c->add_option("--fps", o.fps, "resample clips to this rate, Hz (0 < fps <= 120)")
      ->check(cli::Real(0.5, 120.0));
  c->add_option("--band", o.band, "DTW Sakoe-Chiba half-width, fraction of length [0,1]")
      ->check(cli::Real(0.0, 1.0));
  c->add_option("--samples-per-bone", o.samples, "points sampled inside each bone [0,16]")
      ->check(cli::Integer(0, 16));
  c->add_option("--weights", o.weights, "edge weights: uniform | inverse_length")
      ->check(CLI::IsMember({"uniform", "inverse_length"}));
  c->add_option("--length-scale", o.length_scale, "m, inverse_length weight 1/(len+scale) (>0)")
      ->check(cli::Real(1e-4, 10.0));
  c->add_option("--position-weight", o.position_weight,
                "ground distance: per m of endpoint "
                "distance (>=0)")
      ->check(cli::Real(0.0, 1e6));
  c->add_option("--direction-weight", o.direction_weight,
                "ground distance: times (1-cos)/2 of the edge angle (>=0)")
      ->check(cli::Real(0.0, 1e6));
  c->add_option("--parts", o.parts,
                "only edges touching these parts: comma list of torso, head, "
                "right_arm, left_arm, right_hand, left_hand, hands, arms, all");
  c->add_option("--order", o.order, "people order: min (order-invariant) | recorded | leader")
      ->check(CLI::IsMember({"min", "recorded", "leader"}));
  c->add_option("--threads", o.threads, "worker threads (0 = all cores)")
      ->check(cli::Integer(0, 256));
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
  if (sim::Status s = mi::parse_part_mask(c.parts, &dist.frame.part_mask); !s) {
    std::cerr << "crowdctl interaction: --parts: " << s.message() << "\n";
    return false;
  }
  dist.order = c.order == "recorded" ? mi::PersonOrder::AsRecorded
               : c.order == "leader" ? mi::PersonOrder::MatchLeader
                                     : mi::PersonOrder::MinOverOrder;
  threads = c.threads > 0 ? c.threads : static_cast<int>(sim::hardware_threads());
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
  sim::Status s = mi::load_butepage_dataset(dir, &segs, &warnings);
  for (const auto& w : warnings)
    if (verbose) std::cerr << "warning: " << w << "\n";
  if (!s) {
    std::cerr << "crowdctl interaction: " << s.message() << "\n";
    return false;
  }
  return true;
}

nlohmann::json scores_json(const mi::RetrievalScores& s) {
  return {
      {"precision_at_1", s.precision_at_1}, {"precision_at_5", s.precision_at_5}, {"map", s.map}};
}

struct Figures {
  std::string map_png, matrix_png;
};

int find_segment(const std::vector<mi::ButepageSegment>& segs, const std::string& id) {
  for (size_t i = 0; i < segs.size(); ++i)
    if (segs[i].id == id || std::to_string(i) == id) return static_cast<int>(i);
  std::cerr << "crowdctl interaction: no segment '" << id << "' (use an id like "
            << (segs.empty() ? "" : segs[0].id) << " or an index 0.." << segs.size() - 1 << ")\n";
  return -1;
}

// A clip from a BVH pair (`files` = {person A, person B}); warnings on stderr.
bool bvh_clip(const std::vector<std::string>& files, const mi::ClipOptions& co, int threads,
              mi::Clip& out) {
  if (files.size() != 2) {
    std::cerr << "crowdctl interaction: a BVH pair needs two files (person A, person B)\n";
    return false;
  }
  mi::PairMotion m;
  std::vector<std::string> warnings;
  sim::Status s = mi::load_bvh_pair(files[0], files[1], &m, &warnings);
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
  if (!s) {
    std::cerr << "crowdctl interaction: " << s.message() << "\n";
    return false;
  }
  if (m.frames() < 1) {
    std::cerr << "crowdctl interaction: " << m.source << ": no frames\n";
    return false;
  }
  auto base = [](const std::string& f) { return std::filesystem::path(f).filename().string(); };
  out = mi::make_clip(m, base(files[0]) + "+" + base(files[1]), "", -1, co, threads);
  return true;
}

int run_eval(const Common& c, const std::string& queries, bool json, const Figures& fig) {
  mi::EvalOptions eo;
  if (!to_options(c, eo.clip, eo.distance, eo.threads)) return 2;
  std::vector<mi::ButepageSegment> db, qs;
  if (!load(data_dir(c), db)) return 1;
  if (!queries.empty() && !load(queries, qs)) return 1;
  mi::EvalReport r;
  sim::Status s = mi::evaluate_retrieval(db, queries.empty() ? nullptr : &qs, eo, &r);
  if (!s) {
    std::cerr << "crowdctl interaction eval: " << s.message() << "\n";
    return 1;
  }
  bool figure_failed = false;  // a figure that cannot be written makes the exit code 1
  if (!fig.map_png.empty() || !fig.matrix_png.empty()) {
    std::vector<std::vector<double>> sq = r.distances;
    if (queries.empty()) {
      std::vector<std::string> names;
      for (size_t i = 0; i < db.size(); ++i)
        names.push_back(db[i].ann.class_name.substr(0, 1) + std::to_string(db[i].ann.pair) +
                        std::to_string(db[i].ann.rec));
      if (!fig.map_png.empty()) {
        sim::Status ps =
            mi::write_map_png(fig.map_png, mi::classical_mds(sq, 2), r.db_labels, names,
                              "MDS map of interaction-mesh EMD distances (" +
                                  std::to_string(db.size()) + " Butepage segments)");
        if (!ps) {
          std::cerr << "crowdctl interaction eval: " << ps.message() << "\n";
          figure_failed = true;
        }
      }
      if (!fig.matrix_png.empty()) {
        // Sort by class for the matrix image.
        std::vector<int> order(db.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
        std::stable_sort(order.begin(), order.end(),
                         [&](int x, int y) { return r.db_labels[x] < r.db_labels[y]; });
        std::vector<std::vector<double>> m(order.size(), std::vector<double>(order.size()));
        std::vector<std::string> labels;
        for (size_t i = 0; i < order.size(); ++i) {
          labels.push_back(r.db_labels[order[i]]);
          for (size_t j = 0; j < order.size(); ++j) m[i][j] = sq[order[i]][order[j]];
        }
        sim::Status ps = mi::write_matrix_png(fig.matrix_png, m, labels, "interaction-mesh EMD");
        if (!ps) {
          std::cerr << "crowdctl interaction eval: " << ps.message() << "\n";
          figure_failed = true;
        }
      }
    } else {
      std::cerr << "crowdctl interaction eval: --map-png/--matrix-png need leave-one-out "
                   "(no --queries)\n";
    }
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
      std::printf("%-24s %8.3f %8.3f %8.3f\n", b.name.c_str(), b.precision_at_1, b.precision_at_5,
                  b.map);
  }
  return figure_failed ? 1 : 0;
}

// What `explain` and `find` share: the options, and the annotated segments when a clip is
// named by segment id. Each of their two clips (the query, and the target or the recording
// `other` names) is given as a segment id or as a BVH pair, exactly one of the two.
struct TwoClips {
  mi::ClipOptions co;
  mi::ClipDistanceOptions cd;
  int threads = 1;
  std::string dir;  // the real-data directory
  std::vector<mi::ButepageSegment> segs;
  // A clip from an annotated segment id, or else from a BVH pair; 0 or the exit code.
  int get_clip(const std::string& id, const std::vector<std::string>& bvh, mi::Clip& out) const {
    if (id.empty()) return bvh_clip(bvh, co, threads, out) ? 0 : 1;
    const int i = find_segment(segs, id);
    if (i < 0) return 2;
    out = mi::segment_clip(segs[i], co, threads);
    out.id = segs[i].id;
    return 0;
  }
};
// 0 or the exit code.
int setup_two_clips(const Common& c, const char* command, const char* other, const std::string& qid,
                    const std::vector<std::string>& qbvh, const std::string& oid,
                    const std::vector<std::string>& obvh, TwoClips* t) {
  if (!to_options(c, t->co, t->cd, t->threads)) return 2;
  if (qid.empty() == qbvh.empty() || oid.empty() == obvh.empty()) {
    std::cerr << "crowdctl interaction " << command << ": give --query or --query-bvh, and "
              << other << " or " << other << "-bvh\n";
    return 2;
  }
  t->dir = data_dir(c);
  if ((!qid.empty() || !oid.empty()) && !load(t->dir, t->segs, false)) return 1;
  return 0;
}

int run_explain(const Common& c, const std::string& qid, const std::string& tid,
                const std::vector<std::string>& qbvh, const std::vector<std::string>& tbvh,
                const std::string& png, bool json) {
  TwoClips two;
  if (int rc = setup_two_clips(c, "explain", "--target", qid, qbvh, tid, tbvh, &two)) return rc;
  const mi::ClipDistanceOptions& cd = two.cd;
  mi::Clip q, t;
  if (int rc = two.get_clip(qid, qbvh, q)) return rc;
  if (int rc = two.get_clip(tid, tbvh, t)) return rc;
  if (q.meshes.empty() || t.meshes.empty()) {
    std::cerr << "crowdctl interaction explain: a clip has no frames\n";
    return 1;
  }
  mi::ClipMatch match;
  const mi::PartBreakdown b = mi::explain_clip_distance(q, t, cd, &match);
  const double total = std::max(b.total(), 1e-300);
  if (json) {
    nlohmann::json j;
    j["query"] = q.id;
    j["target"] = t.id;
    j["distance"] = match.distance;
    j["swapped"] = match.swapped;
    for (int p = 0; p < mi::kBodyPartCount; ++p) {
      j["person_a"][mi::body_part_name(static_cast<mi::BodyPart>(p))] = b.a[p];
      j["person_b"][mi::body_part_name(static_cast<mi::BodyPart>(p))] = b.b[p];
    }
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("distance %s -> %s: %.4f (people %s)\n", q.id.c_str(), t.id.c_str(), match.distance,
                match.swapped ? "swapped" : "as recorded");
    for (int who = 0; who < 2; ++who)
      for (int p = 0; p < mi::kBodyPartCount; ++p) {
        const double v = who == 0 ? b.a[p] : b.b[p];
        const bool leg = p == static_cast<int>(mi::BodyPart::RightLeg) ||
                         p == static_cast<int>(mi::BodyPart::LeftLeg);
        if (leg && v == 0) continue;  // skeletons without legs (Butepage)
        std::printf("  %s %-11s %8.4f  %5.1f%%\n", who == 0 ? "A" : "B",
                    mi::body_part_name(static_cast<mi::BodyPart>(p)), v, 100 * v / total);
      }
  }
  if (!png.empty()) {
    const int f = q.motion.frames() / 2;
    sim::Status s = mi::write_breakdown_png(png, q.motion, f, q.meshes[f], b,
                                            "distance breakdown: " + q.id + " vs " + t.id);
    if (!s) {
      std::cerr << s.message() << "\n";
      return 1;
    }
  }
  return 0;
}

int run_query(const Common& c, const std::string& qid, const std::vector<std::string>& qbvh, int k,
              const std::string& cls, bool json) {
  mi::ClipOptions co;
  mi::ClipIndex::Query qo;
  if (!to_options(c, co, qo.distance, qo.threads)) return 2;
  std::vector<mi::ButepageSegment> segs;
  if (!load(data_dir(c), segs, false)) return 1;
  if (qid.empty() == qbvh.empty()) {
    std::cerr << "crowdctl interaction query: give --query or --query-bvh\n";
    return 2;
  }
  int qi = -1;
  mi::Clip qclip;
  if (!qid.empty()) {
    qi = find_segment(segs, qid);
    if (qi < 0) return 2;
  } else if (!bvh_clip(qbvh, co, qo.threads, qclip)) {
    return 1;
  }
  mi::ClipIndex index;
  for (const auto& s : segs) index.add(mi::segment_clip(s, co, qo.threads));
  qo.k = k;
  qo.class_filter = cls;
  qo.exclude = qi;
  mi::ClipIndex::Stats st;
  const auto hits = index.query(qi >= 0 ? index.clip(qi) : qclip, qo, &st);
  nlohmann::json j = nlohmann::json::array();
  for (const auto& h : hits) {
    if (json) {
      j.push_back({{"id", segs[h.index].id},
                   {"class", segs[h.index].ann.class_name},
                   {"distance", h.distance},
                   {"swapped", h.swapped}});
    } else {
      std::printf("%-28s %-10s %.4f%s\n", segs[h.index].id.c_str(),
                  segs[h.index].ann.class_name.c_str(), h.distance, h.swapped ? " (swapped)" : "");
    }
  }
  if (json) std::cout << j.dump(2) << "\n";
  std::fprintf(stderr,
               "%d candidates, %d evaluated exactly, %d pruned (lower bound or abandoned DTW); "
               "%lld of %lld frame EMDs solved\n",
               st.candidates, st.evaluated, st.pruned, static_cast<long long>(st.frame_emds),
               static_cast<long long>(st.frame_emds_unpruned));
  return 0;
}

int run_find(const Common& c, const std::string& qid, const std::vector<std::string>& qbvh,
             const std::string& rec, const std::vector<std::string>& rbvh, int k) {
  TwoClips two;
  if (int rc = setup_two_clips(c, "find", "--recording", qid, qbvh, rec, rbvh, &two)) return rc;
  const mi::ClipOptions& co = two.co;
  const int threads = two.threads;
  const std::string& dir = two.dir;
  mi::Clip q;
  if (int rc = two.get_clip(qid, qbvh, q)) return rc;
  mi::Clip r;
  double file_fps = 30;
  if (!rec.empty()) {
    mi::PairMotion m;
    std::vector<std::string> w;
    sim::Status s = mi::load_butepage_recording(dir + "/" + rec + "_user_1.txt",
                                                dir + "/" + rec + "_user_2.txt", &m, &w);
    if (!s) {
      std::cerr << "crowdctl interaction find: " << s.message() << "\n";
      return 1;
    }
    file_fps = m.fps;
    r = mi::make_clip(m, rec, "", -1, co, threads);
  } else {
    if (!bvh_clip(rbvh, co, threads, r)) return 1;
    mocap::Motion first;
    if (mocap::load_bvh(rbvh[0], &first)) file_fps = first.fps();
  }
  if (q.meshes.empty() || r.meshes.empty()) {
    std::cerr << "crowdctl interaction find: a clip has no frames\n";
    return 1;
  }
  const auto found = mi::find_in_recording(q, r, two.cd, k, threads);
  const double scale = file_fps / co.fps;  // processed frames -> file frames
  for (const auto& f : found)
    std::printf("%s: frames %d..%d of %s (cost %.4f)\n", q.id.c_str(),
                static_cast<int>(f.begin * scale), static_cast<int>(f.end * scale), r.id.c_str(),
                f.cost);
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
  CLI::App* ev = ia->add_subcommand("eval",
                                    "Leave-one-out (or --queries) retrieval: P@1, P@5, "
                                    "mAP for ours and two baselines");
  add_common(ev, eval_c);
  ev->add_option("--queries", eval_queries,
                 "query set in the Butepage layout (searched "
                 "against --data)");
  ev->add_flag("--json", eval_json, "print JSON (precision_at_1, precision_at_5, map, baselines)");
  static Figures eval_fig;
  ev->add_option("--map-png", eval_fig.map_png, "write the 2-D MDS map of the distances (PNG)");
  ev->add_option("--matrix-png", eval_fig.matrix_png, "write the distance matrix (PNG)");
  ev->callback([] { std::exit(run_eval(eval_c, eval_queries, eval_json, eval_fig)); });

  static Common ex_c;
  static std::string ex_q, ex_t, ex_png;
  static std::vector<std::string> ex_qb, ex_tb;
  static bool ex_json = false;
  CLI::App* ex = ia->add_subcommand("explain",
                                    "Per-body-part breakdown of the distance between "
                                    "two segments, heat-map PNG");
  add_common(ex, ex_c);
  ex->add_option("--query", ex_q, "segment id (e.g. shaking/pair_1_rec_0) or index");
  ex->add_option("--target", ex_t, "segment id or index");
  ex->add_option("--query-bvh", ex_qb, "query from a BVH pair: PERSON_A.bvh PERSON_B.bvh")
      ->expected(2);
  ex->add_option("--target-bvh", ex_tb, "target from a BVH pair: PERSON_A.bvh PERSON_B.bvh")
      ->expected(2);
  ex->add_option("--png", ex_png, "write the heat map on the query's skeletons (PNG)");
  ex->add_flag("--json", ex_json, "print JSON");
  ex->callback([] { std::exit(run_explain(ex_c, ex_q, ex_t, ex_qb, ex_tb, ex_png, ex_json)); });

  static Common qu_c;
  static std::string qu_q, qu_class;
  static std::vector<std::string> qu_qb;
  static int qu_k = 5;
  static bool qu_json = false;
  CLI::App* qu = ia->add_subcommand("query",
                                    "Top-k segments nearest to one segment (constraints: "
                                    "--parts, --order leader, --class)");
  add_common(qu, qu_c);
  qu->add_option("--query", qu_q, "segment id or index (left out of the results)");
  qu->add_option("--query-bvh", qu_qb,
                 "query from a BVH pair: PERSON_A.bvh PERSON_B.bvh (searched against --data)")
      ->expected(2);
  qu->add_option("-k", qu_k, "results [1, 1000]")->check(cli::Integer(1, 1000));
  qu->add_option("--class", qu_class, "only segments of this class (waving, shaking, ...)");
  qu->add_flag("--json", qu_json, "print JSON");
  qu->callback([] { std::exit(run_query(qu_c, qu_q, qu_qb, qu_k, qu_class, qu_json)); });

  static Common fi_c;
  static std::string fi_q, fi_rec;
  static std::vector<std::string> fi_qb, fi_rb;
  static int fi_k = 1;
  CLI::App* fi = ia->add_subcommand("find",
                                    "Find a segment inside a whole recording "
                                    "(subsequence DTW)");
  add_common(fi, fi_c);
  fi->add_option("--query", fi_q, "segment id or index");
  fi->add_option("--recording", fi_rec, "recording under --data, e.g. waving/pair_0_rec_0");
  fi->add_option("--query-bvh", fi_qb, "query from a BVH pair: PERSON_A.bvh PERSON_B.bvh")
      ->expected(2);
  fi->add_option("--recording-bvh", fi_rb, "recording from a BVH pair: A.bvh B.bvh")->expected(2);
  fi->add_option("-k", fi_k, "matches [1, 100]")->check(cli::Integer(1, 100));
  fi->callback([] { std::exit(run_find(fi_c, fi_q, fi_qb, fi_rec, fi_rb, fi_k)); });

  register_interaction_adapt(ia);
}

}  // namespace crowdctl
