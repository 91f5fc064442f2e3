// butepage.cpp - the Butepage et al. two-person text format (see butepage.h).
#include "mocap/butepage.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace mocap::interaction {
namespace {

constexpr int kJoints = 8;
constexpr int kFields = 2 + 3 * kJoints;

// Splits a line into whitespace-separated tokens (views into `line`).
void tokenize(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
}

// Parses a number; accepts "nan"/"inf" so that the caller can report them as such.
bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_int(std::string_view s, int& v) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The lines of a text, numbered from 1, each split into blank-separated tokens.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  /// The next line's tokens into *tok; false at the end of the text.
  bool next(std::vector<std::string_view>* tok) {
    if (pos_ >= text_.size()) return false;
    const size_t nl = text_.find('\n', pos_);
    const bool last = nl == std::string_view::npos;
    const std::string_view line = text_.substr(pos_, last ? std::string_view::npos : nl - pos_);
    pos_ = last ? text_.size() : nl + 1;
    ++line_no_;
    tokenize(line, *tok);
    return true;
  }
  int line_no() const { return line_no_; }
  /// Whether only blanks follow the current line.
  bool only_blanks_after() const {
    return text_.find_first_not_of(" \t\r\n", pos_) == std::string_view::npos;
  }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_no_ = 0;
};

std::string where(const std::string& name, int line) {
  return name + ":" + std::to_string(line);
}

sim::Status read_file(const std::string& path, std::string& text) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return sim::Status::Error(path + ": file not found (expected a Butepage person file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) return sim::Status::Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  text = ss.str();
  return sim::Status::Ok();
}

}  // namespace

sim::Status parse_butepage_person(std::string_view text, const std::string& name,
                                  ButepagePerson* out, std::vector<std::string>* warnings) {
  *out = ButepagePerson{};
  std::vector<std::string_view> tok;
  tok.reserve(kFields + 4);
  LineReader lines(text);
  while (lines.next(&tok)) {
    const int line_no = lines.line_no();
    if (tok.empty()) continue;
    if (tok.size() < static_cast<size_t>(kFields)) {
      // A short last line is a record cut mid-write: skipped with a warning. Anywhere else it
      // is an error: skipping it would pair every later frame with the partner's next one.
      if (!lines.only_blanks_after())
        return sim::Status::Error(where(name, line_no) + ": " + std::to_string(tok.size()) +
                                  " fields, expected " + std::to_string(kFields) +
                                  " (dt 8 x1 y1 z1 ... x8 y8 z8); a short line is accepted only at "
                                  "the end of the file (a cut record)");
      ++out->skipped_lines;
      warnings->push_back(where(name, line_no) + ": truncated line skipped (" +
                          std::to_string(tok.size()) + " of " + std::to_string(kFields) +
                          " fields)");
      continue;
    }
    if (tok.size() > static_cast<size_t>(kFields))
      return sim::Status::Error(where(name, line_no) + ": " + std::to_string(tok.size()) +
                                " fields, expected " + std::to_string(kFields) +
                                " (dt 8 x1 y1 z1 ... x8 y8 z8)");
    double dt = 0;
    if (!parse_double(tok[0], dt))
      return sim::Status::Error(where(name, line_no) + ": field 1 (dt) is not a number: '" +
                                std::string(tok[0]) + "'");
    if (!std::isfinite(dt) || dt < 0 || dt > 3600)
      return sim::Status::Error(where(name, line_no) +
                                ": field 1 (dt) must be a finite number of " +
                                "seconds in [0, 3600], got '" + std::string(tok[0]) + "'");
    int count = 0;
    if (!parse_int(tok[1], count) || count != kJoints)
      return sim::Status::Error(where(name, line_no) + ": field 2 (joint count) must be 8, got '" +
                                std::string(tok[1]) + "'");
    Pose pose(kJoints);
    for (int j = 0; j < kJoints; ++j) {
      for (int c = 0; c < 3; ++c) {
        const int f = 2 + 3 * j + c;
        double v = 0;
        if (!parse_double(tok[f], v))
          return sim::Status::Error(where(name, line_no) + ": field " + std::to_string(f + 1) +
                                    " (joint " + std::to_string(j + 1) + " " + "xyz"[c] +
                                    ") is not a number: '" + std::string(tok[f]) + "'");
        if (!std::isfinite(v))
          return sim::Status::Error(where(name, line_no) + ": field " + std::to_string(f + 1) +
                                    " (joint " + std::to_string(j + 1) + " " + "xyz"[c] + ") is " +
                                    std::string(tok[f]) + ", expected a finite position");
        if (std::abs(v) > 1e7)
          return sim::Status::Error(where(name, line_no) + ": field " + std::to_string(f + 1) +
                                    " = " + std::string(tok[f]) +
                                    " mm is outside +-10 km; expected millimetres");
        pose[j][c] = v * 1e-3;  // mm -> m
      }
    }
    out->poses.push_back(std::move(pose));
    out->dt.push_back(dt);
  }
  if (out->poses.empty())
    return sim::Status::Error(name + ": no complete frame (expected lines `dt 8 x1 y1 z1 ... z8`)");
  return sim::Status::Ok();
}

sim::Status load_butepage_recording(const std::string& user1, const std::string& user2,
                                    PairMotion* out, std::vector<std::string>* warnings) {
  *out = PairMotion{};
  ButepagePerson p[2];
  const std::string* paths[2] = {&user1, &user2};
  for (int u = 0; u < 2; ++u) {
    std::string text;
    sim::Status s = read_file(*paths[u], text);
    if (!s)
      return sim::Status::Error(s.message() + " (person " + std::to_string(u + 1) +
                                " of the recording is missing)");
    s = parse_butepage_person(text, *paths[u], &p[u], warnings);
    if (!s) return s;
  }
  size_t n = std::min(p[0].poses.size(), p[1].poses.size());
  if (p[0].poses.size() != p[1].poses.size())
    warnings->push_back(user1 + ": " + std::to_string(p[0].poses.size()) + " frames but " + user2 +
                        " has " + std::to_string(p[1].poses.size()) + "; truncated both to " +
                        std::to_string(n));
  p[0].poses.resize(n);
  p[1].poses.resize(n);
  std::vector<double> dts;
  for (size_t i = 1; i < n; ++i)  // the first dt is often the time since an earlier frame
    if (p[0].dt[i] > 0) dts.push_back(p[0].dt[i]);
  double fps = 30.0;
  if (!dts.empty()) {
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    const double med = dts[dts.size() / 2];
    if (med > 1e-4 && med < 10) fps = 1.0 / med;
  }
  out->skeleton = butepage_skeleton();
  out->fps = fps;
  out->a = std::move(p[0].poses);
  out->b = std::move(p[1].poses);
  out->source = user1 + " + " + user2;
  return sim::Status::Ok();
}

std::string butepage_class_name(char cls) {
  switch (cls) {
    case 'w':
      return "waving";
    case 's':
      return "shaking";
    case 'r':
      return "rocket";
    case 'p':
      return "parachute";
    default:
      return "";
  }
}

sim::Status parse_butepage_annotations(std::string_view text, const std::string& name,
                                       std::vector<ButepageAnnotation>* out) {
  out->clear();
  std::vector<std::string_view> tok;
  LineReader lines(text);
  while (lines.next(&tok)) {
    const int line_no = lines.line_no();
    if (tok.empty() || tok[0][0] == '#') continue;
    if (tok.size() != 6)
      return sim::Status::Error(where(name, line_no) + ": " + std::to_string(tok.size()) +
                                " fields, expected 6 (class pair rec start stop leader)");
    ButepageAnnotation a;
    a.line = line_no;
    if (tok[0].size() != 1 || butepage_class_name(tok[0][0]).empty())
      return sim::Status::Error(where(name, line_no) + ": class '" + std::string(tok[0]) +
                                "' unknown (expected w, s, r or p)");
    a.cls = tok[0][0];
    a.class_name = butepage_class_name(a.cls);
    int* fields[5] = {&a.pair, &a.rec, &a.start, &a.stop, &a.leader};
    const char* names[5] = {"pair", "rec", "start", "stop", "leader"};
    for (int i = 0; i < 5; ++i)
      if (!parse_int(tok[i + 1], *fields[i]) || *fields[i] < 0)
        return sim::Status::Error(where(name, line_no) + ": " + names[i] +
                                  " must be an integer >= 0, got '" + std::string(tok[i + 1]) +
                                  "'");
    if (a.leader > 1)
      return sim::Status::Error(where(name, line_no) + ": leader must be 0 or 1, got " +
                                std::to_string(a.leader));
    if (a.stop < a.start)
      return sim::Status::Error(where(name, line_no) + ": stop " + std::to_string(a.stop) +
                                " is before start " + std::to_string(a.start));
    out->push_back(a);
  }
  if (out->empty()) return sim::Status::Error(name + ": no annotation lines");
  return sim::Status::Ok();
}

sim::Status load_butepage_dataset(const std::string& dir, std::vector<ButepageSegment>* out,
                                  std::vector<std::string>* warnings) {
  out->clear();
  namespace fs = std::filesystem;
  const std::string ann_path = (fs::path(dir) / "annotation.txt").string();
  std::string text;
  sim::Status s = read_file(ann_path, text);
  if (!s) return sim::Status::Error(s.message() + " (a Butepage directory needs annotation.txt)");
  std::vector<ButepageAnnotation> anns;
  s = parse_butepage_annotations(text, ann_path, &anns);
  if (!s) return s;
  std::map<std::string, PairMotion> cache;
  for (const ButepageAnnotation& a : anns) {
    const std::string rec_id =
        a.class_name + "/pair_" + std::to_string(a.pair) + "_rec_" + std::to_string(a.rec);
    auto it = cache.find(rec_id);
    if (it == cache.end()) {
      PairMotion m;
      const std::string base = (fs::path(dir) / rec_id).string();
      s = load_butepage_recording(base + "_user_1.txt", base + "_user_2.txt", &m, warnings);
      if (!s)
        return sim::Status::Error(s.message() + " (needed by " + ann_path + ":" +
                                  std::to_string(a.line) + ")");
      it = cache.emplace(rec_id, std::move(m)).first;
    }
    const PairMotion& m = it->second;
    int stop = a.stop;
    if (a.start >= m.frames())
      return sim::Status::Error(ann_path + ":" + std::to_string(a.line) + ": start frame " +
                                std::to_string(a.start) + " is beyond " + rec_id + " (" +
                                std::to_string(m.frames()) + " frames)");
    if (stop >= m.frames()) {
      warnings->push_back(ann_path + ":" + std::to_string(a.line) + ": stop " +
                          std::to_string(stop) + " clamped to the last frame " +
                          std::to_string(m.frames() - 1) + " of " + rec_id);
      stop = m.frames() - 1;
    }
    ButepageSegment seg;
    seg.ann = a;
    seg.id = rec_id;
    seg.motion = slice(m, a.start, stop + 1);
    seg.motion.source = rec_id + " [" + std::to_string(a.start) + "," + std::to_string(stop) + "]";
    out->push_back(std::move(seg));
  }
  return sim::Status::Ok();
}

}  // namespace mocap::interaction
