// retrieval.h - clips of two-person interaction, clip distances over time, and an index of
// clips searched with top-k, lower bounds, both cores and user constraints.
//
// A clip is a pair motion resampled to ClipOptions::fps with its per-frame interaction meshes
// cached. The clip distance is DTW (banded) over frame EMDs. Order of the two people: by
// default the distance is the minimum over the two assignments (A<->A or A<->B), so swapping
// the people of either clip leaves it unchanged; with a role constraint the assignment that
// aligns the two leaders is used.
#pragma once
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mocap/dtw.h"
#include "mocap/emd.h"
#include "mocap/mesh.h"

namespace mocap::interaction {

struct ClipOptions {
  double fps = 3.0;  ///< clips are resampled to this rate (key frames), Hz [> 0]
  MeshOptions mesh;
};

struct Clip {
  std::string id;                 ///< e.g. "shaking/pair_1_rec_0"
  std::string cls;                ///< class label ("shaking"); may be empty
  int leader = -1;                ///< 0: person A leads, 1: person B leads, -1: unknown
  PairMotion motion;              ///< resampled
  std::vector<FrameMesh> meshes;  ///< one per frame
};

/// Resamples and meshes a motion (`threads` >= 1 for the meshes).
Clip make_clip(const PairMotion& m, const std::string& id, const std::string& cls, int leader,
               const ClipOptions& o = {}, int threads = 1);

enum class PersonOrder {
  MinOverOrder,  ///< min over both assignments of the people (order-invariant)
  AsRecorded,    ///< A with A
  MatchLeader    ///< align leaders (falls back to MinOverOrder if a leader is unknown)
};

struct ClipDistanceOptions {
  FrameDistanceOptions frame;
  DtwOptions dtw;
  PersonOrder order = PersonOrder::MinOverOrder;
};

/// Frame signatures of a clip for given frame options: [0] as recorded, [1] A/B swapped.
struct PreparedClip {
  std::vector<FrameSignature> sig[2];
};
PreparedClip prepare_clip(const Clip& c, const FrameDistanceOptions& o);

struct ClipMatch {
  double distance = 0;
  bool swapped = false;                   ///< the candidate's people were swapped to match
  std::vector<std::pair<int, int>> path;  ///< DTW path (query frame, candidate frame)
};

/// Clip distance (see file comment). `abandon_above` lets DTW stop early (returns +inf).
double clip_distance(const Clip& q, const PreparedClip& pq, const Clip& c, const PreparedClip& pc,
                     const ClipDistanceOptions& o, ClipMatch* match = nullptr,
                     double abandon_above = std::numeric_limits<double>::infinity());

/// Lower bound of clip_distance: DTW over the frames' centroid lower bounds (cheap).
double clip_lower_bound(const Clip& q, const PreparedClip& pq, const Clip& c,
                        const PreparedClip& pc, const ClipDistanceOptions& o);

/// Per-body-part breakdown of clip_distance(q, c) from the optimal flows along the DTW path,
/// weighted like the DTW sum (it adds up to the distance). Parts are those of q's people.
PartBreakdown explain_clip_distance(const Clip& q, const Clip& c, const ClipDistanceOptions& o,
                                    ClipMatch* match = nullptr);

/// Where a query clip occurs inside a long clip (subsequence DTW over frame EMDs, people order
/// as in `o`). Returns up to k non-overlapping matches, best first.
std::vector<SubsequenceMatch> find_in_recording(const Clip& query, const Clip& recording,
                                                const ClipDistanceOptions& o, int k = 1,
                                                int threads = 2);

/// An in-memory index of clips.
class ClipIndex {
 public:
  struct Query {
    int k = 5;                     ///< results [>= 1]
    std::string class_filter;      ///< only clips of this class ("" = all)
    ClipDistanceOptions distance;  ///< includes part mask and person-order (role) constraint
    bool use_lower_bounds = true;  ///< prune with clip_lower_bound and early abandoning
    int threads = 2;               ///< worker threads [>= 1]
    int exclude = -1;              ///< index of a clip to skip (leave-one-out)
  };
  struct Hit {
    int index;
    double distance;
    bool swapped;
  };
  struct Stats {
    int candidates = 0;      ///< clips passing the class filter
    int evaluated = 0;       ///< clips whose DTW over frame EMDs was run (possibly abandoned)
    int pruned = 0;          ///< skipped by the lower bound, or DTW abandoned early
    int64_t frame_emds = 0;  ///< frame EMDs solved (transport problems)
    int64_t frame_cost_matrices = 0;  ///< frame pairs whose ground costs were computed (the
                                      ///< relaxed bound rejected the rest of them unsolved)
    int64_t frame_emds_unpruned = 0;  ///< frame EMDs a query without pruning would solve
    double prepare_s = 0;             ///< signatures (query; index cache if cold)
    double lower_bound_s = 0;         ///< lower bounds + sorting
    double exact_s = 0;               ///< DTW over frame EMDs
  };

  void add(Clip c);
  size_t size() const { return clips_.size(); }
  const Clip& clip(size_t i) const { return clips_[i]; }
  /// Top-k clips nearest to q, nearest first.
  std::vector<Hit> query(const Clip& q, const Query& opt, Stats* stats = nullptr) const;

 private:
  const std::vector<PreparedClip>& prepared(const FrameDistanceOptions& o) const;
  std::vector<Clip> clips_;
  mutable std::mutex mutex_;
  mutable std::vector<std::pair<FrameDistanceOptions, std::vector<PreparedClip>>> cache_;
};

}  // namespace mocap::interaction
