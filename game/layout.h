// layout.h - where the panels sit, and the part of the window they leave to the world.
//
// Expanded: a left column (game panel at the top, controls help at the bottom) and a right
// column (gesture answer at the top, database and frame time at the bottom; the designer
// panel in designer mode), with the answer banner at the top of the free middle. Compact: one
// strip along the top (objective, timer, score, the button that expands the panels again) and
// the banner under it. The camera fits the crowd and the objective zones into `world`, so
// no panel covers them when a scene starts (see App::fit_camera).
#pragma once
#include <algorithm>

#include "input.h"

namespace game {

struct PanelLayout {
  bool compact = false;       ///< the strip (asked for, or the window too narrow for the columns)
  PixelRect left{}, right{};  ///< panel columns (expanded), window pixels
  PixelRect strip{};          ///< the compact strip (compact)
  PixelRect banner{};         ///< the band the answer banner is drawn in
  PixelRect world{};          ///< free for the world: the camera fits the scene here

  static constexpr float kMargin = 8;         ///< px between panels and the window's edge
  static constexpr float kLeftWidth = 300;    ///< px, game panel and help
  static constexpr float kRightWidth = 340;   ///< px, gesture answer, stats, designer
  static constexpr float kHelpHeight = 236;   ///< px reserved for the help at the bottom left
  static constexpr float kStatsHeight = 150;  ///< px, database and frame time
  static constexpr float kBannerHeight = 48;  ///< px band for the banner (2 lines)
  static constexpr float kStripLine = 26;     ///< px per line of the compact strip
};

/// The layout of a `w` x `h` window (pixels). `compact` asks for the strip; `help` is
/// whether the controls help is shown (one more strip line when compact). A window whose
/// middle would be narrower than 40 % of it gets the strip even when not asked.
inline PanelLayout panel_layout(int w, int h, bool compact, bool help) {
  PanelLayout l;
  const float W = static_cast<float>(w), H = static_cast<float>(h), m = PanelLayout::kMargin;
  const float mid_x0 = m + PanelLayout::kLeftWidth + m,
              mid_x1 = W - m - PanelLayout::kRightWidth - m;
  l.compact = compact || mid_x1 - mid_x0 < 0.4f * W;
  if (l.compact) {
    const float sh = PanelLayout::kStripLine * (help ? 2 : 1) + 6;
    l.strip = {0, 0, W, sh};
    l.banner = {0, sh, W, sh + PanelLayout::kBannerHeight};
    l.world = {0, l.banner.y1, W, H};
  } else {
    l.left = {m, m, m + PanelLayout::kLeftWidth, H - m};
    l.right = {W - m - PanelLayout::kRightWidth, m, W - m, H - m};
    l.banner = {mid_x0, 0, mid_x1, PanelLayout::kBannerHeight};
    l.world = {mid_x0, l.banner.y1, mid_x1, H};
  }
  l.world.y1 = std::max(l.world.y1, l.world.y0 + 1);
  return l;
}

}  // namespace game
