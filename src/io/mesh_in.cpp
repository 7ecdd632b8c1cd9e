// Triangle meshes in (OBJ, PLY ASCII and binary, and what else Assimp reads), welded.
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {

SurfaceMesh load_triangle_mesh(const std::string& path, double weld) {
  require(std::isfinite(weld) && weld >= 0 && weld < 1, "--weld: must be finite and in 0..1 m");
  require(std::filesystem::is_regular_file(path), path + ": cannot open (no such file)");
  const aiScene* scene = aiImportFile(
      // ValidateDataStructure runs first and rejects out-of-range indices (a truncated binary
      // PLY), which the later steps would otherwise follow.
      path.c_str(), aiProcess_ValidateDataStructure | aiProcess_Triangulate |
                        aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
                        aiProcess_SortByPType | aiProcess_FindInvalidData);
  if (!scene) {
    const std::string why = aiGetErrorString();
    throw Error(path + ": not a readable mesh (" + (why.empty() ? "unknown format" : why) + ")");
  }
  // Welding: vertices within `weld` of each other become one (a hash grid of that cell size);
  // exact duplicates are merged even at 0.
  SurfaceMesh mesh;
  std::unordered_map<uint64_t, std::vector<int32_t>> grid;
  const double cell = weld > 0 ? weld : 1e-9;
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (static_cast<uint64_t>(x & 0x1fffff) << 42) |
           (static_cast<uint64_t>(y & 0x1fffff) << 21) | static_cast<uint64_t>(z & 0x1fffff);
  };
  auto add_vertex = [&](const aiVector3D& a) -> int32_t {
    const Vec3f p(a.x, a.y, a.z);
    const int64_t cx = static_cast<int64_t>(std::floor(p.x() / cell)),
                  cy = static_cast<int64_t>(std::floor(p.y() / cell)),
                  cz = static_cast<int64_t>(std::floor(p.z() / cell));
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (int32_t v : it->second) {
            if ((mesh.vertices[v] - p).norm() <= weld) return v;
          }
        }
      }
    }
    const int32_t id = static_cast<int32_t>(mesh.vertices.size());
    mesh.vertices.push_back(p);
    grid[key(cx, cy, cz)].push_back(id);
    return id;
  };
  int64_t skipped = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    std::vector<int32_t> id(am->mNumVertices, -1);
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& a = am->mVertices[v];
      if (std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z)) id[v] = add_vertex(a);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) {  // points and lines
        ++skipped;
        continue;
      }
      std::array<int32_t, 3> t{};
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        ok = ok && face.mIndices[k] < am->mNumVertices && id[face.mIndices[k]] >= 0;
        if (ok) t[k] = id[face.mIndices[k]];
      }
      if (ok && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) mesh.triangles.push_back(t);
    }
  }
  aiReleaseImport(scene);
  require(!mesh.triangles.empty(),
          path + ": the mesh has no triangle" + (skipped ? " (only points or lines)" : ""));
  finish_mesh(mesh);
  require(!mesh.triangles.empty(), path + ": every triangle is degenerate");
  return mesh;
}

}  // namespace depthnav
