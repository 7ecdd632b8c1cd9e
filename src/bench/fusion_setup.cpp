// What depthnav bench --fusion sets up before it runs: the Open3D baseline plugin, and the
// sequences to fuse.
#include <dlfcn.h>

#include <filesystem>
#include <optional>

#include "depthnav/bench.hpp"
#include "depthnav/error.hpp"

#ifndef DEPTHNAV_INSTALL_LIBDIR
#define DEPTHNAV_INSTALL_LIBDIR "lib"
#endif

namespace depthnav {

namespace fs = std::filesystem;

SurfaceFusion load_open3d_baseline(const std::string& exe, std::string& error) {
  using Fuse = bool (*)(const std::vector<DepthImage>*, const Intrinsics*,
                        const std::vector<Mat4d>*, FusedSurface*, std::string*);
  const fs::path dir = fs::path(exe).parent_path();
  std::string tried;
  for (const fs::path& p :
       {dir / "libdepthnav_open3d.so",
        dir.parent_path() / "lib" / "depthnav" / "libdepthnav_open3d.so",
        dir.parent_path() / DEPTHNAV_INSTALL_LIBDIR / "depthnav" / "libdepthnav_open3d.so"}) {
    if (!fs::exists(p)) {
      tried += (tried.empty() ? "" : ", ") + p.string();
      continue;
    }
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      error = p.string() + ": " + ::dlerror();
      return nullptr;
    }
    auto fuse = reinterpret_cast<Fuse>(::dlsym(handle, "depthnav_open3d_fuse"));
    if (!fuse) {
      error = p.string() + ": no depthnav_open3d_fuse";
      return nullptr;
    }
    return [fuse](const std::vector<DepthImage>& frames, const Intrinsics& k,
                  const std::vector<Mat4d>& poses) {
      FusedSurface out;
      std::string why;
      if (!fuse(&frames, &k, &poses, &out, &why)) throw Error("Open3D baseline: " + why);
      return out;
    };
  }
  error = "no libdepthnav_open3d.so in " + tried + " (build with libopen3d-dev)";
  return nullptr;
}

std::vector<FusionSequence> fusion_bench_sequences(const std::string& data_dir,
                                                   const std::string& input,
                                                   std::vector<std::string>& left_out) {
  std::optional<FusionSequence> given;
  if (!input.empty()) {
    try {
      given = fusion_sequence(input);
    } catch (const Error& e) {  // a bad folder: one line naming the option
      throw Error(std::string("--input: ") + e.what());
    }
    given->given = true;
  }
  std::vector<FusionSequence> sequences;
  for (const FusionSequence& s : find_fusion_sequences(data_dir, &left_out)) {
    std::error_code ec;  // the --input folder is run once, as the user's
    if (!given || !fs::equivalent(s.dir, given->dir, ec)) sequences.push_back(s);
  }
  if (given) sequences.push_back(*given);
  require(!sequences.empty(),
          "bench --fusion: no sequence in " + data_dir + " (--data) and no --input DIR");
  return sequences;
}

}  // namespace depthnav
