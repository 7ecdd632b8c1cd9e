// The navmesh JSON's "stats" block (formats.md): the counts every build has, then one object
// per stage that ran, named after it, then the stage times. The Python module returns the same.
#include "io/stats_json.hpp"

#include <cmath>
#include <utility>
#include <variant>
#include <vector>

#include "depthnav/pipeline.hpp"

namespace depthnav {
namespace {

// A stage's counts, in the order the JSON lists them: integers, or quantities (areas [m^2]).
using StatsValue = std::variant<int64_t, double>;
using StatsBlock = std::vector<std::pair<const char*, StatsValue>>;

// The stages that ran, in pipeline order.
std::vector<std::pair<const char*, StatsBlock>> stage_blocks(const BuildStats& s) {
  std::vector<std::pair<const char*, StatsBlock>> out;
  if (const auto& c = s.cells) {
    out.push_back({"cells", {{"cells", c->cells}, {"planar_cells", c->planar_cells}}});
  }
  if (const auto& p = s.planes) {
    out.push_back({"planes", {{"planes", p->planes}, {"merged_planes", p->merged_planes}}});
  }
  if (const auto& l = s.labels) {
    out.push_back({"labels",
                   {{"refined_pixels", l->refined_pixels},
                    {"pinch_pixels", l->pinch_pixels},
                    {"dropped_islands", l->dropped_islands},
                    {"dropped_island_pixels", l->dropped_island_pixels},
                    {"filled_holes", l->filled_holes}}});
  }
  if (const auto& p = s.polygons) {
    out.push_back({"polygons",
                   {{"chains", p->chains},
                    {"crease_chains", p->crease_chains},
                    {"shared_chains", p->shared_chains},
                    {"private_chains", p->private_chains},
                    {"restored_chains", p->restored_chains},
                    {"unshared_chains", p->unshared_chains},
                    {"step_planes", p->step_planes},
                    {"image_frame_regions", p->image_frame_regions}}});
  }
  if (const auto& r = s.regions) {
    out.push_back({"regions",
                   {{"regions", r->regions},
                    {"dropped_regions", r->dropped_regions},
                    {"restored_regions", r->restored_regions},
                    {"step_regions", r->step_regions}}});
  }
  if (const auto& h = s.heightfield) {
    out.push_back({"heightfield",
                   {{"grid_width", int64_t{h->width}},
                    {"grid_height", int64_t{h->height}},
                    {"cell_size", h->cell_size},
                    {"cell_height", h->cell_height},
                    {"spans", h->spans},
                    {"walkable_spans", h->walkable_spans},
                    {"low_clearance_spans", h->low_clearance_spans},
                    {"eroded_spans", h->eroded_spans},
                    {"regions", h->regions},
                    {"chains", h->chains},
                    {"restored_chains", h->restored_chains},
                    {"detail_vertices", h->detail_vertices},
                    {"detail_triangles", h->detail_triangles},
                    {"detail_capped_polygons", h->detail_capped_polygons},
                    {"detail_capped_error", h->detail_capped_error},
                    {"rasterize_ms", h->rasterize_ms},
                    {"filter_ms", h->filter_ms},
                    {"regions_ms", h->regions_ms},
                    {"outlines_ms", h->outline_ms},
                    {"detail_ms", h->detail_ms}}});
  }
  if (const auto& u = s.unify) {
    out.push_back({"unify",
                   {{"merges", u->merges},
                    {"convex_rejections", u->convex_rejections},
                    {"plane_rejections", u->plane_rejections}}});
  }
  if (const auto& a = s.agent) {
    out.push_back({"agent",
                   {{"eroded_area", a->eroded_area},
                    {"low_clearance_area", a->low_clearance_area},
                    {"clearance_cells", a->clearance_cells},
                    {"dropped_pieces", a->dropped_pieces}}});
  }
  if (const auto& p = s.partition) {
    out.push_back({"partition",
                   {{"polygons", p->polygons},
                    {"repaired", p->repaired},
                    {"failed", p->failed},
                    {"lattice_fallbacks", p->lattice_fallbacks},
                    {"slivers", p->slivers},
                    {"sliver_area", p->sliver_area}}});
  }
  return out;
}

void field(detail::TextWriter& w, const char* name) {
  w.raw('"');
  w.raw(name);
  w.raw("\": ");
}

}  // namespace

std::vector<std::pair<const char*, double>> stage_times_list(const StageTimes& t) {
  std::vector<std::pair<const char*, double>> out;
  auto add = [&out](const char* name, const std::optional<double>& ms) {
    if (ms) out.emplace_back(name, *ms);
  };
  out.emplace_back("load", t.load);
  add("filter", t.filter);
  out.emplace_back("mesh", t.mesh);
  out.emplace_back("unify", t.unify);
  add("connect", t.connect);
  add("cells", t.cells);
  add("planes", t.planes);
  add("labels", t.labels);
  add("polygons", t.polygons);
  add("agent", t.agent);
  add("partition", t.partition);
  out.emplace_back("graph", t.graph);
  out.emplace_back("build", t.total());
  return out;
}

namespace detail {

void write_stats_json(TextWriter& w, const BuildResult& r, bool record_timings) {
  const BuildStats& s = r.stats;
  const std::pair<const char*, int64_t> top[] = {
      {"triangles_in", s.triangles_in},
      {"polygons_out", s.polygons_out},
      {"convex_rejections", s.unify ? s.unify->convex_rejections : 0},
      {"valid_pixels", s.valid_pixels},
      {"dropped_components", r.navmesh.dropped_components},
      {"dropped_polygons", r.navmesh.dropped_polygons},
      {"graph_nodes", static_cast<int64_t>(r.graph.nodes.size())},
      {"repeat", s.repeat}};
  w.raw('{');
  for (const auto& [name, value] : top) {
    field(w, name);
    w.number(value);
    w.raw(", ");
  }
  w.raw(record_timings ? "\"timings_recorded\": true" : "\"timings_recorded\": false");
  for (const auto& [stage, block] : stage_blocks(s)) {
    w.raw(",\n    ");
    field(w, stage);
    w.raw('{');
    bool first = true;
    for (const auto& [name, value] : block) {
      if (!first) w.raw(", ");
      first = false;
      field(w, name);
      std::visit([&w](auto v) { w.number(v); }, value);
    }
    w.raw('}');
  }
  w.raw(",\n    \"stage_ms\": {");
  bool first = true;
  for (const auto& [name, ms] : stage_times_list(s.ms)) {
    if (!first) w.raw(", ");
    first = false;
    field(w, name);
    w.number(record_timings ? std::round(ms * 1000.0) / 1000.0 : 0.0);
  }
  w.raw("}}");
}

}  // namespace detail

std::string stats_json(const BuildResult& result, bool record_timings) {
  return detail::to_string([&](const TextSink& sink) {
    detail::TextWriter w(sink);
    detail::write_stats_json(w, result, record_timings);
    w.flush();
  });
}

}  // namespace depthnav
