// delaunay_cgal.cpp - the only translation unit that includes CGAL (compile time ~12 s).
// Implements delaunay_edges() of mesh.h.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>

#include "mocap/mesh.h"

namespace mocap::interaction {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;
}  // namespace

std::vector<std::array<int, 2>> delaunay_edges(const std::vector<Vec3>& points, int* dimension) {
  std::vector<std::array<int, 2>> edges;
  if (dimension) *dimension = -1;
  if (points.empty()) return edges;
  Delaunay dt;
  // One at a time: a new vertex gets the point's index; a duplicate returns the existing vertex
  // (whose index stays that of the first copy).
  Delaunay::Vertex_handle hint;
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i];
    const size_t before = dt.number_of_vertices();
    Delaunay::Vertex_handle v = dt.insert(K::Point_3(p.x(), p.y(), p.z()), hint);
    if (dt.number_of_vertices() > before) v->info() = static_cast<int>(i);
    hint = v;
  }
  if (dimension) *dimension = dt.dimension();
  if (dt.dimension() < 1) return edges;
  edges.reserve(dt.number_of_finite_edges());
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    int i = e->first->vertex(e->second)->info();
    int j = e->first->vertex(e->third)->info();
    if (i > j) std::swap(i, j);
    if (i != j) edges.push_back({i, j});
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

}  // namespace mocap::interaction
