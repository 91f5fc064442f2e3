// cmd_boxing.cpp - `crowdctl boxing analyze FILE.bvh... --out DIR [--json]`: the boxing skill
// analysis (mocap/boxing.h) of each take, its figures, a JSON report and a text summary.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "mocap/boxing.h"
#include "mocap/bvh.h"
#include "mocap_lab/figures.h"
#include "sim/file_io.h"

namespace crowdctl {
namespace {

struct BoxingArgs {
  std::vector<std::string> files;
  std::string out_dir = "boxing_out";
  bool json = false;
  bool no_figures = false;
  std::string units = "auto";
  mocap::BoxingOptions opt;
};

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::vector<std::string> joint_names(const mocap::Skeleton& sk, const std::vector<int>& js) {
  std::vector<std::string> r;
  for (int j : js) r.push_back(j >= 0 && j < sk.size() ? sk.joints[j].name : "?");
  return r;
}

nlohmann::json report(const std::string& file, const mocap::Motion& m,
                      const mocap::BoxingAnalysis& a, const mocap::FigurePaths& figs) {
  using nlohmann::json;
  const mocap::Skeleton& sk = m.skeleton;
  json j;
  j["file"] = file;
  j["frames"] = m.num_frames;
  j["fps"] = m.fps();
  j["units"] = mocap::units_name(m.units);
  j["warnings"] = m.warnings;
  j["joint_roles"] = {{"convention", a.roles.convention},
                      {"pelvis", sk.joints[a.roles.pelvis].name},
                      {"left_foot", sk.joints[a.roles.left_foot].name},
                      {"right_foot", sk.joints[a.roles.right_foot].name}};
  j["options"] = {{"foot_height_m", a.options.foot_height},
                  {"foot_speed_m_per_s", a.options.foot_speed},
                  {"posture_threshold_rad", a.options.posture_threshold},
                  {"action_threshold_m", a.options.action_threshold},
                  {"activity_threshold_m2_per_s4", a.activity_threshold},
                  {"skeleton_span_m", a.options.span_m}};
  json acts = json::array();
  for (const auto& s : a.activities)
    acts.push_back({{"start", s.start},
                    {"end", s.end},
                    {"peak_frame", s.peak_frame},
                    {"effective_joint", sk.joints[s.effective_joint].name}});
  j["activity_segments"] = acts;
  json segs = json::array();
  for (size_t k = 0; k < a.actions.size(); ++k) {
    const auto& s = a.actions[k];
    segs.push_back({{"start", s.start},
                    {"end", s.end},
                    {"case", s.kind},
                    {"effective_joints", joint_names(sk, s.effective_joints)},
                    {"activities", s.activities},
                    {"start_node", s.start_node},
                    {"end_node", s.end_node},
                    {"fat_edge", s.fat_edge},
                    {"group", s.group}});
  }
  j["segments"] = segs;
  j["dropped_short_actions"] = a.dropped_short_actions;
  json ds = json::array();
  for (const auto& r : a.double_support_states) ds.push_back({r.start, r.end});
  j["double_support_states"] = ds;
  json nodes = json::array();
  for (size_t k = 0; k < a.nodes.size(); ++k)
    nodes.push_back({{"id", k},
                     {"postures", a.nodes[k].postures.size()},
                     {"actions", a.nodes[k].actions},
                     {"intentional", a.nodes[k].intentional}});
  j["fat_nodes"] = nodes;
  json edges = json::array();
  for (size_t k = 0; k < a.edges.size(); ++k)
    edges.push_back({{"id", k},
                     {"from", a.edges[k].from},
                     {"to", a.edges[k].to},
                     {"members", a.edges[k].actions},
                     {"effective_joints", joint_names(sk, a.edges[k].effective_joints)}});
  j["fat_edges"] = edges;
  j["connectivity_index"] = a.ci.value;
  j["connectivity_index_detail"] = {{"counted_edges", a.ci.counted_edges},
                                    {"counted_nodes", a.ci.counted_nodes},
                                    {"rule",
                                     "edges with >= 3 actions / nodes touched by more than "
                                     "one action"}};
  json groups = json::array();
  for (size_t k = 0; k < a.groups.size(); ++k)
    groups.push_back({{"id", k},
                      {"members", a.groups[k].actions},
                      {"effective_joints", joint_names(sk, a.groups[k].effective_joints)},
                      {"out_degree", a.strategy.out_degree[k]},
                      {"entropy_bits", a.strategy.entropy[k]}});
  j["action_groups"] = groups;
  json tm = json::array();
  for (int r = 0; r < a.strategy.transitions.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < a.strategy.transitions.cols(); ++c)
      row.push_back(a.strategy.transitions(r, c));
    tm.push_back(row);
  }
  j["transition_matrix"] = tm;
  j["action_strategy_index"] = number_or_null(a.strategy.asi);
  j["action_strategy_index_infinite"] = a.strategy.asi_infinite;
  j["out_degree_std"] = a.strategy.out_degree_std;
  j["entropy"] = a.strategy.entropy;
  j["figures"] = {{"fat_graph_png", figs.fat_graph_png},
                  {"fat_graph_svg", figs.fat_graph_svg},
                  {"action_graph_png", figs.action_graph_png},
                  {"action_graph_svg", figs.action_graph_svg},
                  {"signals_png", figs.signals_png}};
  j["times_s"] = {{"fk", a.times.fk},
                  {"signals", a.times.signals},
                  {"segmentation", a.times.segmentation},
                  {"fat_nodes", a.times.fat_nodes},
                  {"fat_edges", a.times.fat_edges},
                  {"groups", a.times.groups},
                  {"total", a.times.total}};
  return j;
}

int run_analyze(const BoxingArgs& args) {
  namespace fs = std::filesystem;
  if (sim::Status s = mocap::validate_boxing_options(args.opt); !s) {  // before any loading
    std::cerr << "crowdctl boxing: " << s.message() << "\n";
    return 2;
  }
  mocap::BvhOptions bo;
  if (args.units == "auto")
    bo.units = mocap::Units::kAuto;
  else if (args.units == "m")
    bo.units = mocap::Units::kMetres;
  else if (args.units == "cm")
    bo.units = mocap::Units::kCentimetres;
  else if (args.units == "mm")
    bo.units = mocap::Units::kMillimetres;
  else if (args.units == "in")
    bo.units = mocap::Units::kInches;
  std::error_code ec;
  fs::create_directories(args.out_dir, ec);
  if (ec) {
    std::cerr << "crowdctl boxing: cannot create output directory '" << args.out_dir
              << "': " << ec.message() << "\n";
    return 1;
  }
  std::vector<mocap::Motion> motions(args.files.size());
  std::vector<mocap::BoxingAnalysis> analyses(args.files.size());
  for (size_t i = 0; i < args.files.size(); ++i) {
    std::cerr << "[" << i + 1 << "/" << args.files.size() << "] " << args.files[i] << "\n";
    if (sim::Status s = mocap::load_bvh(args.files[i], &motions[i], bo); !s) {
      std::cerr << "crowdctl boxing: " << s.message() << "\n";
      return 1;
    }
    for (const auto& w : motions[i].warnings) std::cerr << "  warning: " << w << "\n";
    if (sim::Status s = mocap::analyze_boxing(motions[i], args.opt, &analyses[i]); !s) {
      std::cerr << "crowdctl boxing: " << s.message() << "\n";
      return 1;
    }
  }
  // Figures: one shared PCA layout per skeleton (takes with the same joint names).
  std::vector<mocap::FigurePaths> figs(args.files.size());
  if (!args.no_figures) {
    std::vector<const mocap::Motion*> mp;
    std::vector<const mocap::BoxingAnalysis*> ap;
    std::vector<std::string> stems;
    for (size_t i = 0; i < args.files.size(); ++i) {
      mp.push_back(&motions[i]);
      ap.push_back(&analyses[i]);
      stems.push_back((fs::path(args.out_dir) / fs::path(args.files[i]).stem()).string());
      for (size_t k = 0; k < i; ++k)
        if (stems[k] == stems[i]) {  // the second take's figures would replace the first's
          std::cerr << "crowdctl boxing: " << args.files[k] << " and " << args.files[i]
                    << " have the same name: their figures would overwrite each other in "
                    << args.out_dir << " (rename one, or use --no-figures)\n";
          return 1;
        }
      for (const char* suffix : {"_fat_graph.png", "_fat_graph.svg", "_action_graph.png",
                                 "_action_graph.svg", "_signals.png"})
        if (sim::Status s =
                sim::check_output_not_input(stems[i] + suffix, args.files, "--out figure");
            !s) {
          std::cerr << "crowdctl boxing: " << s.message() << "\n";
          return 1;
        }
    }
    if (sim::Status s = mocap::write_boxing_figures(mp, ap, stems, &figs); !s) {
      std::cerr << "crowdctl boxing: " << s.message() << "\n";
      return 1;
    }
  }
  nlohmann::json all = nlohmann::json::array();
  for (size_t i = 0; i < args.files.size(); ++i)
    all.push_back(report(args.files[i], motions[i], analyses[i], figs[i]));
  nlohmann::json doc = {{"takes", all}};
  const std::string json_path = (fs::path(args.out_dir) / "boxing_report.json").string();
  if (sim::Status s = sim::check_output_not_input(json_path, args.files, "--out report"); !s) {
    std::cerr << "crowdctl boxing: " << s.message() << "\n";
    return 1;
  }
  if (sim::Status s = sim::write_file_atomic(json_path, doc.dump(2) + "\n"); !s) {
    std::cerr << "crowdctl boxing: " << s.message() << "\n";
    return 1;
  }
  if (args.json) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  // Text summary + side-by-side table.
  std::printf("%-34s %6s %5s %6s %6s %6s %6s %6s %7s %8s\n", "take", "frames", "fps", "acts",
              "nodes", "edges", "CI", "groups", "ASI", "H(mean)");
  for (size_t i = 0; i < args.files.size(); ++i) {
    const auto& a = analyses[i];
    double hm = 0;
    for (double h : a.strategy.entropy) hm += h;
    if (!a.strategy.entropy.empty()) hm /= a.strategy.entropy.size();
    char asi[32];
    if (a.strategy.asi_infinite)
      std::snprintf(asi, sizeof asi, "inf");
    else
      std::snprintf(asi, sizeof asi, "%.3f", a.strategy.asi);
    std::printf("%-34s %6d %5.0f %6zu %6zu %6zu %6.3f %6zu %7s %8.3f\n",
                fs::path(args.files[i]).filename().string().substr(0, 34).c_str(), a.frames, a.fps,
                a.actions.size(), a.nodes.size(), a.edges.size(), a.ci.value, a.groups.size(), asi,
                hm);
  }
  std::printf("report: %s\n", json_path.c_str());
  for (const auto& f : figs)
    if (!f.fat_graph_png.empty())
      std::printf("figures: %s %s %s\n", f.fat_graph_png.c_str(), f.action_graph_png.c_str(),
                  f.signals_png.c_str());
  return 0;
}

}  // namespace

void add_boxing_options(CLI::App* c, mocap::BoxingOptions* o) {
  // The ranges are mocap::validate_boxing_options's (checked again there for library callers).
  const double dmax = mocap::kMaxBoxingDuration;
  c->add_option("--foot-height", o->foot_height,
                "Foot contact height above the floor, m (default 0.06 x skeleton span)")
      ->check(cli::Real(0, 10, "m", true));
  c->add_option("--foot-speed", o->foot_speed, "Foot contact speed, m/s (default 0.5 x span per s)")
      ->check(cli::Real(0, 100, "m/s", true));
  c->add_option("--min-double-support", o->min_double_support, "Shortest double-support state, s")
      ->capture_default_str()
      ->check(cli::Real(0, dmax, "s"));
  c->add_option("--smoothing", o->smoothing, "Gaussian sigma on positions before differencing, s")
      ->capture_default_str()
      ->check(cli::Real(0, mocap::kMaxBoxingSmoothing, "s"));
  c->add_option("--activity-k", o->activity_k,
                "Activity threshold: robust sigmas above the median energy")
      ->capture_default_str()
      ->check(cli::Real(1e-3, 1000));
  c->add_option("--activity-min", o->activity_min, "Shortest activity segment, s")
      ->capture_default_str()
      ->check(cli::Real(0, dmax, "s"));
  c->add_option("--activity-merge-gap", o->activity_merge_gap,
                "Merge activity segments closer than this, s")
      ->capture_default_str()
      ->check(cli::Real(0, dmax, "s"));
  c->add_option("--min-action", o->min_action, "Drop pure transitions shorter than this, s")
      ->capture_default_str()
      ->check(cli::Real(0, dmax, "s"));
  c->add_option("--posture-threshold", o->posture_threshold,
                "Fat Node threshold, rad summed over joints (default 0.3 x joints)")
      ->check(cli::Real(0, 1e4, "rad", true));
  c->add_option("--action-threshold", o->action_threshold,
                "Fat Edge / action group threshold, m (default 0.12 x span)")
      ->check(cli::Real(0, 1e4, "m", true));
  c->add_option("--min-edge-members", o->min_edge_members,
                "CI counts Fat Edges with at least this many actions")
      ->capture_default_str()
      ->check(cli::Integer(1, 1000000));
  c->add_option("--up-axis", o->up_axis, "Up axis: 0 X, 1 Y, 2 Z")
      ->capture_default_str()
      ->check(cli::Integer(0, 2));
  c->add_option("--pelvis", o->roles.pelvis, "Pelvis joint name (overrides the convention)");
  c->add_option("--left-foot", o->roles.left_foot, "Left ankle joint name");
  c->add_option("--right-foot", o->roles.right_foot, "Right ankle joint name");
  c->add_option("--left-toe", o->roles.left_toe, "Left toe joint name");
  c->add_option("--right-toe", o->roles.right_toe, "Right toe joint name");
}

void register_boxing(CLI::App& app) {
  CLI::App* boxing = app.add_subcommand(
      "boxing", "Boxing skill analysis of BVH takes (Fat Graph, CI, action graph, ASI)");
  boxing->require_subcommand(1);
  auto args = std::make_shared<BoxingArgs>();
  CLI::App* an = boxing->add_subcommand(
      "analyze", "Segment takes into actions, build the skill graphs, write figures and a report");
  an->add_option("files", args->files, "BVH takes")->required();
  an->add_option("--out", args->out_dir, "Output directory for figures and boxing_report.json")
      ->capture_default_str();
  an->add_flag("--json", args->json, "Print the JSON report on stdout instead of the text summary");
  an->add_flag("--no-figures", args->no_figures, "Skip the figures");
  an->add_option("--units", args->units, "Length unit of the files: auto, m, cm, mm, in")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "m", "cm", "mm", "in"}));
  add_boxing_options(an, &args->opt);
  an->callback([args]() {
    const int rc = run_analyze(*args);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace crowdctl
