// nav.cpp - see nav.h. Recast builds the mesh on a flat heightfield: the world rectangle is
// rasterised as walkable ground, every obstacle's interior and edges are marked non-walkable
// in the compact heightfield (scanline fill, so concave polygons are exact), the walkable area
// is eroded by the agent radius, then regions, contours and polygons follow the usual Recast
// pipeline (Mononen, Recast Navigation, 2009-). Detour answers the queries. World (x, y) is
// Detour (x, 0, y).
//
// [SECTION] Obstacle checks
// [SECTION] Build
// [SECTION] Queries
#include "sim/nav.h"

#include <DetourCommon.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourNavMeshQuery.h>
#include <Recast.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

namespace sim {
namespace {

// [SECTION] Obstacle checks

std::vector<Vec2> clean_vertices(const Obstacle& o, bool* finite) {
  std::vector<Vec2> v;
  *finite = true;
  for (const Vec2& p : o.vertices) {
    if (!is_finite(p)) {
      *finite = false;
      return {};
    }
    if (v.empty() || length_sq(p - v.back()) > 1e-18) v.push_back(p);
  }
  while (v.size() > 1 && length_sq(v.front() - v.back()) <= 1e-18) v.pop_back();
  return v;
}

// Proper or touching intersection of segments ab and cd (collinear overlaps included).
bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on = [](Vec2 p, Vec2 q, Vec2 r, double dd) {  // r collinear with pq and within its box
    return dd == 0 && std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) &&
           std::min(p.y, q.y) <= r.y && r.y <= std::max(p.y, q.y);
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

bool inside_polygon(const std::vector<Vec2>& v, Vec2 p) {
  bool in = false;
  for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y > p.y) != (v[j].y > p.y) &&
        p.x < v[j].x + (p.y - v[j].y) * (v[i].x - v[j].x) / (v[i].y - v[j].y))
      in = !in;
  }
  return in;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}
std::string fmt(Vec2 p) {
  char b[64];
  std::snprintf(b, sizeof b, "(%.2f, %.2f)", p.x, p.y);
  return b;
}

constexpr unsigned short kWalkFlag = 1;

}  // namespace

Status check_obstacles(const std::vector<Obstacle>& obstacles,
                       std::vector<std::pair<int, int>>* overlaps) {
  constexpr size_t kMaxVertices = 20000;
  std::vector<std::vector<Vec2>> polys(obstacles.size());
  std::vector<Vec2> lo(obstacles.size()), hi(obstacles.size());
  for (size_t k = 0; k < obstacles.size(); ++k) {
    const std::string where = "obstacle " + std::to_string(k);
    bool finite = true;
    std::vector<Vec2> v = clean_vertices(obstacles[k], &finite);
    if (!finite) return Status::Error(where + ": a vertex is not a finite number");
    if (v.size() > kMaxVertices)
      return Status::Error(where + ": more than " + std::to_string(kMaxVertices) + " vertices");
    if (v.size() < 2) return Status::Error(where + ": needs at least 2 distinct vertices");
    const size_t m = v.size();
    if (m >= 3) {
      double area = 0;
      for (size_t i = 0; i < m; ++i) area += cross(v[i], v[(i + 1) % m]);
      if (std::fabs(area) < 1e-12)
        return Status::Error(where + ": polygon has no area (collinear vertices)");
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = i + 2; j < m; ++j) {
          if (i == 0 && j == m - 1) continue;  // adjacent through the closing edge
          if (segments_intersect(v[i], v[(i + 1) % m], v[j], v[(j + 1) % m]))
            return Status::Error(where + ": edges " + std::to_string(i) + " and " +
                                 std::to_string(j) + " cross (self-intersecting polygon near " +
                                 fmt(v[j]) + "); split it into simple polygons");
        }
      }
    }
    lo[k] = hi[k] = v[0];
    for (const Vec2& p : v) {
      lo[k] = {std::min(lo[k].x, p.x), std::min(lo[k].y, p.y)};
      hi[k] = {std::max(hi[k].x, p.x), std::max(hi[k].y, p.y)};
    }
    polys[k] = std::move(v);
  }
  if (overlaps) {
    overlaps->clear();
    for (size_t a = 0; a < polys.size(); ++a) {
      for (size_t b = a + 1; b < polys.size(); ++b) {
        if (lo[a].x > hi[b].x || lo[b].x > hi[a].x || lo[a].y > hi[b].y || lo[b].y > hi[a].y)
          continue;
        const auto& p = polys[a];
        const auto& q = polys[b];
        bool hit = (p.size() >= 3 && inside_polygon(p, q[0])) ||
                   (q.size() >= 3 && inside_polygon(q, p[0]));
        const size_t mp = p.size() == 2 ? 1 : p.size(), mq = q.size() == 2 ? 1 : q.size();
        for (size_t i = 0; i < mp && !hit; ++i)
          for (size_t j = 0; j < mq && !hit; ++j)
            hit = segments_intersect(p[i], p[(i + 1) % p.size()], q[j], q[(j + 1) % q.size()]);
        if (hit) overlaps->push_back({static_cast<int>(a), static_cast<int>(b)});
      }
    }
  }
  return Status::Ok();
}

// [SECTION] Build

struct NavMesh::Impl {
  NavMeshDef def;
  NavBuildReport report;
  dtNavMesh* nav = nullptr;
  // Detour query objects (each holds the search state of one query at a time): one per thread
  // querying at once, lent by QueryLease and kept for the next query.
  mutable std::mutex query_mutex;
  mutable std::vector<dtNavMeshQuery*> queries;  // all of them (owned)
  mutable std::vector<dtNavMeshQuery*> idle;     // the ones not lent out
  dtQueryFilter filter;
  std::vector<unsigned char> tile_copy;
  std::vector<int> island;  // island index per polygon (index within the single tile)
  Vec2 wmin, wmax;
  std::vector<NavPost> posts;
  std::unique_ptr<NavMesh> walls;  // the mesh without the posts (null when there are none)

  ~Impl() { clear(); }
  void clear() {
    for (dtNavMeshQuery* q : queries) dtFreeNavMeshQuery(q);
    queries.clear();
    idle.clear();
    if (nav) dtFreeNavMesh(nav);
    nav = nullptr;
    tile_copy.clear();
    island.clear();
    posts.clear();
    walls.reset();
    report = NavBuildReport();
  }
  static void to3(Vec2 p, float* o) {
    o[0] = static_cast<float>(p.x);
    o[1] = 0;
    o[2] = static_cast<float>(p.y);
  }
  static Vec2 to2(const float* o) { return {o[0], o[2]}; }
  // Nearest polygon to p with a growing search box; 0 if none within max_r. A hit farther
  // than the box's half size is checked again with a box that holds every nearer point.
  // A query object for this thread until the lease ends (nullptr if Detour cannot make one).
  dtNavMeshQuery* lend() const {
    std::lock_guard<std::mutex> lock(query_mutex);
    if (!idle.empty()) {
      dtNavMeshQuery* q = idle.back();
      idle.pop_back();
      return q;
    }
    dtNavMeshQuery* q = dtAllocNavMeshQuery();
    if (!q) return nullptr;
    if (dtStatusFailed(q->init(nav, 8192))) {
      dtFreeNavMeshQuery(q);
      return nullptr;
    }
    queries.push_back(q);
    return q;
  }
  void give_back(dtNavMeshQuery* q) const {
    std::lock_guard<std::mutex> lock(query_mutex);
    idle.push_back(q);
  }
  struct QueryLease {
    const Impl& s;
    dtNavMeshQuery* q;
    explicit QueryLease(const Impl& impl) : s(impl), q(impl.lend()) {}
    ~QueryLease() {
      if (q) s.give_back(q);
    }
    QueryLease(const QueryLease&) = delete;
    QueryLease& operator=(const QueryLease&) = delete;
  };
  dtPolyRef nearest(dtNavMeshQuery* query, Vec2 p, Vec2* snapped, double max_r,
                    double r0 = 0.5) const {
    float c[3], np[3];
    to3(p, c);
    auto find = [&](double r, dtPolyRef* ref) {
      const float ext[3] = {static_cast<float>(r), 1.0f, static_cast<float>(r)};
      *ref = 0;
      return dtStatusSucceed(query->findNearestPoly(c, ext, &filter, ref, np)) && *ref;
    };
    for (double r = r0;; r *= 4) {
      dtPolyRef ref = 0;
      if (find(r, &ref)) {
        const double d = length(to2(np) - p);
        if (d > r) {
          dtPolyRef ref2 = 0;
          float keep[3] = {np[0], np[1], np[2]};
          if (find(d * 1.001 + 1e-3, &ref2)) {
            ref = ref2;
          } else {
            dtVcopy(np, keep);
          }
        }
        if (snapped) *snapped = to2(np);
        return ref;
      }
      if (r >= max_r) return 0;
    }
  }
  int poly_index(dtPolyRef ref) const { return static_cast<int>(nav->decodePolyIdPoly(ref)); }
  double world_diag() const { return length(wmax - wmin) + 1; }
};

NavMesh::NavMesh() : impl_(std::make_unique<Impl>()) {}
NavMesh::~NavMesh() = default;

bool NavMesh::ready() const {
  return impl_->nav != nullptr;
}
const NavBuildReport& NavMesh::report() const {
  return impl_->report;
}
const NavMeshDef& NavMesh::def() const {
  return impl_->def;
}
double NavMesh::agent_radius() const {
  return impl_->def.agent_radius;
}

namespace {
// Marks the cells a segment passes through as non-walkable.
void mark_segment(rcCompactHeightfield& chf, Vec2 a, Vec2 b) {
  const double cs = chf.cs;
  const double len = length(b - a);
  const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * cs))));
  for (int k = 0; k <= steps; ++k) {
    const Vec2 p = a + (b - a) * (static_cast<double>(k) / steps);
    const int x = static_cast<int>(std::floor((p.x - chf.bmin[0]) / cs));
    const int z = static_cast<int>(std::floor((p.y - chf.bmin[2]) / cs));
    if (x < 0 || z < 0 || x >= chf.width || z >= chf.height) continue;
    const rcCompactCell& c = chf.cells[x + z * chf.width];
    for (unsigned i = c.index, e = c.index + c.count; i < e; ++i) chf.areas[i] = RC_NULL_AREA;
  }
}
// Marks cells whose centre lies inside the polygon (even-odd scanline fill).
void mark_polygon(rcCompactHeightfield& chf, const std::vector<Vec2>& v) {
  const double cs = chf.cs;
  double ylo = v[0].y, yhi = v[0].y;
  for (const Vec2& p : v) ylo = std::min(ylo, p.y), yhi = std::max(yhi, p.y);
  const int z0 = std::max(0, static_cast<int>(std::floor((ylo - chf.bmin[2]) / cs)));
  const int z1 = std::min(chf.height - 1, static_cast<int>(std::ceil((yhi - chf.bmin[2]) / cs)));
  std::vector<double> xs;
  for (int z = z0; z <= z1; ++z) {
    const double y = chf.bmin[2] + (z + 0.5) * cs;
    xs.clear();
    for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
      if ((v[i].y > y) != (v[j].y > y))
        xs.push_back(v[j].x + (y - v[j].y) * (v[i].x - v[j].x) / (v[i].y - v[j].y));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int xa = std::max(0, static_cast<int>(std::ceil((xs[k] - chf.bmin[0]) / cs - 0.5)));
      const int xb = std::min(chf.width - 1,
                              static_cast<int>(std::floor((xs[k + 1] - chf.bmin[0]) / cs - 0.5)));
      for (int x = xa; x <= xb; ++x) {
        const rcCompactCell& c = chf.cells[x + z * chf.width];
        for (unsigned i = c.index, e = c.index + c.count; i < e; ++i) chf.areas[i] = RC_NULL_AREA;
      }
    }
  }
}

struct RecastScratch {
  rcHeightfield* hf = nullptr;
  rcCompactHeightfield* chf = nullptr;
  rcContourSet* cset = nullptr;
  rcPolyMesh* pmesh = nullptr;
  ~RecastScratch() {
    if (hf) rcFreeHeightField(hf);
    if (chf) rcFreeCompactHeightfield(chf);
    if (cset) rcFreeContourSet(cset);
    if (pmesh) rcFreePolyMesh(pmesh);
  }
};
}  // namespace

Status NavMesh::build(const std::vector<Obstacle>& obstacles, Vec2 world_min, Vec2 world_max,
                      const NavMeshDef& def, NavBuildReport* report_out) {
  const auto t_start = std::chrono::steady_clock::now();
  Impl& s = *impl_;
  s.clear();
  auto fail = [&](const std::string& m) { return Status::Error("navigation mesh: " + m); };
  if (!is_finite(world_min) || !is_finite(world_max) || !(world_max.x > world_min.x) ||
      !(world_max.y > world_min.y))
    return fail("world rectangle must be finite with max > min, got " + fmt(world_min) + " - " +
                fmt(world_max));
  if (world_max.x - world_min.x > 1e5 || world_max.y - world_min.y > 1e5)
    return fail("world rectangle larger than 100 km");
  if (!(def.agent_radius >= 0.05 && def.agent_radius <= 5))
    return fail("agent_radius must be in [0.05, 5] m, got " + fmt(def.agent_radius));
  if (!(def.cell_size < 0 || (def.cell_size >= 0.02 && def.cell_size <= 2)))
    return fail("cell_size must be in [0.02, 2] m (or < 0 for automatic), got " +
                fmt(def.cell_size));
  if (def.max_cells < 10000 || def.max_cells > 50000000)
    return fail("max_cells must be in [1e4, 5e7]");
  if (def.max_path_polys < 16 || def.max_path_polys > 65535)
    return fail("max_path_polys must be in [16, 65535]");
  if (!(def.post_size >= 0 && def.post_size <= 50))
    return fail("post_size must be in [0, 50] m, got " + fmt(def.post_size));
  std::vector<std::pair<int, int>> overlaps;
  if (Status st = check_obstacles(obstacles, &overlaps); !st) return fail(st.message());
  s.def = def;
  s.wmin = world_min;
  s.wmax = world_max;
  NavBuildReport rep;
  for (const auto& [a, b] : overlaps)
    rep.warnings.push_back("obstacles " + std::to_string(a) + " and " + std::to_string(b) +
                           " overlap (merged into one blocked area)");

  const double wx = world_max.x - world_min.x, wy = world_max.y - world_min.y;
  double cs = def.cell_size > 0 ? def.cell_size : def.agent_radius / 2;
  while ((wx / cs) * (wy / cs) > def.max_cells) cs *= 1.25;
  rep.cell_size = cs;
  const int gw = static_cast<int>(std::ceil(wx / cs)), gh = static_cast<int>(std::ceil(wy / cs));
  if (gw > 65000 || gh > 65000) return fail("world too large for cell size " + fmt(cs) + " m");
  const float ch = 0.2f;
  const float bmin[3] = {static_cast<float>(world_min.x), -1.0f, static_cast<float>(world_min.y)};
  const float bmax[3] = {static_cast<float>(world_min.x + gw * cs), 1.0f,
                         static_cast<float>(world_min.y + gh * cs)};
  const float fcs = static_cast<float>(cs);
  rcContext ctx(false);
  RecastScratch rs;
  rs.hf = rcAllocHeightfield();
  if (!rs.hf || !rcCreateHeightfield(&ctx, *rs.hf, gw, gh, bmin, bmax, fcs, ch))
    return fail("Recast could not allocate a " + std::to_string(gw) + " x " + std::to_string(gh) +
                " heightfield");
  // Ground: the world rectangle at y = 0 as two walkable triangles.
  const float g[12] = {bmin[0], 0, bmin[2], bmax[0], 0, bmin[2],
                       bmax[0], 0, bmax[2], bmin[0], 0, bmax[2]};
  const int tris[6] = {0, 2, 1, 0, 3, 2};
  const unsigned char areas[2] = {RC_WALKABLE_AREA, RC_WALKABLE_AREA};
  if (!rcRasterizeTriangles(&ctx, g, 4, tris, areas, 2, *rs.hf, 1))
    return fail("Recast could not rasterise the ground");
  rs.chf = rcAllocCompactHeightfield();
  if (!rs.chf || !rcBuildCompactHeightfield(&ctx, 10, 4, *rs.hf, *rs.chf))
    return fail("Recast could not build the compact heightfield");
  for (const Obstacle& o : obstacles) {
    bool finite = true;
    const std::vector<Vec2> v = clean_vertices(o, &finite);
    if (v.size() >= 3) mark_polygon(*rs.chf, v);
    const size_t m = v.size() == 2 ? 1 : v.size();
    for (size_t i = 0; i < m; ++i) mark_segment(*rs.chf, v[i], v[(i + 1) % v.size()]);
  }
  const int erode = static_cast<int>(std::ceil(def.agent_radius / cs - 1e-6));
  if (!rcErodeWalkableArea(&ctx, erode, *rs.chf)) return fail("Recast erosion failed");
  int walk_cells = 0;
  for (int i = 0; i < rs.chf->spanCount; ++i) walk_cells += rs.chf->areas[i] != RC_NULL_AREA;
  if (walk_cells == 0)
    return fail("no walkable area: the obstacles, widened by the agent radius " +
                fmt(def.agent_radius) + " m, cover the whole world rectangle");
  if (!rcBuildDistanceField(&ctx, *rs.chf)) return fail("Recast distance field failed");
  if (!rcBuildRegions(&ctx, *rs.chf, 0, 4, 20)) return fail("Recast region building failed");
  rs.cset = rcAllocContourSet();
  if (!rs.cset || !rcBuildContours(&ctx, *rs.chf, 1.3f, static_cast<int>(12 / cs), *rs.cset))
    return fail("Recast contour building failed");
  rs.pmesh = rcAllocPolyMesh();
  if (!rs.pmesh || !rcBuildPolyMesh(&ctx, *rs.cset, DT_VERTS_PER_POLYGON, *rs.pmesh))
    return fail("Recast polygon mesh building failed");
  if (rs.pmesh->npolys == 0)
    return fail("no walkable area large enough for an agent of radius " + fmt(def.agent_radius) +
                " m");
  for (int i = 0; i < rs.pmesh->npolys; ++i) rs.pmesh->flags[i] = kWalkFlag;

  dtNavMeshCreateParams p{};
  p.verts = rs.pmesh->verts;
  p.vertCount = rs.pmesh->nverts;
  p.polys = rs.pmesh->polys;
  p.polyAreas = rs.pmesh->areas;
  p.polyFlags = rs.pmesh->flags;
  p.polyCount = rs.pmesh->npolys;
  p.nvp = rs.pmesh->nvp;
  rcVcopy(p.bmin, rs.pmesh->bmin);
  rcVcopy(p.bmax, rs.pmesh->bmax);
  p.walkableHeight = 2.0f;
  p.walkableRadius = static_cast<float>(def.agent_radius);
  p.walkableClimb = 0.8f;
  p.cs = fcs;
  p.ch = ch;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&p, &data, &size))
    return fail("Detour could not create the mesh data (" + std::to_string(rs.pmesh->npolys) +
                " polygons, " + std::to_string(rs.pmesh->nverts) + " vertices)");
  s.tile_copy.assign(data, data + size);
  s.nav = dtAllocNavMesh();
  if (!s.nav || dtStatusFailed(s.nav->init(data, size, DT_TILE_FREE_DATA))) {
    if (!s.nav) dtFree(data);
    s.clear();
    return fail("Detour could not initialise the mesh");
  }
  if (dtNavMeshQuery* q = s.lend()) {
    s.give_back(q);
  } else {
    s.clear();
    return fail("Detour could not initialise the mesh query");
  }
  s.filter.setIncludeFlags(kWalkFlag);
  s.filter.setExcludeFlags(0);

  // Posts, and the mesh of the walls alone for the room between walls.
  std::vector<Obstacle> walls;
  for (const Obstacle& o : obstacles) {
    bool finite = true;
    const std::vector<Vec2> v = clean_vertices(o, &finite);
    NavPost post;
    for (const Vec2& q : v) post.centre += q;
    if (!v.empty()) post.centre = post.centre / static_cast<double>(v.size());
    for (const Vec2& q : v) post.radius = std::max(post.radius, length(q - post.centre));
    if (v.size() >= 3 && 2 * post.radius <= def.post_size) {
      s.posts.push_back(post);
    } else {
      walls.push_back(o);
    }
  }
  if (!s.posts.empty()) {
    NavMeshDef wdef = def;
    wdef.post_size = 0;
    wdef.cell_size = cs;
    s.walls = std::make_unique<NavMesh>();
    if (Status st = s.walls->build(walls, world_min, world_max, wdef); !st) {
      rep.warnings.push_back("the mesh without the posts failed (" + st.message() +
                             "); formations squeeze between posts instead of spreading round");
      s.walls.reset();
      s.posts.clear();
    }
  }

  // Islands: connected components over polygon links; areas from the polygons.
  const dtMeshTile* tile = static_cast<const dtNavMesh*>(s.nav)->getTile(0);
  const int np = tile->header->polyCount;
  s.island.assign(np, -1);
  std::vector<double> island_area;
  std::vector<int> stack;
  for (int i = 0; i < np; ++i) {
    if (s.island[i] >= 0) continue;
    const int id = static_cast<int>(island_area.size());
    island_area.push_back(0);
    stack.assign(1, i);
    s.island[i] = id;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const dtPoly& poly = tile->polys[k];
      double a = 0;
      for (int j = 0; j < poly.vertCount; ++j) {
        const float* va = &tile->verts[poly.verts[j] * 3];
        const float* vb = &tile->verts[poly.verts[(j + 1) % poly.vertCount] * 3];
        a += static_cast<double>(va[0]) * vb[2] - static_cast<double>(vb[0]) * va[2];
      }
      island_area[id] += std::fabs(a) / 2;
      for (unsigned l = poly.firstLink; l != DT_NULL_LINK; l = tile->links[l].next) {
        const int nb = s.poly_index(tile->links[l].ref);
        if (nb >= 0 && nb < np && s.island[nb] < 0) {
          s.island[nb] = id;
          stack.push_back(nb);
        }
      }
    }
  }
  rep.polygons = np;
  rep.islands = static_cast<int>(island_area.size());
  for (double a : island_area) rep.walkable_area += a;
  if (rep.islands > 1) {
    std::string w =
        "the walkable area is split into " + std::to_string(rep.islands) + " islands (m^2:";
    for (size_t k = 0; k < island_area.size() && k < 8; ++k) w += " " + fmt(island_area[k]);
    if (island_area.size() > 8) w += " ...";
    rep.warnings.push_back(w + "); agents cannot walk between them");
  }
  rep.build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  s.report = rep;
  if (report_out) *report_out = rep;
  return Status::Ok();
}

// [SECTION] Queries

Status NavMesh::nearest_walkable(Vec2 p, Vec2* out) const {
  const Impl& s = *impl_;
  if (!s.nav) return Status::Error("navigation mesh: not built");
  if (!is_finite(p)) return Status::Error("navigation mesh: query point is not finite");
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return Status::Error("navigation mesh: Detour could not make a query object");
  Vec2 q;
  if (!s.nearest(dq, p, &q, s.world_diag() + length(p - (s.wmin + s.wmax) * 0.5)))
    return Status::Error("navigation mesh: no walkable point near " + fmt(p));
  if (out) *out = q;
  return Status::Ok();
}

bool NavMesh::walkable(Vec2 p) const {
  const Impl& s = *impl_;
  if (!s.nav || !is_finite(p)) return false;
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return false;
  Vec2 q;
  return s.nearest(dq, p, &q, 0.5) && length_sq(q - p) <= 1e-4;
}

Status NavMesh::route(Vec2 from, Vec2 to, NavRoute* out) const {
  const Impl& s = *impl_;
  if (!s.nav) return Status::Error("navigation mesh: not built");
  if (!is_finite(from) || !is_finite(to))
    return Status::Error("navigation mesh: route end points must be finite");
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return Status::Error("navigation mesh: Detour could not make a query object");
  NavRoute r;
  r.requested_end = to;
  Vec2 a, b;
  const double far = s.world_diag() + length(from - (s.wmin + s.wmax) * 0.5) +
                     length(to - (s.wmin + s.wmax) * 0.5);
  const dtPolyRef sref = s.nearest(dq, from, &a, far);
  if (!sref) return Status::Error("navigation mesh: no walkable point near the start " + fmt(from));
  const dtPolyRef eref = s.nearest(dq, to, &b, far);
  if (!eref) return Status::Error("navigation mesh: no walkable point near the end " + fmt(to));
  if (length(b - to) > 0.01) {
    r.end_moved = true;
    r.note = "the destination " + fmt(to) +
             " is not walkable (inside an obstacle or off the map); going to the nearest "
             "walkable point " +
             fmt(b);
  }
  const int mp = s.def.max_path_polys;
  std::vector<dtPolyRef> polys(mp);
  int npoly = 0;
  float sp[3], ep[3];
  Impl::to3(a, sp);
  Impl::to3(b, ep);
  const dtStatus st = dq->findPath(sref, eref, sp, ep, &s.filter, polys.data(), &npoly, mp);
  if (dtStatusFailed(st) || npoly == 0)
    return Status::Error("navigation mesh: the route search from " + fmt(a) + " failed");
  Vec2 end = b;
  if (polys[npoly - 1] != eref) {
    float cp[3];
    bool over = false;
    dq->closestPointOnPoly(polys[npoly - 1], ep, cp, &over);
    end = Impl::to2(cp);
    const bool island = s.island[s.poly_index(sref)] != s.island[s.poly_index(eref)];
    r.reachable = false;
    const std::string why =
        island ? "the destination " + fmt(b) +
                     " lies on a walkable area the crowd cannot reach (another island)"
               : "the route to " + fmt(b) + " is longer than the search allows (" +
                     std::to_string(mp) + " polygons)";
    r.note = (r.note.empty() ? "" : r.note + "; ") + why +
             "; going to the nearest reachable point " + fmt(end);
  }
  Impl::to3(end, ep);
  constexpr int kMaxStraight = 512;
  float straight[kMaxStraight * 3];
  int ns = 0;
  if (dtStatusFailed(dq->findStraightPath(sp, ep, polys.data(), npoly, straight, nullptr, nullptr,
                                          &ns, kMaxStraight, 0)) ||
      ns == 0)
    return Status::Error("navigation mesh: string pulling of the route from " + fmt(a) + " failed");
  r.points.reserve(ns);
  for (int k = 0; k < ns; ++k) {
    const Vec2 q = Impl::to2(&straight[3 * k]);
    if (r.points.empty() || length_sq(q - r.points.back()) > 1e-8) r.points.push_back(q);
  }
  if (r.points.size() == 1) r.points.push_back(r.points[0]);
  for (size_t k = 1; k < r.points.size(); ++k) r.length += length(r.points[k] - r.points[k - 1]);
  *out = std::move(r);
  return Status::Ok();
}

bool NavMesh::straight_walkable(Vec2 a, Vec2 b) const {
  const Impl& s = *impl_;
  if (!s.nav || !is_finite(a) || !is_finite(b)) return false;
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return false;
  Vec2 q;
  const dtPolyRef ref = s.nearest(dq, a, &q, 0.5);
  if (!ref) return false;
  float sp[3], ep[3], t = 0, nrm[3];
  Impl::to3(q, sp);
  Impl::to3(b, ep);
  dtPolyRef path[256];
  int n = 0;
  if (dtStatusFailed(dq->raycast(ref, sp, ep, &s.filter, &t, nrm, path, &n, 256))) return false;
  return t > 1.0f;
}

double NavMesh::wall_distance(Vec2 p, double max_dist) const {
  const Impl& s = *impl_;
  if (!s.nav || !is_finite(p) || !(max_dist > 0)) return 0;
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return 0;
  Vec2 q;
  const dtPolyRef ref = s.nearest(dq, p, &q, 0.5);
  if (!ref || length_sq(q - p) > 1e-4) return 0;
  float c[3], hit[3], nrm[3], d = 0;
  Impl::to3(q, c);
  if (dtStatusFailed(
          dq->findDistanceToWall(ref, c, static_cast<float>(max_dist), &s.filter, &d, hit, nrm)))
    return 0;
  return std::min<double>(d, max_dist);
}

std::vector<CorridorSample> NavMesh::corridor(const std::vector<Vec2>& line, double step,
                                              double cap) const {
  const Impl& s = *impl_;
  std::vector<CorridorSample> out;
  if (!s.nav || line.size() < 2 || !(step > 0) || !(cap > 0)) return out;
  const Impl::QueryLease lease(s);
  dtNavMeshQuery* const dq = lease.q;
  if (!dq) return out;
  step = std::max(step, 0.01);
  auto ray = [&](dtPolyRef ref, Vec2 from, Vec2 dir) {
    float sp[3], ep[3], t = 0, nrm[3];
    Impl::to3(from, sp);
    Impl::to3(from + dir * cap, ep);
    dtPolyRef path[256];
    int n = 0;
    if (dtStatusFailed(dq->raycast(ref, sp, ep, &s.filter, &t, nrm, path, &n, 256))) return 0.0;
    return t > 1.0f ? cap : static_cast<double>(t) * cap;
  };
  double s0 = 0;  // arc length at the start of segment k
  // The corridor's half-widths at arc length `at`, point p, on a segment of direction t.
  auto sample = [&](double at, Vec2 p, Vec2 t) {
    CorridorSample c;
    c.s = at;
    c.p = p;
    c.normal = {-t.y, t.x};
    Vec2 q;
    const dtPolyRef ref = s.nearest(dq, c.p, &q, 1.0, 0.05);
    if (ref) {
      c.left = ray(ref, q, c.normal);
      c.right = ray(ref, q, c.normal * -1.0);
    }
    return c;
  };
  double next = 0;
  for (size_t k = 0; k + 1 < line.size(); ++k) {
    const Vec2 a = line[k], b = line[k + 1];
    const double len = length(b - a);
    if (!(len > 1e-9)) continue;
    const Vec2 t = (b - a) / len;
    const bool last = k + 2 == line.size();
    while (next <= s0 + len + (last ? 1e-9 : -1e-12)) {
      out.push_back(sample(next, a + t * (next - s0), t));
      next += step;
    }
    s0 += len;
    if (last && (out.empty() || out.back().s < s0 - 1e-9)) out.push_back(sample(s0, b, t));
  }
  return out;
}

std::vector<CorridorSample> NavMesh::wall_corridor(const std::vector<Vec2>& line, double step,
                                                   double cap) const {
  return impl_->walls ? impl_->walls->corridor(line, step, cap) : corridor(line, step, cap);
}

Vec2 NavMesh::world_min() const {
  return impl_->wmin;
}
Vec2 NavMesh::world_max() const {
  return impl_->wmax;
}

bool NavMesh::straight_walkable_walls(Vec2 a, Vec2 b) const {
  return impl_->walls ? impl_->walls->straight_walkable(a, b) : straight_walkable(a, b);
}

const std::vector<NavPost>& NavMesh::posts() const {
  return impl_->posts;
}

std::vector<std::vector<Vec2>> NavMesh::polygons() const {
  const Impl& s = *impl_;
  std::vector<std::vector<Vec2>> out;
  if (!s.nav) return out;
  const dtMeshTile* tile = static_cast<const dtNavMesh*>(s.nav)->getTile(0);
  for (int i = 0; i < tile->header->polyCount; ++i) {
    const dtPoly& p = tile->polys[i];
    std::vector<Vec2> v;
    for (int j = 0; j < p.vertCount; ++j) v.push_back(Impl::to2(&tile->verts[p.verts[j] * 3]));
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<unsigned char> NavMesh::detour_tile_data() const {
  return impl_->tile_copy;
}

}  // namespace sim
