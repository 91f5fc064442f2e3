// bench_boxing.cpp - `crowdctl bench boxing`: the whole boxing analysis of one take (default: the
// 3,070-frame Boxing_Toes.bvh from the real-data directory), per stage, against the < 1 s target.
// There is no outside reference implementation of the thesis's method to run side by side; the
// figure of merit is the target ratio (total / 1 s).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "bench.h"
#include "mocap/boxing.h"
#include "mocap/bvh.h"
#include "mocap_lab/figures.h"

namespace crowdctl {
namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

int run_bench_boxing(const std::string& file_in, const std::string& data, int reps, bool json,
                     bool figures) {
  std::string file = file_in;
  if (file.empty()) {
    const std::string dir = data.empty() ? default_real_data_dir() : data;
    if (dir.empty()) {
      std::cerr << "crowdctl bench boxing: no take given and no real-data directory (--data, "
                   "$CROWDCTL_REAL_DATA or ../shared/data)\n";
      return 1;
    }
    file = dir + "/boxing/assimp_boxing_toes/Boxing_Toes.bvh";
  }
  using Clock = std::chrono::steady_clock;
  std::vector<double> t_load, t_fk, t_sig, t_seg, t_nodes, t_edges, t_groups, t_total, t_fig;
  mocap::Motion m;
  mocap::BoxingAnalysis a;
  for (int r = 0; r < reps; ++r) {
    std::cerr << "\rrun " << r + 1 << "/" << reps << std::flush;
    auto t0 = Clock::now();
    if (sim::Status s = mocap::load_bvh(file, &m); !s) {
      std::cerr << "\ncrowdctl bench boxing: " << s.message() << "\n";
      return 1;
    }
    const double load = std::chrono::duration<double>(Clock::now() - t0).count();
    if (sim::Status s = mocap::analyze_boxing(m, {}, &a); !s) {
      std::cerr << "\ncrowdctl bench boxing: " << s.message() << "\n";
      return 1;
    }
    t_load.push_back(load);
    t_fk.push_back(a.times.fk);
    t_sig.push_back(a.times.signals);
    t_seg.push_back(a.times.segmentation);
    t_nodes.push_back(a.times.fat_nodes);
    t_edges.push_back(a.times.fat_edges);
    t_groups.push_back(a.times.groups);
    t_total.push_back(load + a.times.total);
    if (figures) {
      auto t1 = Clock::now();
      std::vector<mocap::FigurePaths> fp;
      const std::string stem =
          (std::filesystem::temp_directory_path() / "crowdctl_bench_boxing").string();
      if (sim::Status s = mocap::write_boxing_figures({&m}, {&a}, {stem}, &fp); !s) {
        std::cerr << "\ncrowdctl bench boxing: " << s.message() << "\n";
        return 1;
      }
      t_fig.push_back(std::chrono::duration<double>(Clock::now() - t1).count());
    }
  }
  std::cerr << "\n";
  const double total = median(t_total);
  if (json) {
    nlohmann::json j = {{"file", file},
                        {"frames", m.num_frames},
                        {"fps", m.fps()},
                        {"reps", reps},
                        {"median_s",
                         {{"load", median(t_load)},
                          {"fk_postures", median(t_fk)},
                          {"signals", median(t_sig)},
                          {"segmentation", median(t_seg)},
                          {"fat_nodes", median(t_nodes)},
                          {"fat_edges", median(t_edges)},
                          {"action_graph", median(t_groups)},
                          {"total", total},
                          {"figures", figures ? median(t_fig) : 0.0}}},
                        {"target_s", 1.0},
                        {"ratio_to_target", total / 1.0},
                        {"actions", a.actions.size()},
                        {"fat_nodes", a.nodes.size()},
                        {"fat_edges", a.edges.size()}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("boxing analysis of %s (%d frames, %.0f fps), median of %d runs:\n", file.c_str(),
              m.num_frames, m.fps(), reps);
  std::printf("  %-26s %9.2f ms\n", "load BVH", 1e3 * median(t_load));
  std::printf("  %-26s %9.2f ms\n", "forward kinematics+poses", 1e3 * median(t_fk));
  std::printf("  %-26s %9.2f ms\n", "signals (smooth, E, feet)", 1e3 * median(t_sig));
  std::printf("  %-26s %9.2f ms\n", "segmentation", 1e3 * median(t_seg));
  std::printf("  %-26s %9.2f ms\n", "Fat Nodes (k-means)", 1e3 * median(t_nodes));
  std::printf("  %-26s %9.2f ms\n", "Fat Edges (distances, CI)", 1e3 * median(t_edges));
  std::printf("  %-26s %9.2f ms\n", "action graph (ASI)", 1e3 * median(t_groups));
  std::printf("  %-26s %9.2f ms   target < 1000 ms: ratio %.3f %s\n", "total (load + analysis)",
              1e3 * total, total, total < 1.0 ? "(met)" : "(NOT met)");
  if (figures)
    std::printf("  %-26s %9.2f ms (not part of the target)\n", "figures (PNG+SVG)",
                1e3 * median(t_fig));
  std::printf("  %zu actions, %zu Fat Nodes, %zu Fat Edges\n", a.actions.size(), a.nodes.size(),
              a.edges.size());
  return 0;
}

}  // namespace

void register_bench_boxing(CLI::App& bench) {
  struct Args {
    std::string file, data;
    int reps = 5;
    bool json = false, figures = true;
  };
  auto args = std::make_shared<Args>();
  CLI::App* c = bench.add_subcommand(
      "boxing", "Boxing analysis stage times on a take (target: whole analysis < 1 s)");
  c->add_option("file", args->file,
                "BVH take (default: <data>/boxing/assimp_boxing_toes/Boxing_Toes.bvh)");
  c->add_option("--data", args->data,
                "Real-data directory (default $CROWDCTL_REAL_DATA or ../shared/data)");
  c->add_option("--reps", args->reps, "Repetitions (median reported)")
      ->capture_default_str()
      ->check(cli::Integer(1, 1000));
  c->add_flag("--json", args->json, "JSON output");
  c->add_flag("!--no-figures", args->figures, "Do not time the figures");
  c->callback([args]() {
    const int rc = run_bench_boxing(args->file, args->data, args->reps, args->json, args->figures);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace crowdctl
