// Fuzz entry points, one per parser: each takes arbitrary bytes, feeds them to the parser (via a
// temporary file where the parser reads files), and must return normally: a depthnav::Error is
// the expected outcome of bad bytes; anything else (a crash, a sanitizer report, another
// exception) is a bug. Used by the libFuzzer targets (make fuzz) and by the regression test that
// replays tests/fuzz/corpus.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace depthnav::fuzz {

using Target = void (*)(const uint8_t* data, size_t size);

void png_depth(const uint8_t* data, size_t size);
void pcd(const uint8_t* data, size_t size);
void obj_mesh(const uint8_t* data, size_t size);
void ply_mesh(const uint8_t* data, size_t size);
void tum_lists(const uint8_t* data, size_t size);
void fakenect_dump(const uint8_t* data, size_t size);
void navmesh_json(const uint8_t* data, size_t size);
void pgm_depth(const uint8_t* data, size_t size);
void pose_text(const uint8_t* data, size_t size);
void intrinsics_txt(const uint8_t* data, size_t size);
void threedmatch_folder(const uint8_t* data, size_t size);

struct Named {
  const char* name;
  Target run;
};
const std::vector<Named>& targets();

}  // namespace depthnav::fuzz
