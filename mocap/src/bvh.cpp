// bvh.cpp - BVH parser/writer, forward kinematics, joint roles by name.
//
// [SECTION] Helpers
// [SECTION] Skeleton
// [SECTION] Parser
// [SECTION] Writer
// [SECTION] Forward kinematics
// [SECTION] Joint roles
#include "mocap/bvh.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>

namespace mocap {

// [SECTION] Helpers
namespace {

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

/// Lower case, without '_', '-', ' ', ':' and without a "prefix:" namespace.
std::string loose(std::string_view s) {
  if (auto c = s.rfind(':'); c != std::string_view::npos) s = s.substr(c + 1);
  std::string r;
  for (char ch : s) {
    if (ch == '_' || ch == '-' || ch == ' ' || ch == '.') continue;
    r.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(ch))));
  }
  return r;
}

/// Largest magnitude of an OFFSET or channel value, file units or degrees: 1e6 cm is 10 km, far
/// beyond any capture volume, while squared distances of such values stay far from overflow.
constexpr double kMaxBvhMagnitude = 1e6;

bool parse_double(std::string_view tok, double* v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const char* b = tok.data();
  const char* e = b + tok.size();
  auto [p, ec] = std::from_chars(b, e, *v);
  return ec == std::errc() && p == e && std::isfinite(*v);
}

/// One token with the (1-based) line it is on.
struct Token {
  std::string_view text;
  int line;
};

/// Splits text into lines (LF, CRLF or CR).
std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n' || text[i] == '\r') {
      lines.push_back(text.substr(start, i - start));
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      start = i + 1;
    }
  }
  if (start < text.size()) lines.push_back(text.substr(start));
  return lines;
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\f' || c == '\v' || c == '\0';
}

void tokenize_line(std::string_view line, int line_no, std::vector<Token>* out) {
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    if (line[i] == '{' || line[i] == '}') {
      out->push_back({line.substr(i, 1), line_no});
      ++i;
      continue;
    }
    size_t j = i;
    while (j < line.size() && !is_space(line[j]) && line[j] != '{' && line[j] != '}') ++j;
    out->push_back({line.substr(i, j - i), line_no});
    i = j;
  }
}

std::string quote(std::string_view s) {
  std::string r = "'";
  for (char c : s.substr(0, 40)) r.push_back(std::isprint(static_cast<unsigned char>(c)) ? c : '?');
  if (s.size() > 40) r += "...";
  return r + "'";
}

}  // namespace

const char* channel_name(Channel c) {
  switch (c) {
    case Channel::kXpos:
      return "Xposition";
    case Channel::kYpos:
      return "Yposition";
    case Channel::kZpos:
      return "Zposition";
    case Channel::kXrot:
      return "Xrotation";
    case Channel::kYrot:
      return "Yrotation";
    case Channel::kZrot:
      return "Zrotation";
  }
  return "?";
}

const char* units_name(Units u) {
  switch (u) {
    case Units::kAuto:
      return "auto";
    case Units::kMetres:
      return "m";
    case Units::kCentimetres:
      return "cm";
    case Units::kMillimetres:
      return "mm";
    case Units::kInches:
      return "in";
  }
  return "?";
}

double units_to_metre(Units u) {
  switch (u) {
    case Units::kMetres:
      return 1.0;
    case Units::kCentimetres:
      return 0.01;
    case Units::kMillimetres:
      return 0.001;
    case Units::kInches:
      return 0.0254;
    case Units::kAuto:
      break;
  }
  return 0.01;
}

Units detect_units(double span, bool* ambiguous) {
  if (ambiguous) *ambiguous = false;
  if (span >= 0.3 && span < 4) return Units::kMetres;
  if (span >= 30 && span < 400) return Units::kCentimetres;
  if (span >= 400 && span < 4000) return Units::kMillimetres;
  if (ambiguous) *ambiguous = true;
  return Units::kCentimetres;
}

// [SECTION] Skeleton

int Skeleton::find(std::string_view name) const {
  for (int i = 0; i < size(); ++i)
    if (joints[i].name == name) return i;
  return -1;
}

int Skeleton::find_loose(std::string_view name) const {
  const std::string want = loose(name);
  if (want.empty()) return -1;
  for (int i = 0; i < size(); ++i)
    if (loose(joints[i].name) == want) return i;
  return -1;
}

double Skeleton::span() const {
  // Tree diameter over edge lengths |offset|: for each joint the two deepest child chains.
  const int n = size();
  if (n == 0) return 0;
  std::vector<double> down(n, 0.0), best1(n, 0.0), best2(n, 0.0);
  double diameter = 0;
  for (int i = n - 1; i >= 0; --i) {  // children come after parents
    down[i] = best1[i];
    diameter = std::max(diameter, best1[i] + best2[i]);
    const int p = joints[i].parent;
    if (p >= 0) {
      const double d = down[i] + joints[i].offset.norm();
      if (d > best1[p]) {
        best2[p] = best1[p];
        best1[p] = d;
      } else if (d > best2[p]) {
        best2[p] = d;
      }
    }
  }
  return diameter;
}

// [SECTION] Parser

namespace {

class Parser {
 public:
  Parser(std::string_view source, const std::vector<Token>& toks) : src_(source), t_(toks) {}

  sim::Status error(int line, const std::string& what) const {
    return sim::Status::Error(std::string(src_) + ":" + std::to_string(line) + ": " + what);
  }
  int line() const { return pos_ < t_.size() ? t_[pos_].line : (t_.empty() ? 1 : t_.back().line); }
  bool done() const { return pos_ >= t_.size(); }
  std::string_view peek() const { return done() ? std::string_view() : t_[pos_].text; }
  std::string_view next() { return done() ? std::string_view() : t_[pos_++].text; }
  size_t pos() const { return pos_; }

  sim::Status expect(std::string_view word) {
    if (done()) return error(line(), "expected '" + std::string(word) + "', found end of file");
    if (!iequals(peek(), word))
      return error(line(), "expected '" + std::string(word) + "', found " + quote(peek()));
    ++pos_;
    return sim::Status::Ok();
  }

  /// A number with |v| <= kMaxBvhMagnitude; the message names `what` and the range.
  sim::Status number(double* v, const char* what) {
    if (done()) return error(line(), std::string("expected ") + what + ", found end of file");
    const int ln = line();
    std::string_view tok = next();
    if (!parse_double(tok, v) || std::fabs(*v) > kMaxBvhMagnitude)
      return error(ln, std::string("expected ") + what +
                           " (a finite number in [-1e6, 1e6]), found " + quote(tok));
    return sim::Status::Ok();
  }

  /// HIERARCHY ... up to (not including) MOTION.
  sim::Status hierarchy(Skeleton* sk) {
    if (sim::Status s = expect("HIERARCHY"); !s) return s;
    if (done() || !(iequals(peek(), "ROOT")))
      return error(line(), "expected 'ROOT', found " +
                               (done() ? std::string("end of file") : quote(peek())));
    // Iterative: stack of open joints.
    std::vector<int> stack;
    constexpr int kMaxJoints = 100000;
    while (!done()) {
      std::string_view w = peek();
      if (iequals(w, "MOTION")) break;
      if (iequals(w, "ROOT") || iequals(w, "JOINT")) {
        const int ln = line();
        const bool is_root = iequals(w, "ROOT");
        next();
        if (is_root && !stack.empty())
          return error(ln, "'ROOT' inside another joint; expected 'JOINT'");
        if (!is_root && stack.empty())
          return error(ln, "'JOINT' outside any ROOT; expected 'ROOT'");
        if (done() || peek() == "{")
          return error(ln, "expected a joint name after " + std::string(w));
        Joint j;
        j.name = std::string(next());
        // Names with spaces: join until '{'.
        while (!done() && peek() != "{" && t_[pos_].line == ln) {
          j.name += " ";
          j.name += std::string(next());
        }
        j.parent = stack.empty() ? -1 : stack.back();
        if (sk->size() >= kMaxJoints) return error(ln, "more than 100000 joints");
        if (sim::Status s = joint_body_start(&j, sk); !s) return s;
        sk->joints.push_back(std::move(j));
        stack.push_back(sk->size() - 1);
        continue;
      }
      if (iequals(w, "End")) {
        const int ln = line();
        next();
        if (sim::Status s = expect("Site"); !s) return s;
        if (stack.empty()) return error(ln, "'End Site' outside any joint");
        if (sim::Status s = expect("{"); !s) return s;
        Joint j;
        j.parent = stack.back();
        j.name = sk->joints[j.parent].name + "_End";
        j.end_site = true;
        j.first_channel = sk->num_channels;
        if (sim::Status s = expect("OFFSET"); !s) return s;
        for (int k = 0; k < 3; ++k)
          if (sim::Status s = number(&j.offset[k], "an OFFSET value"); !s) return s;
        if (sim::Status s = expect("}"); !s) return s;
        if (sk->size() >= kMaxJoints) return error(ln, "more than 100000 joints");
        sk->joints.push_back(std::move(j));
        continue;
      }
      if (w == "}") {
        if (stack.empty()) return error(line(), "unbalanced '}' (no joint is open)");
        stack.pop_back();
        next();
        continue;
      }
      return error(line(), "expected 'JOINT', 'End Site', '}' or 'MOTION', found " + quote(w));
    }
    if (!stack.empty())
      return error(line(), "expected '}' closing joint '" + sk->joints[stack.back()].name +
                               "' before " +
                               (done() ? std::string("end of file") : std::string("'MOTION'")));
    if (sk->joints.empty()) return error(line(), "no joints in HIERARCHY");
    return sim::Status::Ok();
  }

  /// "{ OFFSET x y z CHANNELS n names..." of a ROOT/JOINT.
  sim::Status joint_body_start(Joint* j, Skeleton* sk) {
    if (sim::Status s = expect("{"); !s) return s;
    if (sim::Status s = expect("OFFSET"); !s) return s;
    for (int k = 0; k < 3; ++k)
      if (sim::Status s = number(&j->offset[k], "an OFFSET value"); !s) return s;
    j->first_channel = sk->num_channels;
    if (!done() && iequals(peek(), "CHANNELS")) {
      next();
      const int ln = line();
      double n = 0;
      if (sim::Status s = number(&n, "a channel count"); !s) return s;
      if (n != std::floor(n) || n < 0 || n > 6)
        return error(ln, "expected a channel count 0..6, found " + std::to_string(n));
      for (int k = 0; k < static_cast<int>(n); ++k) {
        const int cl = line();
        std::string_view c = next();
        Channel ch;
        if (iequals(c, "Xposition"))
          ch = Channel::kXpos;
        else if (iequals(c, "Yposition"))
          ch = Channel::kYpos;
        else if (iequals(c, "Zposition"))
          ch = Channel::kZpos;
        else if (iequals(c, "Xrotation"))
          ch = Channel::kXrot;
        else if (iequals(c, "Yrotation"))
          ch = Channel::kYrot;
        else if (iequals(c, "Zrotation"))
          ch = Channel::kZrot;
        else
          return error(cl, "expected a channel name (Xposition..Zrotation), found " +
                               (c.empty() ? std::string("end of file") : quote(c)));
        j->channels.push_back(ch);
      }
      sk->num_channels += static_cast<int>(n);
    }
    return sim::Status::Ok();
  }

 private:
  std::string_view src_;
  const std::vector<Token>& t_;
  size_t pos_ = 0;
};

}  // namespace

sim::Status parse_bvh(std::string_view text, Motion* out, const BvhOptions& options,
                      std::string_view source) {
  *out = Motion();
  out->source = std::string(source);
  const std::vector<std::string_view> lines = split_lines(text);
  // Find the MOTION line; tokenize only the hierarchy part.
  size_t motion_line = lines.size();
  std::vector<Token> toks;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::vector<Token> lt;
    tokenize_line(lines[i], static_cast<int>(i + 1), &lt);
    if (!lt.empty() && iequals(lt[0].text, "MOTION")) {
      motion_line = i;
      toks.push_back(lt[0]);
      if (lt.size() > 1)
        return sim::Status::Error(std::string(source) + ":" + std::to_string(i + 1) +
                                  ": expected nothing after 'MOTION', found " + quote(lt[1].text));
      break;
    }
    toks.insert(toks.end(), lt.begin(), lt.end());
  }
  Parser p(source, toks);
  if (p.done()) return p.error(1, "expected 'HIERARCHY', found an empty file");
  Skeleton& sk = out->skeleton;
  if (sim::Status s = p.hierarchy(&sk); !s) return s;
  if (motion_line >= lines.size())
    return p.error(p.line(), "expected 'MOTION' after the HIERARCHY, found end of file");

  auto err = [&](size_t line_idx, const std::string& what) {
    return sim::Status::Error(std::string(source) + ":" + std::to_string(line_idx + 1) + ": " +
                              what);
  };
  // Frames: N / Frame Time: t (allow extra spaces/tabs, "Frames:N").
  size_t li = motion_line + 1;
  auto next_nonblank = [&]() {
    while (li < lines.size()) {
      std::vector<Token> lt;
      tokenize_line(lines[li], 0, &lt);
      if (!lt.empty()) break;
      ++li;
    }
  };
  next_nonblank();
  if (li >= lines.size())
    return err(motion_line, "expected 'Frames: N' after 'MOTION', found end of file");
  double declared = 0;
  {
    std::vector<Token> lt;
    tokenize_line(lines[li], static_cast<int>(li + 1), &lt);
    std::string_view a = lt[0].text;
    std::string_view num;
    if (iequals(a, "Frames:") && lt.size() == 2)
      num = lt[1].text;
    else if (a.size() > 7 && iequals(a.substr(0, 7), "Frames:") && lt.size() == 1)
      num = a.substr(7);
    else if (iequals(a, "Frames") && lt.size() == 3 && lt[1].text == ":")
      num = lt[2].text;
    else
      return err(li, "expected 'Frames: N', found " + quote(lines[li]));
    if (!parse_double(num, &declared) || declared < 0 || declared != std::floor(declared) ||
        declared > 2e9)
      return err(li,
                 "expected a non-negative whole frame count after 'Frames:', found " + quote(num));
    ++li;
  }
  next_nonblank();
  if (li >= lines.size()) return err(li - 1, "expected 'Frame Time: seconds', found end of file");
  {
    std::vector<Token> lt;
    tokenize_line(lines[li], static_cast<int>(li + 1), &lt);
    std::string_view num;
    if (lt.size() == 3 && iequals(lt[0].text, "Frame") && iequals(lt[1].text, "Time:"))
      num = lt[2].text;
    else if (lt.size() == 2 && iequals(lt[0].text, "Frame") && lt[1].text.size() > 5 &&
             iequals(lt[1].text.substr(0, 5), "Time:"))
      num = lt[1].text.substr(5);
    else
      return err(li, "expected 'Frame Time: seconds', found " + quote(lines[li]));
    if (!parse_double(num, &out->frame_time) || out->frame_time <= 0 || out->frame_time > 3600)
      return err(li, "expected a frame time in seconds (0, 3600], found " + quote(num));
    ++li;
  }
  // Frame lines.
  const int nc = sk.num_channels;
  const size_t declared_n = static_cast<size_t>(declared);
  int frames = 0;
  int first_frame_line = -1;
  bool dropped_truncated = false;
  // Reserve no more than the lines present (a header may lie).
  out->values.reserve(std::min(declared_n, lines.size() - li) * static_cast<size_t>(nc));
  std::vector<double> row(nc);
  for (; li < lines.size(); ++li) {
    std::string_view line = lines[li];
    size_t i = 0;
    int k = 0;
    bool blank = true;
    while (true) {
      while (i < line.size() && is_space(line[i])) ++i;
      if (i >= line.size()) break;
      blank = false;
      size_t j = i;
      while (j < line.size() && !is_space(line[j])) ++j;
      std::string_view tok = line.substr(i, j - i);
      if (k >= nc)
        return err(li, "expected " + std::to_string(nc) + " channel values on frame line " +
                           std::to_string(frames + 1) + ", found more");
      double v;
      if (!parse_double(tok, &v) || std::fabs(v) > kMaxBvhMagnitude)
        return err(li, "expected a channel value (a finite number in [-1e6, 1e6]) on frame line " +
                           std::to_string(frames + 1) + ", found " + quote(tok));
      row[k++] = v;
      i = j;
    }
    if (blank) continue;
    if (first_frame_line < 0) first_frame_line = static_cast<int>(li);
    if (k != nc) {
      // A short last line (file cut off) is dropped with a warning; anywhere else it is an error.
      bool rest_blank = true;
      for (size_t r = li + 1; r < lines.size() && rest_blank; ++r)
        for (char c : lines[r])
          if (!is_space(c)) {
            rest_blank = false;
            break;
          }
      if (rest_blank) {
        dropped_truncated = true;
        out->warnings.push_back(std::string(source) + ":" + std::to_string(li + 1) +
                                ": last frame line has " + std::to_string(k) + " of " +
                                std::to_string(nc) + " values (file cut off?); dropped");
        break;
      }
      return err(li, "expected " + std::to_string(nc) + " channel values on frame line " +
                         std::to_string(frames + 1) + ", found " + std::to_string(k));
    }
    if (frames >= options.max_frames) {
      out->warnings.push_back("more than max_frames=" + std::to_string(options.max_frames) +
                              " frames; the rest were dropped");
      break;
    }
    out->values.insert(out->values.end(), row.begin(), row.end());
    ++frames;
  }
  out->num_frames = frames;
  if (static_cast<size_t>(frames) != declared_n) {
    std::string msg = std::string(source) + ": header 'Frames: " + std::to_string(declared_n) +
                      "' but the motion section has " + std::to_string(frames) +
                      " complete frame lines";
    if (options.strict_frame_count) return sim::Status::Error(msg + " (strict frame count)");
    if (static_cast<size_t>(frames) > declared_n)
      msg += "; all " + std::to_string(frames) + " loaded";
    else
      msg += "; truncated to " + std::to_string(frames);
    (void)dropped_truncated;
    out->warnings.push_back(msg);
  }
  if (frames == 0) out->warnings.push_back(std::string(source) + ": no frames");
  // Units.
  const double span = sk.span();
  if (options.units == Units::kAuto) {
    bool ambiguous = false;
    out->units = detect_units(span, &ambiguous);
    if (ambiguous)
      out->warnings.push_back(std::string(source) + ": skeleton span " + std::to_string(span) +
                              " does not identify the unit (m/cm/mm); assuming cm - give the "
                              "units explicitly");
  } else {
    out->units = options.units;
  }
  out->unit_to_metre = units_to_metre(out->units);
  return sim::Status::Ok();
}

sim::Status load_bvh(const std::string& path, Motion* out, const BvhOptions& options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *out = Motion();
    return sim::Status::Error(path + ": cannot open file for reading");
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) return sim::Status::Error(path + ": read error");
  const std::string text = ss.str();
  return parse_bvh(text, out, options, path);
}

// [SECTION] Writer

std::string write_bvh(const Motion& m) {
  std::string s = "HIERARCHY\n";
  const Skeleton& sk = m.skeleton;
  char buf[128];
  std::vector<int> depth(sk.size(), 0);
  // Close braces: emit children recursively.
  std::vector<std::vector<int>> children(sk.size());
  for (int i = 0; i < sk.size(); ++i)
    if (sk.joints[i].parent >= 0) children[sk.joints[i].parent].push_back(i);
  std::function<void(int, int)> emit = [&](int j, int d) {
    const Joint& jt = sk.joints[j];
    const std::string ind(2 * d, ' ');
    if (jt.end_site) {
      s += ind + "End Site\n";
    } else {
      s += ind + (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name + "\n";
    }
    s += ind + "{\n";
    std::snprintf(buf, sizeof buf, "%s  OFFSET %.6g %.6g %.6g\n", ind.c_str(), jt.offset.x(),
                  jt.offset.y(), jt.offset.z());
    s += buf;
    if (!jt.end_site) {
      s += ind + "  CHANNELS " + std::to_string(jt.channels.size());
      for (Channel c : jt.channels) s += std::string(" ") + channel_name(c);
      s += "\n";
    }
    for (int c : children[j]) emit(c, d + 1);
    s += ind + "}\n";
  };
  for (int i = 0; i < sk.size(); ++i)
    if (sk.joints[i].parent < 0) emit(i, 0);
  s += "MOTION\nFrames: " + std::to_string(m.num_frames) + "\n";
  std::snprintf(buf, sizeof buf, "Frame Time: %.9g\n", m.frame_time);
  s += buf;
  // The writer assumes channels are numbered in emission order (true for parsed files and
  // for skeletons built parent-before-child with first_channel assigned in order).
  for (int f = 0; f < m.num_frames; ++f) {
    const double* v = m.frame(f);
    for (int c = 0; c < sk.num_channels; ++c) {
      std::snprintf(buf, sizeof buf, c ? " %.6g" : "%.6g", v[c]);
      s += buf;
    }
    s += "\n";
  }
  return s;
}

// [SECTION] Forward kinematics

Eigen::Matrix3d local_rotation(const Joint& joint, const double* v) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    const double a = v[joint.first_channel + k] * kDeg;
    switch (joint.channels[k]) {
      case Channel::kXrot:
        r = r * Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
        break;
      case Channel::kYrot:
        r = r * Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
        break;
      case Channel::kZrot:
        r = r * Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        break;
      default:
        break;
    }
  }
  return r;
}

Eigen::Vector3d local_translation(const Joint& joint, const double* v) {
  Eigen::Vector3d t = joint.offset;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    switch (joint.channels[k]) {
      case Channel::kXpos:
        t.x() = v[joint.first_channel + k];
        break;
      case Channel::kYpos:
        t.y() = v[joint.first_channel + k];
        break;
      case Channel::kZpos:
        t.z() = v[joint.first_channel + k];
        break;
      default:
        break;
    }
  }
  return t;
}

void forward_kinematics(const Skeleton& sk, const double* v, double scale,
                        std::vector<Eigen::Vector3d>* positions,
                        std::vector<Eigen::Matrix3d>* rotations) {
  const int n = sk.size();
  positions->resize(n);
  std::vector<Eigen::Matrix3d> local_rot;
  std::vector<Eigen::Matrix3d>& rot = rotations ? *rotations : local_rot;
  rot.resize(n);
  for (int j = 0; j < n; ++j) {
    const Joint& jt = sk.joints[j];
    const Eigen::Vector3d t = local_translation(jt, v) * scale;
    const Eigen::Matrix3d r = local_rotation(jt, v);
    if (jt.parent < 0) {
      (*positions)[j] = t;
      rot[j] = r;
    } else {
      (*positions)[j] = (*positions)[jt.parent] + rot[jt.parent] * t;
      rot[j] = rot[jt.parent] * r;
    }
  }
}

Positions compute_positions(const Motion& m) {
  Positions out;
  out.num_frames = m.num_frames;
  out.num_joints = m.skeleton.size();
  out.p.resize(static_cast<size_t>(out.num_frames) * out.num_joints);
  std::vector<Eigen::Vector3d> pos;
  std::vector<Eigen::Matrix3d> rot;
  for (int f = 0; f < m.num_frames; ++f) {
    forward_kinematics(m.skeleton, m.frame(f), m.unit_to_metre, &pos, &rot);
    std::copy(pos.begin(), pos.end(), out.p.begin() + static_cast<size_t>(f) * out.num_joints);
  }
  return out;
}

// [SECTION] Joint roles

sim::Status find_joint_roles(const Skeleton& sk, JointRoles* roles, const RoleNames& ov) {
  *roles = JointRoles();
  struct Conv {
    const char* name;
    std::vector<std::string> pelvis, lfoot, rfoot, ltoe, rtoe, lhand, rhand, head;
  };
  static const std::vector<Conv> convs = {
      {"cmu",
       {"Hips"},
       {"LeftFoot"},
       {"RightFoot"},
       {"LeftToeBase"},
       {"RightToeBase"},
       {"LeftHand"},
       {"RightHand"},
       {"Head"}},
      {"bandai-namco",
       {"Hips"},
       {"Foot_L"},
       {"Foot_R"},
       {"Toes_L"},
       {"Toes_R"},
       {"Hand_L"},
       {"Hand_R"},
       {"Head"}},
      {"assimp",
       {"Hips", "pelvis", "Root"},
       {"LeftAnkle", "LeftFoot", "l_ankle", "LFoot"},
       {"RightAnkle", "RightFoot", "r_ankle", "RFoot"},
       {"LeftToes", "LeftToeBase", "LeftToe", "LeftToe_End", "l_toe"},
       {"RightToes", "RightToeBase", "RightToe", "RightToe_End", "r_toe"},
       {"LeftWrist", "LeftHand", "l_wrist", "LHand"},
       {"RightWrist", "RightHand", "r_wrist", "RHand"},
       {"Head", "head"}},
  };
  auto pick = [&](const std::string& o, const std::vector<std::string>& names, int* out,
                  const char* role, bool* used_override) -> sim::Status {
    if (!o.empty()) {
      *out = sk.find_loose(o);
      if (*out < 0)
        return sim::Status::Error("joint role " + std::string(role) + ": no joint named '" + o +
                                  "'");
      *used_override = true;
      return sim::Status::Ok();
    }
    for (const auto& n : names)
      if ((*out = sk.find_loose(n)) >= 0) return sim::Status::Ok();
    return sim::Status::Ok();
  };
  // Score each convention by how many roles it finds; take the best.
  int best_score = -1;
  JointRoles best;
  for (const Conv& c : convs) {
    JointRoles r;
    bool used = false;
    for (auto [o, names, out, role] :
         {std::tuple{&ov.pelvis, &c.pelvis, &r.pelvis, "pelvis"},
          std::tuple{&ov.left_foot, &c.lfoot, &r.left_foot, "left_foot"},
          std::tuple{&ov.right_foot, &c.rfoot, &r.right_foot, "right_foot"},
          std::tuple{&ov.left_toe, &c.ltoe, &r.left_toe, "left_toe"},
          std::tuple{&ov.right_toe, &c.rtoe, &r.right_toe, "right_toe"},
          std::tuple{&ov.left_hand, &c.lhand, &r.left_hand, "left_hand"},
          std::tuple{&ov.right_hand, &c.rhand, &r.right_hand, "right_hand"},
          std::tuple{&ov.head, &c.head, &r.head, "head"}}) {
      if (sim::Status s = pick(*o, *names, out, role, &used); !s) return s;
    }
    int score = 0;
    for (int v : {r.pelvis, r.left_foot, r.right_foot, r.left_toe, r.right_toe, r.left_hand,
                  r.right_hand, r.head})
      score += v >= 0;
    r.convention = used ? std::string(c.name) + "+override" : c.name;
    if (score > best_score) {
      best_score = score;
      best = r;
    }
  }
  // Fallbacks: pelvis = the first joint with children below the root if still missing; toe = the
  // foot's first child (or end site).
  auto first_child = [&](int j) {
    for (int i = j + 1; i < sk.size(); ++i)
      if (sk.joints[i].parent == j) return i;
    return -1;
  };
  if (best.left_toe < 0 && best.left_foot >= 0) best.left_toe = first_child(best.left_foot);
  if (best.right_toe < 0 && best.right_foot >= 0) best.right_toe = first_child(best.right_foot);
  *roles = best;
  std::string missing;
  if (best.pelvis < 0) missing += " pelvis (tried Hips, pelvis, Root)";
  if (best.left_foot < 0) missing += " left_foot (tried LeftFoot, Foot_L, LeftAnkle)";
  if (best.right_foot < 0) missing += " right_foot (tried RightFoot, Foot_R, RightAnkle)";
  if (!missing.empty())
    return sim::Status::Error("skeleton conventions: could not find joint role(s):" + missing +
                              "; name them explicitly (e.g. --pelvis, --left-foot)");
  return sim::Status::Ok();
}

}  // namespace mocap
