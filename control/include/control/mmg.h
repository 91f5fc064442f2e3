// mmg.h - loader for the MMG finger-drawn symbol files (and Gester-like JSON): sequential
// single-finger strokes with absolute millisecond times, turned into touch recordings (each
// stroke one finger down .. up). Points with null/NaN coordinates are dropped (counted).
#pragma once
#include <string>
#include <vector>

#include "control/evemu.h"
#include "control/touch.h"

namespace control {

struct MmgOptions {
  /// The drawing is placed over a crowd: the crowd's centroid at the centre of the drawing's
  /// bounding box, its spread this fraction of the box's larger side [> 0]. So a symbol the
  /// size of the crowd covers it, as a player would draw over the crowd they command.
  double crowd_spread_fraction = 0.25;
  double world_per_px = 0.05;  ///< metres per pixel of the mapping [> 0]
};

/// Parses one MMG JSON sample: {"name", "subject", "paths": {"<device>": {"strokes": [
/// {"x","y","t"(ms),"stroke_id",...}]}}}; also accepts {"strokes": [...]} at top level,
/// and strokes as arrays of point arrays. meta.source = "mmg", meta.designer = "mmg:<subject>",
/// meta.clip = "" and `label` (may be null) receives the symbol name.
Status parse_mmg(const std::string& text, const std::string& source_name, Recording* out,
                 std::string* label = nullptr, const MmgOptions& opts = MmgOptions(),
                 int* dropped_points = nullptr);
Status load_mmg(const std::string& path, Recording* out, std::string* label = nullptr,
                const MmgOptions& opts = MmgOptions(), int* dropped_points = nullptr);

/// Loads a path that is one of our recordings (.jsonl / first line {"type":"session"}), an
/// evemu-record text file (evemu.h: a `.events` name or evemu content, converted with
/// `evemu`), or an MMG/Gester JSON file, deciding by content. `label` receives the MMG symbol
/// name (empty otherwise); `warnings` (may be null) the loaders' warnings.
Status load_any_recording(const std::string& path, Recording* out, std::string* label,
                          const EvemuOptions& evemu, std::vector<std::string>* warnings = nullptr);
/// The same with the default evemu conversion (96 dpi, 250 mm wide device).
Status load_any_recording(const std::string& path, Recording* out, std::string* label = nullptr);

}  // namespace control
