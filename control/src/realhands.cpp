// realhands.cpp - the real-hands evaluation (see realhands.h).
//
// [SECTION] labels.csv
// [SECTION] placement, simulation, outcome
// [SECTION] evaluation
// [SECTION] database examples for the baselines
#include "control/realhands.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "control/mmg.h"
#include "control/query.h"
#include "param_check.h"
#include "sim/crowd.h"

namespace control {

namespace {
namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',')
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

double wrap_deg(double a) {
  a = std::fmod(a, 360.0);
  if (a > 180) a -= 360;
  if (a <= -180) a += 360;
  return a;
}

bool is_command(const std::string& intent) {
  return intent == "move" || intent == "expand" || intent == "contract" || intent == "rotate_cw" ||
         intent == "rotate_ccw";
}
}  // namespace

// [SECTION] labels.csv

Status load_real_hands_labels(const std::string& dir, std::vector<RealHandsCase>* out) {
  const std::string path = (fs::path(dir) / "labels.csv").string();
  std::ifstream f(path);
  if (!f) return Status::Error(path + ": cannot open for reading");
  std::string line;
  int lineno = 0;
  std::vector<RealHandsCase> cases;
  int col_file = -1, col_intent = -1, col_dir = -1, col_fingers = -1;
  while (std::getline(f, line)) {
    ++lineno;
    line = trim(line);
    if (line.empty()) continue;
    auto cols = split_csv(line);
    for (auto& c : cols) c = trim(c);
    if (col_file < 0) {  // header
      for (int i = 0; i < static_cast<int>(cols.size()); ++i) {
        if (cols[i] == "file") col_file = i;
        if (cols[i] == "intent") col_intent = i;
        if (cols[i] == "direction_deg") col_dir = i;
        if (cols[i] == "fingers") col_fingers = i;
      }
      if (col_file < 0 || col_intent < 0 || col_dir < 0)
        return Status::Error(path + ":" + std::to_string(lineno) +
                             ": expected a header with columns file, intent, direction_deg");
      continue;
    }
    const int need = std::max({col_file, col_intent, col_dir, col_fingers}) + 1;
    if (static_cast<int>(cols.size()) < need)
      return Status::Error(path + ":" + std::to_string(lineno) + ": expected at least " +
                           std::to_string(need) + " comma-separated columns, got " +
                           std::to_string(cols.size()));
    RealHandsCase c;
    c.file = cols[col_file];
    c.intent = cols[col_intent];
    c.line = lineno;
    if (c.file.empty() || c.file.find("..") != std::string::npos || c.file[0] == '/')
      return Status::Error(path + ":" + std::to_string(lineno) +
                           ": file must be a relative path inside the set, got \"" + c.file + "\"");
    static const char* kIntents[] = {"move",       "expand", "contract",   "rotate_cw",
                                     "rotate_ccw", "none",   "robustness", "exclude"};
    if (std::find_if(std::begin(kIntents), std::end(kIntents),
                     [&](const char* k) { return c.intent == k; }) == std::end(kIntents))
      return Status::Error(path + ":" + std::to_string(lineno) + ": unknown intent \"" + c.intent +
                           "\" (expected move, expand, contract, rotate_cw, rotate_ccw, none, "
                           "robustness or exclude)");
    const std::string& d = cols[col_dir];
    if (!d.empty()) {
      char* end = nullptr;
      const double v = std::strtod(d.c_str(), &end);
      if (end != d.c_str() + d.size() || !std::isfinite(v) || std::fabs(v) > 360)
        return Status::Error(path + ":" + std::to_string(lineno) + ": direction_deg \"" + d +
                             "\" is not a number of degrees in [-360, 360]");
      c.direction_deg = v;
      c.has_direction = true;
    }
    if (c.intent == "move" && !c.has_direction)
      return Status::Error(path + ":" + std::to_string(lineno) +
                           ": a move needs direction_deg (degrees counter-clockwise from east)");
    if (col_fingers >= 0 && !cols[col_fingers].empty())
      c.fingers = std::atoi(cols[col_fingers].c_str());
    cases.push_back(std::move(c));
  }
  if (col_file < 0) return Status::Error(path + ": empty (no header line)");
  *out = std::move(cases);
  return Status::Ok();
}

// [SECTION] placement, simulation, outcome

Recording place_recording(const Recording& rec, double px_per_metre, double zoom,
                          double crowd_spread) {
  Recording r = rec;
  const Vec2 start_px = world_to_screen(rec.meta, rec.meta.crowd.centroid);
  r.meta.world_origin = {0, 0};
  r.meta.world_per_px = 1.0 / (px_per_metre * zoom);
  r.meta.crowd.centroid = screen_to_world(r.meta, start_px.x, start_px.y);
  r.meta.crowd.spread = crowd_spread;
  return r;
}

bool outcome_matches(const std::string& intent, double direction_deg, bool answered,
                     const CrowdOutcome& o, const RealHandsParams& p) {
  if (intent == "robustness") return true;
  if (intent == "none")
    return !answered || (o.travel < p.none_travel && std::fabs(o.spread_ratio - 1) < p.none_spread);
  if (!answered) return false;
  if (intent == "move")
    return o.travel >= p.min_travel &&
           std::fabs(wrap_deg(o.direction_deg - direction_deg)) <= p.move_angle_deg;
  if (intent == "expand") return o.spread_ratio > p.expand_ratio;
  if (intent == "contract") return o.spread_ratio < p.contract_ratio;
  if (intent == "rotate_ccw") return o.rotation_deg > p.rotate_deg;
  if (intent == "rotate_cw") return o.rotation_deg < -p.rotate_deg;
  return false;
}

Status simulate_motion(const sim::CrowdMotion& motion, const sim::CrowdFrame& frame,
                       const RealHandsParams& p, std::vector<Vec2>* start, std::vector<Vec2>* end) {
  if (Status s =
          detail::ParamCheck("RealHandsParams")
              .in("agents", p.agents, 2, 2000, "[2, 2000]")
              .in("sim_dt", p.sim_dt, std::numeric_limits<double>::min(), 0.25, "(0, 0.25] s")
              .status();
      !s)
    return s;
  const int n = p.agents;
  if (!(frame.spread > 0) || !std::isfinite(frame.spread))
    return Status::Error("simulate_motion: crowd spread must be > 0 m");
  // Sunflower (Vogel) disc: uniform density, radius R has RMS distance R / sqrt(2).
  const double R = frame.spread * std::sqrt(2.0);
  const double golden = kPi * (3 - std::sqrt(5.0));
  std::vector<Vec2> pts(n);
  for (int i = 0; i < n; ++i) {
    const double r = R * std::sqrt((i + 0.5) / n), a = i * golden;
    pts[i] = frame.centroid + Vec2{r * std::cos(a), r * std::sin(a)};
  }
  sim::CrowdSim crowd;
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = crowd.add_agent(pts[i]);
  *start = crowd.positions();
  if (Status s = crowd.command(all, motion, sim::CommandParams()); !s) return s;
  const double dt = p.sim_dt;
  const double cap = p.max_sim_time > 0 ? p.max_sim_time : 120;
  for (double t = 0; t < cap && crowd.busy(); t += dt) crowd.step(dt);
  *end = crowd.positions();
  return Status::Ok();
}

std::string real_hands_device(const std::string& relative_file, const std::string& device_name) {
  const fs::path rel(relative_file);
  const std::string folder = rel.has_parent_path() ? rel.parent_path().string() : ".";
  std::string dev = device_name;
  if (dev.empty()) {
    // "Atmel_maXTouch_Touchscreen.4-finger-drag-down.events" -> up to the first '.';
    // "Wacom_Bamboo_16FG_4x5_Finger_double-tap.events" -> up to the last '_'.
    dev = rel.stem().string();
    if (auto d = dev.find('.'); d != std::string::npos && d > 0)
      dev.resize(d);
    else if (auto u = dev.rfind('_'); u != std::string::npos && u > 0)
      dev.resize(u);
  } else {
    // A converted log names the device, then the gesture and its source file
    // ("Flutter phone drag phone_12.csv"): keep the device.
    std::vector<std::string> words;
    std::istringstream in(dev);
    for (std::string w; in >> w;) words.push_back(w);
    if (words.size() >= 3 && words.back().find('.') != std::string::npos) {
      dev.clear();
      for (size_t i = 0; i + 2 < words.size(); ++i) dev += (i ? " " : "") + words[i];
    }
  }
  return folder + "/" + dev;
}

// [SECTION] evaluation

Status evaluate_real_hands(const std::string& dir, const std::vector<RealHandsCase>& cases,
                           const std::string& mmg_dir, const RealHandsAnswerer& answer,
                           const RealHandsParams& p, RealHandsReport* out,
                           const RealHandsProgress& progress) {
  if (!answer) return Status::Error("evaluate_real_hands: no recogniser");
  if (!(p.px_per_metre > 0) || !(p.crowd_spread > 0) || p.zooms.empty())
    return Status::Error("evaluate_real_hands: px_per_metre, crowd_spread > 0 and a zoom needed");
  for (double z : p.zooms)
    if (!(z > 0) || !std::isfinite(z))
      return Status::Error("evaluate_real_hands: zoom factors must be > 0");
  RealHandsReport rep;
  rep.recogniser = out->recogniser;
  std::vector<std::string> mmg_files;
  if (!mmg_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(mmg_dir, ec))
      return Status::Error(mmg_dir + ": not a folder of MMG .json files");
    for (auto it = fs::recursive_directory_iterator(mmg_dir, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
      if (it->is_regular_file(ec) && it->path().extension() == ".json")
        mmg_files.push_back(it->path().string());
    std::sort(mmg_files.begin(), mmg_files.end());
  }
  int used = 0;
  for (const auto& c : cases) used += c.intent != "exclude";
  const int total = used * static_cast<int>(p.zooms.size()) + static_cast<int>(mmg_files.size());
  int done = 0;
  for (const RealHandsCase& c : cases) {
    if (c.intent == "exclude") continue;
    const std::string path = (fs::path(dir) / c.file).string();
    Recording rec;
    EvemuInfo info;
    std::string label;
    Status load = path.size() > 7 && path.compare(path.size() - 7, 7, ".events") == 0
                      ? load_evemu(path, &rec, p.evemu, &info)
                      : load_any_recording(path, &rec, &label, p.evemu);
    const std::string device = real_hands_device(c.file, info.device_name);
    const std::string folder = fs::path(c.file).has_parent_path()
                                   ? fs::path(c.file).parent_path().string()
                                   : std::string(".");
    for (double zoom : p.zooms) {
      RealHandsResult r;
      r.file = c.file;
      r.intent = c.intent;
      r.folder = folder;
      r.device = device;
      r.zoom = zoom;
      EvalAnswer a;
      Status s = load;
      if (s) s = answer(place_recording(rec, p.px_per_metre, zoom, p.crowd_spread), &a);
      if (s && !a.rejected) {
        std::vector<Vec2> start, end;
        const Recording placed = place_recording(rec, p.px_per_metre, zoom, p.crowd_spread);
        s = simulate_motion(a.motion, placed.meta.crowd, p, &start, &end);
        if (s) r.outcome = measure_outcome(start, end);
      }
      if (!s) {
        r.error = true;
        r.error_message = s.message();
        ++rep.errors;
      } else {
        r.answered = !a.rejected;
        r.label = a.rejected ? "" : a.label;
        r.correct = outcome_matches(c.intent, c.direction_deg, r.answered, r.outcome, p);
        if (r.answered) {
          r.confidence = a.confidence;
          r.route = a.route;
        }
      }
      auto add = [&](Tally& t) {
        ++t.n;
        t.correct += r.correct ? 1 : 0;
      };
      if (is_command(c.intent)) add(rep.command[zoom]);
      if (c.intent == "none") add(rep.none[zoom]);
      if (c.intent == "robustness") add(rep.robustness[zoom]);
      add(rep.per_intent[zoom][c.intent]);
      add(rep.per_device[zoom][device]);
      add(rep.per_folder[folder]);
      if (r.answered && (r.route || r.confidence >= 0) &&
          (is_command(c.intent) || c.intent == "none")) {
        const std::string key = r.route ? "route" : confidence_words(r.confidence);
        add(rep.per_confidence[key]);
        rep.confidence_sum[key] += r.route ? 0.0 : r.confidence;
      }
      rep.results.push_back(std::move(r));
      if (progress) progress(++done, total);
    }
  }
  for (const std::string& f : mmg_files) {
    Recording rec;
    std::string label;
    EvalAnswer a;
    Status s = load_any_recording(f, &rec, &label, p.evemu);
    if (s) s = answer(rec, &a);
    ++rep.mmg_files;
    if (!s)
      ++rep.mmg_errors;
    else if (a.rejected)
      ++rep.mmg_rejected;
    if (progress) progress(++done, total);
  }
  *out = std::move(rep);
  return Status::Ok();
}

// [SECTION] database examples for the baselines

Status load_eval_examples(const Database& db, std::vector<EvalExample>* out,
                          std::map<std::int64_t, sim::CrowdMotion>* motions, int* skipped) {
  std::vector<DesignerRow> designers;
  std::vector<ClipRow> clips;
  std::vector<RecordingRow> recs;
  if (Status s = db.list_designers(&designers); !s) return s;
  if (Status s = db.list_clips(&clips); !s) return s;
  if (Status s = db.list_recordings(&recs, true); !s) return s;
  std::map<std::int64_t, const DesignerRow*> dmap;
  for (const auto& d : designers) dmap[d.id] = &d;
  std::map<std::int64_t, const ClipRow*> cmap;
  for (const auto& c : clips) cmap[c.id] = &c;
  ExampleSet set;
  if (db.load_examples(kFeatureVersion, kMotionFitVersion, &set))
    for (auto& [id, m] : set.motions) (*motions)[id] = m;
  const MotionFitter fit = standard_motion_fitter();
  out->clear();
  if (skipped) *skipped = 0;
  for (const auto& r : recs) {
    if (r.clip_id == 0 || !cmap.count(r.clip_id) || !dmap.count(r.designer_id)) {
      if (skipped) ++*skipped;
      continue;
    }
    if (!motions->count(r.clip_id)) {
      sim::CrowdClip clip;
      if (Status s = db.get_clip(r.clip_id, &clip); !s) return s;
      sim::CrowdMotion m;
      if (Status s = fit(clip, &m); !s)
        return Status::Error("clip " + clip.name + ": " + s.message());
      (*motions)[r.clip_id] = std::move(m);
    }
    EvalExample e;
    if (Status s = parse_recording(r.jsonl, db.path() + ": recording " + std::to_string(r.id),
                                   &e.recording);
        !s)
      return s;
    e.designer = dmap[r.designer_id]->name;
    e.synthetic = dmap[r.designer_id]->synthetic;
    e.label = cmap[r.clip_id]->label;
    e.clip_id = r.clip_id;
    e.motion = &(*motions)[r.clip_id];
    out->push_back(std::move(e));
  }
  return Status::Ok();
}

}  // namespace control
