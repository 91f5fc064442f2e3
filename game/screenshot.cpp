// screenshot.cpp - see screenshot.h.
#include "screenshot.h"

#include <GL/glcorearb.h>
#include <stb_image_write.h>

#include <vector>

#include "sim/file_io.h"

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
  sim::AtomicFile out;  // complete or absent, never a cut PNG
  if (sim::Status s = out.open(path); !s) return sim::Status::Error("screenshot: " + s.message());
  if (!stbi_write_png(out.temp_path().c_str(), width, height, 3, flipped.data(),
                      static_cast<int>(row)))
    return sim::Status::Error("screenshot: cannot write PNG '" + path + "' (is the disk full?)");
  if (sim::Status s = out.commit(); !s) return sim::Status::Error("screenshot: " + s.message());
  return sim::Status::Ok();
}

}  // namespace game
