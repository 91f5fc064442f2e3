// screenshot.cpp - see screenshot.h.
#include "screenshot.h"

#include <GL/glcorearb.h>
#include <stb_image_write.h>

#include <vector>

namespace game {

sim::Status write_screenshot(const std::string& path, int width, int height) {
  if (width <= 0 || height <= 0) return sim::Status::Error("screenshot: empty window");
  std::vector<unsigned char> px(static_cast<size_t>(width) * height * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  // GL rows go bottom-up; PNG rows top-down.
  std::vector<unsigned char> flipped(px.size());
  const size_t row = static_cast<size_t>(width) * 3;
  for (int y = 0; y < height; ++y)
    std::copy(px.begin() + static_cast<long>(y * row),
              px.begin() + static_cast<long>((y + 1) * row),
              flipped.begin() + static_cast<long>((height - 1 - y) * row));
  if (!stbi_write_png(path.c_str(), width, height, 3, flipped.data(), static_cast<int>(row)))
    return sim::Status::Error("screenshot: cannot write PNG '" + path +
                              "' (does the directory exist and is it writable?)");
  return sim::Status::Ok();
}

}  // namespace game
