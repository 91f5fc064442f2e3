// adapt_plot.h - the adaptation figure (cairo PNG) of an interaction adaptation (mocap/adapt.h).
#pragma once
#include <string>

#include "mocap/adapt.h"

namespace mocap::interaction {

/// Figure: before (baseline, grey) and after (adapted, colour) skeletons at key frames, side
/// view in the canonical frame, and the critical distances over time (reference, baseline,
/// adapted). PNG via cairo.
sim::Status write_adapt_png(const std::string& path, const PairMotion& original,
                            const AdaptResult& r, const AdaptMetrics& mt, const std::string& title,
                            int width = 1100, int height = 720);

}  // namespace mocap::interaction
