// Internal to the readers of src/io: pieces that more than one of them uses.
#pragma once
#include <string>

#include "depthnav/io.hpp"
#include "depthnav/types.hpp"

namespace depthnav::detail {

// The samples of a 16-bit greyscale PNG held in `bytes`; errors name `path` (load_depth_image
// reads a file once and dispatches on its first bytes).
DepthSamples png_samples_from_bytes(const std::string& bytes, const std::string& path);

// Throws Error("<path>: ...") unless `m` is a rigid camera-to-world pose: finite, its rotation
// orthonormal (1e-3) with determinant > 0, its last row 0 0 0 1 (1e-9).
void require_rigid_pose(const Mat4d& m, const std::string& path);

}  // namespace depthnav::detail
