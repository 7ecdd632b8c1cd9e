// Engine-ready outputs: Detour navmesh data (loaded back and queried with Detour), PLY, GraphML
// and DOT.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "depthnav/detour.hpp"
#include "depthnav/error.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "support.hpp"

using namespace depthnav;

namespace {

std::string to_string(const std::function<void(const TextSink&)>& produce) {
  std::string out;
  produce([&](std::string_view s) { out.append(s); });
  return out;
}

}  // namespace

TEST(DetourExport, LoadsBackAndAgreesWithDepthnavPaths) {
  for (bool noise : {false, true}) {
    test::SceneCase c = test::table_case(noise, 1, Method::kRegions);
    c.config.connect.agent_radius = 0.05;
    const BuildResult r = build_from_depth(c.frame.depth, c.config);
    DetourExportConfig d;
    d.agent_radius = 0.05;
    const std::string bytes = detour_navmesh_file(r.navmesh, Vec3f::UnitZ(), d);
    const DetourNavMeshPtr detour = load_detour_navmesh(bytes, Vec3f::UnitZ(), "t.bin");
    const PathIndex index = build_path_index(r.navmesh, Vec3f::UnitZ());
    // Random pairs of walkable polygon centres: the same reachability, lengths within 2%.
    std::vector<Vec3f> centres;
    for (int32_t p = 0; p < static_cast<int32_t>(r.navmesh.polygons.size()); ++p) {
      if (!r.navmesh.polygons[p].walkable || r.navmesh.polygons[p].area < 0.01f) continue;
      Vec3f c0 = Vec3f::Zero();
      for (int32_t v : r.navmesh.vertices_of(p)) c0 += r.navmesh.vertices[v];
      centres.push_back(c0 / static_cast<float>(r.navmesh.polygons[p].vertex_count));
    }
    ASSERT_GT(centres.size(), 5u);
    int compared = 0, found = 0;
    for (size_t i = 0; i < centres.size(); ++i) {
      for (size_t j = i + 1; j < centres.size(); ++j) {
        PathQuery q;
        q.from = centres[i], q.to = centres[j], q.snap = 0.05;
        const PathResult ours = find_path(index, q);
        const DetourPath theirs = detour_find_path(*detour, centres[i], centres[j], 0.05f);
        EXPECT_EQ(ours.found, theirs.found) << i << " " << j << " noise " << noise;
        if (ours.found && theirs.found) {
          EXPECT_NEAR(theirs.length, ours.length, 0.02 * ours.length + 0.005)
              << i << " " << j << " noise " << noise;
          ++found;
        }
        ++compared;
      }
    }
    EXPECT_GT(found, compared / 4);
    // Round the box on the table top.
    const DetourPath round =
        detour_find_path(*detour, {-0.05f, 0.05f, 0.61f}, {0.45f, 0.05f, 0.61f});
    ASSERT_TRUE(round.found);
    PathQuery q;
    q.from = {-0.05f, 0.05f, 0.61f}, q.to = {0.45f, 0.05f, 0.61f};
    EXPECT_NEAR(round.length, find_path(index, q).length, 0.02 * round.length);
  }
}

TEST(DetourExport, BadInputsAreErrors) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  EXPECT_THROW(detour_navmesh_file(r.navmesh, Vec3f::Zero(), {}), Error);
  EXPECT_THROW(detour_navmesh_file(NavMesh{}, Vec3f::UnitZ(), {}), Error);
  const std::string bytes = detour_navmesh_file(r.navmesh, Vec3f::UnitZ(), {});
  EXPECT_THROW(load_detour_navmesh(bytes.substr(0, 10), Vec3f::UnitZ(), "t.bin"), Error);
  EXPECT_THROW(load_detour_navmesh(bytes.substr(0, bytes.size() - 7), Vec3f::UnitZ(), "t.bin"),
               Error);
  std::string bad = bytes;
  bad[0] = 'X';
  try {
    load_detour_navmesh(bad, Vec3f::UnitZ(), "t.bin");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("t.bin"), std::string::npos);
  }
  // Polygons of more than 6 vertices are split, and still load.
  c.config.regions.max_verts_per_poly = 0;
  const BuildResult big = build_from_depth(c.frame.depth, c.config);
  EXPECT_NO_THROW(load_detour_navmesh(detour_navmesh_file(big.navmesh, Vec3f::UnitZ(), {}),
                                      Vec3f::UnitZ(), "big.bin"));
}

TEST(GraphFormats, PlyGraphmlAndDotHoldEverything) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  const std::string ply = to_string([&](const TextSink& s) { write_navmesh_ply(s, r.navmesh); });
  EXPECT_NE(ply.find("element vertex " + std::to_string(r.navmesh.vertices.size()) + "\n"),
            std::string::npos);
  EXPECT_NE(ply.find("element face " + std::to_string(r.navmesh.polygons.size()) + "\n"),
            std::string::npos);
  std::istringstream lines(ply.substr(ply.find("end_header\n") + 11));
  size_t count = 0;
  for (std::string line; std::getline(lines, line);) ++count;
  EXPECT_EQ(count, r.navmesh.vertices.size() + r.navmesh.polygons.size());
  const std::string graphml = to_string([&](const TextSink& s) { write_graphml(s, r.graph); });
  const std::string dot = to_string([&](const TextSink& s) { write_dot(s, r.graph); });
  size_t nodes = 0, edges = 0, dot_edges = 0;
  for (size_t at = 0; (at = graphml.find("<node id=", at)) != std::string::npos; ++at) ++nodes;
  for (size_t at = 0; (at = graphml.find("<edge source=", at)) != std::string::npos; ++at) ++edges;
  for (size_t at = 0; (at = dot.find(" -- ", at)) != std::string::npos; ++at) ++dot_edges;
  EXPECT_EQ(nodes, r.graph.nodes.size());
  EXPECT_EQ(edges * 2, r.graph.adjacency.size());  // undirected, each once
  EXPECT_EQ(dot_edges, edges);
  EXPECT_EQ(graphml.rfind("</graphml>\n"), graphml.size() - 11);
}

TEST(Gltf, BinaryGltfHoldsTheNavmeshAndTheSurface) {
  test::SceneCase c = test::table_case(false, 1, Method::kRegions);
  const BuildResult r = build_from_depth(c.frame.depth, c.config);
  const std::string glb = navmesh_glb(r.navmesh, Vec3f::UnitZ(), &r.surface);
  ASSERT_GE(glb.size(), 28u);
  uint32_t head[5];
  std::memcpy(head, glb.data(), sizeof head);
  EXPECT_EQ(head[0], 0x46546C67u);  // "glTF"
  EXPECT_EQ(head[1], 2u);
  EXPECT_EQ(head[2], glb.size());
  EXPECT_EQ(head[4], 0x4E4F534Au);  // "JSON"
  EXPECT_EQ(head[3] % 4, 0u);
  const nlohmann::json j = nlohmann::json::parse(glb.substr(20, head[3]));
  uint32_t bin[2];
  std::memcpy(bin, glb.data() + 20 + head[3], 8);
  EXPECT_EQ(bin[1], 0x004E4942u);  // "BIN"
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<size_t>(), bin[0]);
  EXPECT_EQ(20 + head[3] + 8 + bin[0], glb.size());
  size_t corners = 0, fan = 0;
  for (const NavPolygon& p : r.navmesh.polygons)
    corners += p.vertex_count, fan += 3 * (p.vertex_count - 2);
  const auto& nav = j["meshes"][0]["primitives"][0];
  EXPECT_EQ(j["accessors"][nav["attributes"]["POSITION"].get<int>()]["count"].get<size_t>(),
            corners);
  EXPECT_EQ(j["accessors"][nav["attributes"]["COLOR_0"].get<int>()]["count"].get<size_t>(),
            corners);
  EXPECT_EQ(j["accessors"][nav["indices"].get<int>()]["count"].get<size_t>(), fan);
  const auto& surf = j["meshes"][1]["primitives"][0];
  EXPECT_EQ(j["accessors"][surf["indices"].get<int>()]["count"].get<size_t>(),
            3 * r.surface.triangles.size());
  // Z-up world to glTF's Y-up: the table top (z = 0.61) is at y = 0.61.
  EXPECT_NEAR(j["accessors"][nav["attributes"]["POSITION"].get<int>()]["max"][1].get<double>(),
              0.76, 0.02);  // the box top is the highest walkable surface
  for (const auto& view : j["bufferViews"]) {
    EXPECT_EQ(view["byteOffset"].get<size_t>() % 4, 0u);
    EXPECT_LE(view["byteOffset"].get<size_t>() + view["byteLength"].get<size_t>(), bin[0]);
  }
}
