// The thesis' tables 5.10-5.15 reproduced on synth table (part of depthnav bench; not public API).
#pragma once
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace depthnav::detail {

// For both of the thesis' points of view (synth table, noisy; the second view is turned 15
// degrees) and phi_test in {0, 5, 10, 15, 20, 25, 35, 40}, k in {1, 2}: polygons before and after
// unification and disjoint meshes under the thesis' rules and under depthnav's, and the median
// time of unification + convex test and of search space generation over `runs` runs, each next to
// the published number. Markdown tables go to `log`.
nlohmann::ordered_json thesis_tables(int runs, const std::function<void(const std::string&)>& log);

}  // namespace depthnav::detail
