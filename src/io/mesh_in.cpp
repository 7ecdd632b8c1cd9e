// Triangle meshes in (OBJ, PLY ASCII and binary, and what else Assimp reads), welded.
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"
#include "depthnav/surface.hpp"

namespace depthnav {

namespace {

// Assimp's PLY reader trusts the header: a missing end_header makes it search forever, and huge
// element counts make it allocate for them. Checked here first: the header ends, the format is
// known, and every element fits in the bytes the file has (at least one byte per item).
void check_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(in.good(), path + ": cannot open");
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const uintmax_t file_size = std::filesystem::file_size(path);
  require(head.rfind("ply\n", 0) == 0 || head.rfind("ply\r\n", 0) == 0,
          path + ": not a PLY file (the first line is not 'ply')");
  size_t end = head.find("\nend_header\n");
  if (end == std::string::npos) end = head.find("\nend_header\r\n");
  require(end != std::string::npos,
          path + ": PLY header has no 'end_header' line (in its first 64 KiB)");
  std::istringstream lines(head.substr(0, end));
  uintmax_t items = 0;
  bool format = false;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream w(line);
    std::string key;
    w >> key;
    if (key == "format") {
      std::string kind;
      w >> kind;
      require(kind == "ascii" || kind == "binary_little_endian" || kind == "binary_big_endian",
              path + ": unknown PLY format '" + kind + "'");
      format = true;
    } else if (key == "element") {
      std::string name;
      long long count = -1;
      w >> name >> count;
      require(!w.fail() && count >= 0, path + ": bad PLY element line '" + line + "'");
      items += static_cast<uintmax_t>(count);
    }
  }
  require(format, path + ": PLY header has no format line");
  require(items <= file_size, path + ": PLY header declares " + std::to_string(items) +
                                  " items but the file has only " + std::to_string(file_size) +
                                  " bytes (truncated or corrupt)");
}

// The import proper (Assimp, then welding): vertices and triangles into `mesh`.
void import_with_assimp(const std::string& path, double weld, SurfaceMesh& mesh) {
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
}

bool write_all(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n <= 0) return false;
    p += n, size -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

SurfaceMesh load_triangle_mesh(const std::string& path, double weld) {
  require(std::isfinite(weld) && weld >= 0 && weld < 1, "--weld: must be finite and in 0..1 m");
  require(std::filesystem::is_regular_file(path), path + ": cannot open (no such file)");
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply") check_ply_header(path);
  // Assimp runs in a child process: a malformed file that crashes or hangs it costs the child,
  // not the caller. The child sends back either the welded mesh or its error message.
  int fd[2];
  require(::pipe(fd) == 0, path + ": cannot start the mesh importer (pipe)");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd[0]), ::close(fd[1]);
    throw Error(path + ": cannot start the mesh importer (fork)");
  }
  if (pid == 0) {
    ::close(fd[0]);
    // A crash here is Assimp's: die of it quietly (no inherited crash handlers, e.g. a fuzzer's
    // or a sanitizer's), and keep its assertion messages out of depthnav's one-line errors.
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, 2);
    SurfaceMesh m;
    std::string error;
    try {
      import_with_assimp(path, weld, m);
    } catch (const std::exception& e) {
      error = e.what();
    }
    const uint64_t header[3] = {error.size(), m.vertices.size(), m.triangles.size()};
    const bool ok = write_all(fd[1], header, sizeof header) &&
                    write_all(fd[1], error.data(), error.size()) &&
                    write_all(fd[1], m.vertices.data(), m.vertices.size() * sizeof(Vec3f)) &&
                    write_all(fd[1], m.triangles.data(), m.triangles.size() * 12);
    ::_exit(ok ? 0 : 1);
  }
  ::close(fd[1]);
  constexpr int kTimeoutMs = 120000;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kTimeoutMs);
  std::string bytes;
  bool timed_out = false;
  for (std::vector<char> buf(65536);;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    pollfd pfd{fd[0], POLLIN, 0};
    if (left <= 0 || ::poll(&pfd, 1, static_cast<int>(left)) <= 0) {
      timed_out = true;
      break;
    }
    const ssize_t n = ::read(fd[0], buf.data(), buf.size());
    if (n <= 0) break;
    bytes.append(buf.data(), static_cast<size_t>(n));
  }
  ::close(fd[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  require(!timed_out, path + ": the mesh importer did not finish within " +
                          std::to_string(kTimeoutMs / 1000) + " s (malformed mesh?)");
  require(WIFEXITED(status) && WEXITSTATUS(status) == 0,
          path +
              ": the mesh importer (Assimp) crashed on this file: malformed or unsupported "
              "mesh");
  uint64_t header[3];
  require(bytes.size() >= sizeof header, path + ": the mesh importer returned nothing");
  std::memcpy(header, bytes.data(), sizeof header);
  const uint64_t need = sizeof header + header[0] + header[1] * sizeof(Vec3f) + header[2] * 12;
  require(bytes.size() == need, path + ": the mesh importer returned a truncated result");
  if (header[0] > 0) throw Error(bytes.substr(sizeof header, header[0]));
  SurfaceMesh mesh;
  mesh.vertices.resize(header[1]);
  mesh.triangles.resize(header[2]);
  const char* at = bytes.data() + sizeof header + header[0];
  for (Vec3f& v : mesh.vertices) {
    float xyz[3];
    std::memcpy(xyz, at, sizeof xyz);
    v = Vec3f(xyz[0], xyz[1], xyz[2]);
    at += sizeof xyz;
  }
  std::memcpy(mesh.triangles.data(),
              bytes.data() + sizeof header + header[0] + header[1] * sizeof(Vec3f), header[2] * 12);
  finish_mesh(mesh);
  require(!mesh.triangles.empty(), path + ": every triangle is degenerate");
  return mesh;
}

}  // namespace depthnav
