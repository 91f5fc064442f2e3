// input.cpp - see input.h.
#include "input.h"

#include <cmath>

namespace game {
namespace {
constexpr std::int64_t kMouseDev = -1;  // emulated fingers' device id
constexpr std::int64_t kLeft = 1, kRightA = 2, kRightB = 3, kPinBase = 100;
constexpr double kMirrorHalfGap = 24;  // px: half distance between the mirrored fingers
constexpr double kAxisPx = 6;          // px: a right drag's first move that lays its pair

bool over_ui(float x, float y, bool ui_wants_mouse, const std::vector<PixelRect>& rects) {
  if (ui_wants_mouse) return true;
  for (const PixelRect& r : rects)
    if (r.contains(x, y)) return true;
  return false;
}
}  // namespace

void InputMapper::emit(control::TouchType type, Key key, double t, double x, double y,
                       std::vector<control::TouchEvent>* out) {
  auto it = down_.find(key);
  if (type == control::TouchType::Down) {
    if (it != down_.end()) return;  // already down: ignore the duplicate
    it = down_.emplace(key, next_id_++).first;
  } else if (it == down_.end()) {
    return;  // move/up of a finger we never saw go down (started on a panel): not a touch
  }
  last_pos_[key] = {x, y};
  control::TouchEvent ev;
  ev.type = type;
  ev.finger = it->second;
  ev.t = t;
  ev.x = x;
  ev.y = y;
  out->push_back(ev);
  if (type == control::TouchType::Up) {
    down_.erase(it);
    last_pos_.erase(key);
  }
}

std::pair<double, double> InputMapper::position_of(Key key) const {
  auto it = last_pos_.find(key);
  return it != last_pos_.end() ? it->second : std::pair<double, double>(last_mx_, last_my_);
}

void InputMapper::release_mouse_fingers(double t, std::vector<control::TouchEvent>* out) {
  std::vector<std::pair<Key, std::int64_t>> mouse;
  for (auto& [k, id] : down_)
    if (k.first == kMouseDev) mouse.push_back({k, id});
  // Each finger lifts where it is (the mirrored one on its own side, pins where pinned).
  for (auto& [k, id] : mouse) {
    const auto [x, y] = position_of(k);
    emit(control::TouchType::Up, k, t, x, y, out);
  }
  pins_ = 0;
}

void InputMapper::release_all(double t, std::vector<control::TouchEvent>* out) {
  std::vector<Key> keys;
  for (auto& [k, id] : down_) keys.push_back(k);
  for (const Key& k : keys) {
    const auto [x, y] = position_of(k);
    emit(control::TouchType::Up, k, t, x, y, out);
  }
  left_ = right_ = middle_ = right_pending_ = false;
  pins_ = 0;
}

void InputMapper::lay_pair(double t, std::vector<control::TouchEvent>* out) {
  const double ax = axis_x_ * kMirrorHalfGap, ay = axis_y_ * kMirrorHalfGap;
  emit(control::TouchType::Down, {kMouseDev, kRightA}, t, press_x_ + ax, press_y_ + ay, out);
  emit(control::TouchType::Down, {kMouseDev, kRightB}, t, press_x_ - ax, press_y_ - ay, out);
  right_pending_ = false;
}

bool InputMapper::handle(const SDL_Event& e, double t, bool ui_wants_mouse,
                         const std::vector<PixelRect>& ui_rects, Camera* cam,
                         std::vector<control::TouchEvent>* out) {
  using control::TouchType;
  const double w = cam->width, h = cam->height;
  switch (e.type) {
    case SDL_FINGERDOWN:
    case SDL_FINGERMOTION:
    case SDL_FINGERUP: {
      double x = e.tfinger.x * w, y = e.tfinger.y * h;
      Key key{static_cast<std::int64_t>(e.tfinger.touchId),
              static_cast<std::int64_t>(e.tfinger.fingerId)};
      if (e.type == SDL_FINGERDOWN) {
        // Replayed touches bypass the panel test: they were recorded on the world.
        if (e.tfinger.touchId != kReplayTouchId &&
            over_ui(static_cast<float>(x), static_cast<float>(y), false, ui_rects))
          return false;
        emit(TouchType::Down, key, t, x, y, out);
      } else {
        emit(e.type == SDL_FINGERUP ? TouchType::Up : TouchType::Move, key, t, x, y, out);
      }
      return true;
    }
    case SDL_MOUSEBUTTONDOWN: {
      if (e.button.which == SDL_TOUCH_MOUSEID) return false;
      double x = e.button.x, y = e.button.y;
      last_mx_ = x;
      last_my_ = y;
      if (e.button.button == SDL_BUTTON_MIDDLE) {
        middle_ = true;
        return true;
      }
      if (over_ui(float(x), float(y), ui_wants_mouse, ui_rects)) return false;
      SDL_Keymod mod = SDL_GetModState();
      if (e.button.button == SDL_BUTTON_LEFT) {
        if (mod & KMOD_SHIFT) {
          emit(TouchType::Down, {kMouseDev, kPinBase + pins_++}, t, x, y, out);
        } else if (!left_ && !right_) {
          left_ = true;
          emit(TouchType::Down, {kMouseDev, kLeft}, t, x, y, out);
        }
        return true;
      }
      if (e.button.button == SDL_BUTTON_RIGHT && !left_ && !right_) {
        right_ = true;
        right_ctrl_ = (mod & KMOD_CTRL) != 0;
        press_x_ = x;
        press_y_ = y;
        axis_x_ = 1;
        axis_y_ = 0;
        right_pending_ = true;
        // Side by side across the screen at once; a plain right drag waits for its direction.
        if (right_ctrl_ || (mod & KMOD_SHIFT)) lay_pair(t, out);
        return true;
      }
      return false;
    }
    case SDL_MOUSEMOTION: {
      if (e.motion.which == SDL_TOUCH_MOUSEID) return false;
      double x = e.motion.x, y = e.motion.y;
      if (middle_) cam->pan_pixels(x - last_mx_, y - last_my_);
      last_mx_ = x;
      last_my_ = y;
      if (left_) emit(TouchType::Move, {kMouseDev, kLeft}, t, x, y, out);
      if (right_) {
        const double dx = x - press_x_, dy = y - press_y_;
        const double d = std::hypot(dx, dy);
        if (right_pending_ && d >= kAxisPx) {
          axis_x_ = dx / d;
          axis_y_ = dy / d;
          lay_pair(t, out);
        }
        if (!right_pending_) {
          const double ax = axis_x_ * kMirrorHalfGap, ay = axis_y_ * kMirrorHalfGap;
          emit(TouchType::Move, {kMouseDev, kRightA}, t, press_x_ + ax + dx, press_y_ + ay + dy,
               out);
          if (right_ctrl_)
            emit(TouchType::Move, {kMouseDev, kRightB}, t, press_x_ - ax + dx, press_y_ - ay + dy,
                 out);
          else
            emit(TouchType::Move, {kMouseDev, kRightB}, t, press_x_ - ax - dx, press_y_ - ay - dy,
                 out);
        }
      }
      return left_ || right_ || middle_;
    }
    case SDL_MOUSEBUTTONUP: {
      if (e.button.which == SDL_TOUCH_MOUSEID) return false;
      last_mx_ = e.button.x;
      last_my_ = e.button.y;
      if (e.button.button == SDL_BUTTON_MIDDLE) {
        middle_ = false;
        return true;
      }
      if ((e.button.button == SDL_BUTTON_LEFT && left_) ||
          (e.button.button == SDL_BUTTON_RIGHT && right_)) {
        if (right_ && right_pending_) lay_pair(t, out);  // a click: the pair taps across
        left_ = right_ = false;
        release_mouse_fingers(t, out);  // the drag ends: its fingers and the pins lift
        return true;
      }
      return false;
    }
    case SDL_MOUSEWHEEL: {
      if (e.wheel.which == SDL_TOUCH_MOUSEID || ui_wants_mouse) return false;
      int mx = 0, my = 0;
      SDL_GetMouseState(&mx, &my);
      cam->zoom_at({double(mx), double(my)}, std::pow(1.15, e.wheel.preciseY));
      return true;
    }
    case SDL_KEYDOWN:
      if (e.key.keysym.sym == SDLK_ESCAPE && pins_ > 0 && !left_ && !right_) {
        release_mouse_fingers(t, out);
        return true;
      }
      return false;
    case SDL_WINDOWEVENT:
      if (e.window.event == SDL_WINDOWEVENT_FOCUS_LOST) release_all(t, out);
      return false;
    default:
      return false;
  }
}

void InputMapper::update_keys(double dt, bool ui_wants_keyboard, Camera* cam) {
  if (ui_wants_keyboard) return;
  const Uint8* k = SDL_GetKeyboardState(nullptr);
  double vx = 0, vy = 0;
  if (k[SDL_SCANCODE_A] || k[SDL_SCANCODE_LEFT]) vx -= 1;
  if (k[SDL_SCANCODE_D] || k[SDL_SCANCODE_RIGHT]) vx += 1;
  if (k[SDL_SCANCODE_W] || k[SDL_SCANCODE_UP]) vy += 1;
  if (k[SDL_SCANCODE_S] || k[SDL_SCANCODE_DOWN]) vy -= 1;
  const double speed_px = 600;  // pixels per second
  cam->center += sim::Vec2(vx, vy) * (speed_px * dt / cam->px_per_m);
}

}  // namespace game
