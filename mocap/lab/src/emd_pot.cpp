// emd_pot.cpp - POT reference runner (see emd_pot.h).
#include "mocap_lab/emd_pot.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace mocap::interaction {

EmdProblem random_emd_problem(int n, int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), mass(0.01, 1.0);
  EmdProblem p;
  std::vector<Vec3> x(n), y(m);
  for (auto& v : x) v = Vec3(u(rng), u(rng), u(rng));
  for (auto& v : y) v = Vec3(u(rng), u(rng), u(rng));
  for (int i = 0; i < n; ++i) p.a.push_back(mass(rng));
  for (int j = 0; j < m; ++j) p.b.push_back(mass(rng));
  double sa = 0, sb = 0;
  for (double v : p.a) sa += v;
  for (double v : p.b) sb += v;
  for (double& v : p.a) v /= sa;
  for (double& v : p.b) v /= sb;
  p.cost.resize(static_cast<size_t>(n) * m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) p.cost[static_cast<size_t>(i) * m + j] = (x[i] - y[j]).norm();
  return p;
}

std::string find_emd_pot_script(const std::string& hint) {
  namespace fs = std::filesystem;
  std::vector<fs::path> c;
  if (!hint.empty()) c.push_back(fs::path(hint) / "bench" / "emd_pot.py");
  if (const char* e = std::getenv("CROWDCTL_SOURCE_DIR"))
    c.push_back(fs::path(e) / "bench/emd_pot.py");
  c.push_back("bench/emd_pot.py");
  c.push_back("../bench/emd_pot.py");
  c.push_back("../../bench/emd_pot.py");
  std::error_code ec;
  for (const auto& p : c)
    if (fs::is_regular_file(p, ec)) return p.string();
  return "";
}

bool pot_available() {
  std::error_code ec;
  if (!std::filesystem::exists("/usr/bin/python3", ec)) return false;
  return std::system("/usr/bin/python3 -c 'import ot' >/dev/null 2>&1") == 0;
}

sim::Status run_pot(const std::string& script, const std::vector<EmdProblem>& problems, int repeat,
                    std::vector<double>* values, std::vector<double>* seconds) {
  values->clear();
  seconds->clear();
  if (script.empty())
    return sim::Status::Error("bench/emd_pot.py not found (run from the source tree)");
  const auto tmp = std::filesystem::temp_directory_path() /
                   ("crowdctl_emd_" + std::to_string(std::random_device{}()) + ".txt");
  {
    std::ofstream out(tmp);
    out.precision(17);
    out << problems.size() << "\n";
    for (const auto& p : problems) {
      out << p.a.size() << " " << p.b.size() << "\n";
      for (double v : p.a) out << v << " ";
      out << "\n";
      for (double v : p.b) out << v << " ";
      out << "\n";
      for (double v : p.cost) out << v << " ";
      out << "\n";
    }
    if (!out) return sim::Status::Error(tmp.string() + ": cannot write the problem file");
  }
  const std::string cmd =
      "/usr/bin/python3 '" + script + "' '" + tmp.string() + "' --repeat " + std::to_string(repeat);
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return sim::Status::Error("cannot run: " + cmd);
  std::string text;
  char buf[4096];
  size_t k;
  while ((k = fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, k);
  const int rc = pclose(f);
  std::filesystem::remove(tmp);
  if (rc != 0)
    return sim::Status::Error("POT reference failed (" + cmd + "): exit " + std::to_string(rc) +
                              " (needs /usr/bin/python3 with python3-pot)");
  std::istringstream in(text);
  double v, t;
  while (in >> v >> t) values->push_back(v), seconds->push_back(t);
  if (values->size() != problems.size())
    return sim::Status::Error("POT reference printed " + std::to_string(values->size()) +
                              " values for " + std::to_string(problems.size()) + " problems");
  return sim::Status::Ok();
}

}  // namespace mocap::interaction
