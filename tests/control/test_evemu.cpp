// test_evemu.cpp - the evemu-record loader (multi-touch protocol B) on small generated files,
// one per branch of the format, and on every real recording of the real-hands set.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control/evemu.h"
#include "control/mmg.h"
#include "real_data.h"

using namespace control;
namespace fs = std::filesystem;

namespace {

// Small evemu text builder: E: lines with hex type/code and decimal value.
struct Ev {
  std::ostringstream s;
  Ev& e(double t, int type, int code, long long v, const char* comment = nullptr) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "E: %.6f %04x %04x %lld", t, type, code, v);
    s << buf;
    if (comment) s << "\t# " << comment;
    s << "\n";
    return *this;
  }
  Ev& slot(double t, int n) { return e(t, 3, 0x2f, n); }
  Ev& id(double t, long long n) { return e(t, 3, 0x39, n); }
  Ev& x(double t, int v) { return e(t, 3, 0x35, v); }
  Ev& y(double t, int v) { return e(t, 3, 0x36, v); }
  Ev& syn(double t) { return e(t, 0, 0, 0, "------------ SYN_REPORT (0) ----------"); }
  std::string str() const { return s.str(); }
};

const char* kALines =
    "# EVEMU 1.3\n"
    "N: Test Touchscreen\n"
    "I: 0018 0000 0000 0000\n"
    "A: 2f 0 9 0 0 0\n"
    "A: 35 0 999 0 0 10\n"
    "A: 36 0 499 0 0 10\n"
    "A: 39 0 65535 0 0 0\n";

// One finger down at (100, 200), moved to (300, 200), lifted.
std::string one_drag(double t0 = 0) {
  Ev ev;
  ev.id(t0, 5).x(t0, 100).y(t0, 200).e(t0, 1, 0x14a, 1, "BTN_TOUCH").syn(t0);
  ev.x(t0 + 0.02, 200).syn(t0 + 0.02);
  ev.x(t0 + 0.04, 300).e(t0 + 0.04, 3, 0x30, 7, "TOUCH_MAJOR ignored").syn(t0 + 0.04);
  ev.id(t0 + 0.06, -1).syn(t0 + 0.06);
  return ev.str();
}

int count(const Recording& r, TouchType t) {
  int n = 0;
  for (const auto& e : r.events) n += e.type == t;
  return n;
}

}  // namespace

TEST_CASE("evemu: A: lines give range and resolution, units/mm -> pixels at the stated DPI",
          "[evemu]") {
  Recording r;
  EvemuInfo info;
  std::vector<std::string> warnings;
  REQUIRE(parse_evemu(std::string(kALines) + one_drag(), "a.events", &r, EvemuOptions(), &info,
                      &warnings));
  CHECK(warnings.empty());
  CHECK(r.meta.source == "evemu");
  CHECK(r.meta.designer == "evemu:Test Touchscreen");
  CHECK(info.device_name == "Test Touchscreen");
  CHECK(info.range_declared);
  CHECK(info.x_res == 10);
  // 10 units/mm, 96 dpi: 1 unit = 0.1 mm = 96 / 254 px.
  const double k = 96.0 / 254.0;
  CHECK(info.px_per_unit_x == Approx(k));
  CHECK(r.meta.screen_w == Approx(999 * k));
  CHECK(r.meta.screen_h == Approx(499 * k));
  REQUIRE(r.events.size() == 4);  // down, move, move, up
  CHECK(r.events[0].type == TouchType::Down);
  CHECK(r.events[0].x == Approx(100 * k));
  CHECK(r.events[0].y == Approx(200 * k));
  CHECK(r.events[2].x == Approx(300 * k));
  CHECK(r.events[3].type == TouchType::Up);
  CHECK(r.events[3].t == Approx(0.06));
  CHECK(info.frames == 4);
  CHECK(info.ignored_events == 2);  // BTN_TOUCH, TOUCH_MAJOR
  // The crowd sits at the touch-down point (y flipped into the world).
  Vec2 c = world_to_screen(r.meta, r.meta.crowd.centroid);
  CHECK(c.x == Approx(100 * k));
  CHECK(c.y == Approx(200 * k));
  CHECK(r.meta.crowd.spread == 2.5);
  // Twice the DPI, twice the pixels.
  EvemuOptions o2;
  o2.screen_dpi = 192;
  Recording r2;
  REQUIRE(parse_evemu(std::string(kALines) + one_drag(), "a.events", &r2, o2));
  CHECK(r2.events[2].x == Approx(2 * r.events[2].x));
}

TEST_CASE(
    "evemu: the # header gives ranges when there are no A: lines, no resolution -> "
    "the device width",
    "[evemu]") {
  const std::string header =
      "# EVEMU 1.3\n"
      "# Input device name: \"Header Screen\"\n"
      "#   Event type 3 (EV_ABS)\n"
      "#     Event code 53 (ABS_MT_POSITION_X)\n"
      "#       Value        0\n"
      "#       Min          0\n"
      "#       Max        799\n"
      "#       Fuzz         0\n"
      "#       Flat         0\n"
      "#       Resolution   0\n"
      "#     Event code 54 (ABS_MT_POSITION_Y)\n"
      "#       Value        0\n"
      "#       Min          0\n"
      "#       Max        479\n"
      "#       Resolution   0\n";
  EvemuOptions o;
  o.device_width_mm = 200;
  Recording r;
  EvemuInfo info;
  std::vector<std::string> warnings;
  REQUIRE(parse_evemu(header + one_drag(), "h.events", &r, o, &info, &warnings));
  CHECK(warnings.empty());
  CHECK(info.range_declared);
  CHECK(info.device_name == "Header Screen");
  CHECK(info.x_max == 799);
  CHECK(info.y_max == 479);
  // 799 units over 200 mm; y in the same units per mm.
  const double k = (96 / 25.4) / (799.0 / 200.0);
  CHECK(info.px_per_unit_x == Approx(k));
  CHECK(info.px_per_unit_y == Approx(k));
  CHECK(r.meta.screen_w == Approx(200 * 96 / 25.4));
  // A: lines without a resolution column take the # header's resolution.
  const std::string mixed = header + "A: 35 0 799 0 0\nA: 36 0 479 0 0\n";
  std::string with_res = mixed;
  for (size_t p = 0; (p = with_res.find("Resolution   0", p)) != std::string::npos;)
    with_res.replace(p, 14, "Resolution   4");
  REQUIRE(parse_evemu(with_res + one_drag(), "m.events", &r, o, &info));
  CHECK(info.x_res == 4);
  CHECK(info.px_per_unit_x == Approx(96 / 25.4 / 4));
}

TEST_CASE(
    "evemu: no header at all - absolute times made relative, range from the observed "
    "maximum (2^k - 1) with a warning",
    "[evemu]") {
  Recording r;
  EvemuInfo info;
  std::vector<std::string> warnings;
  REQUIRE(parse_evemu(one_drag(1338280591.5), "bare.events", &r, EvemuOptions(), &info, &warnings));
  CHECK_FALSE(info.range_declared);
  CHECK(info.x_max == 511);  // observed 300 -> 511
  CHECK(info.y_max == 255);  // observed 200 -> 255
  REQUIRE(warnings.size() == 2);
  CHECK(warnings[0].find("2^k - 1") != std::string::npos);
  CHECK(r.meta.designer == "evemu");
  CHECK(r.events.front().t == 0);
  CHECK(r.events.back().t == Approx(0.06).margin(1e-6));
  CHECK(r.meta.screen_w == Approx(250 * 96 / 25.4));  // the default device width
}

TEST_CASE("evemu: protocol A and files without positions are errors naming file and line",
          "[evemu]") {
  Recording r;
  Ev a;
  a.x(0, 10).y(0, 10).e(0, 0, 2, 0, "SYN_MT_REPORT").syn(0);
  Status s = parse_evemu(std::string(kALines) + a.str(), "protoA.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("protoA.events:10:") != std::string::npos);
  CHECK(s.message().find("protocol A") != std::string::npos);

  // A device whose axes are not multi-touch positions.
  const std::string keys = "N: Keyboard\nA: 00 0 100 0 0 0\nA: 01 0 100 0 0 0\n";
  Ev k;
  k.e(0, 1, 30, 1).syn(0).e(0.1, 1, 30, 0).syn(0.1);
  s = parse_evemu(keys + k.str(), "keys.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("keys.events:3:") != std::string::npos);
  CHECK(s.message().find("ABS_MT_POSITION") != std::string::npos);

  // Positions declared, none recorded.
  Ev none;
  none.id(0, 1).syn(0).id(0.1, -1).syn(0.1);
  s = parse_evemu(std::string(kALines) + none.str(), "empty.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("empty.events:") != std::string::npos);
  CHECK(s.message().find("no ABS_MT_POSITION") != std::string::npos);

  // Malformed lines.
  s = parse_evemu(std::string(kALines) + "E: 0.1 0003 zz 5\n", "bad.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("bad.events:8:") != std::string::npos);
  s = parse_evemu("A: 35 0 0 0 0 0\n" + one_drag(), "range.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("range.events:1:") != std::string::npos);
  // Slot beyond the declared slots.
  Ev big;
  big.slot(0, 12).id(0, 1).x(0, 1).y(0, 1).syn(0);
  s = parse_evemu(std::string(kALines) + big.str(), "slot.events", &r);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("slot.events:8:") != std::string::npos);
  // A device name that is not UTF-8 (or holds control characters) is cleaned, so the
  // recording still serialises as JSON.
  Recording named;
  REQUIRE(parse_evemu("N: Bad\xff\xfeName\x01 \xc3\xa9\n" + one_drag(), "name.events", &named));
  CHECK(named.meta.designer == "evemu:Bad??Name? \xc3\xa9");
  Recording back;
  CHECK(parse_recording(recording_to_jsonl(named), "rt", &back));
  // Not evemu at all.
  s = parse_evemu("hello\n", "x.events", &r);
  REQUIRE_FALSE(s);
  // Bad conversion parameters.
  EvemuOptions bad;
  bad.screen_dpi = 0;
  CHECK_FALSE(parse_evemu(std::string(kALines) + one_drag(), "a.events", &r, bad));
}

TEST_CASE("evemu: a finger lifts and lands again (new tracking id) as Up then Down", "[evemu]") {
  Ev ev;
  ev.id(0, 1).x(0, 10).y(0, 10).syn(0);
  ev.id(0.1, -1).syn(0.1);
  ev.id(0.3, 2).x(0.3, 50).syn(0.3);  // lands again; y unchanged: the slot keeps it
  ev.x(0.35, 60).syn(0.35);
  // The same slot switches straight to a third touch in one frame (no -1 in between).
  ev.id(0.4, 3).x(0.4, 90).y(0.4, 90).syn(0.4);
  ev.id(0.5, -1).syn(0.5);
  Recording r;
  std::vector<std::string> warnings;
  REQUIRE(parse_evemu(std::string(kALines) + ev.str(), "lift.events", &r, EvemuOptions(), nullptr,
                      &warnings));
  CHECK(warnings.empty());
  CHECK(count(r, TouchType::Down) == 3);
  CHECK(count(r, TouchType::Up) == 3);
  // Every touch gets its own finger id; the re-landed one keeps the slot's y.
  std::vector<std::int64_t> ids;
  for (const auto& e : r.events)
    if (e.type == TouchType::Down) ids.push_back(e.finger);
  CHECK(ids == std::vector<std::int64_t>{0, 1, 2});
  const double k = 96.0 / 254.0;
  for (const auto& e : r.events)
    if (e.type == TouchType::Down && e.finger == 1) {
      CHECK(e.t == Approx(0.3));
      CHECK(e.x == Approx(50 * k));
      CHECK(e.y == Approx(10 * k));
    }
  // Touch 1 ends (Up) before touch 2 goes down at the same time.
  for (size_t i = 0; i + 1 < r.events.size(); ++i)
    if (r.events[i + 1].type == TouchType::Down && r.events[i + 1].finger == 2) {
      CHECK(r.events[i].type == TouchType::Up);
      CHECK(r.events[i].finger == 1);
    }
  Gesture g;
  REQUIRE(recording_to_gesture(r, &g));
  CHECK(g.tracks.size() == 3);
}

TEST_CASE("evemu: slot switching - two fingers, frames report every finger down", "[evemu]") {
  Ev ev;
  ev.slot(0, 0).id(0, 7).x(0, 100).y(0, 100);
  ev.slot(0, 1).id(0, 8).x(0, 400).y(0, 100).syn(0);
  ev.slot(0.02, 0).x(0.02, 90).slot(0.02, 1).x(0.02, 410).syn(0.02);  // apart
  ev.slot(0.04, 1).x(0.04, 420).syn(0.04);                            // only slot 1 moves
  ev.slot(0.06, 0).id(0.06, -1).syn(0.06);                            // slot 0 lifts
  ev.slot(0.08, 1).x(0.08, 430).syn(0.08);
  ev.id(0.1, -1).syn(0.1);  // still slot 1
  Recording r;
  REQUIRE(parse_evemu(std::string(kALines) + ev.str(), "two.events", &r));
  CHECK(count(r, TouchType::Down) == 2);
  CHECK(count(r, TouchType::Up) == 2);
  // Frame 0.04: both fingers reported (the state of all slots), finger 0 unchanged at 90.
  const double k = 96.0 / 254.0;
  int at04 = 0;
  for (const auto& e : r.events)
    if (std::abs(e.t - 0.04) < 1e-9) {
      ++at04;
      CHECK(e.type == TouchType::Move);
      CHECK(e.x == Approx((e.finger == 0 ? 90 : 420) * k));
    }
  CHECK(at04 == 2);
  // After slot 0 lifted only finger 1 moves.
  for (const auto& e : r.events)
    if (e.t > 0.07 && e.type == TouchType::Move) CHECK(e.finger == 1);
  Gesture g;
  REQUIRE(recording_to_gesture(r, &g));
  REQUIRE(g.tracks.size() == 2);
  // The crowd is centred between the two touch-down points.
  Vec2 c = world_to_screen(r.meta, r.meta.crowd.centroid);
  CHECK(c.x == Approx(250 * k));
}

TEST_CASE("evemu: trailing comments, CRLF, unfinished frame and fingers left down", "[evemu]") {
  std::string text = std::string(kALines) +
                     "E: 0.000001 0003 0039 0006\t# EV_ABS / ABS_MT_TRACKING_ID   6\r\n"
                     "E: 0.000001 0003 0035 0361\t# EV_ABS / ABS_MT_POSITION_X    361\r\n"
                     "E: 0.000001 0003 0036 0379\t# EV_ABS / ABS_MT_POSITION_Y    379\r\n"
                     "E: 0.000001 0000 0000 0000\t# ------------ SYN_REPORT (0) ---------- +0ms\r\n"
                     "E: 0.081454 0003 0036 0368\t# EV_ABS / ABS_MT_POSITION_Y    368\r\n";
  Recording r;
  std::vector<std::string> warnings;
  REQUIRE(parse_evemu(text, "c.events", &r, EvemuOptions(), nullptr, &warnings));
  REQUIRE(r.events.size() == 2);  // down, then the synthetic up at the end
  CHECK(r.events[1].type == TouchType::Up);
  CHECK(warnings.size() == 2);  // unfinished frame, finger still down
}

TEST_CASE("evemu: load_any_recording accepts .events files by name and by content", "[evemu]") {
  fs::path dir = fs::temp_directory_path() / ("crowdctl_evemu_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string text = std::string(kALines) + one_drag();
  for (const char* name : {"g.events", "g.txt"}) {
    std::ofstream(dir / name) << text;
    Recording r;
    std::string label = "x";
    REQUIRE(load_any_recording((dir / name).string(), &r, &label));
    CHECK(r.meta.source == "evemu");
    CHECK(label.empty());
    CHECK(r.events.size() == 4);
  }
  EvemuOptions o;
  o.screen_dpi = 48;
  Recording r;
  REQUIRE(load_any_recording((dir / "g.events").string(), &r, nullptr, o));
  CHECK(r.meta.screen_dpi == 48);
  fs::remove_all(dir);
}

TEST_CASE("evemu: every real-hands recording loads into a gesture", "[evemu][real]") {
  REQUIRE_REAL_DATA(data);
  fs::path dir = fs::path(data) / "touch" / "real_hands";
  REQUIRE_REAL_FILE(dir);
  int files = 0, no_header = 0;
  for (const auto& it : fs::recursive_directory_iterator(dir)) {
    if (!it.is_regular_file() || it.path().extension() != ".events") continue;
    ++files;
    Recording r;
    EvemuInfo info;
    std::vector<std::string> warnings;
    Status s = load_evemu(it.path().string(), &r, EvemuOptions(), &info, &warnings);
    INFO(it.path().string() << ": " << s.message());
    REQUIRE(s);
    CHECK(info.fingers >= 1);
    CHECK(r.meta.screen_w > 50);
    CHECK(r.meta.screen_w < 5000);
    no_header += !info.range_declared;
    for (const auto& e : r.events) {
      REQUIRE(std::isfinite(e.x));
      REQUIRE(std::isfinite(e.y));
      CHECK(e.t >= 0);
      CHECK(e.t < 60);  // absolute timestamps were made relative
    }
    Gesture g;
    CHECK(recording_to_gesture(r, &g));
  }
  CHECK(files == 58);
  CHECK(no_header == 10);  // ELAN, QUANTA, 8 Wacom Bamboo files: bare E: lines
}
