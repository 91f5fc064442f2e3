// interaction_plot.h - PNG figures (cairo) for interaction retrieval: a per-body-part heat map
// drawn on the two skeletons, and a 2-D map (MDS) of a clip collection.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mocap/emd.h"
#include "mocap/interaction.h"

namespace mocap::interaction {

/// Side view (canonical frame: X from A to B, Y up) of frame `frame` of `m`, bones coloured by
/// the breakdown (person A's parts from b.a, B's from b.b; white = 0, red = the largest part),
/// the frame's inter-person mesh edges in grey, and a legend with each part's share.
sim::Status write_breakdown_png(const std::string& path, const PairMotion& m, int frame,
                                const FrameMesh& mesh, const PartBreakdown& b,
                                const std::string& title, int width = 640, int height = 420);

/// Scatter plot of 2-D coordinates with a colour per label and the item names.
sim::Status write_map_png(const std::string& path, const Eigen::MatrixXd& xy,
                          const std::vector<std::string>& labels,
                          const std::vector<std::string>& names, const std::string& title,
                          int width = 640, int height = 520);

/// Grey-scale distance matrix image with label ticks.
sim::Status write_matrix_png(const std::string& path, const std::vector<std::vector<double>>& d,
                             const std::vector<std::string>& labels, const std::string& title,
                             int cell = 14);

}  // namespace mocap::interaction
