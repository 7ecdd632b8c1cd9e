// Recast's solo-mesh pipeline and Detour's queries on depthnav's triangles (the baseline of
// depthnav bench). The stages and their parameters follow RecastDemo's Sample_SoloMesh.
#include "depthnav/recast_baseline.hpp"

#include <recastnavigation/DetourNavMesh.h>
#include <recastnavigation/DetourNavMeshBuilder.h>
#include <recastnavigation/DetourNavMeshQuery.h>
#include <recastnavigation/Recast.h>

#include <chrono>
#include <cmath>

#include "depthnav/error.hpp"
#include "io/detour_internal.hpp"
#include "pipeline_detail.hpp"

namespace depthnav {

namespace {

using detail::Clock;
using detail::lap_ms;

// Owns Recast's intermediate structures.
struct Stages {
  rcHeightfield* solid = rcAllocHeightfield();
  rcCompactHeightfield* chf = rcAllocCompactHeightfield();
  rcContourSet* cset = rcAllocContourSet();
  rcPolyMesh* pmesh = rcAllocPolyMesh();
  rcPolyMeshDetail* dmesh = rcAllocPolyMeshDetail();
  ~Stages() {
    rcFreeHeightField(solid);
    rcFreeCompactHeightfield(chf);
    rcFreeContourSet(cset);
    rcFreePolyMesh(pmesh);
    rcFreePolyMeshDetail(dmesh);
  }
};

void stage(bool ok, const char* name) {
  require(ok, std::string("recast baseline: ") + name + " failed (out of memory?)");
}

// Disjoint meshes of a poly mesh: polygons joined through their neighbour links.
int64_t poly_mesh_components(const rcPolyMesh& pm) {
  std::vector<int> parent(pm.npolys);
  for (int i = 0; i < pm.npolys; ++i) parent[i] = i;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int i = 0; i < pm.npolys; ++i) {
    const unsigned short* poly = &pm.polys[i * 2 * pm.nvp];
    for (int j = 0; j < pm.nvp && poly[j] != RC_MESH_NULL_IDX; ++j) {
      const unsigned short n = poly[pm.nvp + j];
      if (n & 0x8000) continue;  // a tile border (portal flag), not a neighbour
      parent[find(i)] = find(n);
    }
  }
  int64_t n = 0;
  for (int i = 0; i < pm.npolys; ++i) n += find(i) == i;
  return n;
}

}  // namespace

RecastConfig recast_demo_config(double max_slope, double agent_radius, double agent_height,
                                double agent_climb) {
  RecastConfig c;
  c.cell_size = 0.3;
  c.cell_height = 0.2;
  c.max_slope = max_slope;
  c.agent_radius = agent_radius;
  c.agent_height = agent_height;
  c.agent_climb = agent_climb;
  c.min_region_area = 8 * 8 * c.cell_size * c.cell_size;      // m_regionMinSize 8
  c.merge_region_area = 20 * 20 * c.cell_size * c.cell_size;  // m_regionMergeSize 20
  c.max_edge_length = 12;                                     // m_edgeMaxLen
  c.max_simplification_error = 1.3 * c.cell_size;             // m_edgeMaxError (cells)
  c.max_verts_per_poly = 6;
  c.detail_sample_distance = 6;
  c.detail_sample_max_error = 1;
  return c;
}

RecastResult build_recast(const SurfaceMesh& mesh, const Vec3f& up, const RecastConfig& c) {
  require(std::isfinite(c.cell_size) && c.cell_size > 0 && c.cell_size < 10,
          "recast: --cell-size must be in (0, 10) m");
  require(std::isfinite(c.cell_height) && c.cell_height > 0 && c.cell_height < 10,
          "recast: cell height must be in (0, 10) m");
  require(c.max_verts_per_poly >= 3 && c.max_verts_per_poly <= DT_VERTS_PER_POLYGON,
          "recast: max verts per polygon must be in 3..6");
  require(std::isfinite(c.max_edge_length) && c.max_edge_length >= 0,
          "recast: max edge length must be >= 0 m");
  require(up.allFinite() && up.norm() > 0, "recast: up must be a finite, non-zero vector");
  require(!mesh.triangles.empty(), "recast: the mesh has no triangle");
  RecastResult out;
  rcContext ctx(false);
  Stages s;
  const Eigen::Matrix3f rot = detail::rotation_to_y_up(up);
  std::vector<float> verts(3 * mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3f p = rot * mesh.vertices[v];
    verts[3 * v] = p.x(), verts[3 * v + 1] = p.y(), verts[3 * v + 2] = p.z();
  }
  // Only the vertices the triangles use bound the grid (a frame's holes keep stale positions).
  std::vector<int> tris(3 * mesh.triangles.size());
  float bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int i = 0; i < 3; ++i) {
      const int v = mesh.triangles[t][i];
      tris[3 * t + i] = v;
      for (int a = 0; a < 3; ++a) {
        bmin[a] = std::min(bmin[a], verts[3 * v + a]);
        bmax[a] = std::max(bmax[a], verts[3 * v + a]);
      }
    }
  }
  const float cs = static_cast<float>(c.cell_size), ch = static_cast<float>(c.cell_height);
  const int walkable_height = std::max(3, static_cast<int>(std::ceil(c.agent_height / ch)));
  const int walkable_climb = static_cast<int>(std::floor(c.agent_climb / ch));
  const int walkable_radius = static_cast<int>(std::ceil(c.agent_radius / cs));
  int w = 0, h = 0;
  rcCalcGridSize(bmin, bmax, cs, &w, &h);
  require(static_cast<int64_t>(w) * h <= 64ll * 1024 * 1024,
          "recast: the grid would have " + std::to_string(static_cast<int64_t>(w) * h) +
              " cells; use a larger --cell-size");
  out.grid_width = w, out.grid_height = h;
  const int nv = static_cast<int>(mesh.vertices.size()),
            nt = static_cast<int>(mesh.triangles.size());

  auto t = Clock::now();
  const auto t_start = t;
  stage(rcCreateHeightfield(&ctx, *s.solid, w, h, bmin, bmax, cs, ch), "rcCreateHeightfield");
  std::vector<unsigned char> areas(nt, 0);
  rcMarkWalkableTriangles(&ctx, static_cast<float>(c.max_slope), verts.data(), nv, tris.data(), nt,
                          areas.data());
  stage(rcRasterizeTriangles(&ctx, verts.data(), nv, tris.data(), areas.data(), nt, *s.solid,
                             walkable_climb),
        "rcRasterizeTriangles");
  out.ms.rasterize = lap_ms(t);
  rcFilterLowHangingWalkableObstacles(&ctx, walkable_climb, *s.solid);
  rcFilterLedgeSpans(&ctx, walkable_height, walkable_climb, *s.solid);
  rcFilterWalkableLowHeightSpans(&ctx, walkable_height, *s.solid);
  out.ms.filter = lap_ms(t);
  stage(rcBuildCompactHeightfield(&ctx, walkable_height, walkable_climb, *s.solid, *s.chf),
        "rcBuildCompactHeightfield");
  out.ms.compact = lap_ms(t);
  stage(rcErodeWalkableArea(&ctx, walkable_radius, *s.chf), "rcErodeWalkableArea");
  out.ms.erode = lap_ms(t);
  stage(rcBuildDistanceField(&ctx, *s.chf), "rcBuildDistanceField");
  out.ms.distance = lap_ms(t);
  const int min_region =
      static_cast<int>(std::lround(c.min_region_area / (c.cell_size * c.cell_size)));
  const int merge_region =
      static_cast<int>(std::lround(c.merge_region_area / (c.cell_size * c.cell_size)));
  stage(rcBuildRegions(&ctx, *s.chf, 0, min_region, merge_region), "rcBuildRegions");
  out.ms.regions = lap_ms(t);
  const int max_edge_len = static_cast<int>(c.max_edge_length / c.cell_size);
  stage(rcBuildContours(&ctx, *s.chf, static_cast<float>(c.max_simplification_error / cs),
                        max_edge_len, *s.cset),
        "rcBuildContours");
  out.ms.contours = lap_ms(t);
  stage(rcBuildPolyMesh(&ctx, *s.cset, c.max_verts_per_poly, *s.pmesh), "rcBuildPolyMesh");
  out.ms.poly_mesh = lap_ms(t);
  stage(rcBuildPolyMeshDetail(&ctx, *s.pmesh, *s.chf,
                              static_cast<float>(c.detail_sample_distance * cs),
                              static_cast<float>(c.detail_sample_max_error * ch), *s.dmesh),
        "rcBuildPolyMeshDetail");
  out.ms.detail_mesh = lap_ms(t);
  const rcPolyMesh& pm = *s.pmesh;
  out.polygons = pm.npolys;
  out.vertices = pm.nverts;
  out.components = poly_mesh_components(pm);
  if (pm.npolys > 0) {
    std::vector<unsigned short> flags(pm.npolys, 1);
    dtNavMeshCreateParams p = {};
    p.verts = pm.verts;
    p.vertCount = pm.nverts;
    p.polys = pm.polys;
    p.polyAreas = pm.areas;
    p.polyFlags = flags.data();
    p.polyCount = pm.npolys;
    p.nvp = pm.nvp;
    p.detailMeshes = s.dmesh->meshes;
    p.detailVerts = s.dmesh->verts;
    p.detailVertsCount = s.dmesh->nverts;
    p.detailTris = s.dmesh->tris;
    p.detailTriCount = s.dmesh->ntris;
    p.walkableHeight = static_cast<float>(c.agent_height);
    p.walkableRadius = static_cast<float>(c.agent_radius);
    p.walkableClimb = static_cast<float>(c.agent_climb);
    rcVcopy(p.bmin, pm.bmin);
    rcVcopy(p.bmax, pm.bmax);
    p.cs = pm.cs;
    p.ch = pm.ch;
    p.buildBvTree = true;
    unsigned char* data = nullptr;
    int size = 0;
    stage(dtCreateNavMeshData(&p, &data, &size), "dtCreateNavMeshData");
    out.ms.navmesh_data = lap_ms(t);
    out.ms.total = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
    dtNavMesh* nav = dtAllocNavMesh();
    if (!nav || dtStatusFailed(nav->init(data, size, DT_TILE_FREE_DATA))) {
      dtFree(data);
      dtFreeNavMesh(nav);
      throw Error("recast baseline: dtNavMesh::init failed");
    }
    DetourNavMeshPtr d = detail::wrap_detour(nav, rot, "recast baseline");
    out.detour = std::move(d);
  } else {
    out.ms.total = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  }
  // Polygons back in the world frame, and their area across up.
  const Eigen::Matrix3f back = rot.transpose();
  for (int i = 0; i < pm.npolys; ++i) {
    const unsigned short* poly = &pm.polys[i * 2 * pm.nvp];
    std::vector<Vec3f> recast_frame;  // the polygon as Recast has it, y up
    for (int j = 0; j < pm.nvp && poly[j] != RC_MESH_NULL_IDX; ++j) {
      const unsigned short* v = &pm.verts[3 * poly[j]];
      recast_frame.emplace_back(pm.bmin[0] + v[0] * pm.cs, pm.bmin[1] + (v[1] + 1) * pm.ch,
                                pm.bmin[2] + v[2] * pm.cs);
    }
    double area = 0;  // shoelace in Recast's xz plane
    std::vector<Vec3f> loop;
    for (size_t j = 0; j < recast_frame.size(); ++j) {
      const Vec3f &a = recast_frame[j], &b = recast_frame[(j + 1) % recast_frame.size()];
      area += a.z() * b.x() - a.x() * b.z();
      loop.push_back(back * a);
    }
    out.walkable_area += 0.5 * std::abs(area);
    out.walkable.push_back(std::move(loop));
  }
  return out;
}

DetourPath detour_find_path(const RecastResult& recast, const Vec3f& from, const Vec3f& to,
                            float snap) {
  if (!recast.detour) return {};
  return detour_find_path(*recast.detour, from, to, snap);
}

}  // namespace depthnav
