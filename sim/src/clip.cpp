// clip.cpp - crowd clips: ETH/UCY text loader/saver, the project's JSON format, resampling,
// windows.
//
// [SECTION] Helpers
// [SECTION] ETH/UCY text format
// [SECTION] JSON format (crowdclip v1)
// [SECTION] Resampling and windows
#include "sim/clip.h"

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <unordered_map>

#include "sim/file_io.h"

namespace sim {

// [SECTION] Helpers
namespace {

bool read_file(const std::string& path, std::string* out, std::string* err) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *err = path + ": cannot open file for reading";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    *err = path + ": read error";
    return false;
  }
  *out = ss.str();
  return true;
}

Status write_file(const std::string& path, const std::string& text) {
  return write_file_atomic(path, text);  // complete or absent, never a cut file
}

/// Parses a whole token as a double. false if not numeric (or has trailing junk).
bool parse_double(const std::string& tok, double* v) {
  if (tok.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double d = std::strtod(tok.c_str(), &end);
  if (end != tok.c_str() + tok.size()) return false;
  if (errno == ERANGE && std::isinf(d)) {
    *v = d;  // caller reports as non-finite
    return true;
  }
  *v = d;
  return true;
}

double polygon_signed_area(const std::vector<Vec2>& v) {
  double a = 0;
  for (size_t i = 0; i < v.size(); ++i) a += cross(v[i], v[(i + 1) % v.size()]);
  return 0.5 * a;
}

bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  auto orient = [](Vec2 p, Vec2 q, Vec2 r) { return cross(q - p, r - p); };
  const double d1 = orient(c, d, a), d2 = orient(c, d, b);
  const double d3 = orient(a, b, c), d4 = orient(a, b, d);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

/// Checks an obstacle polygon; makes it CCW. Returns an empty string or the problem.
std::string check_obstacle(Obstacle* o) {
  auto& v = o->vertices;
  if (v.size() < 3) return "needs at least 3 vertices, has " + std::to_string(v.size());
  for (const auto& p : v)
    if (!is_finite(p)) return "has a non-finite vertex";
  if (v.front() == v.back()) v.pop_back();  // tolerate a closed ring
  if (v.size() < 3) return "needs at least 3 distinct vertices";
  const double area = polygon_signed_area(v);
  if (!(std::fabs(area) > 1e-12)) return "has zero area";
  const size_t n = v.size();
  if (n <= 512) {
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;
        if (segments_intersect(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]))
          return "is self-intersecting (edges " + std::to_string(i) + " and " + std::to_string(j) +
                 ")";
      }
  }
  if (area < 0) std::reverse(v.begin(), v.end());
  return "";
}

/// Line number (1-based) of byte offset `pos` in `text`.
size_t line_of(const std::string& text, size_t pos) {
  pos = std::min(pos, text.size());
  return 1 + static_cast<size_t>(std::count(text.begin(), text.begin() + pos, '\n'));
}

std::string fmt_num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

// [SECTION] ETH/UCY text format

Status parse_eth_ucy(const std::string& text, const std::string& source_name,
                     const EthUcyOptions& opts, CrowdClip* out,
                     std::vector<std::string>* warnings) {
  assert(out && "parse_eth_ucy: pass a CrowdClip to fill");
  if (!(opts.seconds_per_frame_id > 0) || !std::isfinite(opts.seconds_per_frame_id))
    return Status::Error(source_name + ": seconds_per_frame_id must be a finite number > 0");
  struct Row {
    double frame;
    int id;
    Vec2 p;
  };
  std::vector<Row> rows;
  std::unordered_map<int, double> last_frame;  // id -> last frame seen
  double prev_frame = -std::numeric_limits<double>::infinity();
  size_t line_no = 0, pos = 0;
  bool warned_extra = false;
  while (pos <= text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // Tokenise on spaces/tabs (also commas, which some exports use).
    std::vector<std::string> tok;
    {
      size_t i = 0;
      while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',')) ++i;
        if (i >= line.size()) break;
        size_t j = i;
        while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != ',') ++j;
        tok.push_back(line.substr(i, j - i));
        i = j;
      }
    }
    if (tok.empty() || tok[0][0] == '#') continue;  // blank or comment
    const std::string where = source_name + ":" + std::to_string(line_no) + ": ";
    if (tok.size() < 4)
      return Status::Error(where + "expected 4 columns `frame_id ped_id x y`, found " +
                           std::to_string(tok.size()));
    if (tok.size() > 4 && warnings && !warned_extra) {
      warnings->push_back(where + "more than 4 columns; extra columns ignored");
      warned_extra = true;
    }
    static const char* kNames[4] = {"frame_id", "ped_id", "x", "y"};
    double v[4];
    for (int c = 0; c < 4; ++c) {
      if (!parse_double(tok[c], &v[c]))
        return Status::Error(where + "column " + std::to_string(c + 1) + " (" + kNames[c] +
                             "): expected a number, got '" + tok[c].substr(0, 40) + "'");
      if (!std::isfinite(v[c]))
        return Status::Error(where + "column " + std::to_string(c + 1) + " (" + kNames[c] +
                             "): expected a finite number, got '" + tok[c].substr(0, 40) + "'");
    }
    if (std::fabs(v[0]) > 1e12)
      return Status::Error(where + "frame_id " + tok[0] + " is out of range (|frame| <= 1e12)");
    if (v[1] != std::floor(v[1]) || std::fabs(v[1]) > 2e9)
      return Status::Error(where + "ped_id must be an integer (|id| <= 2e9), got '" + tok[1] + "'");
    if (std::fabs(v[2]) > 1e9 || std::fabs(v[3]) > 1e9)
      return Status::Error(where + "position out of range (|x|, |y| <= 1e9 m)");
    if (v[0] < prev_frame)
      return Status::Error(where + "frames are not sorted: frame " + tok[0] +
                           " comes after frame " + fmt_num(prev_frame));
    prev_frame = v[0];
    const int id = static_cast<int>(v[1]);
    auto it = last_frame.find(id);
    if (it != last_frame.end() && it->second == v[0])
      return Status::Error(where + "duplicate ped_id " + std::to_string(id) + " in frame " +
                           tok[0]);
    last_frame[id] = v[0];
    Vec2 p = opts.swap_xy ? Vec2(v[3], v[2]) : Vec2(v[2], v[3]);
    rows.push_back({v[0], id, p});
  }
  if (rows.empty())
    return Status::Error(source_name + ": no data rows (expected `frame_id ped_id x y`)");

  const double f0 = rows.front().frame;
  CrowdClip clip;
  clip.name = source_name;
  {
    const size_t slash = source_name.find_last_of('/');
    clip.name = slash == std::string::npos ? source_name : source_name.substr(slash + 1);
  }
  clip.label = "";
  clip.motion_type = "real";
  clip.provenance = source_name;
  std::map<int, size_t> index;  // id -> track index, tracks in order of first appearance
  for (const Row& r : rows) {
    auto [it, inserted] = index.emplace(r.id, clip.tracks.size());
    if (inserted) {
      clip.tracks.push_back(Track{});
      clip.tracks.back().id = r.id;
    }
    Track& tr = clip.tracks[it->second];
    const double t = (r.frame - f0) * opts.seconds_per_frame_id;
    if (!tr.t.empty() && !(t > tr.t.back())) {
      // Distinct frames that collapse to one time (huge frame ids): report, do not corrupt.
      return Status::Error(source_name + ": ped_id " + std::to_string(r.id) +
                           ": frame times are not strictly increasing (frame ids too close "
                           "for seconds_per_frame_id)");
    }
    tr.t.push_back(t);
    tr.p.push_back(r.p);
  }
  clip.duration = (rows.back().frame - f0) * opts.seconds_per_frame_id;
  if (!(clip.duration > 0)) clip.duration = opts.seconds_per_frame_id;  // a one-frame file
  if (warnings) {
    int singles = 0;
    for (const auto& tr : clip.tracks) singles += tr.t.size() == 1;
    if (singles > 0)
      warnings->push_back(source_name + ": " + std::to_string(singles) +
                          " character(s) appear in one frame only");
  }
  *out = std::move(clip);
  return Status::Ok();
}

Status load_eth_ucy(const std::string& path, const EthUcyOptions& opts, CrowdClip* out,
                    std::vector<std::string>* warnings) {
  std::string text, err;
  if (!read_file(path, &text, &err)) return Status::Error(err);
  return parse_eth_ucy(text, path, opts, out, warnings);
}

Status save_eth_ucy(const std::string& path, const CrowdClip& clip, const EthUcyOptions& opts) {
  if (!(opts.seconds_per_frame_id > 0))
    return Status::Error("save_eth_ucy: seconds_per_frame_id must be > 0");
  struct Row {
    long long frame;
    int id;
    Vec2 p;
  };
  std::vector<Row> rows;
  for (const auto& tr : clip.tracks) {
    long long prev = std::numeric_limits<long long>::min();
    for (size_t i = 0; i < tr.t.size() && i < tr.p.size(); ++i) {
      const double fr = tr.t[i] / opts.seconds_per_frame_id;
      if (!std::isfinite(fr) || !is_finite(tr.p[i]))
        return Status::Error(path + ": track " + std::to_string(tr.id) + " sample " +
                             std::to_string(i) + " is not finite");
      const long long f = std::llround(fr);
      if (f == prev)
        return Status::Error(path + ": track " + std::to_string(tr.id) +
                             " has two samples in frame " + std::to_string(f) +
                             " (sample the clip more coarsely than seconds_per_frame_id)");
      prev = f;
      rows.push_back({f, tr.id, tr.p[i]});
    }
  }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.id < b.id;
  });
  std::string text;
  text.reserve(rows.size() * 40);
  char buf[160];
  for (const Row& r : rows) {
    const Vec2 p = opts.swap_xy ? Vec2(r.p.y, r.p.x) : r.p;
    std::snprintf(buf, sizeof buf, "%lld.0\t%d.0\t%.9g\t%.9g\n", r.frame, r.id, p.x, p.y);
    text += buf;
  }
  return write_file(path, text);
}

// [SECTION] JSON format (crowdclip v1)
//
// {
//   "format": "crowdclip", "version": 1,
//   "name": "...", "label": "...", "motion_type": "...", "provenance": "...",
//   "duration": 8.0,
//   "tracks": [ {"id": 0, "t": [0, 0.1, ...], "p": [[x, y], ...]}, ... ],
//   "obstacles": [ {"vertices": [[x, y], ...]}, ... ]
// }

std::string clip_to_json(const CrowdClip& clip) {
  using nlohmann::json;
  json j;
  j["format"] = "crowdclip";
  j["version"] = 1;
  j["name"] = clip.name;
  j["label"] = clip.label;
  j["motion_type"] = clip.motion_type;
  j["provenance"] = clip.provenance;
  j["duration"] = clip.duration;
  json tracks = json::array();
  for (const auto& tr : clip.tracks) {
    json jt;
    jt["id"] = tr.id;
    jt["t"] = tr.t;
    json p = json::array();
    for (const auto& v : tr.p) p.push_back(json::array({v.x, v.y}));
    jt["p"] = std::move(p);
    tracks.push_back(std::move(jt));
  }
  j["tracks"] = std::move(tracks);
  json obs = json::array();
  for (const auto& o : clip.obstacles) {
    json v = json::array();
    for (const auto& p : o.vertices) v.push_back(json::array({p.x, p.y}));
    obs.push_back(json{{"vertices", std::move(v)}});
  }
  j["obstacles"] = std::move(obs);
  // Non-finite numbers would become null: the loader rejects them, so a bad clip never
  // round-trips silently.
  return j.dump(1);
}

namespace {

bool get_vec2(const nlohmann::json& j, Vec2* out) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) return false;
  *out = Vec2(j[0].get<double>(), j[1].get<double>());
  return is_finite(*out) && std::fabs(out->x) <= 1e9 && std::fabs(out->y) <= 1e9;
}

Status clip_from_json_value(const nlohmann::json& j, const std::string& src, CrowdClip* out) {
  auto err = [&](const std::string& field, const std::string& what) {
    return Status::Error(src + ": " + field + ": " + what);
  };
  if (!j.is_object()) return err("(top level)", "expected a JSON object");
  if (!j.contains("format") || !j["format"].is_string() || j["format"] != "crowdclip")
    return err("format", "expected \"crowdclip\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != 1)
    return err("version", "expected 1");
  CrowdClip c;
  for (const char* key : {"name", "label", "motion_type", "provenance"}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_string()) return err(key, "expected a string");
    std::string s = j[key].get<std::string>();
    if (std::string(key) == "name") c.name = s;
    if (std::string(key) == "label") c.label = s;
    if (std::string(key) == "motion_type") c.motion_type = s;
    if (std::string(key) == "provenance") c.provenance = s;
  }
  if (!j.contains("duration") || !j["duration"].is_number())
    return err("duration", "expected a number of seconds > 0");
  c.duration = j["duration"].get<double>();
  if (!std::isfinite(c.duration) || !(c.duration > 0) || c.duration > 1e7)
    return err("duration", "expected a finite number of seconds in (0, 1e7]");
  if (!j.contains("tracks") || !j["tracks"].is_array()) return err("tracks", "expected an array");
  std::set<int> ids;
  const auto& jt = j["tracks"];
  for (size_t i = 0; i < jt.size(); ++i) {
    const std::string f = "tracks[" + std::to_string(i) + "]";
    const auto& t = jt[i];
    if (!t.is_object()) return err(f, "expected an object {id, t, p}");
    if (!t.contains("id") || !t["id"].is_number_integer())
      return err(f + ".id", "expected an integer");
    const auto id64 = t["id"].get<long long>();
    if (id64 < std::numeric_limits<int>::min() || id64 > std::numeric_limits<int>::max())
      return err(f + ".id", "out of range");
    Track tr;
    tr.id = static_cast<int>(id64);
    if (!ids.insert(tr.id).second) return err(f + ".id", "duplicate id " + std::to_string(tr.id));
    if (!t.contains("t") || !t["t"].is_array()) return err(f + ".t", "expected an array of times");
    if (!t.contains("p") || !t["p"].is_array())
      return err(f + ".p", "expected an array of [x, y] positions");
    if (t["t"].size() != t["p"].size())
      return err(f, "t has " + std::to_string(t["t"].size()) + " entries but p has " +
                        std::to_string(t["p"].size()));
    if (t["t"].empty()) return err(f, "a track needs at least one sample");
    for (size_t k = 0; k < t["t"].size(); ++k) {
      const auto& tk = t["t"][k];
      if (!tk.is_number()) return err(f + ".t[" + std::to_string(k) + "]", "expected a number");
      const double tv = tk.get<double>();
      if (!std::isfinite(tv) || tv < -1e-9 || tv > c.duration + 1e-6)
        return err(
            f + ".t[" + std::to_string(k) + "]",
            "expected a time in [0, duration=" + fmt_num(c.duration) + "] s, got " + fmt_num(tv));
      if (!tr.t.empty() && !(tv > tr.t.back()))
        return err(f + ".t[" + std::to_string(k) + "]", "times must be strictly increasing");
      Vec2 p;
      if (!get_vec2(t["p"][k], &p))
        return err(f + ".p[" + std::to_string(k) + "]",
                   "expected [x, y] with finite numbers (|v| <= 1e9 m)");
      tr.t.push_back(tv);
      tr.p.push_back(p);
    }
    c.tracks.push_back(std::move(tr));
  }
  if (j.contains("obstacles")) {
    const auto& jo = j["obstacles"];
    if (!jo.is_array()) return err("obstacles", "expected an array");
    for (size_t i = 0; i < jo.size(); ++i) {
      const std::string f = "obstacles[" + std::to_string(i) + "]";
      if (!jo[i].is_object() || !jo[i].contains("vertices") || !jo[i]["vertices"].is_array())
        return err(f, "expected an object {vertices: [[x, y], ...]}");
      Obstacle o;
      const auto& jv = jo[i]["vertices"];
      if (jv.size() > 100000) return err(f + ".vertices", "too many vertices (max 100000)");
      for (size_t k = 0; k < jv.size(); ++k) {
        Vec2 p;
        if (!get_vec2(jv[k], &p))
          return err(f + ".vertices[" + std::to_string(k) + "]",
                     "expected [x, y] with finite numbers");
        o.vertices.push_back(p);
      }
      const std::string problem = check_obstacle(&o);
      if (!problem.empty()) return err(f, "polygon " + problem);
      c.obstacles.push_back(std::move(o));
    }
  }
  *out = std::move(c);
  return Status::Ok();
}

}  // namespace

Status parse_clip_json(const std::string& text, const std::string& source_name, CrowdClip* out) {
  assert(out && "parse_clip_json: pass a CrowdClip to fill");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return Status::Error(source_name + ":" + std::to_string(line_of(text, e.byte)) +
                         ": invalid JSON (" + e.what() + ")");
  } catch (const std::exception& e) {
    return Status::Error(source_name + ": invalid JSON (" + e.what() + ")");
  }
  try {
    return clip_from_json_value(j, source_name, out);
  } catch (const std::exception& e) {  // a type the checks above missed: still a data error
    return Status::Error(source_name + ": unexpected JSON structure (" + e.what() + ")");
  }
}

Status load_clip(const std::string& path, CrowdClip* out) {
  std::string text, err;
  if (!read_file(path, &text, &err)) return Status::Error(err);
  return parse_clip_json(text, path, out);
}

Status save_clip(const std::string& path, const CrowdClip& clip) {
  for (const auto& tr : clip.tracks) {
    if (tr.t.size() != tr.p.size())
      return Status::Error(path + ": track " + std::to_string(tr.id) + ": t and p differ in size");
    for (size_t i = 0; i < tr.t.size(); ++i)
      if (!std::isfinite(tr.t[i]) || !is_finite(tr.p[i]))
        return Status::Error(path + ": track " + std::to_string(tr.id) +
                             " has a non-finite sample; not saved");
  }
  return write_file(path, clip_to_json(clip));
}

// [SECTION] Resampling and windows

namespace {
/// Position of `tr` at time t (linear); false if t is outside the track's span.
bool sample_track(const Track& tr, double t, double tol, Vec2* out) {
  if (tr.t.empty()) return false;
  if (t < tr.t.front() - tol || t > tr.t.back() + tol) return false;
  if (t <= tr.t.front()) {
    *out = tr.p.front();
    return true;
  }
  if (t >= tr.t.back()) {
    *out = tr.p.back();
    return true;
  }
  const auto it = std::upper_bound(tr.t.begin(), tr.t.end(), t);
  const size_t k = static_cast<size_t>(it - tr.t.begin());  // 1 <= k < size
  const double t0 = tr.t[k - 1], t1 = tr.t[k];
  const double a = (t - t0) / (t1 - t0);
  *out = tr.p[k - 1] * (1 - a) + tr.p[k] * a;
  return true;
}
}  // namespace

ResampledClip resample(const CrowdClip& clip, int steps) {
  assert(steps >= 2 && "resample: steps must be >= 2 (use e.g. 16)");
  if (steps < 2) steps = 2;
  ResampledClip r;
  r.steps = steps;
  r.duration = clip.duration;
  const double tol = 1e-9 * std::max(1.0, clip.duration);
  for (const auto& tr : clip.tracks) {
    r.ids.push_back(tr.id);
    std::vector<Vec2> pos(steps);
    std::vector<bool> valid(steps, false);
    for (int i = 0; i < steps; ++i) {
      const double t = clip.duration * i / (steps - 1);
      Vec2 p;
      if (sample_track(tr, t, tol, &p)) {
        pos[i] = p;
        valid[i] = true;
      }
    }
    r.pos.push_back(std::move(pos));
    r.valid.push_back(std::move(valid));
  }
  return r;
}

CrowdClip window(const CrowdClip& clip, double t0, double t1) {
  assert(t1 > t0 && "window: t1 must be > t0 (seconds)");
  CrowdClip w;
  w.name = clip.name;
  w.label = clip.label;
  w.motion_type = clip.motion_type;
  w.provenance = clip.provenance + " [window " + fmt_num(t0) + ", " + fmt_num(t1) + "] s";
  w.duration = t1 - t0;
  w.obstacles = clip.obstacles;
  const double tol = 1e-9 * std::max(1.0, w.duration);
  for (const auto& tr : clip.tracks) {
    if (tr.t.empty() || tr.t.back() < t0 - tol || tr.t.front() > t1 + tol) continue;
    Track o;
    o.id = tr.id;
    Vec2 p;
    // Boundary samples so the sub-track covers the window where the track does.
    if (tr.t.front() < t0 && sample_track(tr, t0, tol, &p)) {
      o.t.push_back(0);
      o.p.push_back(p);
    }
    for (size_t i = 0; i < tr.t.size(); ++i) {
      if (tr.t[i] < t0 - tol || tr.t[i] > t1 + tol) continue;
      const double t = std::clamp(tr.t[i] - t0, 0.0, w.duration);
      if (!o.t.empty() && !(t > o.t.back())) continue;
      o.t.push_back(t);
      o.p.push_back(tr.p[i]);
    }
    if (tr.t.back() > t1 && sample_track(tr, t1, tol, &p)) {
      if (o.t.empty() || w.duration > o.t.back()) {
        o.t.push_back(w.duration);
        o.p.push_back(p);
      }
    }
    if (!o.t.empty()) w.tracks.push_back(std::move(o));
  }
  return w;
}

}  // namespace sim
