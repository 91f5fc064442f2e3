// cairo_file.h - cairo figures written under the one rule for output files (sim/file_io.h):
// the image is encoded in memory and written through sim::write_file_atomic, so a figure file
// is complete or keeps its previous content (full disk, no permission, killed mid-write).
#pragma once
#include <cairo.h>

#include <functional>
#include <string>

#include "mocap/bvh.h"

namespace mocap {

/// Encodes `surface` as PNG and writes it to `path` atomically.
sim::Status write_png_atomic(cairo_surface_t* surface, const std::string& path);

/// Paints `paint` on a `w` x `h` SVG surface and writes it to `path` atomically.
sim::Status write_svg_atomic(const std::string& path, int w, int h,
                             const std::function<void(cairo_t*)>& paint);

}  // namespace mocap
