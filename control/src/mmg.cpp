// mmg.cpp - MMG / Gester-like JSON symbol files -> touch recordings.
#include "control/mmg.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace control {

namespace {
using nlohmann::json;

struct Pt {
  double x, y, t;  // t in ms (NaN if missing)
  std::int64_t stroke;
};

double num_or_nan(const json& o, const char* key) {
  auto it = o.find(key);
  if (it == o.end() || !it->is_number()) return std::numeric_limits<double>::quiet_NaN();
  return it->get<double>();
}

// Collects points from a strokes value: either a flat list of point objects carrying
// stroke_id (MMG), or a list of strokes, each a list of point objects or [x, y, t] arrays.
bool collect(const json& strokes, std::vector<Pt>* pts, std::string* err) {
  if (!strokes.is_array()) {
    *err = "\"strokes\" must be an array";
    return false;
  }
  std::int64_t next_stroke = 0;
  for (const json& s : strokes) {
    if (s.is_object()) {  // a point of a flat MMG list
      Pt p{num_or_nan(s, "x"), num_or_nan(s, "y"), num_or_nan(s, "t"), 0};
      auto sid = s.find("stroke_id");
      if (sid != s.end() && sid->is_number_integer())
        p.stroke = sid->get<std::int64_t>();
      else if (sid != s.end() && sid->is_number())
        p.stroke = static_cast<std::int64_t>(sid->get<double>());
      pts->push_back(p);
    } else if (s.is_array()) {  // one stroke
      const std::int64_t id = next_stroke++;
      for (const json& q : s) {
        Pt p{NAN, NAN, NAN, id};
        if (q.is_object()) {
          p.x = num_or_nan(q, "x");
          p.y = num_or_nan(q, "y");
          p.t = num_or_nan(q, "t");
        } else if (q.is_array() && q.size() >= 2) {
          if (q[0].is_number()) p.x = q[0].get<double>();
          if (q[1].is_number()) p.y = q[1].get<double>();
          if (q.size() >= 3 && q[2].is_number()) p.t = q[2].get<double>();
        } else {
          *err = "a stroke point must be an object {x, y, t} or an array [x, y, t]";
          return false;
        }
        pts->push_back(p);
      }
    } else {
      *err = "\"strokes\" holds a " + std::string(s.type_name()) + " (expected points or strokes)";
      return false;
    }
  }
  return true;
}
}  // namespace

Status parse_mmg(const std::string& text, const std::string& source_name, Recording* out,
                 std::string* label, const MmgOptions& opts, int* dropped_points) {
  const std::string src = source_name.empty() ? "<mmg>" : source_name;
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) return Status::Error(src + ": not valid JSON");
  if (!j.is_object())
    return Status::Error(src + ": expected a JSON object with \"paths\" or \"strokes\"");
  const json* strokes = nullptr;
  if (auto it = j.find("strokes"); it != j.end()) strokes = &*it;
  if (!strokes) {
    auto paths = j.find("paths");
    if (paths == j.end() || !paths->is_object())
      return Status::Error(src + ": missing \"paths\" object (MMG) or \"strokes\" array (Gester)");
    const char* prefer[] = {"Finger", "finger", "Stylus", "Pen"};
    for (const char* k : prefer)
      if (auto p = paths->find(k); p != paths->end() && p->is_object() && p->contains("strokes")) {
        strokes = &(*p)["strokes"];
        break;
      }
    if (!strokes)
      for (auto& [k, v] : paths->items())
        if (v.is_object() && v.contains("strokes")) {
          strokes = &v["strokes"];
          break;
        }
    if (!strokes) return Status::Error(src + ": \"paths\" has no device with \"strokes\"");
  }
  std::vector<Pt> pts;
  std::string err;
  if (!collect(*strokes, &pts, &err)) return Status::Error(src + ": " + err);

  int dropped = 0;
  std::vector<Pt> good;
  for (const Pt& p : pts) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || std::abs(p.x) > 1e7 || std::abs(p.y) > 1e7) {
      ++dropped;
      continue;
    }
    good.push_back(p);
  }
  if (good.empty())
    return Status::Error(src + ": no point with numeric x and y (" + std::to_string(pts.size()) +
                         " points)");
  // Times: ms, absolute; missing ones take the previous time; backwards ones are clamped.
  double t0 = HUGE_VAL;
  for (const Pt& p : good)
    if (std::isfinite(p.t)) t0 = std::min(t0, p.t);
  const bool have_t = std::isfinite(t0);
  double last = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    double t =
        have_t && std::isfinite(good[i].t) ? (good[i].t - t0) / 1000.0 : (have_t ? last : i / 60.0);
    if (t < last) t = last;
    if (t > 1e6) t = last;  // absurd time: keep order
    good[i].t = t;
    last = t;
  }
  double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
  for (const Pt& p : good) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  Recording rec;
  RecordingMeta& m = rec.meta;
  m.source = "mmg";
  if (auto s = j.find("subject"); s != j.end() && s->is_string())
    m.designer = "mmg:" + s->get<std::string>();
  else
    m.designer = "mmg";
  m.screen_w = std::max(x1 + 1, 1.0);
  m.screen_h = std::max(y1 + 1, 1.0);
  m.screen_dpi = 96;
  m.world_per_px = opts.world_per_px > 0 ? opts.world_per_px : 0.05;
  m.world_origin = {0, 0};
  const double frac = opts.crowd_spread_fraction > 0 ? opts.crowd_spread_fraction : 0.25;
  m.crowd.centroid = screen_to_world(m, (x0 + x1) / 2, (y0 + y1) / 2);
  m.crowd.spread = std::max(frac * std::max(x1 - x0, y1 - y0), 1.0) * m.world_per_px;
  if (auto d = j.find("date"); d != j.end() && d->is_string()) m.created = d->get<std::string>();

  // Strokes in order of first appearance; each stroke a finger down .. up (finger id 0 reused).
  size_t i = 0;
  while (i < good.size()) {
    size_t k = i;
    while (k + 1 < good.size() && good[k + 1].stroke == good[i].stroke) ++k;
    for (size_t q = i; q <= k; ++q) {
      TouchEvent e;
      e.finger = 0;
      e.t = good[q].t;
      e.x = good[q].x;
      e.y = good[q].y;
      e.type = q == i ? TouchType::Down : TouchType::Move;
      rec.events.push_back(e);
    }
    TouchEvent up = rec.events.back();
    up.type = TouchType::Up;
    rec.events.push_back(up);
    i = k + 1;
  }
  if (label) {
    label->clear();
    if (auto n = j.find("name"); n != j.end() && n->is_string()) *label = n->get<std::string>();
  }
  if (dropped_points) *dropped_points = dropped;
  *out = std::move(rec);
  return Status::Ok();
}

static Status read_file(const std::string& path, std::string* text) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  *text = ss.str();
  return Status::Ok();
}

Status load_mmg(const std::string& path, Recording* out, std::string* label, const MmgOptions& opts,
                int* dropped_points) {
  std::string text;
  if (Status s = read_file(path, &text); !s) return s;
  return parse_mmg(text, path, out, label, opts, dropped_points);
}

Status load_any_recording(const std::string& path, Recording* out, std::string* label) {
  return load_any_recording(path, out, label, EvemuOptions());
}

Status load_any_recording(const std::string& path, Recording* out, std::string* label,
                          const EvemuOptions& evemu, std::vector<std::string>* warnings) {
  std::string text;
  if (Status s = read_file(path, &text); !s) return s;
  const bool events_name = path.size() >= 7 && path.compare(path.size() - 7, 7, ".events") == 0;
  if (events_name || looks_like_evemu(text)) {
    if (label) label->clear();
    return parse_evemu(text, path, out, evemu, nullptr, warnings);
  }
  // Ours: the first non-blank line is a JSON object with "type":"session".
  std::istringstream in(text);
  std::string first;
  while (std::getline(in, first))
    if (first.find_first_not_of(" \t\r") != std::string::npos) break;
  json j = json::parse(first, nullptr, false);
  if (!j.is_discarded() && j.is_object() && j.contains("type") && j["type"].is_string() &&
      j["type"].get<std::string>() == "session") {
    if (label) label->clear();
    return parse_recording(text, path, out, warnings);
  }
  return parse_mmg(text, path, out, label);
}

}  // namespace control
