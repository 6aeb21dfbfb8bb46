#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/leader/lidar_odometry.hpp"
#include "box_room.hpp"
#include "leader_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace mlm::leader {
namespace {

// ---- A synthetic world: the inside of a box room with solid boxes in it, seen by a VLP-16. ----

using test::BoxWorld;
using test::boxRoom;
using test::castRay;

// 0.1 m voxel centroids, as the caller of the odometry hands them over.
Points voxelCentroids(const Points& points, float voxel_m) {
  std::unordered_map<std::int64_t, std::size_t> slot;
  std::vector<std::pair<Eigen::Vector3f, int>> sums;
  for (const Eigen::Vector3f& point : points) {
    const auto cell = [&](float c) {
      return static_cast<std::int64_t>(std::floor(c / voxel_m)) & 0x1FFFFF;
    };
    const std::int64_t key = (cell(point.x()) << 42) | (cell(point.y()) << 21) | cell(point.z());
    const auto [it, fresh] = slot.emplace(key, sums.size());
    if (fresh) sums.emplace_back(Eigen::Vector3f::Zero(), 0);
    sums[it->second].first += point;
    ++sums[it->second].second;
  }
  Points centroids;
  for (const auto& [sum, count] : sums) centroids.push_back(sum / static_cast<float>(count));
  return centroids;
}

// One noise-free turn from T_world_base: 16 rings over +-15 deg, 0.4 deg columns, the LiDAR
// 0.6 m above base_link, returns beyond max_range_m dropped; voxelised to 0.1 m.
Points scanOf(const BoxWorld& world, const Pose3& T_world_base, double max_range_m = 80.0) {
  return voxelCentroids(test::ringScan(world, T_world_base, 900, 0.4, max_range_m), 0.1f);
}

// A straight corridor, 2 m wide, whose ends lie far beyond the LiDAR's range: nothing in it
// fixes the position along x.
BoxWorld corridor() { return {{Vector3(-200, -1, 0), Vector3(200, 1, 2.5)}, {}}; }

double positionErrorM(const Pose3& a, const Pose3& b) {
  return (a.translation() - b.translation()).norm();
}
double rotationErrorRad(const Pose3& a, const Pose3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

// Drives `truth` (poses in the world, the first one the odom origin) through the odometry, with
// wheel odometry whose distance is scaled by `wheel_scale` and whose turns by `turn_scale`; the
// IMU gives the true roll and pitch except where `imu_gap` says no.
struct Drive {
  std::vector<OdometryResult> results;
  std::vector<Pose3> truth_in_odom;
  std::vector<Pose3> dead_reckoning_in_odom;
};

Drive drive(LidarOdometry& odometry, const BoxWorld& world, const std::vector<Pose3>& truth,
            double wheel_scale, double turn_scale,
            const std::function<bool(std::size_t)>& imu_gap = {}, double max_range_m = 80.0) {
  Drive run;
  Pose2 T_wheel_base = Pose2::Identity();
  Pose3 dead_reckoning = Pose3::Identity();
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) {
      const Pose2 step = toPose2(truth[i - 1]).inverse() * toPose2(truth[i]);
      const Pose2 measured = makePose2(wheel_scale * step.translation().x(),
                                       wheel_scale * step.translation().y(),
                                       turn_scale * yawOf(step));
      T_wheel_base = T_wheel_base * measured;
      dead_reckoning = dead_reckoning * makePose3(Vector3(measured.translation().x(),
                                                          measured.translation().y(), 0.0),
                                                  0.0, 0.0, yawOf(measured));
    }
    OdometryInput input;
    input.stamp_s = 0.1 * static_cast<double>(i);
    input.points_in_lidar = scanOf(world, truth[i], max_range_m);
    input.T_wheel_base = T_wheel_base;
    const Vector3 rpy = rollPitchYawOf(truth[i]);
    if (!imu_gap || !imu_gap(i)) input.imu_tilt = ImuTilt{rpy.x(), rpy.y()};
    run.results.push_back(odometry.registerScan(input));
    run.truth_in_odom.push_back(truth.front().inverse() * truth[i]);
    run.dead_reckoning_in_odom.push_back(dead_reckoning);
  }
  return run;
}

// Forward 5 cm and left 0.01 rad per scan from (-3, -0.5), 60 scans: 3 m and 34 deg.
std::vector<Pose3> arcInRoom() {
  std::vector<Pose3> poses;
  Pose3 pose = makePose3(Vector3(-3.0, -0.5, 0.0), 0.0, 0.0, 0.0);
  for (int i = 0; i < 60; ++i) {
    poses.push_back(pose);
    pose = pose * makePose3(Vector3(0.05, 0.0, 0.0), 0.0, 0.0, 0.01);
  }
  return poses;
}

TEST(PointToPlaneIcp, RecoversASixDofOffsetInTheBoxRoom) {
  const BoxWorld room = boxRoom();
  const Pose3 T_world_a = makePose3(Vector3(-1.0, 0.0, 0.0), 0.0, 0.0, 0.0);
  const Pose3 T_world_b = makePose3(Vector3(-0.8, -0.1, 0.05), 0.03, -0.02, 0.1);
  const Vector3 lidar_in_base(0.0, 0.0, 0.6);
  const Pose3 T_base_lidar = makePose3(lidar_in_base, 0.0, 0.0, 0.0);
  LocalMap map;
  map.insert(transformPoints(scanOf(room, T_world_a), T_base_lidar), lidar_in_base.cast<float>());
  const Points points_in_base = transformPoints(scanOf(room, T_world_b), T_base_lidar);
  const Pose3 truth = T_world_a.inverse() * T_world_b;
  const IcpResult result = alignPointToPlane(points_in_base, lidar_in_base, map,
                                             Pose3::Identity(), PriorInformation::Zero(),
                                             IcpConfig{});
  ASSERT_TRUE(result.ok()) << static_cast<int>(result.status);
  EXPECT_FALSE(result.degenerate);
  EXPECT_LT(positionErrorM(result.T_odom_base, truth), 0.005);
  EXPECT_LT(rotationErrorRad(result.T_odom_base, truth), 0.001);
  EXPECT_GT(result.inlier_fraction, 0.5);  // a one-scan map: far floor rings have no normal
}

TEST(LidarOdometry, RecoversTheMotionThroughTheBoxRoomDespiteBadWheels) {
  LidarOdometry odometry;
  const Drive run = drive(odometry, boxRoom(), arcInRoom(), 1.05, 1.2);
  EXPECT_EQ(run.results.front().status, OdometryStatus::kFirstScan);
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].status, OdometryStatus::kRegistered) << "scan " << i;
  }
  const Pose3& truth = run.truth_in_odom.back();
  EXPECT_GT(positionErrorM(run.dead_reckoning_in_odom.back(), truth), 0.1);  // the wheels drift
  EXPECT_LT(positionErrorM(run.results.back().T_odom_base, truth), 0.01);
  EXPECT_LT(rotationErrorRad(run.results.back().T_odom_base, truth), 0.002);
  EXPECT_GE(odometry.poseGraph().size(), 3u);  // keyframes about every metre
}

TEST(LidarOdometry, RidesThroughAnImuGap) {
  LidarOdometry odometry;
  const Drive run = drive(odometry, boxRoom(), arcInRoom(), 1.05, 1.2,
                          [](std::size_t i) { return i >= 20 && i < 45; });
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].status, OdometryStatus::kRegistered) << "scan " << i;
    EXPECT_LT(positionErrorM(run.results[i].T_odom_base, run.truth_in_odom[i]), 0.01);
    EXPECT_LT(rotationErrorRad(run.results[i].T_odom_base, run.truth_in_odom[i]), 0.002);
  }
}

TEST(LidarOdometry, TooFewPointsFallsBackToTheSeedAndSaysSo) {
  LidarOdometry odometry;
  const BoxWorld room = boxRoom();
  // No points at all before the first real scan: the odom frame is still the first pose.
  OdometryInput empty;
  const OdometryResult first = odometry.registerScan(empty);
  EXPECT_EQ(first.status, OdometryStatus::kTooFewPoints);
  EXPECT_FALSE(first.registered());
  EXPECT_TRUE(first.T_odom_base.isApprox(Pose3::Identity()));
  const std::vector<Pose3> truth = arcInRoom();
  Pose2 T_wheel_base = Pose2::Identity();
  for (std::size_t i = 0; i < 30; ++i) {
    if (i > 0) T_wheel_base = T_wheel_base * (toPose2(truth[i - 1]).inverse() * toPose2(truth[i]));
    OdometryInput input;
    input.stamp_s = 0.1 * static_cast<double>(i + 1);
    input.T_wheel_base = T_wheel_base;
    input.imu_tilt = ImuTilt{};
    // Scan 10 is empty, scan 20 has a handful of points: both are dead-reckoned.
    if (i != 10) input.points_in_lidar = scanOf(room, truth[i]);
    if (i == 20) input.points_in_lidar.resize(5);
    const OdometryResult result = odometry.registerScan(input);
    const Pose3 truth_in_odom = truth.front().inverse() * truth[i];
    if (i == 0) {
      EXPECT_EQ(result.status, OdometryStatus::kFirstScan);
    } else if (i == 10 || i == 20) {
      EXPECT_EQ(result.status, OdometryStatus::kTooFewPoints) << "scan " << i;
      EXPECT_FALSE(result.registered());
      EXPECT_TRUE(result.T_odom_base.isApprox(result.T_odom_base_seed));
      EXPECT_GT(result.T_odom_base.translation().norm(), 0.4);  // not the identity
      EXPECT_LT(positionErrorM(result.T_odom_base, truth_in_odom), 0.01);
    } else {
      EXPECT_EQ(result.status, OdometryStatus::kRegistered) << "scan " << i;
    }
    EXPECT_STREQ(odometryStatusName(OdometryStatus::kTooFewPoints), "too_few_points");
  }
}

TEST(LidarOdometry, AnEndlessCorridorLeavesTheLengthToTheWheels) {
  LidarOdometryConfig config;
  config.max_range_m = 40.0;
  LidarOdometry odometry(config);
  std::vector<Pose3> truth;
  for (int i = 0; i < 50; ++i) truth.push_back(makePose3(Vector3(0.1 * i, 0.0, 0.0), 0, 0, 0));
  const Drive run = drive(odometry, corridor(), truth, 1.02, 1.0);
  int degenerate = 0;
  for (std::size_t i = 1; i < run.results.size(); ++i) {
    const OdometryResult& result = run.results[i];
    ASSERT_TRUE(result.T_odom_base.matrix().allFinite());
    EXPECT_EQ(result.status, OdometryStatus::kRegistered) << "scan " << i;
    degenerate += result.degenerate;
    // Across the corridor, in height and in attitude the scan holds the pose ...
    const Pose3 error = run.truth_in_odom[i].inverse() * result.T_odom_base;
    EXPECT_LT(std::abs(error.translation().y()), 0.01) << "scan " << i;
    EXPECT_LT(std::abs(error.translation().z()), 0.01) << "scan " << i;
    EXPECT_LT(rotationErrorRad(result.T_odom_base, run.truth_in_odom[i]), 0.002);
    // ... and along it the estimate follows the wheels instead of sliding.
    EXPECT_NEAR(result.T_odom_base.translation().x(),
                run.dead_reckoning_in_odom[i].translation().x(), 0.01) << "scan " << i;
  }
  EXPECT_GT(degenerate, 40);
}

TEST(LidarOdometry, RejectsStampsThatGoBack) {
  LidarOdometry odometry;
  OdometryInput input;
  input.stamp_s = 5.0;
  odometry.registerScan(input);
  input.stamp_s = 4.9;
  EXPECT_THROW(odometry.registerScan(input), std::invalid_argument);
}

TEST(LocalMap, KeepsTheTwoFacesOfASlabApart) {
  // A 0.2 m slab seen from above and from below: a query on top finds the top face, facing up.
  Points top;
  Points bottom;
  for (float x = -1.0f; x <= 1.0f; x += 0.1f) {
    for (float y = -1.0f; y <= 1.0f; y += 0.1f) {
      top.emplace_back(x, y, 3.0f);
      bottom.emplace_back(x, y, 2.8f);
    }
  }
  LocalMap map;
  map.insert(bottom, Eigen::Vector3f(0.0f, 0.0f, 0.6f));
  map.insert(top, Eigen::Vector3f(3.0f, 0.0f, 3.6f));
  const Eigen::Vector3f above(0.05f, 0.05f, 3.6f);
  const std::optional<MapPlane> plane = map.nearestPlane({0.05f, 0.05f, 2.92f}, 0.4f, above);
  ASSERT_TRUE(plane);
  EXPECT_NEAR(plane->point_in_odom.z(), 3.0f, 1e-4f);
  EXPECT_GT(plane->normal_in_odom.z(), 0.99f);
  const std::optional<MapPlane> below =
      map.nearestPlane({0.05f, 0.05f, 2.92f}, 0.4f, Eigen::Vector3f(0.0f, 0.0f, 0.6f));
  ASSERT_TRUE(below);
  EXPECT_NEAR(below->point_in_odom.z(), 2.8f, 1e-4f);
  EXPECT_LT(below->normal_in_odom.z(), -0.99f);
  EXPECT_FALSE(map.nearestPlane({0.0f, 0.0f, 5.0f}, 0.4f, above));  // nothing within reach
  map.removeFarFrom(Vector3(100.0, 0.0, 0.0));
  EXPECT_TRUE(map.empty());
}

TEST(LidarOdometryConfig, LoadsEverySectionAndRejectsUnknownKeys) {
  LidarOdometryConfig config;
  ConfigReader reader = ConfigReader::fromString(
      "{lidar_xyz_in_base_m: [0.1, 0, 0.5], registration_voxel_m: 0.3, icp: {max_iterations: 9},"
      " local_map: {radius_m: 30}, loop_closure: {enabled: false}, pose_graph: {num_threads: 2}}",
      "odometry.yaml");
  loadLidarOdometryConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.lidar_xyz_in_base_m[0], 0.1);
  EXPECT_DOUBLE_EQ(config.registration_voxel_m, 0.3);
  EXPECT_EQ(config.icp.max_iterations, 9);
  EXPECT_DOUBLE_EQ(config.local_map.radius_m, 30.0);
  EXPECT_FALSE(config.loop_closure.enabled);
  EXPECT_EQ(config.pose_graph.num_threads, 2);
  for (const char* bad : {"{registration_voxel: 0.3}", "{icp: {max_iteration: 3}}",
                          "{local_map: {radius: 3}}", "{max_range_m: 0.1}",
                          "{icp: {min_inlier_fraction: 2}}", "{keyframe_gravity_gain: -1}"}) {
    ConfigReader wrong = ConfigReader::fromString(bad, "odometry.yaml");
    LidarOdometryConfig fresh;
    EXPECT_THROW(loadLidarOdometryConfig(wrong, fresh), InputError) << bad;
  }
}

// ---- Loop closure: a corridor ring whose south side is blind beyond 8 m. ----

// A ring of corridors around a solid 20 x 4 m block: the south one 2 m wide and plain, the north
// one 4 m wide with a pillar every 5 m, so that its length is seen and the drift of the south
// corridor is not undone on the way back. The robot drives it once counter-clockwise from (1, 1)
// and on to (6, 1).
BoxWorld corridorRing() {
  BoxWorld world{{Vector3(0, 0, 0), Vector3(24, 10, 2.5)},
                 {{Vector3(2, 2, 0), Vector3(22, 6, 2.5)}}};
  for (double x = 4.0; x < 21.0; x += 5.0) {
    world.solids.push_back({Vector3(x, 8.3, 0), Vector3(x + 0.5, 9.8, 2.5)});
  }
  return world;
}

std::vector<Pose3> ringRoute() {
  const std::vector<Vector2> corners{{1, 1}, {23, 1}, {23, 7.3}, {1, 7.3}, {1, 1}, {6, 1}};
  std::vector<Pose3> poses;
  for (std::size_t leg = 0; leg + 1 < corners.size(); ++leg) {
    const Vector2 delta = corners[leg + 1] - corners[leg];
    const double yaw = std::atan2(delta.y(), delta.x());
    // Turn on the spot first, then drive 0.1 m a scan.
    if (!poses.empty()) {
      const double from = rollPitchYawOf(poses.back()).z();
      for (int k = 1; k <= 8; ++k) {
        poses.push_back(makePose3(poses.back().translation(), 0, 0,
                                  from + wrapAngle(yaw - from) * k / 8.0));
      }
    }
    const int steps = static_cast<int>(std::round(delta.norm() / 0.1));
    for (int k = poses.empty() ? 0 : 1; k <= steps; ++k) {
      const Vector2 at = corners[leg] + delta * k / steps;
      poses.push_back(makePose3(Vector3(at.x(), at.y(), 0.0), 0, 0, yaw));
    }
  }
  return poses;
}

TEST(LidarOdometry, ClosingTheLoopTakesOutTheDriftOfTheBlindCorridor) {
  const BoxWorld ring = corridorRing();
  const std::vector<Pose3> route = ringRoute();
  const auto finalError = [&](bool loops, std::size_t& closed) {
    LidarOdometryConfig config;
    config.max_range_m = 8.0;        // the middle of the south corridor sees no end wall
    config.local_map.radius_m = 10;  // the start is forgotten by the time the robot returns
    config.loop_closure.enabled = loops;
    LidarOdometry odometry(config);
    const Drive run = drive(odometry, ring, route, 1.03, 1.0, {}, 8.0);
    closed = odometry.loopClosures();
    return positionErrorM(run.results.back().T_odom_base, run.truth_in_odom.back());
  };
  std::size_t loops_off = 0;
  std::size_t loops_on = 0;
  const double drifted = finalError(false, loops_off);
  const double closed = finalError(true, loops_on);
  std::printf("ring: final position error %.3f m without loop closure, %.3f m with %zu loops\n",
              drifted, closed, loops_on);
  EXPECT_EQ(loops_off, 0u);
  EXPECT_GE(loops_on, 1u);
  EXPECT_GT(drifted, 0.1);
  EXPECT_LT(closed, 0.3 * drifted);
}

// ---- Acceptance: the simulated leader's whole run, ATE in the frame of the start pose. ----

struct WorldCase {
  const char* world;
  test::LeaderRoute route;
};

std::string caseName(const testing::TestParamInfo<WorldCase>& info) {
  return std::string(info.param.world) +
         (info.param.route == test::LeaderRoute::kLeader ? "_leader" : "_follower");
}

class LeaderRunAte : public testing::TestWithParam<WorldCase> {};

TEST_P(LeaderRunAte, PerAxisWithinFiveCentimetres) {
  const WorldCase& param = GetParam();
  sim::Simulator simulator(test::leaderWorld(param.world, param.route), sim::SimConfig{});
  LidarOdometry odometry;
  Trajectory estimate;
  Trajectory dead_reckoning;
  Trajectory truth;
  Pose3 T_world_start = Pose3::Identity();
  Pose3 T_odom_dead_reckoning = Pose3::Identity();
  Pose2 last_T_wheel_base = Pose2::Identity();
  std::vector<double> times_ms;
  std::size_t fallbacks = 0;
  while (!simulator.done()) {
    const sim::RobotFrame frame = std::move(simulator.step().front());
    if (truth.empty()) T_world_start = frame.T_world_base;
    OdometryInput input;
    input.stamp_s = frame.stamp_s;
    input.points_in_lidar = voxelCentroids(frame.scan3d->points_in_lidar, 0.1f);
    input.T_wheel_base = frame.T_odom_base;
    input.imu_tilt = tiltOf(frame.imu.orientation);
    const auto start = std::chrono::steady_clock::now();
    const OdometryResult result = odometry.registerScan(input);
    times_ms.push_back(std::chrono::duration<double, std::milli>(
                           std::chrono::steady_clock::now() - start).count());
    fallbacks += !result.registered();
    // The baseline: wheel odometry lifted with the IMU's roll and pitch, as the seed is.
    const Pose2 step = last_T_wheel_base.inverse() * frame.T_odom_base;
    last_T_wheel_base = frame.T_odom_base;
    const Vector3 rpy = rollPitchYawOf(T_odom_dead_reckoning);
    T_odom_dead_reckoning = makePose3(
        T_odom_dead_reckoning * Vector3(step.translation().x(), step.translation().y(), 0.0),
        input.imu_tilt->roll_rad, input.imu_tilt->pitch_rad, rpy.z() + yawOf(step));
    estimate.push_back({frame.stamp_s, T_world_start * result.T_odom_base});
    dead_reckoning.push_back({frame.stamp_s, T_world_start * T_odom_dead_reckoning});
    truth.push_back({frame.stamp_s, frame.T_world_base});
  }
  const AteResult ours = *computeAte(estimate, truth);
  const AteResult baseline = *computeAte(dead_reckoning, truth);
  const SummaryStats time = *summarize(times_ms);
  std::printf("%-28s %4zu scans | ATE [m] x %.4f y %.4f z %.4f | wheel+IMU x %.4f y %.4f "
              "z %.4f | %.1f ms median, %.1f ms p99 per scan | %zu fallbacks, %zu loops\n",
              caseName(testing::TestParamInfo<WorldCase>(param, 0)).c_str(), truth.size(),
              ours.x_m, ours.y_m, ours.z_m,
              baseline.x_m, baseline.y_m, baseline.z_m, time.median, time.p99, fallbacks,
              odometry.loopClosures());
  EXPECT_LE(ours.x_m, 0.05);
  EXPECT_LE(ours.y_m, 0.05);
  EXPECT_LE(ours.z_m, 0.05);
  EXPECT_EQ(fallbacks, 0u);
}

// Three runs (about 80 s in Release on one core) by default; the two longest with
// --gtest_also_run_disabled_tests.
INSTANTIATE_TEST_SUITE_P(Worlds, LeaderRunAte,
                         testing::Values(WorldCase{"mezzanine", test::LeaderRoute::kLeader},
                                         WorldCase{"two_level_ramp", test::LeaderRoute::kFollower},
                                         WorldCase{"long_corridor", test::LeaderRoute::kFollower}),
                         caseName);
INSTANTIATE_TEST_SUITE_P(DISABLED_LongWorlds, LeaderRunAte,
                         testing::Values(WorldCase{"four_ramps", test::LeaderRoute::kLeader},
                                         WorldCase{"mezzanine", test::LeaderRoute::kFollower}),
                         caseName);

}  // namespace
}  // namespace mlm::leader
