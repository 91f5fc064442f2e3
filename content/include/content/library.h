// library.h - the crowd-clip library: parametric, deterministic generators of crowd clips
// (at least 16 motion types). Authored here; nothing is copied. Used by the game, the
// default database, the benchmarks and the tests alike.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sim/clip.h"

namespace content {

/// One entry of the library: how to make a clip.
struct ClipSpec {
  std::string name;         ///< unique, e.g. "move_e_8m"
  std::string label;        ///< the command, e.g. "move_e", "split2_x", "line"
  std::string motion_type;  ///< family: move, rotate, expand, contract, split2, split3, merge,
                            ///< line, column, circle, wedge, scatter, gather, flank, gap, turn
  std::string description;  ///< one line for people
};

/// Every clip of the library (specs only; cheap).
const std::vector<ClipSpec>& clip_library();

/// Generates the clip `name` with `agents` characters (deterministic for a given seed).
/// Returns false if the name is unknown.
bool make_clip(const std::string& name, int agents, std::uint64_t seed, sim::CrowdClip* out);

/// All motion types the library covers.
std::vector<std::string> motion_types();

}  // namespace content
