// clip.h - crowd clips: N characters' trajectories over time plus optional static obstacles.
#pragma once
#include <string>
#include <vector>

#include "sim/status.h"
#include "sim/types.h"

namespace sim {

/// A simple polygon (world metres), vertices in counter-clockwise order, not closed
/// (last vertex != first). Agents never pass through it.
struct Obstacle {
  std::vector<Vec2> vertices;
};

/// One character's trajectory: strictly increasing times (seconds from clip start) and
/// positions (metres). A character may enter late and leave early (ETH/UCY).
struct Track {
  int id = 0;
  std::vector<double> t;
  std::vector<Vec2> p;
};

/// A crowd clip. Clips from the content library carry name/label/motion_type; loaded
/// real data carries provenance (file name).
struct CrowdClip {
  std::string name;         ///< unique within the library, e.g. "move_e_10m"
  std::string label;        ///< the command it shows, e.g. "move", "split2", "line"
  std::string motion_type;  ///< one of the library's motion types (== label family)
  std::string provenance;   ///< generator + parameters, or the file it was loaded from
  double duration = 0;      ///< seconds [> 0]
  std::vector<Track> tracks;
  std::vector<Obstacle> obstacles;
};

/// Positions resampled at `steps` normalised times u = i/(steps-1) in [0,1] (u * duration
/// seconds). valid[c][i] is false where character c was not present (no extrapolation).
struct ResampledClip {
  int steps = 0;
  double duration = 0;
  std::vector<int> ids;                  ///< track id per character
  std::vector<std::vector<Vec2>> pos;    ///< [character][step]
  std::vector<std::vector<bool>> valid;  ///< [character][step]
};

/// Linear interpolation of every track at `steps` normalised times [steps >= 2].
ResampledClip resample(const CrowdClip& clip, int steps);

/// Options for the ETH/UCY text format: `frame_id ped_id x y` (tab/space separated).
struct EthUcyOptions {
  double seconds_per_frame_id = 0.04;  ///< ETH/UCY frame ids step by 10 = 0.4 s, so 0.04 s [> 0]
  bool swap_xy = false;                ///< some files store y first
};

/// Loads an ETH/UCY file. Errors name file and line (non-numeric fields, missing columns,
/// NaN/inf, duplicate ids in a frame, unsorted frames). Gaps in a track stay gaps (the two
/// sides are linearly interpolated by resample()). `warnings` may be null.
Status load_eth_ucy(const std::string& path, const EthUcyOptions& opts, CrowdClip* out,
                    std::vector<std::string>* warnings);
/// Parses ETH/UCY text held in memory (`source_name` is used in messages).
Status parse_eth_ucy(const std::string& text, const std::string& source_name,
                     const EthUcyOptions& opts, CrowdClip* out, std::vector<std::string>* warnings);
Status save_eth_ucy(const std::string& path, const CrowdClip& clip, const EthUcyOptions& opts);

/// The project's own format: JSON (`crowdclip` version 1) with metadata, tracks, obstacles.
Status load_clip(const std::string& path, CrowdClip* out);
Status parse_clip_json(const std::string& text, const std::string& source_name, CrowdClip* out);
Status save_clip(const std::string& path, const CrowdClip& clip);
std::string clip_to_json(const CrowdClip& clip);

/// Sub-clip of characters present in [t0, t1] seconds, times shifted so t0 -> 0.
CrowdClip window(const CrowdClip& clip, double t0, double t1);

}  // namespace sim
