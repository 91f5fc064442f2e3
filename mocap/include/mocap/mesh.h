// mesh.h - interaction meshes: the edges of a 3-D Delaunay tetrahedralisation over both people's
// joints (plus points sampled along their bones) that join person A to person B.
//
// Frames are first canonicalised (canonical_frame): translated so the pair's centre (mean of all
// joints of both people) is at the origin, and rotated about the vertical (+Y) axis so that the
// horizontal direction from A's joint centroid to B's points along +X. The mesh is then
// invariant to where the pair stands and faces in the room.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "mocap/interaction.h"

namespace mocap::interaction {

/// Edges (i, j), i < j, of the 3-D Delaunay triangulation of `points` (CGAL, exact predicates).
/// Degenerate input still gives an answer: coplanar points give the 2-D Delaunay edges,
/// collinear points the chain, duplicates are merged (their edges go to the first copy).
/// Fewer than 2 distinct points give no edges. `dimension` (optional) receives the
/// triangulation's dimension (3, or 2/1/0 for flat input; -1 for no points).
std::vector<std::array<int, 2>> delaunay_edges(const std::vector<Vec3>& points,
                                               int* dimension = nullptr);

struct MeshOptions {
  int samples_per_bone = 1;  ///< points inserted evenly inside each bone [0, 16]
};

/// One edge joining a point of A to a point of B.
struct MeshEdge {
  Vec3 pa, pb;      ///< endpoint on person A, on person B (canonical frame, metres)
  BodyPart part_a;  ///< body part of the A endpoint
  BodyPart part_b;  ///< body part of the B endpoint
  double length() const { return (pb - pa).norm(); }
};

/// The inter-person edges of one frame.
struct FrameMesh {
  std::vector<MeshEdge> edges;
  int delaunay_dimension = 3;  ///< 3 normally; 2 or 1 for degenerate (flat) frames
};

/// Canonical placement of a frame (see the file comment): returns the transformed poses.
void canonical_frame(const Pose& a, const Pose& b, Pose* ca, Pose* cb);

/// Points of one person: joints then `samples_per_bone` points inside each bone, with parts.
void sample_points(const Pose& p, const Skeleton& s, const MeshOptions& o, std::vector<Vec3>* pts,
                   std::vector<BodyPart>* parts);

/// The interaction mesh of one frame (canonicalised inside). Always has at least one edge when
/// both poses are non-empty: if the triangulation gives no A-B edge (all points coincide), the
/// closest A-B point pair is used.
FrameMesh build_frame_mesh(const Pose& a, const Pose& b, const Skeleton& s, const MeshOptions& o);

/// Meshes of every frame of a motion (uses `threads` worker threads [>= 1]).
std::vector<FrameMesh> build_meshes(const PairMotion& m, const MeshOptions& o, int threads = 1);

/// The same mesh seen with A and B swapped (edges reversed, then re-canonicalised: a rotation
/// by 180 degrees about +Y, since the A->B heading flips).
FrameMesh swap_mesh(const FrameMesh& m);

}  // namespace mocap::interaction
