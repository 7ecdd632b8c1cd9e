// The navmesh JSON's "stats" block, for the JSON writer (navmesh_json.cpp). Not public API:
// depthnav::stats_json (pipeline.hpp) returns the same text.
#pragma once
#include "depthnav/pipeline.hpp"
#include "io/text_writer.hpp"

namespace depthnav::detail {

// Writes the "stats" object (from '{' to '}', formats.md) of `result`.
void write_stats_json(TextWriter& w, const BuildResult& result, bool record_timings);

}  // namespace depthnav::detail
