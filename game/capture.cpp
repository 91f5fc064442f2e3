// capture.cpp - see capture.h.
#include "capture.h"

#include <cmath>

namespace game {

GestureCapture::GestureCapture(const Camera* cam) : cam_(cam) {
  auto to_world = [cam](double px, double py) { return cam->to_world({px, py}); };
  stream_ = std::make_unique<control::TouchStream>(to_world, sim::CrowdFrame());
}

void GestureCapture::complete() {
  while (stream_->has_gesture()) {
    control::Gesture g = stream_->take_gesture();
    if (!cur_open_) continue;
    cur_.gesture = std::move(g);
    done_.push_back(std::move(cur_));
    last_end_ = done_.back().t_end;
    cur_ = CapturedGesture();
    cur_open_ = false;
  }
}

void GestureCapture::feed(const control::TouchEvent& e) {
  // A grace period that expired before this event ends the previous gesture first.
  if (stream_->update(e.t)) complete();
  if (!stream_->in_gesture() && e.type == control::TouchType::Down) {
    cur_ = CapturedGesture();
    cur_open_ = true;
    cur_.start_world = cam_->to_world({e.x, e.y});
    cur_.frame = begin_ ? begin_(cur_.start_world) : sim::CrowdFrame();
    cur_.t_start = e.t;
    cur_.world_origin = cam_->world_origin();
    cur_.world_per_px = cam_->world_per_px();
    stream_->set_crowd(cur_.frame);
    ink_.clear();
  }
  bool ended = stream_->feed(e);
  if (cur_open_) {
    cur_.raw.push_back(e);
    cur_.t_end = e.t;
    if (std::isfinite(e.x) && std::isfinite(e.y)) {
      sim::Vec2 w = cam_->to_world({e.x, e.y});
      cur_.world_points.push_back(w);
      ink_[e.finger].push_back(w);
    }
  }
  if (ended) complete();
}

void GestureCapture::update(double t) {
  if (stream_->update(t)) complete();
}

void GestureCapture::finish() {
  if (stream_->finish()) complete();
}

CapturedGesture GestureCapture::take() {
  CapturedGesture g = std::move(done_.front());
  done_.erase(done_.begin());
  return g;
}

control::Gesture GestureCapture::regesture(const std::vector<control::TouchEvent>& raw,
                                           const sim::CrowdFrame& frame) const {
  const Camera* cam = cam_;
  control::TouchStream s([cam](double px, double py) { return cam->to_world({px, py}); }, frame);
  for (const control::TouchEvent& e : raw) s.feed(e);
  s.finish();
  control::Gesture g;
  while (s.has_gesture()) {
    control::Gesture part = s.take_gesture();
    if (g.tracks.empty()) g = std::move(part);  // the raw events hold one gesture
  }
  return g;
}

}  // namespace game
