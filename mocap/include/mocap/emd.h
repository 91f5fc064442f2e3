// emd.h - exact Earth Mover's Distance, and the EMD between two interaction-mesh frames.
//
// emd() solves the balanced transportation problem exactly with a network simplex specialised to
// the dense bipartite problem (emd_transport, mocap/src/emd_simplex.cpp: row-minimum initial
// basis, block-search pricing by rows, implicit arcs). Masses are scaled to 2^40 integer units
// and rounded by largest remainder so both sides balance exactly (flows are exact integers);
// costs and dual potentials are double. emd_lemon() is the reference: LEMON's NetworkSimplex on
// integer-scaled costs. Both recompute the returned cost in double from the optimal flow, and
// agree with POT's ot.emd2 to about 1e-11 relative (tests/mocap/test_emd.cpp checks 1e-9).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "mocap/mesh.h"

namespace mocap::interaction {

/// A transported amount from source item i to target item j.
struct Flow {
  int i, j;
  double amount;
};

/// Exact EMD between histograms a (n items) and b (m items) with ground costs `cost`
/// (row-major n x m, finite, >= 0). a and b are non-negative with positive totals; each is
/// normalised to total 1 (so the result is the cost per unit mass). If `flow` is given it
/// receives the optimal flow (amounts sum to 1). Returns -1 on invalid input (sizes 0, negative
/// or non-finite values).
double emd(const std::vector<double>& a, const std::vector<double>& b,
           const std::vector<double>& cost, std::vector<Flow>* flow = nullptr);

/// Solver statistics of one emd_transport call.
struct EmdStats {
  int64_t pivots = 0;     ///< simplex pivots after the initial basis
  bool fallback = false;  ///< the pivot budget ran out and LEMON solved it (guards cycling)
};

/// The dedicated transportation simplex behind emd() (same contract), with statistics.
double emd_transport(const std::vector<double>& a, const std::vector<double>& b,
                     const std::vector<double>& cost, std::vector<Flow>* flow = nullptr,
                     EmdStats* stats = nullptr);

/// Reference solver (same contract): LEMON's NetworkSimplex on a SmartDigraph with costs
/// scaled to int64 (largest cost = 2^40). Slower; kept for cross-checks and the benchmark.
double emd_lemon(const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<double>& cost, std::vector<Flow>* flow = nullptr);

/// How two frames' edge sets are compared.
struct FrameDistanceOptions {
  enum class Weights { Uniform, InverseLength };
  Weights weights = Weights::InverseLength;  ///< larger weight for shorter (closer-contact) edges
  double length_scale = 0.1;       ///< m; InverseLength weight = 1 / (length + length_scale) [> 0]
  double position_weight = 1.0;    ///< per metre of summed endpoint distance [>= 0]
  double direction_weight = 0.5;   ///< multiplies 1/2 (1 - cos theta) of the edge angle [>= 0]
  uint32_t part_mask = kAllParts;  ///< keep only edges with an endpoint in these parts; a frame
                                   ///< with no such edge keeps all its edges
  bool operator==(const FrameDistanceOptions&) const = default;
};

/// A frame's edges prepared for comparison: weights (total 1), endpoints, unit directions.
struct FrameSignature {
  std::vector<double> w;
  std::vector<Vec3> pa, pb, dir;
  std::vector<BodyPart> part_a, part_b;
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();  ///< weighted (pa, pb)
  Vec3 mean_dir = Vec3::Zero();  ///< weighted mean of the unit directions
  int size() const { return static_cast<int>(w.size()); }
};

FrameSignature make_signature(const FrameMesh& m, const FrameDistanceOptions& o);

/// Ground distance between edge i of x and edge j of y:
/// position_weight * (|pa_i - pa_j| + |pb_i - pb_j|) + direction_weight * (1 - cos theta) / 2.
double edge_ground_distance(const FrameSignature& x, int i, const FrameSignature& y, int j,
                            const FrameDistanceOptions& o);

/// Contributions of each body part of person A and of person B to a distance (they sum to it):
/// each matched edge pair's cost is split half to the A-endpoint's part, half to the B-endpoint's.
struct PartBreakdown {
  std::array<double, kBodyPartCount> a{}, b{};
  double total() const;
  PartBreakdown& operator+=(const PartBreakdown& o);
  PartBreakdown& operator*=(double s);
};

/// EMD between two frames (see FrameDistanceOptions). `breakdown` (optional) is accumulated into.
double frame_distance(const FrameSignature& x, const FrameSignature& y,
                      const FrameDistanceOptions& o, PartBreakdown* breakdown = nullptr);

/// frame_distance for a search: the exact distance when it is <= `budget`, otherwise a value
/// above `budget` that does not exceed it (the relaxed bound max(sum_i w_i min_j c_ij,
/// sum_j w_j min_i c_ij), tried before the transport problem is solved).
/// `solved` (optional) tells whether the transport problem was solved.
double frame_distance_bounded(const FrameSignature& x, const FrameSignature& y,
                              const FrameDistanceOptions& o, double budget, bool* solved = nullptr);

/// Cheap lower bound of frame_distance (centroid bound): position_weight * (|mean_a(x) -
/// mean_a(y)| + |mean_b(x) - mean_b(y)|) + direction_weight / 4 * |mean_dir(x) - mean_dir(y)|^2.
/// Valid because an EMD with a sum of ground costs is >= the sum of the EMDs of the terms, the
/// EMD of |p - q| is >= the distance of the means, and (1 - cos)/2 = |d - e|^2 / 4 for unit
/// vectors, convex, so its EMD is >= |mean d - mean e|^2 / 4 (Jensen).
double frame_distance_lower_bound(const FrameSignature& x, const FrameSignature& y,
                                  const FrameDistanceOptions& o);

}  // namespace mocap::interaction
