// default_db.h - the default (synthetic) example database: every library clip (content/), its
// fitted crowd motion and synthetic designers' gestures for it. Offline (target control_lab):
// `crowdctl db build` and the tests build it; the game only reads a built database.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "control/database.h"
#include "control/features.h"
#include "control/query.h"

namespace control {

/// Settings of the default (synthetic) database build.
struct DefaultBuildParams {
  int gestures_per_style = 3;       ///< recordings per clip per designer style [1, 1000]
  int agents = 40;                  ///< characters per library clip [2, 2000]
  std::uint64_t seed = 1;           ///< clips and gestures are deterministic for a seed
  std::vector<std::string> styles;  ///< designer styles (empty = all of designer_styles())
  std::vector<std::string> clips;   ///< library clip names (empty = all of clip_library())
  std::int64_t max_recordings = 0;  ///< stop after this many (0 = no limit)
  FeatureParams features;
  /// Database::set_bulk_load during the build (only for a new file the caller renames into
  /// place and deletes if the build dies: `crowdctl db build` does that).
  bool bulk_load = false;
};
struct DefaultBuildStats {
  std::int64_t clips = 0, recordings = 0, styles = 0;
  double seconds_clips = 0, seconds_gestures = 0, seconds_total = 0;
};
/// Fills an empty database with the default content: every library clip (content::make_clip),
/// its fitted crowd motion, and synthetic designers' gestures for it (control/synth.h), with
/// features. Marks the database synthetic with the provenance. One transaction.
Status build_default_database(Database& db, const DefaultBuildParams& params,
                              const Progress& progress = nullptr,
                              DefaultBuildStats* stats = nullptr);

}  // namespace control
