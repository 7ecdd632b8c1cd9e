// A path result as `depthnav path --json` prints it; the view server answers with the same text.
#include <algorithm>
#include <cstdio>
#include <string>

#include "depthnav/path.hpp"

namespace depthnav {
namespace {

void append(std::string& out, const char* format, auto... args) {
  char buf[128];
  const int n = std::snprintf(buf, sizeof buf, format, args...);
  if (n > 0) out.append(buf, static_cast<size_t>(std::min(n, static_cast<int>(sizeof buf) - 1)));
}

}  // namespace

std::string path_result_json(const PathResult& r, bool graph) {
  std::string out;
  append(out, "{\"found\": %s, \"length\": %.9g, \"points\": [", r.found ? "true" : "false",
         r.length);
  for (size_t i = 0; i < r.points.size(); ++i) {
    if (i) out += ", ";
    append(out, "[%.9g, %.9g, %.9g]", r.points[i].x(), r.points[i].y(), r.points[i].z());
  }
  out += "], \"polygons\": [";
  for (size_t i = 0; i < r.polygons.size(); ++i) append(out, i ? ", %d" : "%d", r.polygons[i]);
  append(out, "], \"expanded\": %lld, \"micros\": %.3f, \"graph\": \"%s\"}",
         static_cast<long long>(r.expanded), r.micros, graph ? "edge-as-node" : "polygons");
  return out;
}

}  // namespace depthnav
