// replay.cpp - see replay.h.
#include "replay.h"

#include <SDL.h>

#include <cmath>

#include "control/mmg.h"
#include "input.h"

namespace game {

sim::Status Replayer::load(const std::string& path, const control::EvemuOptions& evemu) {
  control::Recording rec;
  std::vector<std::string> warnings;
  sim::Status s = control::load_any_recording(path, &rec, nullptr, evemu, &warnings);
  if (!s) return s;
  for (const std::string& w : warnings) SDL_Log("replay: %s", w.c_str());
  if (rec.events.empty()) return sim::Status::Error("replay: '" + path + "' holds no touch events");
  set(std::move(rec));
  return sim::Status::Ok();
}

void Replayer::set(control::Recording rec) {
  rec_ = std::move(rec);
  next_ = 0;
  started_ = false;
}

void Replayer::start(double t0, Camera* cam) {
  t0_ = t0;
  next_ = 0;
  mouse_finger_ = -1;
  started_ = true;
  const control::RecordingMeta& m = rec_.meta;
  if (m.world_per_px > 0 && m.screen_w > 0)
    cam->set_mapping(m.world_origin, m.world_per_px * m.screen_w / cam->width);
}

double Replayer::end_time() const {
  return rec_.events.empty() ? t0_ : t0_ + rec_.events.back().t;
}

int Replayer::push_due(double t, int w, int h) {
  if (!started_) return 0;
  int pushed = 0;
  const double sw = rec_.meta.screen_w > 0 ? rec_.meta.screen_w : 1280;
  const double sh = rec_.meta.screen_h > 0 ? rec_.meta.screen_h : 720;
  while (next_ < rec_.events.size() && t0_ + rec_.events[next_].t <= t + 1e-9) {
    const control::TouchEvent& ev = rec_.events[next_++];
    SDL_Event e{};
    if (mouse_button_ != 0) {
      if (mouse_finger_ < 0 && ev.type == control::TouchType::Down) mouse_finger_ = ev.finger;
      if (ev.finger != mouse_finger_) continue;
      const int x = static_cast<int>(std::lround(ev.x / sw * w)),
                y = static_cast<int>(std::lround(ev.y / sh * h));
      if (ev.type == control::TouchType::Move) {
        e.type = SDL_MOUSEMOTION;
        e.motion.which = 0;
        e.motion.x = x;
        e.motion.y = y;
        e.motion.state = SDL_BUTTON(mouse_button_);
      } else {
        e.type = ev.type == control::TouchType::Down ? SDL_MOUSEBUTTONDOWN : SDL_MOUSEBUTTONUP;
        e.button.which = 0;
        e.button.button = static_cast<Uint8>(mouse_button_);
        e.button.state = ev.type == control::TouchType::Down ? SDL_PRESSED : SDL_RELEASED;
        e.button.clicks = 1;
        e.button.x = x;
        e.button.y = y;
        if (ev.type == control::TouchType::Up) mouse_finger_ = -1;
      }
      if (SDL_PushEvent(&e) == 1) ++pushed;
      continue;
    }
    e.type = ev.type == control::TouchType::Down ? SDL_FINGERDOWN
             : ev.type == control::TouchType::Up ? SDL_FINGERUP
                                                 : SDL_FINGERMOTION;
    e.tfinger.timestamp = SDL_GetTicks();
    e.tfinger.touchId = kReplayTouchId;
    e.tfinger.fingerId = ev.finger;
    e.tfinger.x = static_cast<float>(ev.x / sw);  // normalised, as a touch device reports
    e.tfinger.y = static_cast<float>(ev.y / sh);
    e.tfinger.pressure = 1;
    if (SDL_PushEvent(&e) == 1) ++pushed;
  }
  return pushed;
}

}  // namespace game
