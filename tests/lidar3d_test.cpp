#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace mlm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kHalf = 4.95;  // inner faces of the room's walls from (6, 6) [m]

// A closed room around (6, 6) on a 12 m x 12 m floor at z = 0, walls 2.5 m high; the floor has
// material 1 (reflectivity 0.8), the walls material 0 (0.5).
std::vector<Triangle> roomMesh() {
  World world;
  world.levels.push_back({0, 0.0, {{0, 0}, {12, 0}, {12, 12}, {0, 12}}, 0.2});
  const double c = kHalf + 0.05;
  world.walls.push_back({0, 2.5, 0.1,
                         {{6 - c, 6 - c}, {6 + c, 6 - c}, {6 + c, 6 + c}, {6 - c, 6 + c},
                          {6 - c, 6 - c}}});
  std::vector<Triangle> mesh = buildWorldMesh(world);
  for (Triangle& t : mesh) t.material = t.surface == SurfaceClass::kFloor ? 1 : 0;
  return mesh;
}

std::vector<Material> roomMaterials() {
  Material floor;
  floor.name = "floor";
  floor.reflectivity = 0.8;
  return {Material{}, floor};
}

Lidar3dConfig noiseless() {
  Lidar3dConfig config;
  config.range_noise_sigma_m = 0.0;
  config.dropout_probability = 0.0;
  return config;
}

class Lidar3dTest : public ::testing::TestWithParam<RayCasterBackend> {
 protected:
  std::unique_ptr<RayCaster> caster_ = makeRayCaster(roomMesh(), GetParam());
  Pose3 centre_ = makePose3(Vector3(6.0, 6.0, 0.0), 0.0, 0.0, 0.0);
};

std::string backendName(const ::testing::TestParamInfo<RayCasterBackend>& param_info) {
  return param_info.param == RayCasterBackend::kEmbree ? "embree" : "bvh";
}

INSTANTIATE_TEST_SUITE_P(Backends, Lidar3dTest,
                         ::testing::Values(RayCasterBackend::kEmbree, RayCasterBackend::kBvh),
                         backendName);

TEST_P(Lidar3dTest, RangesAndIntensitiesInAClosedRoomMatchTheGeometry) {
  const Lidar3dConfig config = noiseless();
  std::mt19937_64 rng(3);
  const Scan3d scan = simulateScan3d(*caster_, centre_, config, roomMaterials(), 1.5, rng);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 1.5);
  ASSERT_EQ(lidar3dColumns(config), 1800);
  // Closed room, no dropouts: every one of the 28,800 beams returns, in beam order.
  ASSERT_EQ(scan.points_in_lidar.size(), 28800u);
  ASSERT_EQ(scan.intensity.size(), 28800u);
  ASSERT_EQ(scan.ring.size(), 28800u);
  ASSERT_EQ(scan.surface.size(), 28800u);
  for (std::size_t i = 0; i < scan.points_in_lidar.size(); ++i) {
    const double azimuth = static_cast<double>(i / 16) * 0.2 * kDeg;
    const double elevation = (-15.0 + 2.0 * static_cast<double>(i % 16)) * kDeg;
    ASSERT_EQ(scan.ring[i], i % 16);
    const double c = std::abs(std::cos(azimuth)), s = std::abs(std::sin(azimuth));
    const double to_wall_m = kHalf / std::max(c, s);  // horizontally
    const bool floor = elevation < 0.0 && config.mount_height_m / std::tan(-elevation) < to_wall_m;
    const double expected_m = floor ? config.mount_height_m / std::sin(-elevation)
                                    : to_wall_m / std::cos(elevation);
    const Eigen::Vector3d point = scan.points_in_lidar[i].cast<double>();
    EXPECT_NEAR(point.norm(), expected_m, 1e-3) << "beam " << i;
    EXPECT_NEAR(std::atan2(point.z(), point.head<2>().norm()), elevation, 1e-5) << "beam " << i;
    EXPECT_EQ(scan.surface[i], floor ? SurfaceClass::kFloor : SurfaceClass::kWall) << i;
    // |cos| of the angle to the floor's +z, or to the normal of the wall the beam meets.
    const double cos_incidence =
        floor ? std::sin(-elevation) : std::max(c, s) * std::cos(elevation);
    const double expected_intensity = 255.0 * (floor ? 0.8 : 0.5) * cos_incidence;
    if (std::abs(c - s) > 1e-3) {  // not into a corner, where either wall may be met
      EXPECT_NEAR(scan.intensity[i], expected_intensity, 0.01) << "beam " << i;
    }
  }
}

TEST_P(Lidar3dTest, PointsAreInTheLidarFrameOfATurnedRobot) {
  const Lidar3dConfig config = noiseless();
  std::mt19937_64 rng(3);
  const Pose3 turned = makePose3(Vector3(6.0, 6.0, 0.0), 0.0, 0.0, 0.5);
  const Scan3d straight = simulateScan3d(*caster_, centre_, config, roomMaterials(), 0.0, rng);
  const Scan3d scan = simulateScan3d(*caster_, turned, config, roomMaterials(), 0.0, rng);
  ASSERT_EQ(scan.points_in_lidar.size(), 28800u);
  const Pose3 T_world_lidar = turned * Eigen::Translation3d(0.0, 0.0, config.mount_height_m);
  for (std::size_t i = 0; i < scan.points_in_lidar.size(); i += 7) {
    const Vector3 in_world = T_world_lidar * scan.points_in_lidar[i].cast<double>();
    const bool on_floor = std::abs(in_world.z()) < 1e-3;
    const bool on_wall = std::abs(std::max(std::abs(in_world.x() - 6.0),
                                           std::abs(in_world.y() - 6.0)) - kHalf) < 1e-3;
    EXPECT_TRUE(on_floor || on_wall) << "beam " << i << ": " << in_world.transpose();
  }
  // Beams at the same angle from the robot meet the floor at the same range.
  EXPECT_NEAR(scan.points_in_lidar[0].norm(), straight.points_in_lidar[0].norm(), 1e-4);
}

TEST_P(Lidar3dTest, NoiseAndDropoutsHaveTheirRatesAndAreDeterministic) {
  const Lidar3dConfig config;  // sigma 2 cm, 1 % dropouts
  std::mt19937_64 rng(11);
  const Scan3d scan = simulateScan3d(*caster_, centre_, config, roomMaterials(), 0.0, rng);
  std::mt19937_64 again(11);
  const Scan3d repeat = simulateScan3d(*caster_, centre_, config, roomMaterials(), 0.0, again);
  ASSERT_EQ(scan.points_in_lidar.size(), repeat.points_in_lidar.size());
  for (std::size_t i = 0; i < scan.points_in_lidar.size(); ++i) {
    ASSERT_EQ(scan.points_in_lidar[i], repeat.points_in_lidar[i]) << i;
  }
  EXPECT_EQ(rng(), again());
  const double kept = static_cast<double>(scan.points_in_lidar.size()) / 28800.0;
  EXPECT_NEAR(kept, 0.99, 0.003);
  // Range errors against the noiseless scan of the same beams: zero mean, sigma 2 cm. The
  // rings are kept, so the same beam is found by walking both clouds.
  std::mt19937_64 other(1);
  const Scan3d exact = simulateScan3d(*caster_, centre_, noiseless(), roomMaterials(), 0.0, other);
  double sum = 0.0, sum_sq = 0.0;
  std::size_t n = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < scan.points_in_lidar.size(); ++i) {
    const Eigen::Vector3f direction = scan.points_in_lidar[i].normalized();
    while (j < exact.points_in_lidar.size() &&
           exact.points_in_lidar[j].normalized().dot(direction) < 1.0f - 1e-6f) {
      ++j;
    }
    ASSERT_LT(j, exact.points_in_lidar.size());
    const double error = scan.points_in_lidar[i].norm() - exact.points_in_lidar[j].norm();
    sum += error;
    sum_sq += error * error;
    ++n;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.02, 0.001);
}

TEST_P(Lidar3dTest, DrawsTheSameRandomsInAnyGeometryAndDropsOutOfRange) {
  const auto open = makeRayCaster({}, GetParam());
  std::mt19937_64 a(5), b(5);
  EXPECT_TRUE(simulateScan3d(*open, centre_, Lidar3dConfig{}, {}, 0.0, a).points_in_lidar.empty());
  simulateScan3d(*caster_, centre_, Lidar3dConfig{}, roomMaterials(), 0.0, b);
  EXPECT_EQ(a(), b());
  // Only returns inside [range_min_m, range_max_m) are kept.
  Lidar3dConfig window = noiseless();
  window.range_min_m = 3.0;
  window.range_max_m = 5.5;
  const Scan3d scan = simulateScan3d(*caster_, centre_, window, roomMaterials(), 0.0, a);
  ASSERT_FALSE(scan.points_in_lidar.empty());
  EXPECT_LT(scan.points_in_lidar.size(), 28800u);
  for (const Eigen::Vector3f& p : scan.points_in_lidar) {
    EXPECT_GE(p.norm(), 3.0f - 1e-4f);
    EXPECT_LT(p.norm(), 5.5f + 1e-4f);
  }
}

TEST(Lidar3dConfigTest, LoadsAndRejectsBadValues) {
  ConfigReader reader = ConfigReader::fromString(
      "rings: 32\nvertical_min_deg: -30\nvertical_max_deg: 10\nazimuth_increment_deg: 0.4\n"
      "range_max_m: 50\nmount_height_m: 0.8\n",
      "l3.yaml");
  Lidar3dConfig config;
  loadLidar3dConfig(reader, config);
  EXPECT_EQ(config.rings, 32);
  EXPECT_DOUBLE_EQ(config.vertical_min_deg, -30.0);
  EXPECT_DOUBLE_EQ(config.vertical_max_deg, 10.0);
  EXPECT_EQ(lidar3dColumns(config), 900);
  EXPECT_DOUBLE_EQ(config.range_max_m, 50.0);
  EXPECT_DOUBLE_EQ(config.range_min_m, 0.4);
  EXPECT_DOUBLE_EQ(config.mount_height_m, 0.8);
  const auto error = [](const std::string& yaml) {
    return test::inputErrorOf([&] {
      ConfigReader r = ConfigReader::fromString(yaml, "l3.yaml");
      Lidar3dConfig c;
      loadLidar3dConfig(r, c);
    });
  };
  EXPECT_TRUE(test::has(error("ring: 16\n"), "ring")) << error("ring: 16\n");
  EXPECT_TRUE(test::has(error("rings: 0\n"), "rings"));
  EXPECT_TRUE(test::has(error("rings: 70000\n"), "rings"));
  EXPECT_TRUE(test::has(error("vertical_min_deg: 20\n"), "vertical_min_deg"));
  EXPECT_TRUE(test::has(error("vertical_max_deg: 95\n"), "vertical_min_deg"));
  EXPECT_TRUE(test::has(error("azimuth_increment_deg: 0\n"), "azimuth_increment_deg"));
  EXPECT_TRUE(test::has(error("azimuth_increment_deg: 400\n"), "azimuth_increment_deg"));
  EXPECT_TRUE(test::has(error("range_min_m: 200\n"), "range_min_m"));
  EXPECT_TRUE(test::has(error("range_noise_sigma_m: -1\n"), "range_noise_sigma_m"));
  EXPECT_TRUE(test::has(error("dropout_probability: 2\n"), "dropout_probability"));
  EXPECT_TRUE(test::has(error("rings: sixteen\n"), "rings"));
}

}  // namespace
}  // namespace mlm::sim
