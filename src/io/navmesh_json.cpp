// Navmesh JSON (formats.md): a streaming writer with shortest round-trip numbers, and the
// validator that checks a file against the contract.
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "depthnav/error.hpp"
#include "depthnav/graph.hpp"
#include "depthnav/navmesh.hpp"
#include "depthnav/pipeline.hpp"
#include "io/stats_json.hpp"
#include "io/text_writer.hpp"
#include "navmesh/geometry.hpp"

namespace depthnav {
namespace {

nlohmann::ordered_json params_json(const BuildConfig& c, const InputInfo& input) {
  nlohmann::ordered_json p;
  p["input"] = input.path;
  p["input_kind"] = input.kind;
  p["depth_scale"] = input.depth_scale;
  if (input.depth_encoding != DepthEncoding::kPlain) {
    p["depth_encoding"] = depth_encoding_name(input.depth_encoding);
  }
  if (input.frame >= 0) {
    p["frame"] = input.frame;
    p["frame_file"] = input.frame_file;
    p["timestamp"] = input.timestamp;
  }
  const Intrinsics& k = c.camera.intrinsics;
  p["intrinsics"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
                     {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy}};
  p["intrinsics_source"] = c.camera.intrinsics_from_user ? "user" : "kinect-v1-default";
  if (c.camera.camera_to_world) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int r = 0; r < 4; ++r) {
      const auto& m = *c.camera.camera_to_world;
      rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    }
    p["camera_to_world"] = rows;
  } else {
    p["camera_to_world"] = nullptr;
  }
  p["filter"] = {{"enabled", c.filter.enabled},
                 {"kind", "bilateral"},
                 {"radius", c.filter.radius},
                 {"sigma_space", c.filter.sigma_space},
                 {"sigma_depth", c.filter.sigma_depth}};
  p["triangulate"] = {{"max_depth_jump", c.triangulate.max_depth_jump},
                      {"min_depth", c.triangulate.min_depth},
                      {"max_depth", c.triangulate.max_depth}};
  p["method"] = method_name(c.method);
  p["planes"] = {{"cell_size_px", c.planes.cell_size},
                 {"noise_multiple", c.planes.noise_multiple},
                 {"min_valid_fraction", c.planes.min_valid_fraction},
                 {"min_region_cells", c.planes.min_region_cells},
                 {"disparity_step", c.planes.disparity_step}};
  p["regions"] = {{"max_angle", c.regions.max_angle},
                  {"min_distance", c.regions.min_distance},
                  {"noise_multiple", c.regions.noise_multiple},
                  {"min_region_triangles", c.regions.min_region_triangles},
                  {"max_simplification_error", c.regions.max_simplification_error},
                  {"max_verts_per_poly", c.regions.max_verts_per_poly}};
  if (c.method == Method::kHeightfield) {
    p["heightfield"] = {{"voxel_size", c.heightfield.cell_size},
                        {"voxel_height", c.heightfield.cell_height},
                        {"contour_error", c.heightfield.contour_error},
                        {"max_edge_length", c.heightfield.max_edge_length},
                        {"detail_sample_dist", c.heightfield.detail_sample_dist},
                        {"detail_max_error", c.heightfield.detail_max_error}};
  }
  p["phi_test"] = c.unify.phi_test;
  p["phi_obstacle"] = c.unify.phi_obstacle;
  p["unification_index"] = c.unify.unification_index;
  p["convex_tolerance"] = c.unify.convex_tolerance;
  p["max_plane_error"] = c.unify.max_plane_error;
  p["components"] = component_rule_name(c.connect.rule);
  p["min_component_area"] = c.connect.min_component_area;
  p["max_slope"] = c.connect.max_slope;
  p["agent_height"] = c.connect.agent_height;
  p["agent_radius"] = c.connect.agent_radius;
  p["step_height"] = c.connect.step_height;
  return p;
}

// A polygon's "detail" object into m (appended) and q's detail ranges; throws Error naming the
// file and the polygon for anything malformed.
void read_detail(const nlohmann::json& d, const std::string& path, int32_t index, NavMesh& m,
                 NavPolygon& q) {
  const std::string where = path + ": polygon " + std::to_string(index) + ": detail ";
  require(d.is_object() && d.contains("vertices") && d["vertices"].is_array() &&
              d.contains("triangles") && d["triangles"].is_array(),
          where + "needs \"vertices\" and \"triangles\" lists");
  q.first_detail_vertex = static_cast<int32_t>(m.detail_vertices.size());
  for (const auto& v : d["vertices"]) {
    require(
        v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number(),
        where + "vertex is not [x, y, z]");
    const Vec3f p(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
    require(p.allFinite(), where + "vertex is not finite");
    m.detail_vertices.push_back(p);
  }
  q.detail_vertex_count = static_cast<int32_t>(m.detail_vertices.size()) - q.first_detail_vertex;
  const int64_t corners = int64_t{q.vertex_count} + q.detail_vertex_count;
  q.first_detail_triangle = static_cast<int32_t>(m.detail_triangles.size());
  for (const auto& t : d["triangles"]) {
    require(t.is_array() && t.size() == 3, where + "triangle is not [a, b, c]");
    std::array<int32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      require(t[k].is_number_integer() && t[k].get<int64_t>() >= 0 && t[k].get<int64_t>() < corners,
              where + "triangle corner out of range (0.." + std::to_string(corners - 1) + ")");
      tri[k] = t[k].get<int32_t>();
    }
    m.detail_triangles.push_back(tri);
  }
  q.detail_triangle_count =
      static_cast<int32_t>(m.detail_triangles.size()) - q.first_detail_triangle;
}

}  // namespace

void write_navmesh_json(const TextSink& sink, const BuildResult& r, const BuildConfig& config,
                        const InputInfo& input, bool record_timings) {
  write_navmesh_json(sink, r, config, input, record_timings, NavMeshJsonExtras{});
}

void write_navmesh_json(const TextSink& sink, const BuildResult& r, const BuildConfig& config,
                        const InputInfo& input, bool record_timings,
                        const NavMeshJsonExtras& extras) {
  const NavMesh& m = r.navmesh;
  require(!extras.polygon_ids || extras.polygon_ids->size() == m.polygons.size(),
          "navmesh JSON: one id per polygon");
  require(!extras.polygon_planes || extras.polygon_planes->size() == m.polygons.size(),
          "navmesh JSON: one plane per polygon");
  detail::TextWriter w(sink);
  w.raw("{\n");
  w.raw("  \"format\": \"depthnav-navmesh\",\n  \"version\": 1,\n  \"units\": \"m\",\n");
  w.raw(config.camera.camera_to_world ? "  \"frame\": \"world\",\n" : "  \"frame\": \"camera\",\n");
  w.raw("  \"up\": ");
  if (r.up) {
    w.vec3(*r.up);
  } else {
    w.raw("null");
  }
  w.raw(",\n  \"up_source\": \"");
  w.raw(up_source_name(r.up_source));
  w.raw("\", \"up_confidence\": ");
  w.number(r.up_confidence);
  w.raw(",\n  \"params\": ");
  w.raw(params_json(config, input).dump());
  w.raw(",\n  \"vertices\": [");
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    w.raw(i ? ",\n    " : "\n    ");
    w.vec3(m.vertices[i]);
  }
  w.raw(m.vertices.empty() ? "],\n" : "\n  ],\n");
  w.raw("  \"polygons\": [");
  for (size_t i = 0; i < m.polygons.size(); ++i) {
    const NavPolygon& p = m.polygons[i];
    w.raw(i ? ",\n    " : "\n    ");
    w.raw("{");
    if (extras.polygon_ids) {
      w.raw("\"id\": ");
      w.number((*extras.polygon_ids)[i]);
      w.raw(", ");
    }
    if (extras.polygon_planes) {
      w.raw("\"plane\": ");
      w.number((*extras.polygon_planes)[i]);
      w.raw(", ");
    }
    w.raw("\"vertices\": ");
    w.int_list(m.vertices_of(static_cast<int32_t>(i)));
    w.raw(", \"normal\": ");
    w.vec3(p.normal);
    w.raw(", \"component\": ");
    w.number(p.component);
    w.raw(p.walkable ? ", \"walkable\": true" : ", \"walkable\": false");
    w.raw(", \"area\": ");
    w.number(p.area);
    w.raw(", \"neighbors\": ");
    w.int_list(m.neighbors_of(static_cast<int32_t>(i)));
    if (p.detail_triangle_count > 0) {
      // Detail heights: triangles over the polygon's vertices (0 .. n-1) and these (n ...).
      w.raw(", \"detail\": {\"vertices\": [");
      for (int32_t k = 0; k < p.detail_vertex_count; ++k) {
        if (k) w.raw(", ");
        w.vec3(m.detail_vertices[p.first_detail_vertex + k]);
      }
      w.raw("], \"triangles\": [");
      for (int32_t k = 0; k < p.detail_triangle_count; ++k) {
        if (k) w.raw(", ");
        w.int_list(m.detail_triangles[p.first_detail_triangle + k]);
      }
      w.raw("]}");
    }
    w.raw('}');
  }
  w.raw(m.polygons.empty() ? "],\n" : "\n  ],\n");
  w.raw("  \"components\": ");
  w.number(m.components);
  w.raw(",\n  \"graph\": {\"kind\": \"edge-as-node\", \"nodes\": [");
  for (size_t i = 0; i < r.graph.nodes.size(); ++i) {
    const GraphNode& n = r.graph.nodes[i];
    w.raw(i ? ",\n    " : "\n    ");
    w.raw("{\"position\": ");
    w.vec3(n.position);
    w.raw(", \"polygons\": ");
    w.int_list(n.polygons);
    w.raw('}');
  }
  w.raw(r.graph.nodes.empty() ? "],\n" : "\n  ],\n");
  w.raw("  \"adjacency\": [");
  for (size_t i = 0; i < r.graph.nodes.size(); ++i) {
    w.raw(i ? ",\n    " : "\n    ");
    w.int_list(r.graph.neighbors(static_cast<int32_t>(i)));
  }
  w.raw(r.graph.nodes.empty() ? "]},\n" : "\n  ]},\n");
  w.raw("  \"stats\": ");
  detail::write_stats_json(w, r, record_timings);
  if (!extras.block_name.empty()) {
    w.raw(",\n  \"");
    w.raw(extras.block_name);
    w.raw("\": ");
    w.raw(extras.block_json);
  }
  w.raw("\n}\n");
  w.flush();
}

std::string navmesh_json(const BuildResult& r, const BuildConfig& config, const InputInfo& input,
                         bool record_timings) {
  return detail::to_string(
      [&](const TextSink& sink) { write_navmesh_json(sink, r, config, input, record_timings); });
}

namespace {

std::vector<std::string> validate_parsed(const nlohmann::json& j, double tolerance) {
  std::vector<std::string> problems;
  auto fail = [&problems](const std::string& what) {
    if (problems.size() < 50) problems.push_back(what);
  };
  if (!j.is_object()) return {"top level is not an object"};
  if (j.value("format", "") != "depthnav-navmesh") fail("\"format\" is not \"depthnav-navmesh\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != 1) {
    fail("\"version\" is not 1");
  }
  if (j.value("units", "") != "m") fail("\"units\" is not \"m\"");
  const std::string frame = j.value("frame", "");
  if (frame != "camera" && frame != "world") fail("\"frame\" is not \"camera\" or \"world\"");
  auto is_vec3 = [](const nlohmann::json& v) {
    return v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() &&
           v[2].is_number();
  };
  if (!j.contains("up") || !(j["up"].is_null() || is_vec3(j["up"]))) {
    fail("\"up\" is not null or [x, y, z]");
  }
  if (!j.contains("params") || !j["params"].is_object()) fail("\"params\" is missing");
  for (const char* key : {"vertices", "polygons"}) {
    if (!j.contains(key) || !j[key].is_array()) {
      fail(std::string("\"") + key + "\" is not an array");
      return problems;
    }
  }
  std::vector<Vec3f> vertices;
  for (const auto& v : j["vertices"]) {
    if (!is_vec3(v)) {
      fail("a vertex is not [x, y, z]");
      return problems;
    }
    vertices.emplace_back(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
  }
  if (!j.contains("components") || !j["components"].is_number_integer()) {
    fail("\"components\" is not an integer");
    return problems;
  }
  const int64_t components = j["components"].get<int64_t>();
  const auto& polys = j["polygons"];
  const int64_t pcount = static_cast<int64_t>(polys.size());
  std::vector<std::vector<int64_t>> neighbors(pcount);
  std::vector<Vec3f> loop;
  for (int64_t i = 0; i < pcount; ++i) {
    const auto& p = polys[i];
    const std::string at = "polygon " + std::to_string(i) + ": ";
    if (!p.is_object()) {
      fail(at + "not an object");
      continue;
    }
    bool missing = false;
    for (const char* key : {"vertices", "normal", "component", "walkable", "neighbors"}) {
      if (!p.contains(key)) fail(at + "missing \"" + key + "\""), missing = true;
    }
    if (missing) continue;  // (a const json's operator[] must not see a missing key)
    if (!p.contains("vertices") || !p["vertices"].is_array() || !p.contains("normal") ||
        !is_vec3(p["normal"])) {
      fail(at + "bad \"vertices\" or \"normal\"");
      continue;
    }
    loop.clear();
    bool indices_ok = true;
    for (const auto& v : p["vertices"]) {
      if (!v.is_number_integer() || v.get<int64_t>() < 0 ||
          v.get<int64_t>() >= static_cast<int64_t>(vertices.size())) {
        indices_ok = false;
        break;
      }
      loop.push_back(vertices[v.get<size_t>()]);
    }
    if (!indices_ok) {
      fail(at + "vertex index out of range");
      continue;
    }
    const Vec3f n(p["normal"][0].get<float>(), p["normal"][1].get<float>(),
                  p["normal"][2].get<float>());
    if (std::abs(n.norm() - 1.0f) > 1e-3f) fail(at + "normal is not unit length");
    if (!is_convex(loop, n, tolerance))
      fail(at + "not convex and counter-clockwise about its normal");
    if (!p["component"].is_number_integer() || p["component"].get<int64_t>() < 0 ||
        p["component"].get<int64_t>() >= components) {
      fail(at + "component out of range");
    }
    if (!p["walkable"].is_boolean()) fail(at + "\"walkable\" is not a boolean");
    if (!p["neighbors"].is_array()) {
      fail(at + "\"neighbors\" is not an array");
      continue;
    }
    for (const auto& q : p["neighbors"]) {
      if (!q.is_number_integer() || q.get<int64_t>() < 0 || q.get<int64_t>() >= pcount ||
          q.get<int64_t>() == i) {
        fail(at + "neighbour id out of range");
      } else {
        neighbors[i].push_back(q.get<int64_t>());
        if (polys[q.get<size_t>()].value("component", -1) != p["component"]) {
          fail(at + "neighbour " + std::to_string(q.get<int64_t>()) + " is in another component");
        }
      }
    }
  }
  for (int64_t i = 0; i < pcount; ++i) {
    for (int64_t q : neighbors[i]) {
      if (std::find(neighbors[q].begin(), neighbors[q].end(), i) == neighbors[q].end()) {
        fail("polygon " + std::to_string(i) + ": neighbour " + std::to_string(q) +
             " does not list it back");
      }
    }
  }
  if (!j.contains("graph") || !j["graph"].is_object()) {
    fail("\"graph\" is missing");
    return problems;
  }
  const auto& g = j["graph"];
  if (g.value("kind", "") != "edge-as-node") fail("graph.kind is not \"edge-as-node\"");
  if (!g.contains("nodes") || !g["nodes"].is_array() || !g.contains("adjacency") ||
      !g["adjacency"].is_array() || g["nodes"].size() != g["adjacency"].size()) {
    fail("graph.nodes / graph.adjacency missing or of different lengths");
    return problems;
  }
  const int64_t ncount = static_cast<int64_t>(g["nodes"].size());
  for (int64_t i = 0; i < ncount; ++i) {
    const auto& node = g["nodes"][i];
    const std::string at = "graph node " + std::to_string(i) + ": ";
    if (!node.contains("position") || !is_vec3(node["position"])) fail(at + "bad position");
    if (!node.contains("polygons") || !node["polygons"].is_array() ||
        node["polygons"].size() != 2) {
      fail(at + "\"polygons\" is not [a, b]");
      continue;
    }
    const int64_t a = node["polygons"][0].get<int64_t>(), b = node["polygons"][1].get<int64_t>();
    if (a < 0 || b < 0 || a >= pcount || b >= pcount ||
        std::find(neighbors[a].begin(), neighbors[a].end(), b) == neighbors[a].end()) {
      fail(at + "its polygons are not neighbours");
    }
  }
  const auto& adj = g["adjacency"];
  for (int64_t i = 0; i < ncount; ++i) {
    for (const auto& x : adj[i]) {
      if (!x.is_number_integer() || x.get<int64_t>() < 0 || x.get<int64_t>() >= ncount ||
          x.get<int64_t>() == i) {
        fail("graph adjacency " + std::to_string(i) + ": node id out of range");
        continue;
      }
      const auto& back = adj[x.get<size_t>()];
      if (std::find(back.begin(), back.end(), i) == back.end()) {
        fail("graph adjacency " + std::to_string(i) + ": link to " +
             std::to_string(x.get<int64_t>()) + " is not symmetric");
      }
    }
  }
  if (!j.contains("stats") || !j["stats"].is_object()) {
    fail("\"stats\" is missing");
    return problems;
  }
  const auto& s = j["stats"];
  for (const char* key : {"triangles_in", "polygons_out", "convex_rejections"}) {
    if (!s.contains(key) || !s[key].is_number_integer())
      fail(std::string("stats.") + key + " missing");
  }
  if (s.value("polygons_out", -1) != pcount) fail("stats.polygons_out differs from polygon count");
  // One object of counts per stage that ran (older files list flat counts: those stay valid).
  for (const auto& [stage, counts] : s.items()) {
    if (stage == "stage_ms" || !counts.is_object()) continue;
    for (const auto& [name, value] : counts.items()) {
      if (!value.is_number()) fail("stats." + stage + "." + name + " is not a number");
    }
  }
  if (!s.contains("stage_ms") || !s["stage_ms"].is_object()) {
    fail("stats.stage_ms missing");
  } else {
    for (const char* key : {"load", "mesh", "unify", "graph"}) {
      if (!s["stage_ms"].contains(key) || !s["stage_ms"][key].is_number()) {
        fail(std::string("stats.stage_ms.") + key + " missing");
      }
    }
  }
  return problems;
}

}  // namespace

std::vector<std::string> validate_navmesh_json(const std::string& text, double tolerance) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, out_of_range (huge numbers)
    return {std::string("not valid JSON (") + e.what() + ")"};
  }
  try {
    return validate_parsed(j, tolerance);
  } catch (const nlohmann::json::exception& e) {  // a value of the wrong type somewhere
    return {std::string("malformed: ") + e.what()};
  }
}

LoadedNavMesh load_navmesh_json(const std::string& path, double tolerance) {
  return parse_navmesh_json(read_file(path), path, tolerance);
}

LoadedNavMesh parse_navmesh_json(const std::string& text, const std::string& path,
                                 double tolerance) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, out_of_range (huge numbers)
    throw Error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  std::vector<std::string> problems;
  try {
    problems = validate_parsed(j, tolerance);
  } catch (const nlohmann::json::exception& e) {
    problems = {std::string("malformed: ") + e.what()};
  }
  if (!problems.empty()) {
    throw Error(
        path + ": not a valid depthnav navmesh (" + problems.front() +
        (problems.size() > 1 ? ", and " + std::to_string(problems.size() - 1) + " more" : "") +
        ")");
  }
  LoadedNavMesh out;
  NavMesh& m = out.navmesh;
  if (j["up"].is_array()) {
    out.up = Vec3f(j["up"][0].get<float>(), j["up"][1].get<float>(), j["up"][2].get<float>());
  }
  for (const auto& v : j["vertices"]) {
    m.vertices.emplace_back(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
  }
  m.components = j["components"].get<int32_t>();
  const auto& polys = j["polygons"];
  m.polygons.resize(polys.size());
  for (size_t i = 0; i < polys.size(); ++i) {
    const auto& p = polys[i];
    NavPolygon& q = m.polygons[i];
    q.first_vertex = static_cast<int32_t>(m.polygon_vertices.size());
    for (const auto& v : p["vertices"]) m.polygon_vertices.push_back(v.get<int32_t>());
    q.vertex_count = static_cast<int32_t>(m.polygon_vertices.size()) - q.first_vertex;
    q.first_neighbor = static_cast<int32_t>(m.polygon_neighbors.size());
    std::vector<int32_t> nb = p["neighbors"].get<std::vector<int32_t>>();
    std::sort(nb.begin(), nb.end());
    m.polygon_neighbors.insert(m.polygon_neighbors.end(), nb.begin(), nb.end());
    q.neighbor_count = static_cast<int32_t>(nb.size());
    q.normal =
        Vec3f(p["normal"][0].get<float>(), p["normal"][1].get<float>(), p["normal"][2].get<float>())
            .normalized();
    q.component = p["component"].get<int32_t>();
    q.walkable = p["walkable"].get<bool>();
    q.area = p.value("area", 0.0f);
    if (p.contains("detail")) read_detail(p["detail"], path, static_cast<int32_t>(i), m, q);
  }
  // Portals from the shared edges of the listed neighbours (numbered as connect_polygons does);
  // every listed neighbour must share an edge.
  std::vector<std::vector<int32_t>> listed(m.polygons.size());
  for (size_t p = 0; p < m.polygons.size(); ++p) {
    const auto nb = m.neighbors_of(static_cast<int32_t>(p));
    listed[p].assign(nb.begin(), nb.end());
  }
  detail::link_shared_edges(m, [&listed](int32_t p, int32_t q) {
    return std::binary_search(listed[p].begin(), listed[p].end(), q);
  });
  for (size_t p = 0; p < m.polygons.size(); ++p) {
    const auto nb = m.neighbors_of(static_cast<int32_t>(p));
    if (!std::equal(nb.begin(), nb.end(), listed[p].begin(), listed[p].end())) {
      throw Error(path + ": polygon " + std::to_string(p) +
                  " lists a neighbour it shares no edge with");
    }
  }
  out.graph = build_search_graph(m);
  // The camera of the build, when the file records it (params are free-form beyond the contract).
  const auto& params = j["params"];
  try {
    if (params.contains("intrinsics") && params["intrinsics"].is_object()) {
      const auto& k = params["intrinsics"];
      out.intrinsics =
          Intrinsics{k.at("width").get<int>(), k.at("height").get<int>(), k.at("fx").get<double>(),
                     k.at("fy").get<double>(), k.at("cx").get<double>(),  k.at("cy").get<double>()};
    }
    if (params.contains("camera_to_world") && params["camera_to_world"].is_array()) {
      Mat4d c2w;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) c2w(r, c) = params["camera_to_world"].at(r).at(c).get<double>();
      out.camera_to_world = c2w;
    }
    if (params.contains("depth_scale") && params["depth_scale"].is_number())
      out.depth_scale = params["depth_scale"].get<double>();
    if (params.contains("depth_encoding") && params["depth_encoding"].is_string()) {
      try {
        out.depth_encoding = parse_depth_encoding(params["depth_encoding"].get<std::string>());
      } catch (const Error&) {
        throw Error(path + ": params.depth_encoding is not plain, sun3d or nyu");
      }
    }
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": params.intrinsics or params.camera_to_world is malformed");
  }
  return out;
}

}  // namespace depthnav
