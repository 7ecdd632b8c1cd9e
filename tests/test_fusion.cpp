// Fusion: the plane map (association, occupancy hits, misses and obstacles), the incremental
// navmesh (stable ids, changed planes only), synthetic sequences against their truth, and the
// shared 7-Scenes redkitchen sequence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "depthnav/bench.hpp"
#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"
#include "depthnav/fusion.hpp"
#include "depthnav/io.hpp"
#include "depthnav/path.hpp"
#include "depthnav/pipeline.hpp"
#include "depthnav/synth.hpp"
#include "fusion/fusion_internal.hpp"
#include "support.hpp"

namespace depthnav {
namespace {

BuildConfig room_build(const Intrinsics& k) {
  BuildConfig c;
  c.method = Method::kPlanes;
  c.camera.intrinsics = k;
  c.camera.intrinsics_from_user = true;
  return c;
}

SequenceConfig room_sequence(int frames, int remove_at, int width = 640, int height = 480) {
  SequenceConfig s;
  s.frame.scene = SceneKind::kRoom;
  s.frame.intrinsics = synth_intrinsics(width, height);
  s.frame.noise = true;
  s.frames = frames;
  s.remove_at = remove_at;
  return s;
}

double iou(const std::vector<int64_t>& a, const std::vector<int64_t>& b) {
  std::vector<int64_t> both;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  const double uni = static_cast<double>(a.size() + b.size() - both.size());
  return uni > 0 ? static_cast<double>(both.size()) / uni : 0.0;
}

// The truth's cells in walkable_cells' keys (up = +Z).
std::vector<int64_t> truth_cells(const SynthConfig& scene, double cell) {
  const Vec3d up = Vec3d::UnitZ();
  const Vec3d ax = up.unitOrthogonal(), ay = up.cross(ax);
  std::vector<int64_t> out;
  for (const Vec3d& p : walkable_truth(scene, cell)) {
    const int64_t i = static_cast<int64_t>(std::floor(p.dot(ax) / cell));
    const int64_t j = static_cast<int64_t>(std::floor(p.dot(ay) / cell));
    out.push_back((i << 32) | static_cast<int64_t>(static_cast<uint32_t>(j)));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

TEST(Fusion, TransformedSumsAreTheSumsOfTheMovedPoints) {
  PointSums s, moved;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3d t(1, -2, 0.5);
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 7; ++j) {
      const Vec3d p(0.1 * i, 0.13 * j, 2.0 + 0.01 * i * j);
      s.add(p);
      moved.add(Vec3d(R * p + t));
    }
  }
  const PointSums got = detail::transform_sums(s, R, t);
  EXPECT_EQ(got.n, moved.n);
  for (const auto& [g, w] : {std::pair{got.x, moved.x},
                             {got.y, moved.y},
                             {got.z, moved.z},
                             {got.xx, moved.xx},
                             {got.xy, moved.xy},
                             {got.xz, moved.xz},
                             {got.yy, moved.yy},
                             {got.yz, moved.yz},
                             {got.zz, moved.zz}}) {
    EXPECT_NEAR(g, w, 1e-9 * std::max(1.0, std::abs(w)));
  }
}

TEST(Fusion, RejectsBadOptionsAndFrames) {
  const Intrinsics k = synth_intrinsics(160, 120);
  FusionConfig bad;
  bad.grid_cell = 0;
  EXPECT_THROW(MapFuser(room_build(k), bad, Vec3d::UnitZ()), Error);
  FusionConfig nan;
  nan.associate_distance = NAN;
  EXPECT_THROW(MapFuser(room_build(k), nan, Vec3d::UnitZ()), Error);
  EXPECT_THROW(MapFuser(room_build(k), FusionConfig{}, Vec3d::Zero()), Error);
  BuildConfig regions = room_build(k);
  regions.method = Method::kRegions;
  EXPECT_THROW(MapFuser(regions, FusionConfig{}, Vec3d::UnitZ()), Error);
  MapFuser fuser(room_build(k), FusionConfig{}, Vec3d::UnitZ());
  DepthImage wrong{100, 100, std::vector<float>(100 * 100, 1.0f)};
  EXPECT_THROW(fuser.integrate(wrong, Mat4d::Identity()), Error);
  DepthImage zero{160, 120, std::vector<float>(160 * 120, 0.0f)};
  const FrameFusionStats st = fuser.integrate(zero, Mat4d::Identity());
  EXPECT_FALSE(st.skipped.empty());
  EXPECT_TRUE(fuser.planes().empty());
  DepthImage ok{160, 120, std::vector<float>(160 * 120, 1.0f)};
  Mat4d sheared = Mat4d::Identity();
  sheared(0, 1) = 0.5;
  EXPECT_THROW(fuser.integrate(ok, sheared), Error);
  DepthImage nan_depth = ok;
  nan_depth.depth[5] = NAN;
  EXPECT_THROW(fuser.integrate(nan_depth, Mat4d::Identity()), Error);
  EXPECT_THROW(fuser.update_navmesh(), Error);  // nothing fused: an empty map is an error
}

TEST(Fusion, AssociatesTheFloorAcrossViews) {
  // Two views of the table scene 8 degrees apart: the floor and the table top each become one map
  // plane (no second floor), and the fused floor's plane is the true one.
  SynthConfig a;
  a.scene = SceneKind::kTable;
  a.noise = true;
  SynthConfig b = a;
  b.yaw_deg = 8;
  b.seed = 2;
  const SynthFrame fa = render_scene(a), fb = render_scene(b);
  MapFuser fuser(room_build(fa.intrinsics), FusionConfig{}, Vec3d::UnitZ());
  const FrameFusionStats s1 = fuser.integrate(fa.depth, fa.camera_to_world);
  const size_t planes_after_one = fuser.planes().size();
  const FrameFusionStats s2 = fuser.integrate(fb.depth, fb.camera_to_world);
  EXPECT_GT(s1.new_planes, 0);
  EXPECT_EQ(s2.new_planes, 0) << "the second view should only refine the map";
  EXPECT_GE(s2.associated, 2);
  EXPECT_EQ(fuser.planes().size(), planes_after_one);
  int floors = 0;
  for (const MapPlane& m : fuser.planes()) {
    if (m.kind != PlaneClass::kWalkable) continue;
    const double height = -m.plane.d;  // normal ~ +Z: n.p + d = 0 at z = -d
    if (std::abs(height) < 0.03) {
      ++floors;
      EXPECT_GT(m.plane.normal.z(), 0.999);
      EXPECT_EQ(m.frames, 2);
    }
  }
  EXPECT_EQ(floors, 1);
}

TEST(Fusion, UnchangedPlanesKeepTheirPolygonsAndIds) {
  SequenceConfig seq = room_sequence(24, 12);
  const BuildConfig build = room_build(seq.frame.intrinsics);
  MapFuser fuser(build, FusionConfig{}, Vec3d::UnitZ());
  for (int i = 0; i < 8; ++i) {
    const SynthFrame f = render_sequence_frame(seq, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh first = fuser.update_navmesh();
  ASSERT_GT(first.result.navmesh.polygons.size(), 0u);
  EXPECT_EQ(first.polygon_ids.size(), first.result.navmesh.polygons.size());
  std::set<int64_t> unique(first.polygon_ids.begin(), first.polygon_ids.end());
  EXPECT_EQ(unique.size(), first.polygon_ids.size()) << "ids are unique";
  // Nothing new integrated: every plane is kept, ids and vertices identical.
  const FusedNavMesh& again = fuser.update_navmesh();
  EXPECT_EQ(again.stats.rebuilt_planes, 0);
  EXPECT_EQ(again.polygon_ids, first.polygon_ids);
  EXPECT_EQ(again.result.navmesh.polygon_vertices, first.result.navmesh.polygon_vertices);
  // The same view again: its cells seen once before cross the evidence threshold, so the planes
  // it sees are redone. Once more: nothing crosses, every plane is left alone and keeps its
  // polygons and ids.
  const SynthFrame f7 = render_sequence_frame(seq, 7);
  fuser.integrate(f7.depth, f7.camera_to_world);
  const FusedNavMesh redone = fuser.update_navmesh();
  EXPECT_GT(redone.stats.rebuilt_planes, 0);
  fuser.integrate(f7.depth, f7.camera_to_world);
  const FusedNavMesh settled = fuser.update_navmesh();
  EXPECT_EQ(settled.stats.rebuilt_planes, 0);
  EXPECT_GT(settled.stats.kept_planes, 0);
  EXPECT_EQ(settled.polygon_ids, redone.polygon_ids);
  EXPECT_EQ(settled.result.navmesh.polygon_vertices, redone.result.navmesh.polygon_vertices);
  // Redone planes keep the ids of the polygons that came out the same.
  EXPECT_GT(redone.stats.kept_ids, 0);
  // A full rebuild gives the same polygons, and so the same ids.
  const FusedNavMesh& full = fuser.rebuild_navmesh();
  EXPECT_GT(full.stats.rebuilt_planes, 0);
  EXPECT_EQ(full.polygon_ids, settled.polygon_ids);
  EXPECT_EQ(full.stats.kept_ids, static_cast<int64_t>(settled.polygon_ids.size()));
  EXPECT_EQ(full.stats.new_ids, 0);
}

TEST(Fusion, AChangedPlaneIsRedoneTheOthersKeepTheirIds) {
  // The box leaves: the floor (which now shows where it stood) is redone; the cabinet top, which
  // the views see the same, keeps its polygons and ids.
  SequenceConfig seq = room_sequence(60, 20);
  seq.radius = 1.6;  // near the east wall, looking across the box at the cabinet
  seq.pitch_deg = 45;
  seq.turns = 0.15;
  const BuildConfig build = room_build(seq.frame.intrinsics);
  MapFuser fuser(build, FusionConfig{}, Vec3d::UnitZ());
  for (int i = 0; i < 20; ++i) {
    const SynthFrame f = render_sequence_frame(seq, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh before = fuser.update_navmesh();
  auto ids_at = [](const FusedNavMesh& m, double z0, double z1) {
    std::vector<int64_t> ids;
    for (size_t p = 0; p < m.result.navmesh.polygons.size(); ++p) {
      const NavPolygon& q = m.result.navmesh.polygons[p];
      const double z = m.result.navmesh.vertices[m.result.navmesh.vertices_of(p)[0]].z();
      if (q.walkable && z > z0 && z < z1) ids.push_back(m.polygon_ids[p]);
    }
    std::sort(ids.begin(), ids.end());
    return ids;
  };
  const auto box_before = ids_at(before, 0.25, 0.35);
  ASSERT_FALSE(box_before.empty()) << "the box top is walkable while it is there";
  for (int i = 20; i < 40; ++i) {
    const SynthFrame f = render_sequence_frame(seq, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh& after = fuser.update_navmesh();
  EXPECT_GT(after.stats.rebuilt_planes, 0);
  EXPECT_TRUE(ids_at(after, 0.25, 0.35).empty()) << "the box is gone from the navmesh";
  // Where the box stood is walkable floor now.
  const PathIndex index = build_path_index(after.result.navmesh, Vec3f::UnitZ());
  Vec3f on;
  const int32_t p = locate_polygon(index, Vec3f(0.5f, 0.5f, 0.0f), 0.02, &on);
  ASSERT_GE(p, 0);
  EXPECT_NEAR(on.z(), 0.0f, 0.03f);
}

TEST(Fusion, SyntheticRoomMatchesTheTruth) {
  // One turn round the room, the box removed half-way: the fused walkable area against the truth
  // of the whole scene without the box.
  const SequenceConfig seq = room_sequence(72, 36);
  const BuildConfig build = room_build(seq.frame.intrinsics);
  FusionConfig fusion;
  MapFuser fuser(build, fusion, Vec3d::UnitZ());
  for (int i = 0; i < seq.frames; ++i) {
    const SynthFrame f = render_sequence_frame(seq, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh& fused = fuser.rebuild_navmesh();
  SynthConfig final_scene = seq.frame;
  final_scene.hidden = {"box"};
  const auto truth = truth_cells(final_scene, fusion.grid_cell);
  const auto got = walkable_cells(fused.result.navmesh, Vec3d::UnitZ(), fusion.grid_cell);
  const double score = iou(got, truth);
  if (const char* dump = std::getenv("DEPTHNAV_DUMP_CELLS")) {
    std::ofstream o(dump);
    const Vec3d ax = Vec3d::UnitZ().unitOrthogonal(), ay = Vec3d::UnitZ().cross(ax);
    auto put = [&](char tag, int64_t c) {
      const Vec3d w = ((c >> 32) + 0.5) * fusion.grid_cell * ax +
                      (static_cast<int32_t>(c) + 0.5) * fusion.grid_cell * ay;
      o << tag << " " << w.x() << " " << w.y() << "\n";
    };
    for (const int64_t c : got) put('g', c);
    for (const int64_t c : truth) put('t', c);
  }
  std::printf("room: IoU %.4f, %zu cells vs truth %zu, %zu polygons, %d meshes\n", score,
              got.size(), truth.size(), fused.result.navmesh.polygons.size(),
              fused.result.navmesh.components);
  EXPECT_GE(score, 0.97);
}

TEST(Fusion, MemoryIsBoundedByTheMappedAreaNotTheFrames) {
  // The same camera path twice: the second pass sees no new ground, so the grids do not grow.
  const SequenceConfig seq = room_sequence(24, -1, 320, 240);
  MapFuser fuser(room_build(seq.frame.intrinsics), FusionConfig{}, Vec3d::UnitZ());
  size_t after_first = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < seq.frames; ++i) {
      const SynthFrame f = render_sequence_frame(seq, i);
      const FrameFusionStats st = fuser.integrate(f.depth, f.camera_to_world);
      if (pass == 0 && i == seq.frames - 1) after_first = st.map_bytes;
      if (pass == 1) {
        EXPECT_LE(st.map_bytes, after_first + after_first / 20) << "frame " << i;
      }
    }
  }
  EXPECT_GT(after_first, 0u);
  EXPECT_EQ(fuser.frames(), 2 * seq.frames);
}

TEST(Fusion, JsonHasIdsAndValidates) {
  SequenceConfig seq = room_sequence(6, -1, 320, 240);
  BuildConfig build = room_build(seq.frame.intrinsics);
  MapFuser fuser(build, FusionConfig{}, Vec3d::UnitZ());
  for (int i = 0; i < seq.frames; ++i) {
    const SynthFrame f = render_sequence_frame(seq, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh& fused = fuser.update_navmesh();
  const std::string text = fused_navmesh_json(fused, build, InputInfo("synth", "synth"), 6, false);
  EXPECT_TRUE(validate_navmesh_json(text).empty()) << validate_navmesh_json(text).front();
  EXPECT_NE(text.find("\"frame\": \"world\""), std::string::npos);
  EXPECT_NE(text.find("\"id\": "), std::string::npos);
  EXPECT_NE(text.find("\"fusion\": {"), std::string::npos);
  EXPECT_EQ(text, fused_navmesh_json(fused, build, InputInfo("synth", "synth"), 6, false));
}

// A synthetic room sequence on disk (3DMatch layout), small frames for speed.
std::string room_folder(const std::string& name, int frames, double turns = 1.0) {
  const std::string dir = test::temp_dir(name);
  SequenceConfig seq = room_sequence(frames, frames / 2, 320, 240);
  seq.turns = turns;
  write_synth_sequence(dir, seq);
  return dir;
}

TEST(FusionSequence, CorruptAndEmptyFramesAreSkippedAndReported) {
  const std::string dir = room_folder("fuse_corrupt", 12);
  // Frame 3: a truncated PNG; frame 5: no reading at all.
  {
    std::ofstream(dir + "/frame-000003.depth.png", std::ios::binary | std::ios::trunc)
        << "\x89PNG\r\n";
  }
  {
    DepthImage zero{320, 240, std::vector<float>(320 * 240, 0.0f)};
    std::ofstream(dir + "/frame-000005.depth.png", std::ios::binary | std::ios::trunc)
        << encode_depth_png(zero, 1000.0);
  }
  FuseSequenceConfig sc;
  sc.input = dir;
  const FuseSequenceResult r = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(r.integrated, 10);
  EXPECT_EQ(r.skipped, 2);
  ASSERT_EQ(r.notes.size(), 2u);
  EXPECT_NE(r.notes[0].find("frame 3"), std::string::npos) << r.notes[0];
  EXPECT_NE(r.notes[0].find("frame-000003.depth.png"), std::string::npos) << r.notes[0];
  EXPECT_NE(r.notes[1].find("frame 5"), std::string::npos) << r.notes[1];
  EXPECT_EQ(std::find(r.pose_frames.begin(), r.pose_frames.end(), 3), r.pose_frames.end());
  EXPECT_GT(r.fused.result.navmesh.polygons.size(), 0u);
  // The CLI says so on stderr and still writes the navmesh; the same input twice gives the same
  // bytes with --reproducible.
  std::string out;
  const std::string nav = test::temp_dir("fuse_corrupt_out") + "/nav.json";
  ASSERT_EQ(
      test::run(std::string(DEPTHNAV_CLI) + " fuse " + dir + " -o " + nav + " --reproducible 2>&1",
                out),
      0)
      << out;
  EXPECT_NE(out.find("frame 3 skipped"), std::string::npos) << out;
  EXPECT_NE(out.find("2 of 12 frames skipped"), std::string::npos) << out;
  std::ifstream in(nav);
  const std::string first((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(validate_navmesh_json(first).empty());
  ASSERT_EQ(test::run(std::string(DEPTHNAV_CLI) + " fuse " + dir + " -o " + nav +
                          " --reproducible -q 2>&1",
                      out),
            0);
  std::ifstream again(nav);
  EXPECT_EQ(first,
            std::string((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>()));
}

TEST(FusionSequence, TrackingFollowsTheTrueCameraAndSkipsWhatDoesNotRegister) {
  const std::string dir = room_folder("fuse_track", 16, 0.1);  // 2.25 degrees a frame
  {
    // Frame 8: a flat wall 1 m away, nothing like the room: it must not be merged.
    DepthImage wall{320, 240, std::vector<float>(320 * 240, 1.0f)};
    std::ofstream(dir + "/frame-000008.depth.png", std::ios::binary | std::ios::trunc)
        << encode_depth_png(wall, 1000.0);
  }
  FuseSequenceConfig sc;
  sc.input = dir;
  sc.track = true;
  const FuseSequenceResult r = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(r.unregistered, 1);
  EXPECT_EQ(std::find(r.pose_frames.begin(), r.pose_frames.end(), 8), r.pose_frames.end());
  ASSERT_EQ(r.dataset_poses.size(), r.poses.size());
  const double ate = absolute_trajectory_rmse(r.poses, r.dataset_poses);
  std::printf("synthetic room, tracked: ATE %.4f m over %lld frames\n", ate,
              static_cast<long long>(r.integrated));
  EXPECT_LT(ate, 0.02);
}

TEST(FusionSequence, CliRejectsBadInputs) {
  const std::string dir = room_folder("fuse_cli_bad", 2);
  const std::string cli = DEPTHNAV_CLI;
  const std::string nav = test::temp_dir("fuse_cli_bad_out") + "/nav.json";
  for (const auto& [args, says] : std::vector<std::pair<std::string, std::string>>{
           {dir + "/frame-000000.depth.png", "not a folder"},
           {dir + " --frames 5:2", "before the first"},
           {dir + " --frames x", "--frames"},
           {dir + " --frames 9:", "out of range"},
           {dir + " --every 0", "--every"},
           {dir + " --grid-cell nan", "--grid-cell"},
           {dir + " --associate-angle 90", "--associate-angle"},
           {dir + " --pose " + dir + "/frame-000000.pose.txt", "--pose"},
           {dir + " --method regions", "--method"}}) {
    std::string out;
    EXPECT_EQ(test::run(cli + " fuse " + args + " -o " + nav + " 2>&1", out), 2) << args << out;
    EXPECT_NE(out.find(says), std::string::npos) << args << ": " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  }
  EXPECT_FALSE(std::filesystem::exists(nav));
}

TEST(FusionSequence, LiveFuseUnderFakenect) {
  std::string out;
  if (test::run("command -v fakenect", out) != 0) GTEST_SKIP() << "fakenect not installed";
  const std::string work = test::temp_dir("live_fuse");
  const std::string cli = DEPTHNAV_CLI;
  ASSERT_EQ(test::run(cli + " synth table -o " + work + "/t.png --fakenect " + work +
                          "/dump --frames 12 2>&1",
                      out),
            0)
      << out;
  // The replay's end stops it (exit 3); frames that came while one was fused are dropped.
  ASSERT_EQ(test::run("fakenect " + work + "/dump " + cli + " live --fuse --timeout 1 -q -o " +
                          work + "/out 2>&1",
                      out),
            3)
      << out;
  long long received = -1, fused = -1, skipped = -1, dropped = -1;
  const size_t at = out.find("live --fuse: ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at,
                        "live --fuse: %lld frames received, %lld fused, %lld skipped, %lld dropped",
                        &received, &fused, &skipped, &dropped),
            4)
      << out;
  EXPECT_EQ(received, 12) << out;
  EXPECT_GE(fused, 1) << out;
  EXPECT_EQ(fused + skipped + dropped, 12) << out;
  std::ifstream in(work + "/out/fused.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(text.empty());
  EXPECT_TRUE(validate_navmesh_json(text).empty());
  EXPECT_NE(text.find("\"fusion\": {\"frames\":"), std::string::npos);
}

TEST(FusionReal, RedkitchenFloorCoversTheFramesFloorAndConnectsDistantPlaces) {
  const std::string dir = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is not there";
  FusionBenchConfig cfg;
  cfg.input = dir;
  cfg.every = 5;
  cfg.agent_radius = 0;
  cfg.agent_height = 0;
  cfg.agent_climb = 0;
  const nlohmann::json j = nlohmann::json::parse(run_fusion_bench(
      cfg, nullptr, [](const std::string& line) { std::printf("%s\n", line.c_str()); }));
  const auto& d = j["depthnav"];
  EXPECT_EQ(d["frames"].get<int64_t>(), 40);
  EXPECT_EQ(d["skipped"].get<int64_t>(), 0);
  // The fused floor holds most of what the frames saw of the floor, as one mesh.
  EXPECT_GE(d["floor_union_covered"].get<double>(), 0.70);
  EXPECT_GE(d["floor_mesh_area"].get<double>(), 1.0);
  // Places first seen 100+ frames apart are connected.
  ASSERT_FALSE(d["path"].is_null());
  EXPECT_GE(d["path"]["to_first_seen"].get<int64_t>() - d["path"]["from_first_seen"].get<int64_t>(),
            100);
  EXPECT_TRUE(d["path"]["found"].get<bool>());
}

// ---- Up, measured ----

// Rewrites a sequence folder's poses into another world: pose' = world * pose.
void move_world(const std::string& dir, const Mat4d& world) {
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() < 9 || name.substr(name.size() - 9) != ".pose.txt") continue;
    const Mat4d pose = world * load_pose(e.path().string());
    std::ofstream out(e.path(), std::ios::trunc);
    out.precision(17);
    for (int r = 0; r < 4; ++r) {
      out << pose(r, 0) << ' ' << pose(r, 1) << ' ' << pose(r, 2) << ' ' << pose(r, 3) << '\n';
    }
  }
}

double degrees_between(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(FusionUp, AYUpWorldWhoseFirstPoseIsNotTheIdentityIsMeasured) {
  // The room's world turned Y-up (z -> y) and moved; no gravity file: up is the planes', in the
  // world, whatever the axes.
  const std::string dir = room_folder("fuse_yup", 8, 0.3);
  Mat4d world = Mat4d::Identity();
  world.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // +Z to +Y
  world.block<3, 1>(0, 3) = Vec3d(3.0, 1.0, -2.0);
  move_world(dir, world);
  std::filesystem::remove(dir + "/gravity-direction.txt");
  ASSERT_GT((load_pose(dir + "/frame-000000.pose.txt") - Mat4d::Identity()).norm(), 1.0);
  FuseSequenceConfig sc;
  sc.input = dir;
  const FuseSequenceResult r = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(r.up_source, UpSource::kEstimated);
  EXPECT_LT(degrees_between(r.up, Vec3d::UnitY()), 5.0) << r.up.transpose();
  double walkable = 0;
  for (const NavPolygon& q : r.fused.result.navmesh.polygons) walkable += q.walkable ? q.area : 0;
  EXPECT_GT(walkable, 2.0) << "the floor is walkable (not upside down)";
  // A gravity file is taken where the planes agree ...
  std::ofstream(dir + "/gravity-direction.txt") << "0 -1 0\n";
  const FuseSequenceResult g = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(g.up_source, UpSource::kGravityFile);
  EXPECT_LT(degrees_between(g.up, Vec3d::UnitY()), 1e-6);
  // ... and overruled, with a remark, where it points 90 degrees away from their floor.
  std::ofstream(dir + "/gravity-direction.txt", std::ios::trunc) << "0 0 -1\n";
  const FuseSequenceResult w = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(w.up_source, UpSource::kEstimated);
  EXPECT_LT(degrees_between(w.up, Vec3d::UnitY()), 5.0);
  ASSERT_FALSE(w.remarks.empty());
  EXPECT_NE(w.remarks.front().find("gravity file"), std::string::npos) << w.remarks.front();
  // The rule itself.
  const SequenceUp none = sequence_up({}, std::nullopt);
  EXPECT_FALSE(none.up.has_value());
  const SequenceUp only = sequence_up({}, std::pair{Vec3d(0, 0, 2), UpSource::kAccelerometer});
  EXPECT_EQ(only.source, UpSource::kAccelerometer);
  EXPECT_NEAR(only.up->z(), 1.0, 1e-12);
}

// ---- Dataset folders by what they hold ----

TEST(FusionDatasets, ASliceOfARecordingWithAGapIsASequence) {
  const std::string whole = room_folder("fuse_whole", 12);
  const std::string dir = test::temp_dir("fuse_slice");
  // Frames 3..10 as a user copies them out of a longer recording, frame 6 missing.
  for (int i = 3; i <= 10; ++i) {
    if (i == 6) continue;
    char name[32];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    for (const char* ext : {".depth.png", ".pose.txt"}) {
      std::filesystem::copy_file(whole + "/" + name + ext, dir + "/" + name + ext);
    }
  }
  std::filesystem::copy_file(whole + "/camera-intrinsics.txt", dir + "/camera-intrinsics.txt");
  std::filesystem::copy_file(whole + "/gravity-direction.txt", dir + "/gravity-direction.txt");
  EXPECT_EQ(detect_dataset(dir), DatasetKind::k3DMatch);
  EXPECT_EQ(dataset_frame_numbers(dir), (std::vector<int64_t>{3, 4, 5, 7, 8, 9, 10}));
  FrameSelector first;
  first.index = 0;
  const DatasetFrame f = load_dataset_frame(dir, first);
  EXPECT_EQ(f.number, 3);
  EXPECT_EQ(f.frame_count, 7);
  EXPECT_NE(f.depth_file.find("frame-000003.depth.png"), std::string::npos);
  FuseSequenceConfig sc;
  sc.input = dir;
  const FuseSequenceResult r = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(r.integrated, 7);
  ASSERT_FALSE(r.remarks.empty());
  EXPECT_NE(r.remarks.front().find("frame 6 is missing"), std::string::npos) << r.remarks.front();
  // --frames counts positions; a range in the folder's own numbers says so.
  sc.first = 8;
  try {
    fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
    ADD_FAILURE() << "--frames 8: out of range";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("numbered 3..10"), std::string::npos) << e.what();
  }
  EXPECT_EQ(numbering_gaps({0, 1, 2}), "");
  EXPECT_EQ(numbering_gaps({0, 4, 5, 7}), "frames 1..3 and 6 are missing from the numbering");
}

// ---- Walkable surfaces: planes joined within the step height ----

// The steps scene from a circle round it: the floor, a 0.10 m platform and a 0.30 m one.
FuseSequenceResult fuse_steps(double step_height) {
  const std::string dir = test::temp_dir("fuse_steps");
  SequenceConfig seq;
  seq.frame.scene = SceneKind::kSteps;
  seq.frame.intrinsics = synth_intrinsics(320, 240);
  seq.frames = 12;
  seq.radius = 1.4;
  seq.height = 1.4;
  seq.pitch_deg = 45;
  write_synth_sequence(dir, seq);
  BuildConfig build;
  build.connect.agent_radius = 0.04;
  build.connect.agent_height = 1.0;
  build.connect.step_height = step_height;
  FuseSequenceConfig sc;
  sc.input = dir;
  return fuse_sequence(build, FusionConfig{}, sc);
}

// The disjoint mesh of the walkable polygon over (x, y) at height z (+-2 cm), or -1.
int32_t mesh_at(const NavMesh& m, double x, double y, double z) {
  const PathIndex index = build_path_index(m, Vec3f::UnitZ());
  Vec3f on;
  const int32_t p = locate_polygon(
      index, Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)), 0.02, &on);
  if (p < 0 || std::abs(on.z() - z) > 0.02) return -1;
  return m.polygons[p].component;
}

TEST(FusionSurfaces, AClimbableStepJoinsTwoPlanesATallOneDoesNot) {
  const FuseSequenceResult climb = fuse_steps(0.15);
  const NavMesh& m = climb.fused.result.navmesh;
  const int32_t floor = mesh_at(m, -0.9, 0.0, 0.0), low = mesh_at(m, -0.3, 0.0, 0.10);
  const int32_t high = mesh_at(m, 0.3, 0.1, 0.30);
  ASSERT_GE(floor, 0);
  ASSERT_GE(low, 0);
  ASSERT_GE(high, 0);
  EXPECT_EQ(floor, low) << "the 0.10 m step joins the platform to the floor";
  EXPECT_NE(floor, high) << "the 0.30 m one does not";
  EXPECT_GT(climb.fused.stats.steps, 0);
  // A path climbs onto the platform from the floor.
  const PathIndex index = build_path_index(m, Vec3f::UnitZ());
  PathQuery q;
  q.from = Vec3f(-0.9f, 0.0f, 0.0f);
  q.to = Vec3f(-0.3f, 0.0f, 0.10f);
  q.snap = 0.02;
  const PathResult path = find_path(index, q);
  EXPECT_TRUE(path.found);
  // Every polygon convex and planar within 5 mm.
  for (int32_t p = 0; p < static_cast<int32_t>(m.polygons.size()); ++p) {
    const Vec3d n = m.polygons[p].normal.cast<double>();
    const auto ids = m.vertices_of(p);
    const Vec3d o = m.vertices[ids[0]].cast<double>();
    for (const int32_t v : ids)
      EXPECT_LT(std::abs((m.vertices[v].cast<double>() - o).dot(n)), 0.005);
  }
  const std::string text = fused_navmesh_json(climb.fused, BuildConfig{}, climb.input, 12, false);
  const std::vector<std::string> problems = validate_navmesh_json(text);
  EXPECT_TRUE(problems.empty()) << problems.front();
  // Read back (portals from shared edges), the path is the same.
  const std::string file = test::temp_dir("fuse_steps_json") + "/steps.json";
  std::ofstream(file) << text;
  const LoadedNavMesh back = load_navmesh_json(file);
  EXPECT_TRUE(find_path(build_path_index(back.navmesh, back.up), q).found);
  // With a 5 cm climb the platform is a mesh of its own.
  const FuseSequenceResult tall = fuse_steps(0.05);
  const NavMesh& t = tall.fused.result.navmesh;
  const int32_t f2 = mesh_at(t, -0.9, 0.0, 0.0), l2 = mesh_at(t, -0.3, 0.0, 0.10);
  ASSERT_GE(f2, 0);
  ASSERT_GE(l2, 0);
  EXPECT_NE(f2, l2);
}

TEST(FusionSurfaces, AnObjectRemovesOnlyItsFootprintGrownByTheRadius) {
  // The room's box (0.3..0.7 m square on the floor), seen all round: the floor stays walkable up
  // to the radius (plus a cell) from its sides, and not within it.
  const std::string dir = test::temp_dir("fuse_footprint");
  SequenceConfig seq = room_sequence(24, -1, 320, 240);
  write_synth_sequence(dir, seq);
  BuildConfig build;
  build.connect.agent_radius = 0.05;
  build.connect.agent_height = 1.0;
  build.connect.step_height = 0.05;
  FuseSequenceConfig sc;
  sc.input = dir;
  const FuseSequenceResult r = fuse_sequence(build, FusionConfig{}, sc);
  const double cell = 0.02;
  std::vector<float> heights;
  const std::vector<int64_t> cells =
      walkable_cells(r.fused.result.navmesh, Vec3d::UnitZ(), cell, &heights);
  const Vec3d ax = Vec3d::UnitZ().unitOrthogonal(), ay = Vec3d::UnitZ().cross(ax);
  int64_t near = 0, near_walkable = 0, inside_walkable = 0;
  for (double x = 0.0; x <= 1.0; x += cell) {
    for (double y = 0.0; y <= 1.0; y += cell) {
      // Distance from the box's footprint [0.3, 0.7]^2.
      const double dx = std::max({0.3 - x, 0.0, x - 0.7}), dy = std::max({0.3 - y, 0.0, y - 0.7});
      const double d = std::hypot(dx, dy);
      const Vec3d p(x, y, 0);
      const int64_t i = static_cast<int64_t>(std::floor(p.dot(ax) / cell));
      const int64_t j = static_cast<int64_t>(std::floor(p.dot(ay) / cell));
      const int64_t key = (i << 32) | static_cast<int64_t>(static_cast<uint32_t>(j));
      // Walkable floor (the box's own top, 0.3 m up, is walkable too, and not floor).
      const auto it = std::lower_bound(cells.begin(), cells.end(), key);
      const bool walkable = it != cells.end() && *it == key && heights[it - cells.begin()] < 0.1f;
      if (d < 0.05 - cell) inside_walkable += walkable;
      if (d > 0.05 + 2 * cell && d < 0.25) ++near, near_walkable += walkable;
    }
  }
  EXPECT_EQ(inside_walkable, 0) << "no walkable floor within the radius of the box";
  ASSERT_GT(near, 0);
  EXPECT_GT(static_cast<double>(near_walkable) / near, 0.9)
      << near_walkable << " of " << near << " floor cells beyond the radius are walkable";
}

TEST(FusionReal, RedkitchenUpWithoutItsGravityFileIsWithinFiveDegrees) {
  const std::string data = test::shared_data("sevenscenes_redkitchen_f000000-000199");
  if (!std::filesystem::exists(data)) GTEST_SKIP() << data << " is not there";
  // Its first 10 frames and poses, without gravity-direction.txt: up is measured from the
  // planes, in the dataset's world (not the first camera's: its -y is 25 degrees off).
  const std::string dir = test::temp_dir("rk_nogravity");
  for (int i = 0; i < 10; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    for (const char* ext : {".depth.png", ".pose.txt"}) {
      std::filesystem::copy_file(data + "/" + name + ext, dir + "/" + name + ext);
    }
  }
  std::filesystem::copy_file(data + "/camera-intrinsics.txt", dir + "/camera-intrinsics.txt");
  Vec3d gravity;
  std::ifstream(data + "/gravity-direction.txt") >> gravity.x() >> gravity.y() >> gravity.z();
  FuseSequenceConfig sc;
  sc.input = dir;
  const FuseSequenceResult r = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(r.up_source, UpSource::kEstimated);
  EXPECT_LT(degrees_between(r.up, -gravity), 5.0) << r.up.transpose();
  sc.input = data;
  sc.last = 9;
  const FuseSequenceResult g = fuse_sequence(BuildConfig{}, FusionConfig{}, sc);
  EXPECT_EQ(g.up_source, UpSource::kGravityFile);
}

TEST(FusionSurfaces, OnlyTheDirtyTilesArePartitionedAgainAndTheOthersKeepTheirIds) {
  // The room seen twice all round (its evidence settled), then the box taken away: only the
  // floor's tile that held the box changes; the polygons of the tile across the room keep their
  // ids and their vertices on the ground (lifted onto the refit floor, within a millimetre).
  SequenceConfig seq = room_sequence(24, -1, 320, 240);
  const BuildConfig build = room_build(seq.frame.intrinsics);
  MapFuser fuser(build, FusionConfig{}, Vec3d::UnitZ());
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < 24; ++i) {
      const SynthFrame f = render_sequence_frame(seq, i);
      fuser.integrate(f.depth, f.camera_to_world);
    }
  }
  const FusedNavMesh before = fuser.update_navmesh();
  SequenceConfig gone = seq;
  gone.remove_at = 0;
  for (int i = 0; i < 24; ++i) {
    const SynthFrame f = render_sequence_frame(gone, i);
    fuser.integrate(f.depth, f.camera_to_world);
  }
  const FusedNavMesh after = fuser.update_navmesh();
  EXPECT_GT(after.stats.rebuilt_tiles, 0);
  EXPECT_GT(after.stats.kept_tiles, 0);
  // Polygons wholly in the quarter x < 0, y < 0 (a tile of its own, far from the box).
  auto far_quarter = [](const FusedNavMesh& m) {
    std::map<int64_t, std::vector<float>> out;
    const NavMesh& nm = m.result.navmesh;
    for (int32_t p = 0; p < static_cast<int32_t>(nm.polygons.size()); ++p) {
      std::vector<float> xyz;
      bool inside = true;
      for (const int32_t v : nm.vertices_of(p)) {
        const Vec3f& q = nm.vertices[v];
        inside = inside && q.x() < 0.001f && q.y() < 0.001f && q.z() < 0.05f;
        // Ground position to 0.1 mm, height to 1 mm.
        xyz.insert(xyz.end(),
                   {std::round(q.x() * 1e4f), std::round(q.y() * 1e4f), std::round(q.z() * 1e3f)});
      }
      if (inside) out[m.polygon_ids[p]] = xyz;
    }
    return out;
  };
  const auto a = far_quarter(before), b = far_quarter(after);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b) << "the far tile's polygons keep their ids and vertices";
  // The box is gone and the floor where it stood is walkable.
  const PathIndex index = build_path_index(after.result.navmesh, Vec3f::UnitZ());
  Vec3f on;
  ASSERT_GE(locate_polygon(index, Vec3f(0.5f, 0.5f, 0.0f), 0.02, &on), 0);
  EXPECT_NEAR(on.z(), 0.0f, 0.03f);
}

TEST(FusionUp, ConvertTakesNoAxisOfAPosedWorldWithoutGravityAsUp) {
  // A Y-up world with no gravity file: each frame's accelerometer sample in the dump is the
  // planes' up in its camera, not the poses' world +Z.
  const std::string dir = test::temp_dir("convert_yup");
  write_synth_sequence(dir, room_sequence(3, -1));
  Mat4d world = Mat4d::Identity();
  world.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // +Z to +Y
  move_world(dir, world);
  std::filesystem::remove(dir + "/gravity-direction.txt");
  FakenectConvertConfig c;
  c.input = dir;
  c.output = test::temp_dir("convert_yup_dump");
  const FakenectConvertResult r = convert_to_fakenect(c);
  EXPECT_EQ(r.up_from_pose, 0);
  EXPECT_EQ(r.up_estimated, 3);
  for (int i = 0; i < 3; ++i) {
    FrameSelector which;
    which.index = i;
    const DatasetFrame f = load_dataset_frame(c.output, which);
    FrameSelector original;
    original.index = i;
    const Mat4d pose = load_dataset_frame(dir, original).camera_to_world.value();
    const Vec3d truth = pose.block<3, 3>(0, 0).transpose() * Vec3d::UnitY();
    ASSERT_TRUE(f.up.has_value());
    EXPECT_LT(degrees_between(*f.up, truth), 5.0) << "frame " << i;
  }
}

}  // namespace
}  // namespace depthnav
