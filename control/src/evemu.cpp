// evemu.cpp - evemu-record text (multi-touch protocol B) -> touch recordings. See evemu.h.
//
// [SECTION] line parsing helpers
// [SECTION] header (N:, A:, # comments)
// [SECTION] events and frames
// [SECTION] conversion to screen pixels
#include "control/evemu.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

namespace control {

namespace {

constexpr int kEvSyn = 0x00, kEvAbs = 0x03;
constexpr int kSynReport = 0x00, kSynMtReport = 0x02;
constexpr int kAbsX = 0x00, kAbsY = 0x01;
constexpr int kMtSlot = 0x2f, kMtPosX = 0x35, kMtPosY = 0x36, kMtTrackingId = 0x39;
constexpr int kMaxSlots = 256;                 // more than any device has; bounds memory
constexpr double kMaxAbsValue = 2147483647.0;  // values are 32-bit in the kernel

// [SECTION] line parsing helpers

std::string where(const std::string& src, int line) {
  return (src.empty() ? std::string("<evemu>") : src) + ":" + std::to_string(line) + ": ";
}

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string tok;
  while (in >> tok) out.push_back(tok);
  return out;
}

bool parse_hex(const std::string& s, long* v) {
  if (s.empty() || s.size() > 8) return false;
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(s.c_str(), &end, 16);
  if (errno || end != s.c_str() + s.size() || x < 0) return false;
  *v = x;
  return true;
}

bool parse_int(const std::string& s, long long* v) {
  if (s.empty() || s.size() > 20) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 10);
  if (errno || end != s.c_str() + s.size() || std::fabs(static_cast<double>(x)) > kMaxAbsValue)
    return false;
  *v = x;
  return true;
}

bool parse_seconds(const std::string& s, double* v) {
  if (s.empty() || s.size() > 32) return false;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(s.c_str(), &end);
  if (errno || end != s.c_str() + s.size() || !std::isfinite(x) || x < 0 || x > 1e12) return false;
  *v = x;
  return true;
}

bool starts_with(const std::string& s, const char* p) {
  return s.rfind(p, 0) == 0;
}

// A device name as it goes into the recording's metadata (JSON): valid UTF-8 sequences kept,
// other bytes and control characters replaced by '?', at most 200 bytes, trimmed.
std::string clean_name(const std::string& in) {
  std::string out;
  const size_t n = std::min<size_t>(in.size(), 200);
  for (size_t i = 0; i < n;) {
    const unsigned char c = static_cast<unsigned char>(in[i]);
    const size_t len = c < 0x80           ? 1
                       : (c >> 5) == 0x6  ? 2
                       : (c >> 4) == 0xe  ? 3
                       : (c >> 3) == 0x1e ? 4
                                          : 0;
    bool ok = len > 0 && i + len <= n;
    for (size_t k = 1; ok && k < len; ++k)
      ok = (static_cast<unsigned char>(in[i + k]) & 0xc0) == 0x80;
    if (ok && len == 2) ok = c >= 0xc2;  // no overlong 2-byte forms
    if (ok && len == 3) {
      const unsigned char c1 = static_cast<unsigned char>(in[i + 1]);
      ok = !(c == 0xe0 && c1 < 0xa0) && !(c == 0xed && c1 >= 0xa0);  // overlong, surrogates
    }
    if (ok && len == 4) {
      const unsigned char c1 = static_cast<unsigned char>(in[i + 1]);
      ok = c <= 0xf4 && !(c == 0xf0 && c1 < 0x90) && !(c == 0xf4 && c1 >= 0x90);
    }
    if (!ok) {
      out += '?';
      ++i;
      continue;
    }
    if (len == 1 && (c < 0x20 || c == 0x7f))
      out += '?';
    else
      out.append(in, i, len);
    i += len;
  }
  const auto a = out.find_first_not_of(' '), b = out.find_last_not_of(' ');
  return a == std::string::npos ? std::string() : out.substr(a, b - a + 1);
}

// [SECTION] header (N:, A:, # comments)

struct Axis {
  bool have_range = false;
  double min = 0, max = 0;
  double res = -1;  // < 0: not stated
  int line = 0;
};

struct Header {
  std::string name, comment_name;
  std::map<int, Axis> a_lines, comments;  // by event code
  int last_a_line = 0;
  // `#` header parser state: inside "Event type 3 (EV_ABS)", at "Event code N".
  int comment_type = -1, comment_code = -1;
};

// "#     Event code 53 (ABS_MT_POSITION_X)", "#       Min 0", "# Input device name: "x"".
void read_comment(const std::string& line, int lineno, Header* h) {
  std::string body = line.substr(1);
  const auto tok = split_ws(body);
  if (tok.size() >= 3 && tok[0] == "Event" && tok[1] == "type") {
    h->comment_type = std::atoi(tok[2].c_str());
    h->comment_code = -1;
    return;
  }
  if (tok.size() >= 3 && tok[0] == "Event" && tok[1] == "code") {
    h->comment_code = h->comment_type == kEvAbs ? std::atoi(tok[2].c_str()) : -1;
    return;
  }
  if (tok.size() >= 3 && tok[0] == "Input" && tok[1] == "device" && starts_with(tok[2], "name")) {
    const auto q0 = body.find('"'), q1 = body.rfind('"');
    if (q0 != std::string::npos && q1 > q0) h->comment_name = body.substr(q0 + 1, q1 - q0 - 1);
    return;
  }
  if (h->comment_code < 0 || tok.size() != 2) return;
  long long v = 0;
  if (!parse_int(tok[1], &v)) return;
  Axis& ax = h->comments[h->comment_code];
  if (tok[0] == "Min") {
    ax.min = static_cast<double>(v);
    ax.line = lineno;
  } else if (tok[0] == "Max") {
    ax.max = static_cast<double>(v);
    ax.have_range = true;
    ax.line = lineno;
  } else if (tok[0] == "Resolution") {
    ax.res = static_cast<double>(v);
  }
}

// "A: 35 0 3098 0 0 63" (code hex; min max fuzz flat [resolution] decimal).
Status read_a_line(const std::string& line, const std::string& src, int lineno, Header* h) {
  const auto tok = split_ws(line.substr(2));
  long code = 0;
  if (tok.size() < 3 || !parse_hex(tok[0], &code))
    return Status::Error(where(src, lineno) +
                         "expected an axis line \"A: CODE MIN MAX FUZZ FLAT [RESOLUTION]\" "
                         "(code in hex)");
  long long vals[5] = {0, 0, 0, 0, -1};
  for (size_t i = 1; i < tok.size() && i <= 5; ++i)
    if (!parse_int(tok[i], &vals[i - 1]))
      return Status::Error(where(src, lineno) + "axis " + tok[0] + ": \"" + tok[i] +
                           "\" is not an integer");
  Axis ax;
  ax.have_range = true;
  ax.min = static_cast<double>(vals[0]);
  ax.max = static_cast<double>(vals[1]);
  ax.res = tok.size() >= 6 ? static_cast<double>(vals[4]) : -1;
  ax.line = lineno;
  if ((code == kMtPosX || code == kMtPosY) && !(ax.max > ax.min))
    return Status::Error(where(src, lineno) + "axis " + tok[0] + ": max " +
                         std::to_string(vals[1]) + " must be greater than min " +
                         std::to_string(vals[0]));
  if (ax.res < -1) ax.res = -1;
  h->a_lines[static_cast<int>(code)] = ax;
  h->last_a_line = lineno;
  return Status::Ok();
}

// The range and resolution of an axis: A: line first, then the # header, then the
// single-touch axis (ABS_X / ABS_Y) of the same device.
Axis resolve_axis(const Header& h, int mt_code, int st_code) {
  Axis out;
  for (int code : {mt_code, st_code}) {
    auto a = h.a_lines.find(code);
    auto c = h.comments.find(code);
    if (!out.have_range) {
      if (a != h.a_lines.end() && a->second.have_range)
        out = a->second;
      else if (c != h.comments.end() && c->second.have_range && c->second.max > c->second.min)
        out = c->second;
    }
    if (out.have_range && out.res < 0) {
      if (a != h.a_lines.end() && a->second.res >= 0)
        out.res = a->second.res;
      else if (c != h.comments.end() && c->second.res >= 0)
        out.res = c->second.res;
    }
    if (out.have_range) break;
  }
  return out;
}

// [SECTION] events and frames

struct Slot {
  long long tracking_id = -1;  // current tracking id of the slot (-1 = no finger)
  bool has_x = false, has_y = false;
  double x = 0, y = 0;       // device units
  bool down = false;         // a Down was emitted for the current touch
  std::int64_t finger = -1;  // output finger id of the emitted touch
};

struct RawEvent {
  TouchType type;
  std::int64_t finger;
  double t;
  double x, y;  // device units
};

}  // namespace

bool looks_like_evemu(const std::string& text) {
  // Lines are read in place: a copy of the text would double a large file's footprint.
  const std::string_view all(text);
  std::size_t pos = 0;
  for (int n = 0; pos < all.size() && n < 4096; ++n) {
    const std::size_t nl = std::min(all.find('\n', pos), all.size());
    std::string_view line = all.substr(pos, nl - pos);
    pos = nl + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto p = line.find_first_not_of(" \t");
    if (p == std::string_view::npos) continue;
    if (line.starts_with("# EVEMU") || line.starts_with("E: ") || line.starts_with("A: ") ||
        line.starts_with("N: "))
      return true;
    if (line[p] == '#') continue;
    return false;
  }
  return false;
}

Status parse_evemu(const std::string& text, const std::string& source_name, Recording* out,
                   const EvemuOptions& opts, EvemuInfo* info, std::vector<std::string>* warnings) {
  const std::string src = source_name.empty() ? "<evemu>" : source_name;
  if (!(opts.screen_dpi >= 1 && opts.screen_dpi <= 2000))
    return Status::Error(src + ": screen DPI must be in [1, 2000], got " +
                         std::to_string(opts.screen_dpi));
  if (!(opts.device_width_mm >= 1 && opts.device_width_mm <= 5000))
    return Status::Error(src + ": device width must be in [1, 5000] mm, got " +
                         std::to_string(opts.device_width_mm));
  if (!(opts.crowd_spread > 0) || !std::isfinite(opts.crowd_spread) || !(opts.world_per_px > 0) ||
      !std::isfinite(opts.world_per_px))
    return Status::Error(src + ": crowd spread and world scale must be finite and > 0");

  Header h;
  std::vector<Slot> slots(1);
  int slot = 0;
  std::vector<RawEvent> raw;
  std::int64_t next_finger = 0;
  bool have_t0 = false, pending = false, any_pos = false, any_tracking = false;
  double t0 = 0, last_t = 0;
  int lineno = 0, frames = 0, ignored = 0, backwards = 0, first_e_line = 0;
  int max_slot = kMaxSlots - 1;
  double obs_max_x = 0, obs_max_y = 0;

  auto emit_frame = [&](double t) {
    for (Slot& s : slots) {
      if (s.down && s.tracking_id < 0) {
        raw.push_back({TouchType::Up, s.finger, t, s.x, s.y});
        s.down = false;
      }
      if (s.tracking_id >= 0 && !s.down && s.has_x && s.has_y) {
        s.finger = next_finger++;
        s.down = true;
        raw.push_back({TouchType::Down, s.finger, t, s.x, s.y});
      } else if (s.down) {
        raw.push_back({TouchType::Move, s.finger, t, s.x, s.y});
      }
    }
  };

  // One coordinate of a slot's position: the value, its "seen" flag, the largest seen.
  auto set_position = [&](double* coord, bool* has, double* obs_max, long long value) {
    *coord = static_cast<double>(value);
    *has = true;
    *obs_max = std::max(*obs_max, *coord);
    any_pos = true;
    pending = true;
  };

  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (!have_t0) read_comment(line, lineno, &h);
      continue;
    }
    if (starts_with(line, "N:")) {
      auto p = line.find_first_not_of(" \t", 2);
      if (p != std::string::npos && h.name.empty()) h.name = line.substr(p);
      continue;
    }
    if (starts_with(line, "A:")) {
      if (Status s = read_a_line(line, src, lineno, &h); !s) return s;
      continue;
    }
    if (!starts_with(line, "E:")) continue;  // I:, P:, B: and anything else: not needed
    std::string body = line.substr(2);
    if (auto c = body.find('#'); c != std::string::npos) body.resize(c);
    const auto tok = split_ws(body);
    double sec = 0;
    long type = 0, code = 0;
    long long value = 0;
    if (tok.size() != 4 || !parse_seconds(tok[0], &sec) || !parse_hex(tok[1], &type) ||
        !parse_hex(tok[2], &code) || !parse_int(tok[3], &value))
      return Status::Error(where(src, lineno) +
                           "expected an event line \"E: SECONDS TYPE CODE VALUE\" (seconds >= 0, "
                           "type and code in hex, value a decimal integer)");
    if (!have_t0) {
      have_t0 = true;
      t0 = sec;
      first_e_line = lineno;
      if (auto a = h.a_lines.find(kMtSlot); a != h.a_lines.end())
        max_slot = static_cast<int>(std::clamp(a->second.max, 0.0, kMaxSlots - 1.0));
    }
    double t = sec - t0;
    if (t < last_t) {
      ++backwards;
      t = last_t;
    }
    last_t = t;
    if (type == kEvSyn) {
      if (code == kSynMtReport)
        return Status::Error(where(src, lineno) +
                             "SYN_MT_REPORT: a multi-touch protocol A recording (no slots); only "
                             "protocol B (ABS_MT_SLOT + ABS_MT_TRACKING_ID) is supported");
      if (code == kSynReport) {
        emit_frame(t);
        ++frames;
        pending = false;
      } else {
        ++ignored;
      }
      continue;
    }
    if (type != kEvAbs) {
      ++ignored;
      continue;
    }
    switch (code) {
      case kMtSlot:
        if (value < 0 || value > max_slot)
          return Status::Error(where(src, lineno) + "ABS_MT_SLOT " + std::to_string(value) +
                               " is outside the device's slots [0, " + std::to_string(max_slot) +
                               "]");
        slot = static_cast<int>(value);
        if (slot >= static_cast<int>(slots.size())) slots.resize(slot + 1);
        break;
      case kMtTrackingId: {
        Slot& s = slots[slot];
        const long long id = value < 0 ? -1 : value;
        if (id >= 0) {
          any_tracking = true;
          // A new id on a slot whose touch is still down: that touch ended (the slot was
          // reused within one frame); Up now, the new touch goes Down at the SYN_REPORT.
          if (s.down && id != s.tracking_id) {
            raw.push_back({TouchType::Up, s.finger, t, s.x, s.y});
            s.down = false;
          }
        }
        s.tracking_id = id;
        pending = true;
        break;
      }
      case kMtPosX:
        set_position(&slots[slot].x, &slots[slot].has_x, &obs_max_x, value);
        break;
      case kMtPosY:
        set_position(&slots[slot].y, &slots[slot].has_y, &obs_max_y, value);
        break;
      default:
        ++ignored;
    }
  }

  // The file must be a protocol-B multi-touch recording with positions.
  const bool declares_axes = !h.a_lines.empty() || !h.comments.empty();
  const bool declares_pos = h.a_lines.count(kMtPosX) || h.a_lines.count(kMtPosY) ||
                            h.comments.count(kMtPosX) || h.comments.count(kMtPosY);
  if (!have_t0)
    return Status::Error(where(src, lineno) +
                         "no event lines (\"E: ...\"): not an evemu "
                         "recording, or an empty one");
  if (!any_pos) {
    if (declares_axes && !declares_pos)
      return Status::Error(where(src, h.last_a_line ? h.last_a_line : first_e_line) +
                           "the device has no ABS_MT_POSITION_X/Y axes (codes 0x35/0x36): not a "
                           "multi-touch device");
    return Status::Error(where(src, lineno) +
                         "no ABS_MT_POSITION_X/Y (0x35/0x36) events in the recording");
  }
  if (!any_tracking)
    return Status::Error(where(src, lineno) +
                         "no ABS_MT_TRACKING_ID (0x39) events: fingers never touch down "
                         "(protocol B needs tracking ids)");
  if (pending) {
    if (warnings)
      warnings->push_back(src + ": events after the last SYN_REPORT ignored (an unfinished frame)");
  }
  int still_down = 0;
  for (Slot& s : slots)
    if (s.down) {
      raw.push_back({TouchType::Up, s.finger, last_t, s.x, s.y});
      s.down = false;
      ++still_down;
    }
  if (still_down && warnings)
    warnings->push_back(src + ": " + std::to_string(still_down) +
                        " fingers still down at the end (lifted at the last event time)");
  if (backwards && warnings)
    warnings->push_back(src + ": " + std::to_string(backwards) +
                        " events go back in time (clamped)");
  if (raw.empty())
    return Status::Error(where(src, lineno) +
                         "no finger both has a tracking id and a position at a SYN_REPORT");

  // [SECTION] conversion to screen pixels

  auto fallback = [&](double observed, const char* axis) {
    double m = 1;
    while (m < observed && m < kMaxAbsValue) m = m * 2 + 1;  // 2^k - 1
    if (warnings)
      warnings->push_back(src + ": no range for " + axis +
                          " (no A: line or # header): assumed [0, " +
                          std::to_string(static_cast<long long>(m)) +
                          "], the observed maximum rounded up to 2^k - 1");
    Axis a;
    a.have_range = true;
    a.min = 0;
    a.max = m;
    return a;
  };
  Axis ax = resolve_axis(h, kMtPosX, kAbsX), ay = resolve_axis(h, kMtPosY, kAbsY);
  const bool declared = ax.have_range && ay.have_range;
  if (!ax.have_range) ax = fallback(obs_max_x, "ABS_MT_POSITION_X");
  if (!ay.have_range) ay = fallback(obs_max_y, "ABS_MT_POSITION_Y");
  const double rx = ax.res > 0 ? ax.res : 0, ry = ay.res > 0 ? ay.res : 0;
  // Units per millimetre: the resolution; an axis without one takes the other's, and with
  // neither the x range spans the stated device width.
  double upmm_x = rx > 0 ? rx : (ry > 0 ? ry : (ax.max - ax.min) / opts.device_width_mm);
  double upmm_y = ry > 0 ? ry : upmm_x;
  if (!(upmm_x > 0)) upmm_x = 1;
  if (!(upmm_y > 0)) upmm_y = 1;
  const double px_per_mm = opts.screen_dpi / 25.4;
  const double sx = px_per_mm / upmm_x, sy = px_per_mm / upmm_y;

  Recording rec;
  RecordingMeta& m = rec.meta;
  m.source = "evemu";
  const std::string name = clean_name(!h.name.empty() ? h.name : h.comment_name);
  m.designer = name.empty() ? "evemu" : "evemu:" + name;
  m.screen_w = std::max((ax.max - ax.min) * sx, 1.0);
  m.screen_h = std::max((ay.max - ay.min) * sy, 1.0);
  m.screen_dpi = opts.screen_dpi;
  m.world_per_px = opts.world_per_px;
  m.world_origin = {0, 0};
  rec.events.reserve(raw.size());
  for (const RawEvent& r : raw)
    rec.events.push_back({r.type, r.finger, r.t, (r.x - ax.min) * sx, (r.y - ay.min) * sy});
  // The crowd: centred on the touch-down positions of the gesture's first 0.1 s.
  double cx = 0, cy = 0, t_first = -1;
  int n = 0;
  for (const TouchEvent& e : rec.events) {
    if (e.type != TouchType::Down) continue;
    if (t_first < 0) t_first = e.t;
    if (e.t > t_first + 0.1) break;
    cx += e.x;
    cy += e.y;
    ++n;
  }
  if (n > 0) m.crowd.centroid = screen_to_world(m, cx / n, cy / n);
  m.crowd.spread = opts.crowd_spread;

  if (info) {
    *info = EvemuInfo();
    info->device_name = name;
    info->x_min = ax.min;
    info->x_max = ax.max;
    info->y_min = ay.min;
    info->y_max = ay.max;
    info->x_res = rx;
    info->y_res = ry;
    info->range_declared = declared;
    info->px_per_unit_x = sx;
    info->px_per_unit_y = sy;
    info->frames = frames;
    info->fingers = static_cast<int>(next_finger);
    info->ignored_events = ignored;
  }
  *out = std::move(rec);
  return Status::Ok();
}

Status load_evemu(const std::string& path, Recording* out, const EvemuOptions& opts,
                  EvemuInfo* info, std::vector<std::string>* warnings) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_evemu(ss.str(), path, out, opts, info, warnings);
}

}  // namespace control
