// ui_util.h - small ImGui helpers shared by the panels and tools.
#pragma once
#include <imgui.h>

#include <vector>

#include "input.h"

namespace game {

/// Call inside Begin()/End(): remembers the window's rectangle, so presses there never
/// become touches (see InputMapper).
inline void remember_window_rect(std::vector<PixelRect>* rects) {
  ImVec2 p = ImGui::GetWindowPos(), s = ImGui::GetWindowSize();
  rects->push_back({p.x, p.y, p.x + s.x, p.y + s.y});
}

}  // namespace game
