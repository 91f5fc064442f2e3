// screenshot.h - reads the back buffer and writes a PNG (stb_image_write).
#pragma once
#include <string>

#include "sim/status.h"

namespace game {

/// Writes the current GL read buffer (width x height, RGB) to `path` as PNG.
/// Call after drawing and before swapping.
sim::Status write_screenshot(const std::string& path, int width, int height);

}  // namespace game
