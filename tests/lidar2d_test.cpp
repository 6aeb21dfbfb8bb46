#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/lidar2d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace mlm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr float kInf = std::numeric_limits<float>::infinity();

// A closed room whose walls' inner faces lie `half_m` from (6, 6), on a 12 m x 12 m floor.
World squareRoom(double half_m) {
  World world;
  world.levels.push_back({0, 0.0, {{0, 0}, {12, 0}, {12, 12}, {0, 12}}, 0.2});
  const double c = half_m + 0.05;  // wall centre line; thickness 0.1
  world.walls.push_back({0, 2.5, 0.1,
                         {{6 - c, 6 - c}, {6 + c, 6 - c}, {6 + c, 6 + c}, {6 - c, 6 + c},
                          {6 - c, 6 - c}}});
  return world;
}

TEST(Lidar2dTest, RangesInASquareRoomMatchTheGeometry) {
  const double half = 4.95;
  const EmbreeRayCaster caster(buildWorldMesh(squareRoom(half)));
  const Lidar2dConfig config;
  const double yaw = 0.3;
  const Pose3 T_world_base = makePose3(Vector3(6.0, 6.0, 0.0), 0.0, 0.0, yaw);
  std::mt19937_64 rng(11);
  const Scan2d scan = simulateScan(caster, T_world_base, config, 2.5, rng);
  ASSERT_EQ(scan.ranges_m.size(), 720u);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 2.5);
  EXPECT_DOUBLE_EQ(scan.angle_min_rad, -M_PI);
  EXPECT_DOUBLE_EQ(scan.angle_increment_rad, 0.5 * kDeg);
  double sum_error = 0.0;
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double angle =
        yaw + scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const double expected = half / std::max(std::abs(std::cos(angle)), std::abs(std::sin(angle)));
    const double error = scan.ranges_m[i] - expected;
    EXPECT_LT(std::abs(error), 4.0 * config.range_noise_sigma_m) << "beam " << i;
    EXPECT_EQ(scan.surfaces[i], SurfaceClass::kWall);
    sum_error += error;
  }
  EXPECT_LT(std::abs(sum_error / 720.0), 0.002);  // no bias
}

TEST(Lidar2dTest, PitchedRobotSeesTheFloorAhead) {
  const EmbreeRayCaster caster(buildWorldMesh(squareRoom(4.95)));
  Lidar2dConfig config;
  config.range_noise_sigma_m = 0.0;
  // Nose down by 10 deg (positive pitch in Rz Ry Rx).
  const Pose3 T_world_base = makePose3(Vector3(6.0, 6.0, 0.0), 0.0, 10.0 * kDeg, 0.0);
  std::mt19937_64 rng(1);
  const Scan2d scan = simulateScan(caster, T_world_base, config, 0.0, rng);
  const std::size_t ahead = 360;  // angle 0
  EXPECT_NEAR(scan.ranges_m[ahead], config.mount_height_m / std::tan(10.0 * kDeg), 1e-5);
  EXPECT_EQ(scan.surfaces[ahead], SurfaceClass::kFloor);
  // Behind, the beam climbs and meets the wall.
  EXPECT_EQ(scan.surfaces[0], SurfaceClass::kWall);
  EXPECT_GT(scan.ranges_m[0], 4.95);
}

TEST(Lidar2dTest, NoReturnIsPlusInfinityAndTooCloseIsMinusInfinity) {
  World open;
  open.levels.push_back({0, 0.0, {{0, 0}, {100, 0}, {100, 100}, {0, 100}}, 0.2});
  const EmbreeRayCaster empty(buildWorldMesh(open));
  std::mt19937_64 rng(2);
  const Pose3 center = makePose3(Vector3(50.0, 50.0, 0.0), 0.0, 0.0, 0.0);
  for (const float range : simulateScan(empty, center, Lidar2dConfig{}, 0.0, rng).ranges_m) {
    EXPECT_EQ(range, kInf);
  }
  // A room larger than range_max: nothing within range.
  const EmbreeRayCaster big(buildWorldMesh(squareRoom(4.95)));
  Lidar2dConfig short_range;
  short_range.range_max_m = 3.0;
  const Pose3 room_center = makePose3(Vector3(6.0, 6.0, 0.0), 0.0, 0.0, 0.0);
  for (const float range : simulateScan(big, room_center, short_range, 0.0, rng).ranges_m) {
    EXPECT_EQ(range, kInf);
  }
  // 5 cm from the east wall: the beam at angle 0 reads -infinity.
  const Pose3 near_wall = makePose3(Vector3(6.0 + 4.90, 6.0, 0.0), 0.0, 0.0, 0.0);
  EXPECT_EQ(simulateScan(big, near_wall, Lidar2dConfig{}, 0.0, rng).ranges_m[360], -kInf);
  Lidar2dConfig all_dropped;
  all_dropped.dropout_probability = 1.0;
  for (const float range : simulateScan(big, room_center, all_dropped, 0.0, rng).ranges_m) {
    EXPECT_EQ(range, kInf);
  }
}

TEST(Lidar2dTest, LoadsConfigInDegreesOrRadians) {
  ConfigReader reader = ConfigReader::fromString(
      "angle_min_deg: -90\nangle_increment_deg: 1.0\nbeams: 181\nrange_max_m: 12\n", "l.yaml");
  Lidar2dConfig config;
  loadLidar2dConfig(reader, config);
  EXPECT_NEAR(config.angle_min_rad, -M_PI / 2, 1e-12);
  EXPECT_NEAR(config.angle_increment_rad, kDeg, 1e-12);
  EXPECT_EQ(config.beams, 181);
  EXPECT_DOUBLE_EQ(config.range_max_m, 12.0);
  EXPECT_DOUBLE_EQ(config.mount_height_m, 0.3);
  const auto fails = [](const std::string& yaml) {
    ConfigReader r = ConfigReader::fromString(yaml, "l.yaml");
    Lidar2dConfig c;
    loadLidar2dConfig(r, c);
  };
  EXPECT_THROW(fails("angle_min_deg: -90\nangle_min_rad: -1\n"), InputError);
  EXPECT_THROW(fails("beam: 10\n"), InputError);
  EXPECT_THROW(fails("beams: 0\n"), InputError);
  EXPECT_THROW(fails("beams: 1000\n"), InputError);  // 500 deg
  EXPECT_THROW(fails("range_min_m: 40\n"), InputError);
  EXPECT_THROW(fails("dropout_probability: 1.5\n"), InputError);
}

}  // namespace
}  // namespace mlm::sim
