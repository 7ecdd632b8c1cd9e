// Detour navmesh data from depthnav's polygons, RecastDemo's "MSET" file, and Detour queries.
#include <recastnavigation/DetourNavMeshBuilder.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "io/detour_internal.hpp"

namespace depthnav {

void DetourNavMeshDeleter::operator()(DetourNavMesh* m) const {
  if (!m) return;
  dtFreeNavMeshQuery(m->query);
  dtFreeNavMesh(m->mesh);
  delete m;
}

namespace detail {

DetourNavMeshPtr wrap_detour(dtNavMesh* mesh, const Eigen::Matrix3f& to_detour,
                             const std::string& what) {
  DetourNavMeshPtr d(new DetourNavMesh);
  d->mesh = mesh;
  d->to_detour = to_detour;
  d->query = dtAllocNavMeshQuery();
  require(d->query && !dtStatusFailed(d->query->init(d->mesh, 65535)),
          what + ": dtNavMeshQuery::init failed");
  return d;
}

}  // namespace detail

namespace {

// RecastDemo's all-tiles file (Sample_TileMesh / Sample_SoloMesh saveAll / loadAll).
constexpr int kMsetMagic = 'M' << 24 | 'S' << 16 | 'E' << 8 | 'T';
constexpr int kMsetVersion = 1;
struct NavMeshSetHeader {
  int magic;
  int version;
  int numTiles;
  dtNavMeshParams params;
};
struct NavMeshTileHeader {
  dtTileRef tileRef;
  int dataSize;
};

constexpr unsigned short kNoIndex = 0xffff;  // Recast's RC_MESH_NULL_IDX

template <class T>
void append(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

}  // namespace

namespace {

// Detour's detail triangle flags: DT_DETAIL_EDGE_BOUNDARY for each edge on the polygon's boundary
// (both ends within 1 mm of one polygon edge in plan), two bits per edge.
unsigned char detail_edge_flags(const std::array<Vec3f, 3>& tri, const std::vector<Vec3f>& loop) {
  auto on_edge = [&](const Vec3f& p, const Vec3f& a, const Vec3f& b) {
    const Eigen::Vector2f p2(p.x(), p.z()), a2(a.x(), a.z()), b2(b.x(), b.z());
    const Eigen::Vector2f e = b2 - a2;
    const float len2 = e.squaredNorm();
    const float t = len2 > 0 ? std::clamp((p2 - a2).dot(e) / len2, 0.0f, 1.0f) : 0.0f;
    return (a2 + t * e - p2).squaredNorm() < 1e-6f;
  };
  unsigned char flags = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3f &u = tri[k], &v = tri[(k + 1) % 3];
    for (size_t j = 0; j < loop.size(); ++j) {
      const Vec3f &a = loop[j], &b = loop[(j + 1) % loop.size()];
      if (on_edge(u, a, b) && on_edge(v, a, b)) {
        flags |= static_cast<unsigned char>(DT_DETAIL_EDGE_BOUNDARY << (k * 2));
        break;
      }
    }
  }
  return flags;
}

// dtNavMeshCreateParams' detail arrays for the exported polygons (`loops`, from polygons
// `source`), in Detour's Y-up frame (`rot`).
void export_detail(const NavMesh& m, const Eigen::Matrix3f& rot,
                   const std::vector<std::vector<int32_t>>& loops,
                   const std::vector<int32_t>& source, std::vector<unsigned int>& meshes,
                   std::vector<float>& verts, std::vector<unsigned char>& tris) {
  std::vector<Vec3f> loop3;
  for (size_t i = 0; i < loops.size(); ++i) {
    const int32_t src = source[i];
    const NavPolygon& q = m.polygons[src];
    loop3.clear();
    for (const int32_t v : loops[i]) loop3.push_back(rot * m.vertices[v]);
    const bool whole = static_cast<int32_t>(loops[i].size()) == q.vertex_count;
    const unsigned int vert_base = static_cast<unsigned int>(verts.size() / 3);
    const unsigned int tri_base = static_cast<unsigned int>(tris.size() / 4);
    unsigned int vert_count = 0, tri_count = 0;
    // Each sub-mesh lists the polygon's own vertices first (dtCreateNavMeshData drops them).
    for (const Vec3f& v : loop3) verts.insert(verts.end(), {v.x(), v.y(), v.z()});
    vert_count = static_cast<unsigned int>(loop3.size());
    if (whole && q.detail_triangle_count > 0 && q.vertex_count + q.detail_vertex_count <= 255) {
      for (int32_t k = 0; k < q.detail_vertex_count; ++k) {
        const Vec3f v = rot * m.detail_vertices[q.first_detail_vertex + k];
        verts.insert(verts.end(), {v.x(), v.y(), v.z()});
      }
      vert_count += static_cast<unsigned int>(q.detail_vertex_count);
      for (int32_t t = 0; t < q.detail_triangle_count; ++t) {
        const auto& tri = m.detail_triangles[q.first_detail_triangle + t];
        std::array<Vec3f, 3> corners;
        for (int k = 0; k < 3; ++k) corners[k] = rot * m.detail_corner(src, tri[k]);
        tris.insert(tris.end(),
                    {static_cast<unsigned char>(tri[0]), static_cast<unsigned char>(tri[1]),
                     static_cast<unsigned char>(tri[2]), detail_edge_flags(corners, loop3)});
        ++tri_count;
      }
    } else {
      for (size_t k = 1; k + 1 < loops[i].size(); ++k) {
        const std::array<Vec3f, 3> corners = {loop3[0], loop3[k], loop3[k + 1]};
        tris.insert(tris.end(),
                    {0, static_cast<unsigned char>(k), static_cast<unsigned char>(k + 1),
                     detail_edge_flags(corners, loop3)});
        ++tri_count;
      }
    }
    meshes.insert(meshes.end(), {vert_base, vert_count, tri_base, tri_count});
  }
}

}  // namespace

DetourExportConfig detour_export_config(const ConnectConfig& agent) {
  DetourExportConfig d;
  d.agent_height = agent.agent_height > 0 ? agent.agent_height : 1.0;
  d.agent_radius = agent.agent_radius;
  d.agent_climb = agent.step_height;
  return d;
}

std::string detour_navmesh_file(const NavMesh& m, const Vec3f& up, const DetourExportConfig& c) {
  require(
      up.allFinite() && up.norm() > 0,
      "--detour: needs an up vector (give --up or --pose, or a scene it can be estimated from)");
  require(!m.polygons.empty(), "--detour: the navmesh has no polygon");
  require(std::isfinite(c.cell_size) && c.cell_size > 0 && std::isfinite(c.cell_height) &&
              c.cell_height > 0,
          "--detour: cell sizes must be finite and > 0");
  const Eigen::Matrix3f rot = detail::rotation_to_y_up(up);
  std::vector<Vec3f> v(m.vertices.size());
  float bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = rot * m.vertices[i];
    for (int a = 0; a < 3; ++a)
      bmin[a] = std::min(bmin[a], v[i][a]), bmax[a] = std::max(bmax[a], v[i][a]);
  }
  const float cs = static_cast<float>(c.cell_size), ch = static_cast<float>(c.cell_height);
  require((bmax[0] - bmin[0]) / cs < 65000 && (bmax[2] - bmin[2]) / cs < 65000 &&
              (bmax[1] - bmin[1]) / ch < 65000,
          "--detour: the navmesh spans more than 65000 cells; use a larger cell size");
  // Quantised vertices (cells), as Recast's poly mesh stores them.
  std::vector<unsigned short> verts(3 * v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    verts[3 * i] = static_cast<unsigned short>(std::lround((v[i].x() - bmin[0]) / cs));
    verts[3 * i + 1] = static_cast<unsigned short>(std::lround((v[i].y() - bmin[1]) / ch));
    verts[3 * i + 2] = static_cast<unsigned short>(std::lround((v[i].z() - bmin[2]) / cs));
  }
  // Polygons of at most DT_VERTS_PER_POLYGON vertices: larger (convex) ones split into fans.
  constexpr int nvp = DT_VERTS_PER_POLYGON;
  std::vector<std::vector<int32_t>> loops;
  std::vector<int32_t> source;  // depthnav polygon of each piece
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    const auto vs = m.vertices_of(p);
    for (size_t first = 1; first + 1 < vs.size(); first += nvp - 2) {
      std::vector<int32_t> loop = {vs[0]};
      for (size_t k = first; k < vs.size() && loop.size() < static_cast<size_t>(nvp); ++k)
        loop.push_back(vs[k]);
      loops.push_back(std::move(loop));
      source.push_back(p);
    }
  }
  require(loops.size() < 65535 && v.size() < 65535,
          "--detour: more than 65534 polygons or vertices in one tile");
  // Neighbours: the piece across each edge (reversed) within the same disjoint mesh.
  auto key = [](int32_t a, int32_t b) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
  };
  std::unordered_map<uint64_t, int32_t> owner;
  for (int32_t i = 0; i < static_cast<int32_t>(loops.size()); ++i) {
    for (size_t k = 0; k < loops[i].size(); ++k)
      owner[key(loops[i][k], loops[i][(k + 1) % loops[i].size()])] = i;
  }
  const size_t n = loops.size();
  std::vector<unsigned short> polys(n * 2 * nvp, kNoIndex), flags(n);
  std::vector<unsigned char> areas(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& loop = loops[i];
    const NavPolygon& src = m.polygons[source[i]];
    for (size_t k = 0; k < loop.size(); ++k) {
      polys[i * 2 * nvp + k] = static_cast<unsigned short>(loop[k]);
      const auto it = owner.find(key(loop[(k + 1) % loop.size()], loop[k]));
      if (it != owner.end() && m.polygons[source[it->second]].component == src.component)
        polys[i * 2 * nvp + nvp + k] = static_cast<unsigned short>(it->second);
    }
    flags[i] = src.walkable ? 1 : 0;
    areas[i] = src.walkable ? 63 : 0;  // RC_WALKABLE_AREA, RC_NULL_AREA
  }
  // Detail meshes (a heightfield's polygons): copied for polygons exported whole, a fan for the
  // pieces of split ones; none at all when every polygon is planar (Detour makes the fans).
  std::vector<unsigned int> detail_meshes;
  std::vector<float> detail_verts;
  std::vector<unsigned char> detail_tris;
  if (!m.detail_triangles.empty()) {
    export_detail(m, rot, loops, source, detail_meshes, detail_verts, detail_tris);
  }
  dtNavMeshCreateParams p = {};
  if (!detail_meshes.empty()) {
    p.detailMeshes = detail_meshes.data();
    p.detailVerts = detail_verts.data();
    p.detailVertsCount = static_cast<int>(detail_verts.size() / 3);
    p.detailTris = detail_tris.data();
    p.detailTriCount = static_cast<int>(detail_tris.size() / 4);
  }
  p.verts = verts.data();
  p.vertCount = static_cast<int>(v.size());
  p.polys = polys.data();
  p.polyAreas = areas.data();
  p.polyFlags = flags.data();
  p.polyCount = static_cast<int>(n);
  p.nvp = nvp;
  p.walkableHeight = static_cast<float>(c.agent_height);
  p.walkableRadius = static_cast<float>(c.agent_radius);
  p.walkableClimb = static_cast<float>(c.agent_climb);
  std::memcpy(p.bmin, bmin, sizeof bmin);
  std::memcpy(p.bmax, bmax, sizeof bmax);
  p.bmax[1] += ch;  // the top vertex row is inside the bounds
  p.cs = cs;
  p.ch = ch;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  require(dtCreateNavMeshData(&p, &data, &size), "--detour: dtCreateNavMeshData failed");
  // One tile in a navmesh, for its tile reference, then RecastDemo's file layout.
  dtNavMesh* mesh = dtAllocNavMesh();
  if (!mesh || dtStatusFailed(mesh->init(data, size, DT_TILE_FREE_DATA))) {
    dtFree(data);
    dtFreeNavMesh(mesh);
    throw Error("--detour: dtNavMesh::init failed");
  }
  std::string out;
  NavMeshSetHeader header = {};
  header.magic = kMsetMagic;
  header.version = kMsetVersion;
  header.numTiles = 1;
  header.params = *mesh->getParams();
  append(out, header);
  const dtMeshTile* tile = static_cast<const dtNavMesh*>(mesh)->getTile(0);
  NavMeshTileHeader th = {mesh->getTileRef(tile), tile->dataSize};
  append(out, th);
  out.append(reinterpret_cast<const char*>(tile->data), static_cast<size_t>(tile->dataSize));
  dtFreeNavMesh(mesh);
  return out;
}

DetourNavMeshPtr load_detour_navmesh(const std::string& bytes, const Vec3f& up,
                                     const std::string& name) {
  require(up.allFinite() && up.norm() > 0, name + ": needs a finite, non-zero up vector");
  NavMeshSetHeader header;
  require(bytes.size() >= sizeof header, name + ": truncated Detour file (no header)");
  std::memcpy(&header, bytes.data(), sizeof header);
  require(header.magic == kMsetMagic, name + ": not a Detour navmesh set (bad magic)");
  require(header.version == kMsetVersion, name + ": unsupported Detour set version");
  require(header.numTiles >= 0 && header.numTiles <= 1 << 20, name + ": bad tile count");
  dtNavMesh* mesh = dtAllocNavMesh();
  require(mesh && !dtStatusFailed(mesh->init(&header.params)), name + ": dtNavMesh::init failed");
  DetourNavMeshPtr d = detail::wrap_detour(mesh, detail::rotation_to_y_up(up), name);
  size_t at = sizeof header;
  for (int t = 0; t < header.numTiles; ++t) {
    NavMeshTileHeader th;
    require(bytes.size() - at >= sizeof th, name + ": truncated Detour file (tile header)");
    std::memcpy(&th, bytes.data() + at, sizeof th);
    at += sizeof th;
    require(
        th.tileRef != 0 && th.dataSize > 0 && bytes.size() - at >= static_cast<size_t>(th.dataSize),
        name + ": truncated Detour file (tile data)");
    unsigned char* data = static_cast<unsigned char*>(dtAlloc(th.dataSize, DT_ALLOC_PERM));
    require(data != nullptr, name + ": out of memory");
    std::memcpy(data, bytes.data() + at, static_cast<size_t>(th.dataSize));
    at += static_cast<size_t>(th.dataSize);
    if (dtStatusFailed(
            d->mesh->addTile(data, th.dataSize, DT_TILE_FREE_DATA, th.tileRef, nullptr))) {
      dtFree(data);
      throw Error(name + ": a tile is not valid Detour data");
    }
  }
  // The query needs the tiles: set it up again now that they are in.
  require(!dtStatusFailed(d->query->init(d->mesh, 65535)), name + ": dtNavMeshQuery::init failed");
  return d;
}

DetourPath detour_find_path(const DetourNavMesh& d, const Vec3f& from, const Vec3f& to,
                            float snap) {
  using Clock = std::chrono::steady_clock;
  DetourPath out;
  const auto t0 = Clock::now();
  const Vec3f a = d.to_detour * from, b = d.to_detour * to;
  const float start[3] = {a.x(), a.y(), a.z()}, end[3] = {b.x(), b.y(), b.z()};
  const float extents[3] = {snap, 2 * snap, snap};
  dtQueryFilter filter;
  dtPolyRef sref = 0, eref = 0;
  float snearest[3], enearest[3];
  d.query->findNearestPoly(start, extents, &filter, &sref, snearest);
  d.query->findNearestPoly(end, extents, &filter, &eref, enearest);
  if (sref && eref) {
    constexpr int kMaxPolys = 2048;
    dtPolyRef polys[kMaxPolys];
    int npolys = 0;
    d.query->findPath(sref, eref, snearest, enearest, &filter, polys, &npolys, kMaxPolys);
    if (npolys > 0 && polys[npolys - 1] == eref) {
      float straight[3 * kMaxPolys];
      unsigned char flags[kMaxPolys];
      dtPolyRef refs[kMaxPolys];
      int count = 0;
      d.query->findStraightPath(snearest, enearest, polys, npolys, straight, flags, refs, &count,
                                kMaxPolys);
      if (count > 0) {
        out.found = true;
        out.polygons = npolys;
        const Eigen::Matrix3f back = d.to_detour.transpose();
        for (int i = 0; i < count; ++i) {
          out.points.push_back(back *
                               Vec3f(straight[3 * i], straight[3 * i + 1], straight[3 * i + 2]));
          if (i > 0) out.length += (out.points[i] - out.points[i - 1]).norm();
        }
      }
    }
  }
  out.micros = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out;
}

}  // namespace depthnav
