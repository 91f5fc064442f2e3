// mesh.cpp - interaction meshes (see mesh.h). The Delaunay step is in delaunay_cgal.cpp.
#include "mocap/mesh.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "parallel_each.h"

namespace mocap::interaction {

void canonical_frame(const Pose& a, const Pose& b, Pose* ca, Pose* cb) {
  Vec3 centre = Vec3::Zero(), ma = Vec3::Zero(), mb = Vec3::Zero();
  for (const Vec3& p : a) ma += p;
  for (const Vec3& p : b) mb += p;
  const double na = std::max<size_t>(a.size(), 1), nb = std::max<size_t>(b.size(), 1);
  centre = (ma + mb) / (na + nb);
  const Vec3 d = mb / nb - ma / na;
  double c = 1, s = 0;
  const double h = std::hypot(d.x(), d.z());
  if (h > 1e-9) {
    c = d.x() / h;
    s = d.z() / h;
  }
  // Rotation about +Y taking (d.x, ., d.z) to (h, ., 0): x' = c x + s z, z' = -s x + c z.
  auto tf = [&](const Vec3& p) {
    const Vec3 q = p - centre;
    return Vec3(c * q.x() + s * q.z(), q.y(), -s * q.x() + c * q.z());
  };
  ca->resize(a.size());
  cb->resize(b.size());
  for (size_t i = 0; i < a.size(); ++i) (*ca)[i] = tf(a[i]);
  for (size_t i = 0; i < b.size(); ++i) (*cb)[i] = tf(b[i]);
}

void sample_points(const Pose& p, const Skeleton& s, const MeshOptions& o, std::vector<Vec3>* pts,
                   std::vector<BodyPart>* parts) {
  assert(p.size() == s.joints.size() && "pose size must match the skeleton's joint count");
  pts->clear();
  parts->clear();
  for (size_t j = 0; j < p.size(); ++j) {
    pts->push_back(p[j]);
    parts->push_back(s.part[j]);
  }
  const int k = std::clamp(o.samples_per_bone, 0, 16);
  for (size_t bi = 0; bi < s.bones.size(); ++bi) {
    const Vec3& p0 = p[s.bones[bi][0]];
    const Vec3& p1 = p[s.bones[bi][1]];
    for (int i = 1; i <= k; ++i) {
      const double t = static_cast<double>(i) / (k + 1);
      pts->push_back((1 - t) * p0 + t * p1);
      parts->push_back(s.bone_part(static_cast<int>(bi)));
    }
  }
}

FrameMesh build_frame_mesh(const Pose& a, const Pose& b, const Skeleton& s, const MeshOptions& o) {
  FrameMesh mesh;
  if (a.empty() || b.empty()) return mesh;
  Pose ca, cb;
  canonical_frame(a, b, &ca, &cb);
  std::vector<Vec3> pa, pb;
  std::vector<BodyPart> la, lb;
  sample_points(ca, s, o, &pa, &la);
  sample_points(cb, s, o, &pb, &lb);
  const int na = static_cast<int>(pa.size());
  std::vector<Vec3> all = pa;
  all.insert(all.end(), pb.begin(), pb.end());
  int dim = 3;
  const auto edges = delaunay_edges(all, &dim);
  mesh.delaunay_dimension = dim;
  for (const auto& e : edges) {
    if (e[0] < na && e[1] >= na) {
      mesh.edges.push_back({pa[e[0]], pb[e[1] - na], la[e[0]], lb[e[1] - na]});
    }
  }
  if (mesh.edges.empty()) {
    // All points coincide (or A and B share every point): use the closest pair.
    double best = std::numeric_limits<double>::infinity();
    int bi = 0, bj = 0;
    for (int i = 0; i < na; ++i)
      for (size_t j = 0; j < pb.size(); ++j) {
        const double d = (pa[i] - pb[j]).squaredNorm();
        if (d < best) best = d, bi = i, bj = static_cast<int>(j);
      }
    mesh.edges.push_back({pa[bi], pb[bj], la[bi], lb[bj]});
  }
  return mesh;
}

std::vector<FrameMesh> build_meshes(const PairMotion& m, const MeshOptions& o, int threads) {
  std::vector<FrameMesh> out(m.frames());
  sim::ThreadPool pool(detail::pool_threads(std::min(threads, m.frames())));
  detail::parallel_each(pool, m.frames(),
                        [&](int f) { out[f] = build_frame_mesh(m.a[f], m.b[f], m.skeleton, o); });
  return out;
}

FrameMesh swap_mesh(const FrameMesh& m) {
  FrameMesh r;
  r.delaunay_dimension = m.delaunay_dimension;
  r.edges.reserve(m.edges.size());
  auto rot = [](const Vec3& p) { return Vec3(-p.x(), p.y(), -p.z()); };
  for (const MeshEdge& e : m.edges) r.edges.push_back({rot(e.pb), rot(e.pa), e.part_b, e.part_a});
  return r;
}

}  // namespace mocap::interaction
