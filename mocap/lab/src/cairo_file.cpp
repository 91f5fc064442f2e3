// cairo_file.cpp - cairo figures encoded in memory, written atomically (see cairo_file.h).
#include "cairo_file.h"

#include <cairo-svg.h>

#include "sim/file_io.h"

namespace mocap {

namespace {

cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

sim::Status write_bytes(const std::string& path, const std::string& bytes) {
  if (sim::Status s = sim::write_file_atomic(path, bytes); !s)
    return sim::Status::Error(s.message());
  return sim::Status::Ok();
}

}  // namespace

sim::Status write_png_atomic(cairo_surface_t* surface, const std::string& path) {
  std::string bytes;
  const cairo_status_t st = cairo_surface_write_to_png_stream(surface, append, &bytes);
  if (st != CAIRO_STATUS_SUCCESS)
    return sim::Status::Error(path + ": cannot encode PNG (" + cairo_status_to_string(st) + ")");
  return write_bytes(path, bytes);
}

sim::Status write_svg_atomic(const std::string& path, int w, int h,
                             const std::function<void(cairo_t*)>& paint) {
  std::string bytes;
  cairo_surface_t* sv = cairo_svg_surface_create_for_stream(append, &bytes, w, h);
  cairo_t* cr = cairo_create(sv);
  paint(cr);
  cairo_destroy(cr);
  cairo_surface_finish(sv);
  const cairo_status_t st = cairo_surface_status(sv);
  cairo_surface_destroy(sv);
  if (st != CAIRO_STATUS_SUCCESS)
    return sim::Status::Error(path + ": cannot encode SVG (" + cairo_status_to_string(st) + ")");
  return write_bytes(path, bytes);
}

}  // namespace mocap
