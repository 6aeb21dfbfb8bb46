#include "leader_sim.hpp"
#include "multilevel_mapping/leader/map_export.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/surface_map_eval.hpp"
#include "multilevel_mapping/sim/mesh.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <random>

namespace mlm::leader {
namespace {

using HeightField = std::function<double(double x, double y)>;

// Ground points every 3 cm over [x0, x1) x [y0, y1] at z = height(x, y) plus gaussian noise.
Points surfacePoints(double x0, double x1, double y0, double y1, const HeightField& height,
                     double sigma_m = 0.01, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_m);
  Points points;
  for (double x = x0 + 0.015; x < x1; x += 0.03) {
    for (double y = y0 + 0.015; y < y1; y += 0.03) {
      points.emplace_back(static_cast<float>(x), static_cast<float>(y),
                          static_cast<float>(height(x, y) + noise(rng)));
    }
  }
  return points;
}

HeightField flat(double z) {
  return [z](double, double) { return z; };
}

Pose3 poseAt(double x, double y, double z) { return makePose3(Vector3(x, y, z), 0, 0, 0); }

// Floor at 0 for x < 6, a 10 deg ramp up to 1 m, a platform at 1 m beyond; y in [0, 3].
double rampWorld(double x, double) {
  const double run = 1.0 / std::tan(10.0 * M_PI / 180.0);
  return std::clamp((x - 6.0) / run, 0.0, 1.0);
}

TEST(SurfaceMap, FlatFloorIsOnePatchPerCellAndOneLevel) {
  SurfaceMap map;
  const Points floor = surfacePoints(0, 6, 0, 6, flat(0.0));
  const SurfaceInsertStats stats = map.insert(floor, poseAt(3, 3, 0));
  EXPECT_EQ(stats.points_used, floor.size());
  EXPECT_EQ(map.cellCount(), 60u * 60u);
  EXPECT_EQ(map.patchCount(), map.cellCount());
  const std::vector<SurfacePatch>& patches = map.patches(CellIndex(10, 20));
  ASSERT_EQ(patches.size(), 1u);
  EXPECT_NEAR(patches[0].height_m, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(patches[0].variance_m2), 0.01, 0.005);
  EXPECT_GT(patches[0].thickness_m(), 0.0f);
  EXPECT_NEAR(patches[0].mean_xy.x(), 1.05, 0.01);
  EXPECT_TRUE(map.patches(CellIndex(100, 100)).empty());

  map.deriveLevels();
  ASSERT_EQ(map.levels().size(), 1u);
  EXPECT_EQ(map.levels()[0].id, 0);
  EXPECT_NEAR(map.levels()[0].height_m, 0.0, 0.005);
  EXPECT_EQ(map.levels()[0].cells, map.patchCount());
  EXPECT_TRUE(map.ramps().empty());
  EXPECT_EQ(map.patches(CellIndex(10, 20))[0].level, 0);
  EXPECT_LT(map.patches(CellIndex(10, 20))[0].slope_rad, 1.0 * M_PI / 180.0);
}

TEST(SurfaceMap, TwoSlabsOverTheSameCellsAreNeverMerged) {
  SurfaceMap map;
  // Scans alternate between the two floors, so that every cell of the overlap sees both.
  for (unsigned scan = 0; scan < 4; ++scan) {
    map.insert(surfacePoints(0, 6, 0, 6, flat(0.0), 0.01, scan), poseAt(5, 5, 0));
    map.insert(surfacePoints(0, 6, 0, 3, flat(3.0), 0.01, 10 + scan), poseAt(5, 5, 0));
  }
  // A stray return between them starts a patch of its own instead of pulling either.
  map.insert({Eigen::Vector3f(1.05f, 1.05f, 1.5f)}, poseAt(5, 5, 0));
  const std::vector<SurfacePatch>& overlap = map.patches(*map.cellOf({1.05f, 1.05f}));
  ASSERT_EQ(overlap.size(), 3u);
  EXPECT_NEAR(overlap[0].height_m, 0.0, 0.01);
  EXPECT_NEAR(overlap[1].height_m, 1.5, 1e-6);
  EXPECT_NEAR(overlap[2].height_m, 3.0, 0.01);
  EXPECT_LT(overlap[0].thickness_m(), 0.1f);
  EXPECT_LT(overlap[2].thickness_m(), 0.1f);
  EXPECT_EQ(map.patches(*map.cellOf({1.05f, 4.05f})).size(), 1u);

  map.deriveLevels();
  ASSERT_EQ(map.levels().size(), 2u);
  EXPECT_NEAR(map.levels()[0].height_m, 0.0, 0.005);  // under the first pose
  EXPECT_NEAR(map.levels()[1].height_m, 3.0, 0.005);
  EXPECT_EQ(overlap[0].level, 0);
  EXPECT_EQ(overlap[1].level, kNoLevel);  // one point: below min_patch_points
  EXPECT_EQ(overlap[2].level, 1);
  EXPECT_TRUE(map.ramps().empty());
}

TEST(SurfaceMap, LevelZeroIsTheOneUnderTheFirstPose) {
  SurfaceMap map;
  map.insert(surfacePoints(0, 6, 0, 3, flat(3.0)), poseAt(1, 1, 3.0));
  map.insert(surfacePoints(0, 6, 0, 6, flat(0.0)), poseAt(1, 5, 0.0));
  map.deriveLevels();
  ASSERT_EQ(map.levels().size(), 2u);
  EXPECT_NEAR(map.levels()[0].height_m, 3.0, 0.005);
  EXPECT_NEAR(map.levels()[1].height_m, 0.0, 0.005);
  EXPECT_EQ(map.levels()[1].first_scan, 1u);
}

TEST(SurfaceMap, PatchesWhoseMeansMeetMerge) {
  SurfaceMap map;
  const CellIndex cell(0, 0);
  map.insert({{0.05f, 0.05f, 0.0f}, {0.05f, 0.05f, 0.15f}}, poseAt(0, 0, 0));
  ASSERT_EQ(map.patches(cell).size(), 2u);  // 0.15 m apart: beyond the 0.1 m gate
  SurfaceInsertStats stats;
  for (int i = 0; i < 10 && map.patches(cell).size() == 2; ++i) {
    stats = map.insert({{0.05f, 0.05f, 0.09f}}, poseAt(0, 0, 0));
  }
  ASSERT_EQ(map.patches(cell).size(), 1u);
  EXPECT_EQ(stats.patches_merged, 1u);
  const SurfacePatch& merged = map.patches(cell)[0];
  EXPECT_FLOAT_EQ(merged.min_z_m, 0.0f);
  EXPECT_FLOAT_EQ(merged.max_z_m, 0.15f);
  EXPECT_EQ(merged.first_scan, 0u);
}

TEST(SurfaceMap, RampIsLinkedToTheTwoLevelsItJoins) {
  SurfaceMap map;
  map.insert(surfacePoints(0, 17, 0, 3, rampWorld), poseAt(2, 1.5, 0));
  map.deriveLevels();
  ASSERT_EQ(map.levels().size(), 2u);
  EXPECT_NEAR(map.levels()[0].height_m, 0.0, 0.005);
  EXPECT_NEAR(map.levels()[1].height_m, 1.0, 0.005);
  ASSERT_EQ(map.ramps().size(), 1u);
  const SurfaceRamp& ramp = map.ramps()[0];
  EXPECT_EQ(ramp.levels[0], 0);
  EXPECT_EQ(ramp.levels[1], 1);
  EXPECT_NEAR(ramp.slope_rad * 180.0 / M_PI, 10.0, 0.5);
  EXPECT_NEAR(ramp.center_xy.x(), 6.0 + 0.5 / std::tan(10.0 * M_PI / 180.0), 0.5);
  // The rectangle: foot at x = 6, top where the 10 deg slope reaches 1 m, 3 m wide in y.
  ASSERT_TRUE(ramp.hasRectangle());
  EXPECT_NEAR(ramp.start_xy.x(), 6.0, 0.05);
  EXPECT_NEAR(ramp.end_xy.x(), 6.0 + 1.0 / std::tan(10.0 * M_PI / 180.0), 0.05);
  EXPECT_NEAR(ramp.start_xy.y(), 1.5, 0.05);
  EXPECT_NEAR(ramp.end_xy.y(), 1.5, 0.05);
  EXPECT_NEAR(ramp.width_m, 3.0, 0.1);
  const SurfacePatch& middle = map.patches(*map.cellOf({8.85f, 1.45f}))[0];
  EXPECT_EQ(middle.ramp, 0);
  EXPECT_EQ(middle.level, kNoLevel);
  EXPECT_EQ(map.patches(*map.cellOf({2.f, 1.45f}))[0].level, 0);
  EXPECT_EQ(map.patches(*map.cellOf({15.f, 1.45f}))[0].level, 1);
}

TEST(SurfaceMap, AStripOneCellWideIsNoFloor) {
  SurfaceMap map;
  // A 6 x 6 m floor with a 0.1 m wide strip at its own height running 3 m out of it (points on
  // a wall's face at the floor's height), and a wall's top at 2 m: 6 m long, 0.1 m wide.
  Points points = surfacePoints(0, 6, 0, 6, flat(0.0));
  const Points out = surfacePoints(6, 9, 3.0, 3.1, flat(0.0), 0.005, 2);
  const Points wall_top = surfacePoints(0, 6, 7.0, 7.1, flat(2.0), 0.005, 3);
  points.insert(points.end(), out.begin(), out.end());
  points.insert(points.end(), wall_top.begin(), wall_top.end());
  map.insert(points, poseAt(3, 3, 0));
  map.deriveLevels();
  ASSERT_EQ(map.levels().size(), 1u);  // the wall's top is no level
  EXPECT_EQ(map.patches(CellIndex(30, 30))[0].level, 0);
  EXPECT_EQ(map.patches(CellIndex(75, 30))[0].level, kNoLevel);  // the strip fell off
  EXPECT_EQ(map.patches(CellIndex(30, 70))[0].level, kNoLevel);
  EXPECT_EQ(map.levels()[0].cells, 60u * 60u);

  SurfaceMapConfig unopened;
  unopened.open_levels = false;
  SurfaceMap kept(unopened);
  kept.insert(points, poseAt(3, 3, 0));
  kept.deriveLevels();
  EXPECT_EQ(kept.levels().size(), 2u);
  EXPECT_EQ(kept.patches(CellIndex(75, 30))[0].level, 0);
}

TEST(SurfaceMap, ExcludedPatchesTakeNoPartInLevels) {
  SurfaceMap map;
  Points points = surfacePoints(0, 6, 0, 6, flat(0.0));
  const Points deck = surfacePoints(0, 6, 8, 14, flat(1.0), 0.01, 2);
  points.insert(points.end(), deck.begin(), deck.end());
  map.insert(points, poseAt(3, 3, 0));
  map.deriveLevels();
  EXPECT_EQ(map.levels().size(), 2u);
  map.deriveLevels([](const SurfacePatch& patch) { return patch.height_m > 0.5f; });
  ASSERT_EQ(map.levels().size(), 1u);
  EXPECT_NEAR(map.levels()[0].height_m, 0.0, 0.005);
  EXPECT_EQ(map.patches(CellIndex(30, 100))[0].level, kNoLevel);
  EXPECT_EQ(map.patches(CellIndex(30, 100)).size(), 1u);  // still in the map
}

TEST(SurfaceMap, EmptyInputLeavesAnEmptyMap) {
  SurfaceMap map;
  const SurfaceInsertStats stats = map.insert({}, poseAt(0, 0, 0));
  EXPECT_EQ(stats.points_used, 0u);
  map.deriveLevels();
  EXPECT_EQ(map.cellCount(), 0u);
  EXPECT_TRUE(map.levels().empty());
  EXPECT_TRUE(map.ramps().empty());
  EXPECT_EQ(map.insertCount(), 1u);
  const std::string dir = ::testing::TempDir();
  EXPECT_TRUE(writeElevationPngs(map, dir + "/empty_level_").empty());
  EXPECT_THROW(writeElevationPng(map, 0, dir + "/empty.png"), InputError);
  EXPECT_NO_THROW(writeMapPly(map, nullptr, dir + "/empty.ply"));
}

TEST(SurfaceMap, NonFinitePointsAreRejectedWithoutCorruptingTheMap) {
  const Points floor = surfacePoints(0, 2, 0, 2, flat(0.2));
  Points with_nan;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < floor.size(); ++i) {
    with_nan.push_back(floor[i]);
    if (i % 10 == 0) with_nan.emplace_back(floor[i].x(), floor[i].y(), nan);
    if (i % 10 == 5) with_nan.emplace_back(nan, floor[i].y(), 0.2f);
  }
  with_nan.emplace_back(inf, 0.f, 0.f);
  with_nan.emplace_back(1e12f, 0.f, 0.f);  // beyond 2^31 cells
  SurfaceMap clean, dirty;
  clean.insert(floor, poseAt(1, 1, 0));
  const SurfaceInsertStats stats = dirty.insert(with_nan, poseAt(1, 1, 0));
  EXPECT_EQ(stats.points_used, floor.size());
  EXPECT_EQ(stats.points_rejected, with_nan.size() - floor.size());
  ASSERT_EQ(dirty.cellCount(), clean.cellCount());
  clean.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>& patches) {
    const std::vector<SurfacePatch>& other = dirty.patches(cell);
    ASSERT_EQ(other.size(), patches.size());
    EXPECT_EQ(other[0].points, patches[0].points);
    EXPECT_FLOAT_EQ(other[0].height_m, patches[0].height_m);
    EXPECT_FLOAT_EQ(other[0].variance_m2, patches[0].variance_m2);
  });
  Pose3 bad = poseAt(0, 0, 0);
  bad.translation().x() = nan;
  EXPECT_THROW(dirty.insert(floor, bad), std::invalid_argument);
}

TEST(SurfaceMap, MaxRangeDropsFarPoints) {
  SurfaceMapConfig config;
  config.max_range_m = 2.0;
  SurfaceMap map(config);
  const SurfaceInsertStats stats =
      map.insert({{1.f, 0.f, 0.f}, {3.f, 0.f, 0.f}}, poseAt(0, 0, 0));
  EXPECT_EQ(stats.points_used, 1u);
  EXPECT_EQ(stats.points_rejected, 1u);
}

TEST(SurfaceMap, ConfigIsCheckedWhereverItComesFrom) {
  SurfaceMapConfig config;
  ConfigReader reader = ConfigReader::fromString(
      "resolution_m: 0.2\nheight_gate_m: 0.15\nramp_min_slope_deg: 4\nmin_level_cells: 10\n",
      "surface_map");
  loadSurfaceMapConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.resolution_m, 0.2);
  EXPECT_DOUBLE_EQ(config.height_gate_m, 0.15);
  EXPECT_DOUBLE_EQ(config.ramp_min_slope_deg, 4.0);
  EXPECT_EQ(config.min_level_cells, 10);
  const auto fails = [](const std::string& yaml) {
    SurfaceMapConfig loaded;
    ConfigReader bad = ConfigReader::fromString(yaml, "surface_map");
    loadSurfaceMapConfig(bad, loaded);
  };
  EXPECT_THROW(fails("step: 0.1\n"), InputError);
  EXPECT_THROW(fails("height_gate_m: 0\n"), InputError);
  EXPECT_THROW(fails("ramp_min_slope_deg: 90\n"), InputError);
  EXPECT_THROW(fails("slope_window_cells: 0\n"), InputError);
  SurfaceMapConfig bad;
  bad.step_m = -1.0;
  EXPECT_THROW(SurfaceMap{bad}, std::invalid_argument);
}

// Reads a PLY or PCD header up to and including its last line; returns the header text.
std::string readHeader(std::ifstream& in, const std::string& last_line) {
  std::string header, line;
  while (std::getline(in, line)) {
    header += line + "\n";
    if (line.rfind(last_line, 0) == 0) break;
  }
  return header;
}

TEST(SurfaceMap, ExportsAreWrittenAndReadBack) {
  SurfaceMap map;
  map.insert(surfacePoints(0, 17, 0, 3, rampWorld), poseAt(2, 1.5, 0));
  map.deriveLevels();
  VoxelMap voxels;
  voxels.insert(surfacePoints(0, 2, 0, 2, flat(0.5)), Eigen::Vector3f(1.f, 1.f, 1.5f));
  const std::size_t points = map.patchCount() + voxels.occupiedCount();
  const std::string dir = ::testing::TempDir();

  writeMapPly(map, &voxels, dir + "/map_25d.ply");
  std::ifstream ply(dir + "/map_25d.ply", std::ios::binary);
  const std::string ply_header = readHeader(ply, "end_header");
  EXPECT_NE(ply_header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(ply_header.find("element vertex " + std::to_string(points) + "\n"), std::string::npos);
  std::vector<char> body((std::istreambuf_iterator<char>(ply)), std::istreambuf_iterator<char>());
  ASSERT_EQ(body.size(), points * 20);  // 3 floats, 3 uchar, int, uchar
  float z = 0.f;
  std::int32_t level = 0;
  std::memcpy(&z, body.data() + 8, 4);
  std::memcpy(&level, body.data() + 15, 4);
  const std::uint8_t kind = static_cast<std::uint8_t>(body[19]);
  EXPECT_TRUE(kind <= 2);
  EXPECT_TRUE(level == kNoLevel || map.findLevel(level) != nullptr);
  EXPECT_GE(z, -0.1f);
  EXPECT_LE(z, 1.1f);
  const auto last_kind = static_cast<std::uint8_t>(body[body.size() - 1]);
  EXPECT_EQ(last_kind, static_cast<std::uint8_t>(MapPointKind::kVoxel));

  writeMapPcd(map, &voxels, dir + "/map_25d.pcd");
  std::ifstream pcd(dir + "/map_25d.pcd", std::ios::binary);
  const std::string pcd_header = readHeader(pcd, "DATA");
  EXPECT_NE(pcd_header.find("POINTS " + std::to_string(points) + "\n"), std::string::npos);
  EXPECT_EQ(std::filesystem::file_size(dir + "/map_25d.pcd"), pcd_header.size() + points * 20);

  const std::vector<std::string> pngs = writeElevationPngs(map, dir + "/elevation_level_");
  ASSERT_EQ(pngs.size(), 2u);
  for (const std::string& png : pngs) {
    const cv::Mat image = cv::imread(png);
    ASSERT_FALSE(image.empty()) << png;
    EXPECT_GE(image.cols, 600);
  }
  EXPECT_THROW(writeMapPly(map, &voxels, "/nonexistent_dir/map.ply"), InputError);
  EXPECT_THROW(writeMapPcd(map, nullptr, "/nonexistent_dir/map.pcd"), InputError);
  EXPECT_THROW(writeElevationPng(map, 0, "/nonexistent_dir/e.png"), InputError);
}

std::unique_ptr<sim::RayCaster> builtInCaster(const std::string& name) {
  return sim::makeRayCaster(sim::buildWorldMesh(sim::loadWorld(test::builtInWorldPath(name))));
}

TEST(SurfaceMapEval, TrueSurfacesSkipFloorsInsideSolids) {
  const auto mezzanine = builtInCaster("mezzanine");
  const std::vector<double> under = TrueSurfaces(*mezzanine).at(Vector2(3.0, 9.5));
  ASSERT_EQ(under.size(), 2u);
  EXPECT_NEAR(under[0], 0.0, 1e-6);
  EXPECT_NEAR(under[1], 3.0, 1e-6);
  const auto four_ramps = builtInCaster("four_ramps");
  const TrueSurfaces truth(*four_ramps);
  const std::vector<double> platform = truth.at(Vector2(8.0, 20.0));  // the floor under it: no
  ASSERT_EQ(platform.size(), 1u);
  EXPECT_NEAR(platform[0], 0.8, 1e-6);
  const std::vector<double> ramp = truth.at(Vector2(6.0, 11.73));
  ASSERT_EQ(ramp.size(), 1u);
  EXPECT_NEAR(ramp[0], (11.73 - 9.462975) * std::tan(10.0 * M_PI / 180.0), 1e-3);
  EXPECT_TRUE(truth.at(Vector2(14.0, 7.5)).empty());  // inside a pillar
}

TEST(SurfaceMapEval, MixedLevelsCountAsOverwrites) {
  const auto caster = builtInCaster("mezzanine");
  // The floor and the mezzanine deck over x 1-5, y 8.5-10.5, as a perfect LiDAR sees them.
  Points ground = surfacePoints(1, 5, 8.5, 10.5, flat(0.0), 0.005, 1);
  const Points deck = surfacePoints(1, 5, 8.5, 10.5, flat(3.0), 0.005, 2);
  ground.insert(ground.end(), deck.begin(), deck.end());
  SurfaceMap good;
  good.insert(ground, poseAt(3, 7, 0));
  const SurfaceMapErrors fine = evaluateSurfaceMap(good, *caster);
  EXPECT_EQ(fine.cells, 40u * 20u);
  EXPECT_EQ(fine.multi_surface_cells, fine.cells);
  EXPECT_EQ(fine.cross_level_overwrites, 0u);
  EXPECT_LT(fine.height_rmse_m, 0.01);
  EXPECT_NE(fine.json().find("\"cross_level_overwrites\": 0"), std::string::npos);

  SurfaceMapConfig one_patch;  // a gate wider than the storey: every cell averages both
  one_patch.height_gate_m = 5.0;
  SurfaceMap mixed(one_patch);
  mixed.insert(ground, poseAt(3, 7, 0));
  const SurfaceMapErrors bad = evaluateSurfaceMap(mixed, *caster);
  EXPECT_EQ(bad.cross_level_overwrites, bad.cells);
  EXPECT_NEAR(bad.height_rmse_m, 1.5, 0.01);

  // The same points in a map frame that is the world moved and turned: the same score.
  const Pose3 T_world_map = makePose3(Vector3(2.0, -1.0, 0.5), 0, 0, M_PI / 2);
  Points in_map;
  for (const Eigen::Vector3f& p : ground) {
    in_map.push_back((T_world_map.inverse() * p.cast<double>()).cast<float>());
  }
  SurfaceMap moved;
  moved.insert(in_map, T_world_map.inverse() * poseAt(3, 7, 0));
  const SurfaceMapErrors moved_errors = evaluateSurfaceMap(moved, *caster, T_world_map);
  EXPECT_EQ(moved_errors.cross_level_overwrites, 0u);
  EXPECT_LT(moved_errors.height_rmse_m, 0.01);
  moved.deriveLevels();
  const std::vector<LevelMatch> matches =
      matchLevels(moved, sim::loadWorld(test::builtInWorldPath("mezzanine")), T_world_map);
  ASSERT_EQ(matches.size(), 2u);
  EXPECT_EQ(matches[0].world_level, 0);
  EXPECT_EQ(matches[1].world_level, 1);
}

// --- Acceptance on the simulated built-in worlds, with ground-truth poses. ---

struct WorldCase {
  const char* name;
  std::size_t levels;
  std::size_t ramps;
};

class SurfaceMapOnWorld : public ::testing::TestWithParam<WorldCase> {};

// The kFloor and kRamp returns of a scan (what floor removal takes out), in the world frame.
Points groundPointsInWorld(const sim::RobotFrame& frame, double mount_height_m) {
  const Pose3 T_world_lidar = frame.T_world_base * Eigen::Translation3d(0.0, 0.0, mount_height_m);
  const sim::Scan3d& scan = *frame.scan3d;
  Points points;
  for (std::size_t i = 0; i < scan.points_in_lidar.size(); ++i) {
    if (scan.surface[i] != sim::SurfaceClass::kFloor && scan.surface[i] != sim::SurfaceClass::kRamp) {
      continue;
    }
    points.push_back((T_world_lidar * scan.points_in_lidar[i].cast<double>()).cast<float>());
  }
  return points;
}

// Whether a ramp found in the map lies on the world's ramp and joins the same two heights.
bool sameRamp(const SurfaceMap& map, const SurfaceRamp& found, const sim::World& world,
              const sim::RampSpec& spec) {
  const double low = std::min(world.findLevel(spec.from_level)->height_m,
                              world.findLevel(spec.to_level)->height_m);
  const double high = std::max(world.findLevel(spec.from_level)->height_m,
                               world.findLevel(spec.to_level)->height_m);
  if (std::abs(map.findLevel(found.levels[0])->height_m - low) > 0.05 ||
      std::abs(map.findLevel(found.levels[1])->height_m - high) > 0.05) {
    return false;
  }
  const Vector2 axis = spec.end - spec.start;
  const double along = (found.center_xy - spec.start).dot(axis) / axis.squaredNorm();
  const double across = std::abs((found.center_xy - spec.start).dot(Vector2(-axis.y(), axis.x()))) /
                        axis.norm();
  return along > 0.0 && along < 1.0 && across < spec.width_m / 2;
}

// How far a found ramp's rectangle lies from the world's: the foot edge's centre, the top
// edge's centre [m], and the width [m] (found - world).
struct RectangleError {
  double foot_m = 0.0;
  double top_m = 0.0;
  double width_m = 0.0;
};

RectangleError rectangleError(const SurfaceRamp& found, const sim::World& world,
                              const sim::RampSpec& spec) {
  const bool rises = world.findLevel(spec.to_level)->height_m >
                     world.findLevel(spec.from_level)->height_m;
  const Vector2& foot = rises ? spec.start : spec.end;
  const Vector2& top = rises ? spec.end : spec.start;
  return {(found.start_xy - foot).norm(), (found.end_xy - top).norm(),
          found.width_m - spec.width_m};
}

TEST_P(SurfaceMapOnWorld, HeightsLevelsAndRampsMatchTheWorld) {
  const WorldCase& param = GetParam();
  const auto start = std::chrono::steady_clock::now();
  // 0.5 s steps (0.2 m of driving) and every 2nd: one scan per 0.4 m keeps the test short.
  sim::SimConfig sim_config;
  sim_config.dt_s = 0.5;
  const std::vector<sim::RobotFrame> frames =
      test::leaderFrames(param.name, test::LeaderRoute::kFollower, 2, sim_config);
  SurfaceMap map;
  std::size_t points = 0;
  for (const sim::RobotFrame& frame : frames) {
    const Points ground = groundPointsInWorld(frame, sim_config.lidar3d.mount_height_m);
    points += map.insert(ground, frame.T_world_base).points_used;
  }
  map.deriveLevels();
  const sim::World world = test::leaderWorld(param.name, test::LeaderRoute::kFollower);
  const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  const SurfaceMapErrors errors = evaluateSurfaceMap(map, *caster);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("[ %s ] %zu scans, %zu ground points, %zu cells, %zu patches scored, %.0f KiB, "
              "%.1f s\n", param.name, frames.size(), points, errors.cells, errors.patches,
              static_cast<double>(map.memoryBytes()) / 1024.0, seconds);
  std::printf("  surface height RMSE %.4f m (at cell centres %.4f m), max |error| %.3f m, "
              "%zu patches scored nearby, %zu without truth\n", errors.height_rmse_m,
              errors.height_rmse_at_cell_center_m, errors.max_abs_error_m,
              errors.patches_scored_nearby, errors.patches_without_truth);
  std::printf("  cells over two surfaces %zu, cross-level overwrites %zu\n",
              errors.multi_surface_cells, errors.cross_level_overwrites);
  const std::vector<LevelMatch> matches = matchLevels(map, world);
  for (const LevelMatch& match : matches) {
    std::printf("  level %d: %.3f m, %zu cells -> world level %s (error %+.3f m)\n",
                match.map_level, match.map_height_m, map.findLevel(match.map_level)->cells,
                match.world_level ? std::to_string(*match.world_level).c_str() : "none",
                match.error_m);
  }
  for (const SurfaceRamp& ramp : map.ramps()) {
    std::printf("  ramp: levels %d-%d, %.1f deg, %zu cells, centre (%.1f, %.1f)\n",
                ramp.levels[0], ramp.levels[1], ramp.slope_rad * 180.0 / M_PI, ramp.cells,
                ramp.center_xy.x(), ramp.center_xy.y());
  }

  EXPECT_LE(errors.height_rmse_m, 0.03);
  EXPECT_EQ(errors.cross_level_overwrites, 0u);
  EXPECT_EQ(errors.patches_without_truth, 0u);
  ASSERT_EQ(map.levels().size(), param.levels);
  std::vector<LevelId> matched;
  for (const LevelMatch& match : matches) {
    ASSERT_TRUE(match.world_level) << "level " << match.map_level;
    EXPECT_EQ(std::count(matched.begin(), matched.end(), *match.world_level), 0);
    matched.push_back(*match.world_level);
  }
  EXPECT_EQ(matches[0].world_level, world.robots.front().start_level);
  ASSERT_EQ(map.ramps().size(), param.ramps);
  for (const SurfaceRamp& ramp : map.ramps()) {
    const auto spec = std::find_if(world.ramps.begin(), world.ramps.end(),
                                   [&](const sim::RampSpec& s) { return sameRamp(map, ramp, world, s); });
    ASSERT_NE(spec, world.ramps.end()) << "ramp at " << ramp.center_xy.transpose();
    // The rectangle the localizer changes level through: within two cells of the world's.
    ASSERT_TRUE(ramp.hasRectangle()) << "ramp at " << ramp.center_xy.transpose();
    const RectangleError error = rectangleError(ramp, world, *spec);
    std::printf("  ramp rectangle: foot (%.2f, %.2f) %.3f m off, top (%.2f, %.2f) %.3f m off, "
                "width %.2f m (%+.3f m)\n", ramp.start_xy.x(), ramp.start_xy.y(), error.foot_m,
                ramp.end_xy.x(), ramp.end_xy.y(), error.top_m, ramp.width_m, error.width_m);
    EXPECT_LE(error.foot_m, 0.2);
    EXPECT_LE(error.top_m, 0.2);
    // The ramp's side faces, seen from the floor, put points at ramp heights into the cells
    // beside it: up to one cell (0.1 m) too wide on each side.
    EXPECT_GE(error.width_m, -0.1);
    EXPECT_LE(error.width_m, 0.25);
  }
}

INSTANTIATE_TEST_SUITE_P(BuiltInWorlds, SurfaceMapOnWorld,
                         ::testing::Values(WorldCase{"two_level_ramp", 2, 1},
                                           WorldCase{"four_ramps", 4, 4},
                                           WorldCase{"mezzanine", 2, 1},
                                           WorldCase{"long_corridor", 1, 0}),
                         [](const ::testing::TestParamInfo<WorldCase>& test) {
                           return std::string(test.param.name);
                         });

}  // namespace
}  // namespace mlm::leader
