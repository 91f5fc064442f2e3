// mmg.cpp - MMG / Gester-like JSON symbol files -> touch recordings.
#include "control/mmg.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>

namespace control {

namespace {
using nlohmann::json;

struct Pt {
  double x, y, t;  // t in ms (NaN if missing)
  std::int64_t stroke;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A stroke id that is a floating-point number: truncated like an integer one, saturated
// outside the int64 range (only equality of neighbours matters).
std::int64_t stroke_of(double d) {
  if (!(d > -9.2e18)) return std::numeric_limits<std::int64_t>::min();
  if (!(d < 9.2e18)) return std::numeric_limits<std::int64_t>::max();
  return static_cast<std::int64_t>(d);
}

// The points of one "strokes" value (the top-level one, or one device's under "paths"):
// either a flat list of point objects carrying stroke_id (MMG), or a list of strokes, each a
// list of point objects or [x, y, t] arrays. `err` holds the first reason the value cannot
// be used (it is reported only if this value is the one chosen).
struct Bucket {
  std::vector<Pt> pts;
  std::string err;
  bool has_strokes = false;  // a device object with a "strokes" key (or the top-level one)
  void reset() {
    pts.clear();
    err.clear();
    has_strokes = true;
  }
  void fail(const std::string& e) {
    if (err.empty()) err = e;
  }
};

// Streams the JSON text without building a document: a point costs 32 bytes instead of a
// document's ~3 KB (an object map per point with every MMG field), so an 80 MB file is parsed
// in a small multiple of its size. Mirrors what the document-based reading accepted: the last
// of duplicate keys wins, non-numeric coordinates read as NaN, nested values are skipped.
class MmgSax : public nlohmann::json_sax<json> {
 public:
  // What the parser is inside of.
  enum class Ctx {
    Root,         // the document's value
    Top,          // the top-level object
    Paths,        // "paths": devices
    Device,       // one device object
    Strokes,      // a "strokes" array
    FlatPoint,    // a point object of a flat MMG list
    Stroke,       // one stroke: an array of points
    StrokePoint,  // a point object inside a stroke
    PointArray,   // [x, y, t] inside a stroke
    Skip,         // a value that is not read (nested structures counted)
  };

  bool top_is_object = false, saw_top = false;
  bool paths_present = false, paths_is_object = false;
  Bucket top_strokes;
  std::vector<std::pair<std::string, Bucket>> devices;  // in order of appearance
  std::string name, subject, date;
  bool has_name = false, has_subject = false, has_date = false;
  bool syntax_error = false;
  std::size_t error_byte = 0;
  std::string error_what;

  bool null() override { return scalar(kNaN, false, "null"); }
  bool boolean(bool) override { return scalar(kNaN, false, "boolean"); }
  bool number_integer(number_integer_t v) override {
    return scalar(static_cast<double>(v), true, "number", v);
  }
  bool number_unsigned(number_unsigned_t v) override {
    return scalar(static_cast<double>(v), true, "number", static_cast<std::int64_t>(v));
  }
  bool number_float(number_float_t v, const string_t&) override {
    return scalar(v, false, "number", stroke_of(v), true);
  }
  bool string(string_t& v) override {
    if (stack_.back().ctx == Ctx::Top) {
      clear_top_field();
      if (key_ == "name") name = v, has_name = true;
      if (key_ == "subject") subject = v, has_subject = true;
      if (key_ == "date") date = v, has_date = true;
    }
    return scalar(kNaN, false, "string");
  }
  bool binary(binary_t&) override { return scalar(kNaN, false, "binary"); }

  bool start_object(std::size_t) override {
    Frame& f = stack_.back();
    switch (f.ctx) {
      case Ctx::Root:
        saw_top = true;
        top_is_object = true;
        return push(Ctx::Top);
      case Ctx::Top:
        clear_top_field();
        if (key_ == "strokes") return open_strokes(&top_strokes, false);
        if (key_ == "paths") {
          paths_present = paths_is_object = true;
          devices.clear();
          return push(Ctx::Paths);
        }
        return push(Ctx::Skip);
      case Ctx::Paths:
        drop_device(key_);
        devices.emplace_back(key_, Bucket());
        devices.back().second.has_strokes = false;
        return push(Ctx::Device, &devices.back().second);
      case Ctx::Device:
        if (key_ == "strokes") return open_strokes(f.bucket, false);
        return push(Ctx::Skip);
      case Ctx::Strokes:
        f.bucket->pts.push_back(Pt{kNaN, kNaN, kNaN, 0});
        return push(Ctx::FlatPoint, f.bucket);
      default:  // inside a stroke, a point or a skipped value
        return open_nested(f, false);
    }
  }
  bool key(string_t& k) override {
    if (stack_.back().ctx != Ctx::Skip) key_ = k;
    return true;
  }
  bool end_object() override { return pop(); }

  bool start_array(std::size_t) override {
    Frame& f = stack_.back();
    switch (f.ctx) {
      case Ctx::Root:
        saw_top = true;
        return push(Ctx::Skip);
      case Ctx::Top:
        clear_top_field();
        if (key_ == "strokes") return open_strokes(&top_strokes, true);
        if (key_ == "paths") paths_present = true, paths_is_object = false, devices.clear();
        return push(Ctx::Skip);
      case Ctx::Paths:
        drop_device(key_);
        return push(Ctx::Skip);
      case Ctx::Device:
        if (key_ == "strokes") return open_strokes(f.bucket, true);
        return push(Ctx::Skip);
      case Ctx::Strokes: {
        Frame s{Ctx::Stroke, f.bucket};
        s.stroke = f.next_stroke++;
        stack_.push_back(s);
        return true;
      }
      default:  // inside a stroke, a point or a skipped value
        return open_nested(f, true);
    }
  }
  bool end_array() override {
    Frame& f = stack_.back();
    if (f.ctx == Ctx::PointArray && f.count < 2) {
      f.bucket->pts.pop_back();
      f.bucket->fail("a stroke point must be an object {x, y, t} or an array [x, y, t]");
    }
    return pop();
  }

  bool parse_error(std::size_t byte, const std::string&,
                   const nlohmann::detail::exception& e) override {
    syntax_error = true;
    error_byte = byte;
    error_what = e.what();
    return false;
  }

 private:
  struct Frame {
    Ctx ctx;
    Bucket* bucket = nullptr;
    std::int64_t stroke = 0;       // Stroke: its id
    std::int64_t next_stroke = 0;  // Strokes: the next stroke's id
    int count = 0;                 // PointArray: elements seen
    int depth = 0;                 // Skip: nested structures open
  };
  std::vector<Frame> stack_{Frame{Ctx::Root}};
  std::string key_;

  // An object or array opened inside a stroke (a point: {x, y, t} or [x, y, t]), a point (it
  // voids the field being read, or in [x, y, t] counts as an element) or a skipped value.
  bool open_nested(Frame& f, bool array) {
    switch (f.ctx) {
      case Ctx::Stroke:
        f.bucket->pts.push_back(Pt{kNaN, kNaN, kNaN, f.stroke});
        return push(array ? Ctx::PointArray : Ctx::StrokePoint, f.bucket);
      case Ctx::FlatPoint:
      case Ctx::StrokePoint:
        set_field(f, kNaN, false, 0);
        return push(Ctx::Skip);
      case Ctx::PointArray:
        ++f.count;
        return push(Ctx::Skip);
      default:  // Ctx::Skip
        ++f.depth;
        return true;
    }
  }

  /// A "strokes" value: an array is read as the strokes of `b`; anything else leaves `b`
  /// empty with the error.
  bool open_strokes(Bucket* b, bool array) {
    b->reset();
    if (array) return push(Ctx::Strokes, b);
    b->fail("\"strokes\" must be an array");
    return push(Ctx::Skip);
  }
  bool push(Ctx c, Bucket* b = nullptr) {
    stack_.push_back(Frame{c, b});
    return true;
  }
  bool pop() {
    Frame& f = stack_.back();
    if (f.ctx == Ctx::Skip && f.depth > 0) {
      --f.depth;
      return true;
    }
    stack_.pop_back();
    return true;
  }
  // A top-level key whose value is not a string any more (a later duplicate).
  void clear_top_field() {
    if (key_ == "name") name.clear(), has_name = false;
    if (key_ == "subject") subject.clear(), has_subject = false;
    if (key_ == "date") date.clear(), has_date = false;
    if (key_ == "strokes") top_strokes = Bucket(), top_strokes.has_strokes = true;
    if (key_ == "paths") paths_present = true, paths_is_object = false, devices.clear();
  }
  void drop_device(const std::string& k) {
    devices.erase(
        std::remove_if(devices.begin(), devices.end(), [&](const auto& d) { return d.first == k; }),
        devices.end());
  }
  void set_field(Frame& f, double v, bool integer, std::int64_t as_int, bool numeric = false) {
    Pt& p = f.bucket->pts.back();
    if (key_ == "x") p.x = v;
    if (key_ == "y") p.y = v;
    if (key_ == "t") p.t = v;
    // stroke_id keeps its last numeric value (a non-numeric one leaves it as it was).
    if (f.ctx == Ctx::FlatPoint && key_ == "stroke_id" && (integer || numeric)) p.stroke = as_int;
  }
  bool scalar(double v, bool integer, const char* type, std::int64_t as_int = 0,
              bool numeric = false) {
    Frame& f = stack_.back();
    switch (f.ctx) {
      case Ctx::Root:
        saw_top = true;
        break;
      case Ctx::Top:
        if (std::string_view(type) != "string") clear_top_field();  // string(): already
        if (key_ == "strokes")
          top_strokes.reset(), top_strokes.fail("\"strokes\" must be an array");
        break;
      case Ctx::Paths:
        drop_device(key_);
        break;
      case Ctx::Device:
        if (key_ == "strokes") f.bucket->reset(), f.bucket->fail("\"strokes\" must be an array");
        break;
      case Ctx::Strokes:
        f.bucket->fail("\"strokes\" holds a " + std::string(type) +
                       " (expected points or strokes)");
        break;
      case Ctx::Stroke:
        f.bucket->fail("a stroke point must be an object {x, y, t} or an array [x, y, t]");
        break;
      case Ctx::FlatPoint:
      case Ctx::StrokePoint:
        set_field(f, integer || numeric ? v : kNaN, integer, as_int, numeric);
        break;
      case Ctx::PointArray: {
        Pt& p = f.bucket->pts.back();
        const bool num = integer || numeric;
        if (f.count == 0) p.x = num ? v : kNaN;
        if (f.count == 1) p.y = num ? v : kNaN;
        if (f.count == 2) p.t = num ? v : kNaN;
        ++f.count;
        break;
      }
      case Ctx::Skip:
        break;
    }
    return true;
  }
};

// Whether a JSON text is an object whose top-level "type" is the string "session" (the first
// line of our recordings), read without building a document (an MMG file may be one line of
// tens of MB).
class SessionProbe : public nlohmann::json_sax<json> {
 public:
  bool session() const { return is_object_ && type_session_; }
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t& v) override { return value(&v); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(true); }
  bool start_array(std::size_t) override { return open(false); }
  bool end_object() override { return --depth_, true; }
  bool end_array() override { return --depth_, true; }
  bool key(string_t& k) override {
    if (depth_ == 1) key_is_type_ = k == "type";
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  int depth_ = 0;
  bool is_object_ = false, type_session_ = false, key_is_type_ = false;
  bool open(bool object) {
    if (depth_ == 0) is_object_ = object;
    if (depth_ == 1 && key_is_type_) type_session_ = false;  // a later "type" that is not a string
    ++depth_;
    return true;
  }
  bool value(const std::string* s = nullptr) {
    if (depth_ == 1 && key_is_type_) type_session_ = s && *s == "session";
    return true;
  }
};

// Line (1-based) of byte `pos` in `text`.
std::size_t line_of(std::string_view text, std::size_t pos) {
  pos = std::min(pos, text.size());
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + pos, '\n'));
}
}  // namespace

Status parse_mmg(const std::string& text, const std::string& source_name, Recording* out,
                 std::string* label, const MmgOptions& opts, int* dropped_points) {
  const std::string src = source_name.empty() ? "<mmg>" : source_name;
  MmgSax sax;
  json::sax_parse(text, &sax);
  if (sax.syntax_error)
    return Status::Error(src + ": not valid JSON (line " +
                         std::to_string(line_of(text, sax.error_byte)) + ", byte " +
                         std::to_string(sax.error_byte) + ")");
  if (!sax.top_is_object)
    return Status::Error(src + ": expected a JSON object with \"paths\" or \"strokes\"");
  Bucket* strokes = nullptr;
  if (sax.top_strokes.has_strokes) strokes = &sax.top_strokes;
  if (!strokes) {
    if (!sax.paths_present || !sax.paths_is_object)
      return Status::Error(src + ": missing \"paths\" object (MMG) or \"strokes\" array (Gester)");
    auto device = [&](const std::string& k) -> Bucket* {
      for (auto& [name, b] : sax.devices)
        if (name == k && b.has_strokes) return &b;
      return nullptr;
    };
    for (const char* k : {"Finger", "finger", "Stylus", "Pen"})
      if ((strokes = device(k))) break;
    // Otherwise the first device by name (the order a JSON document's object keeps).
    const std::string* first = nullptr;
    if (!strokes)
      for (auto& [name, b] : sax.devices)
        if (b.has_strokes && (!first || name < *first)) first = &name, strokes = &b;
    if (!strokes) return Status::Error(src + ": \"paths\" has no device with \"strokes\"");
  }
  if (!strokes->err.empty()) return Status::Error(src + ": " + strokes->err);
  std::vector<Pt>& good = strokes->pts;

  const std::size_t total_points = good.size();
  int dropped = 0;
  good.erase(std::remove_if(good.begin(), good.end(),
                            [&](const Pt& p) {
                              const bool bad = !std::isfinite(p.x) || !std::isfinite(p.y) ||
                                               std::abs(p.x) > 1e7 || std::abs(p.y) > 1e7;
                              dropped += bad;
                              return bad;
                            }),
             good.end());
  if (good.empty())
    return Status::Error(src + ": no point with numeric x and y (" + std::to_string(total_points) +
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
  if (sax.has_subject)
    m.designer = "mmg:" + sax.subject;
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
  if (sax.has_date) m.created = sax.date;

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
    if (sax.has_name) *label = sax.name;
  }
  if (dropped_points) *dropped_points = dropped;
  *out = std::move(rec);
  return Status::Ok();
}

static Status read_file(const std::string& path, std::string* text) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::Error(path + ": cannot open for reading");
  // Read into a string of the file's size (a stringstream would hold a second copy).
  text->clear();
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  f.seekg(0, std::ios::beg);
  if (size > 0) {
    text->resize(static_cast<std::size_t>(size));
    f.read(text->data(), size);
    text->resize(static_cast<std::size_t>(std::max<std::streamsize>(f.gcount(), 0)));
  }
  // Not a regular file (a pipe) or it grew: the rest as a stream.
  if (size <= 0 || !f.eof()) {
    f.clear();
    std::string rest((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    *text += rest;
  }
  if (f.bad()) return Status::Error(path + ": read error");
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
  // (Read in place: a copy of the text would double a large file's footprint.)
  std::string_view first;
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t nl = std::min(text.find('\n', pos), text.size());
    first = std::string_view(text).substr(pos, nl - pos);
    if (first.find_first_not_of(" \t\r") != std::string_view::npos) break;
    first = {};
    pos = nl + 1;
  }
  SessionProbe probe;
  if (json::sax_parse(first.begin(), first.end(), &probe) && probe.session()) {
    if (label) label->clear();
    return parse_recording(text, path, out, warnings);
  }
  return parse_mmg(text, path, out, label);
}

}  // namespace control
