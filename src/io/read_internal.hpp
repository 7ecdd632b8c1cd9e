// Internal to the readers of src/io: pieces that more than one of them uses.
#pragma once
#include <string>

#include "depthnav/io.hpp"
#include "depthnav/types.hpp"

namespace depthnav::detail {

// The samples of a 16-bit greyscale PNG held in `bytes`; errors name `path` (load_depth_image
// reads a file once and dispatches on its first bytes).
DepthSamples png_samples_from_bytes(const std::string& bytes, const std::string& path);

}  // namespace depthnav::detail
