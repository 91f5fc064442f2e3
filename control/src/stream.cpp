// stream.cpp - TouchStream: raw touch events -> gestures (per-finger tracks in the crowd frame).
//
// [SECTION] mapping
// [SECTION] TouchStream
// [SECTION] recordings -> gestures
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "control/touch.h"
#include "param_check.h"

namespace control {

// [SECTION] mapping

Vec2 screen_to_world(const RecordingMeta& meta, double px, double py) {
  return {meta.world_origin.x + px * meta.world_per_px,
          meta.world_origin.y - py * meta.world_per_px};
}

Vec2 world_to_screen(const RecordingMeta& meta, Vec2 w) {
  const double s = meta.world_per_px != 0 ? meta.world_per_px : 1.0;
  return {(w.x - meta.world_origin.x) / s, (meta.world_origin.y - w.y) / s};
}

// [SECTION] TouchStream

Status validate(const TouchStreamParams& p) {
  return detail::ParamCheck("TouchStreamParams")
      .at_least("grace", p.grace, 0, "[>= 0] s")
      .in("max_points_per_track", p.max_points_per_track, 16, 1e6, "[16, 1e6]")
      .in("max_active_fingers", p.max_active_fingers, 1, 64, "[1, 64]")
      .in("max_tracks", p.max_tracks, 1, 1024, "[1, 1024]")
      .status();
}

TouchStream::TouchStream(ScreenToWorld to_world, const sim::CrowdFrame& crowd,
                         const TouchStreamParams& params)
    : to_world_(std::move(to_world)), crowd_(crowd), gesture_crowd_(crowd), params_(params) {
  assert(to_world_ && "TouchStream needs a screen->world mapping (e.g. screen_to_world of a meta)");
  assert(validate(params_).ok() && "TouchStream: TouchStreamParams out of range (see validate())");
  if (!(crowd_.spread > 0) || !std::isfinite(crowd_.spread)) crowd_.spread = 1;
}

int TouchStream::fingers_down() const {
  return static_cast<int>(live_.size());
}

void TouchStream::start(double t) {
  active_ = true;
  t0_ = t;
  all_up_t_ = -1;
  gesture_crowd_ = crowd_;
  if (!(gesture_crowd_.spread > 0) || !std::isfinite(gesture_crowd_.spread))
    gesture_crowd_.spread = 1;
  cur_ = Gesture();
  // Screen scale: world metres per pixel from the caller's mapping (linear), so the gesture
  // can be read in pixels and millimetres as well as in crowd units.
  if (to_world_) {
    const Vec2 a = to_world_(0, 0), b = to_world_(100, 0);
    const double wpp = length(b - a) / 100;
    if (wpp > 0 && std::isfinite(wpp)) cur_.px_per_local = gesture_crowd_.spread / wpp;
  }
  cur_.px_per_mm = dpi_ / 25.4;
  min_dt_.clear();
  live_.clear();
}

void TouchStream::end_gesture() {
  if (!active_) return;
  cur_.finished = true;
  double end = 0;
  for (const FingerTrack& tr : cur_.tracks)
    if (!tr.t.empty()) end = std::max(end, tr.t.back());
  cur_.duration = end;
  // A gesture whose every sample was dropped holds no track worth keeping; drop empty tracks.
  cur_.tracks.erase(std::remove_if(cur_.tracks.begin(), cur_.tracks.end(),
                                   [](const FingerTrack& tr) { return tr.t.empty(); }),
                    cur_.tracks.end());
  for (size_t i = 0; i < cur_.tracks.size(); ++i) cur_.tracks[i].slot = static_cast<int>(i);
  if (!cur_.tracks.empty() || cur_.dropped_samples > 0) done_.push_back(std::move(cur_));
  cur_ = Gesture();
  active_ = false;
  live_.clear();
  min_dt_.clear();
  all_up_t_ = -1;
}

int TouchStream::open_track(std::int64_t finger, double t) {
  (void)t;
  if (static_cast<int>(live_.size()) >= params_.max_active_fingers ||
      static_cast<int>(cur_.tracks.size()) >= params_.max_tracks)
    return -1;
  FingerTrack tr;
  tr.slot = static_cast<int>(cur_.tracks.size());
  cur_.tracks.push_back(std::move(tr));
  min_dt_.push_back(0);
  live_.push_back({finger, static_cast<int>(cur_.tracks.size()) - 1});
  return static_cast<int>(cur_.tracks.size()) - 1;
}

// Appends a sample; keeps at most max_points_per_track per track by merging uniformly in
// time: when full, the spacing doubles (or becomes span / (M/2)) and the track is thinned
// greedily to that spacing; later samples closer than the spacing to the previous kept
// sample replace the last one, so the newest position is always current.
void TouchStream::add_point(int track, double t, Vec2 local) {
  FingerTrack& tr = cur_.tracks[track];
  double& min_dt = min_dt_[track];
  if (!tr.t.empty() && tr.t.back() == t && tr.p.back() == local) return;  // duplicate point
  if (tr.t.size() >= 2 && min_dt > 0 && t - tr.t[tr.t.size() - 2] < min_dt) {
    tr.t.back() = t;
    tr.p.back() = local;
    return;
  }
  tr.t.push_back(t);
  tr.p.push_back(local);
  const size_t cap = static_cast<size_t>(params_.max_points_per_track);
  if (tr.t.size() <= cap) return;
  const double span = tr.t.back() - tr.t.front();
  min_dt = std::max(2 * min_dt, span / (static_cast<double>(cap) / 2));
  if (!(min_dt > 0)) {
    // All samples at one instant (dt = 0 stream): keep the first and the newest.
    tr.t = {tr.t.front(), tr.t.back()};
    tr.p = {tr.p.front(), tr.p.back()};
    return;
  }
  std::vector<double> nt;
  std::vector<Vec2> np;
  nt.reserve(cap / 2 + 2);
  np.reserve(cap / 2 + 2);
  for (size_t i = 0; i < tr.t.size(); ++i) {
    const bool last = i + 1 == tr.t.size();
    if (nt.empty() || tr.t[i] - nt.back() >= min_dt || last) {
      if (last && !nt.empty() && nt.size() >= 2 && tr.t[i] - nt.back() < min_dt) {
        nt.back() = tr.t[i];
        np.back() = tr.p[i];
      } else {
        nt.push_back(tr.t[i]);
        np.push_back(tr.p[i]);
      }
    }
  }
  tr.t = std::move(nt);
  tr.p = std::move(np);
}

bool TouchStream::update(double t) {
  if (!std::isfinite(t)) return false;
  if (active_ && live_.empty() && all_up_t_ >= 0 && t - all_up_t_ > params_.grace) {
    end_gesture();
    return true;
  }
  return false;
}

bool TouchStream::finish() {
  if (!active_) return false;
  const size_t before = done_.size();
  end_gesture();
  return done_.size() > before;
}

bool TouchStream::feed(const TouchEvent& e_in) {
  TouchEvent e = e_in;
  bool completed = false;
  if (!std::isfinite(e.t)) {
    ++dropped_total_;
    if (active_) ++cur_.dropped_samples;
    return false;
  }
  if (any_time_ && e.t < last_t_) {  // time going backwards: clamp
    e.t = last_t_;
    ++clamped_total_;
  }
  any_time_ = true;
  last_t_ = e.t;
  if (update(e.t)) completed = true;

  const bool finite = std::isfinite(e.x) && std::isfinite(e.y);
  auto find_live = [&](std::int64_t f) -> int {
    for (size_t i = 0; i < live_.size(); ++i)
      if (live_[i].finger == f) return static_cast<int>(i);
    return -1;
  };

  if (!active_) {
    if (e.type == TouchType::Up) return completed;  // an Up outside a gesture: nothing to end
    if (!finite) {
      ++dropped_total_;  // no gesture to count it in
      return completed;
    }
    start(e.t);
  }

  Vec2 local;
  if (finite) {
    const Vec2 w = to_world_(e.x, e.y);
    local = gesture_crowd_.to_local(w);
    if (!is_finite(local)) {
      ++dropped_total_;
      ++cur_.dropped_samples;
      if (e.type != TouchType::Up) return completed;
    }
  } else {
    ++dropped_total_;
    ++cur_.dropped_samples;
  }
  const bool have_point = finite && is_finite(local);
  const double tg = e.t - t0_;
  int li = find_live(e.finger);

  switch (e.type) {
    case TouchType::Down:
    case TouchType::Move: {
      if (e.type == TouchType::Down && li >= 0) {
        // A second Down for an active id: the device missed the Up. New track.
        live_.erase(live_.begin() + li);
        li = -1;
      }
      if (li < 0) {
        if (!have_point) break;  // cannot start a track without a position
        const int tr = open_track(e.finger, tg);
        if (tr < 0) {
          ++ignored_total_;
          break;
        }
        li = static_cast<int>(live_.size()) - 1;
      }
      if (have_point) add_point(live_[li].track, tg, local);
      all_up_t_ = -1;
      break;
    }
    case TouchType::Up: {
      if (li < 0) break;  // Up for a finger we never saw (or ignored)
      if (have_point) add_point(live_[li].track, tg, local);
      live_.erase(live_.begin() + li);
      break;
    }
  }
  if (active_ && live_.empty()) {
    if (all_up_t_ < 0) all_up_t_ = e.t;
    if (params_.grace == 0) {
      end_gesture();
      completed = true;
    }
  }
  cur_.duration = e.t - t0_;
  return completed;
}

Gesture TouchStream::take_gesture() {
  assert(!done_.empty() && "take_gesture() needs has_gesture()");
  Gesture g = std::move(done_.front());
  done_.erase(done_.begin());
  return g;
}

Gesture TouchStream::partial() const {
  if (!active_) return Gesture();
  Gesture g = cur_;
  g.finished = false;
  g.tracks.erase(std::remove_if(g.tracks.begin(), g.tracks.end(),
                                [](const FingerTrack& tr) { return tr.t.empty(); }),
                 g.tracks.end());
  for (size_t i = 0; i < g.tracks.size(); ++i) g.tracks[i].slot = static_cast<int>(i);
  return g;
}

// [SECTION] recordings -> gestures

static TouchStream stream_for(const Recording& rec, const TouchStreamParams& params) {
  const RecordingMeta meta = rec.meta;
  TouchStream s([meta](double px, double py) { return screen_to_world(meta, px, py); },
                rec.meta.crowd, params);
  s.set_screen_dpi(rec.meta.screen_dpi);
  return s;
}

std::vector<Gesture> recording_to_gestures(const Recording& rec, const TouchStreamParams& params) {
  TouchStream s = stream_for(rec, params);
  std::vector<Gesture> out;
  for (const TouchEvent& e : rec.events) {
    s.feed(e);
    while (s.has_gesture()) out.push_back(s.take_gesture());
  }
  s.finish();
  while (s.has_gesture()) out.push_back(s.take_gesture());
  return out;
}

Status recording_to_gesture(const Recording& rec, Gesture* out, const TouchStreamParams& params) {
  TouchStreamParams p = params;
  p.grace = std::numeric_limits<double>::infinity();
  std::vector<Gesture> gs = recording_to_gestures(rec, p);
  Gesture g;
  for (Gesture& x : gs) {  // with infinite grace there is one; be safe anyway
    if (g.tracks.empty() && x.tracks.empty()) {
      g.dropped_samples += x.dropped_samples;
      continue;
    }
    if (g.tracks.empty()) {
      const int d = g.dropped_samples;
      g = std::move(x);
      g.dropped_samples += d;
    }
  }
  if (g.tracks.empty())
    return Status::Error("recording" +
                         (rec.meta.designer.empty() ? "" : " by " + rec.meta.designer) +
                         " holds no valid touch sample (" + std::to_string(rec.events.size()) +
                         " events, " + std::to_string(g.dropped_samples) + " dropped as NaN/inf)");
  g.finished = true;
  *out = std::move(g);
  return Status::Ok();
}

}  // namespace control
