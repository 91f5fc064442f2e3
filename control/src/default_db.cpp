// default_db.cpp - the default example database: the content library's clips, their fitted
// crowd motions, and synthetic designers' gestures (control/synth.h), with features.
#include "control/default_db.h"

#include <chrono>
#include <sstream>

#include "content/library.h"
#include "control/query.h"
#include "control/synth.h"
#include "param_check.h"

namespace control {

Status build_default_database(Database& db, const DefaultBuildParams& params,
                              const Progress& progress, DefaultBuildStats* stats) {
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  DefaultBuildStats st;
  std::int64_t existing = 0;
  if (Status s = db.counts(nullptr, nullptr, &existing, nullptr, nullptr); !s) return s;
  if (existing > 0)
    return Status::Error(db.path() + ": not empty; the default build needs a new file");
  if (Status s = detail::ParamCheck("DefaultBuildParams")
                     .in("gestures_per_style", params.gestures_per_style, 1, 1000, "[1, 1000]")
                     .in("agents", params.agents, 2, 2000, "[2, 2000]")
                     .status();
      !s)
    return s;
  const int per_style = params.gestures_per_style;
  const int agents = params.agents;
  std::vector<const DesignerStyle*> styles;
  if (params.styles.empty()) {
    for (const auto& s : designer_styles()) styles.push_back(&s);
  } else {
    for (const auto& n : params.styles) {
      const DesignerStyle* s = find_designer_style(n);
      if (!s) return Status::Error("unknown designer style '" + n + "'");
      styles.push_back(s);
    }
  }
  std::vector<content::ClipSpec> specs;
  if (params.clips.empty()) {
    specs = content::clip_library();
  } else {
    for (const auto& n : params.clips) {
      bool found = false;
      for (const auto& s : content::clip_library())
        if (s.name == n) specs.push_back(s), found = true;
      if (!found) return Status::Error("unknown library clip '" + n + "'");
    }
  }
  std::int64_t total = static_cast<std::int64_t>(specs.size()) *
                       static_cast<std::int64_t>(styles.size()) * per_style;
  if (params.max_recordings > 0) total = std::min(total, params.max_recordings);
  std::ostringstream prov;
  prov << "synthetic: crowdctl db build (content::clip_library x control::designer_styles); "
       << specs.size() << " clips, " << agents << " agents, " << styles.size() << " styles (";
  for (std::size_t i = 0; i < styles.size(); ++i) prov << (i ? "," : "") << styles[i]->name;
  prov << "), " << per_style << " gestures per style per clip, seed " << params.seed
       << ", feature version " << kFeatureVersion << ", motion fit version " << kMotionFitVersion;
  Featurizer featurize = standard_featurizer(params.features);
  MotionFitter fit = standard_motion_fitter();
  double t_clips = 0;
  if (params.bulk_load) {
    if (Status x = db.set_bulk_load(true); !x) return x;
  }
  Status s = db.transaction([&]() -> Status {
    if (Status x = db.set_provenance(true, prov.str()); !x) return x;
    // Sets meta.feature_version on the empty database, so add_recording computes features.
    if (Status x = db.rebuild_features(featurize, kFeatureVersion, false); !x) return x;
    std::int64_t done = 0, next_report = 0;
    for (std::size_t ci = 0; ci < specs.size(); ++ci) {
      const content::ClipSpec& spec = specs[ci];
      auto tc = clock::now();
      sim::CrowdClip clip;
      if (!content::make_clip(spec.name, agents, params.seed + ci, &clip))
        return Status::Error("content::make_clip failed for '" + spec.name + "'");
      if (clip.label.empty()) clip.label = spec.label;
      std::int64_t cid = 0;
      if (Status x = db.add_clip(clip, &cid); !x) return x;
      sim::CrowdMotion m;
      if (Status x = fit(clip, &m); !x)
        return Status::Error("clip '" + spec.name + "': " + x.message());
      m.label = clip.label;
      if (Status x = db.set_motion(cid, m); !x)
        return Status::Error("clip '" + spec.name + "': " + x.message());
      t_clips += std::chrono::duration<double>(clock::now() - tc).count();
      ++st.clips;
      for (std::size_t si = 0; si < styles.size(); ++si) {
        std::uint64_t seed = params.seed * 1000003ull + ci * 7919ull + si * 104729ull;
        std::vector<Recording> recs =
            synthesize_gestures(clip, clip.label, *styles[si], per_style, seed);
        for (const Recording& r : recs) {
          if (params.max_recordings > 0 && done >= params.max_recordings) break;
          std::int64_t rid = 0;
          if (Status x = db.add_recording(r, &rid, &featurize); !x)
            return Status::Error("clip '" + spec.name + "', style " + styles[si]->name + ": " +
                                 x.message());
          ++done;
          if (progress && done >= next_report) {
            progress(done, total);
            next_report = done + std::max<std::int64_t>(1, total / 100);
          }
        }
      }
      if (params.max_recordings > 0 && done >= params.max_recordings) break;
    }
    st.recordings = done;
    if (progress) progress(done, total);
    return Status::Ok();
  });
  if (params.bulk_load) {
    Status x = db.set_bulk_load(false);
    if (s && !x) s = x;
  }
  st.styles = static_cast<std::int64_t>(styles.size());
  st.seconds_total = std::chrono::duration<double>(clock::now() - t0).count();
  st.seconds_clips = t_clips;
  st.seconds_gestures = st.seconds_total - t_clips;
  if (stats) *stats = st;
  return s;
}

}  // namespace control
