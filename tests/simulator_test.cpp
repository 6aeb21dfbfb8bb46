#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>

namespace mlm::sim {
namespace {

const char* const kWorld = MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml";

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

bool sameFrames(const std::vector<RobotFrame>& a, const std::vector<RobotFrame>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].stamp_s != b[i].stamp_s || a[i].T_world_base.matrix() != b[i].T_world_base.matrix() ||
        a[i].T_odom_base.matrix() != b[i].T_odom_base.matrix() ||
        a[i].imu.orientation.coeffs() != b[i].imu.orientation.coeffs() ||
        a[i].imu.angular_velocity_radps != b[i].imu.angular_velocity_radps ||
        a[i].imu.linear_acceleration_mps2 != b[i].imu.linear_acceleration_mps2 ||
        !sameBits(a[i].scan.ranges_m, b[i].scan.ranges_m) ||
        a[i].scan.surfaces != b[i].scan.surfaces) {
      return false;
    }
  }
  return true;
}

TEST(SimulatorTest, DrivesTheDefaultWorldUpTheRampToTheEnd) {
  const auto started = std::chrono::steady_clock::now();
  Simulator sim(loadWorld(kWorld), SimConfig{});
  const std::vector<RobotFrame> first = sim.step();
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].robot, "follower");
  EXPECT_EQ(first[0].kind, "follower");
  EXPECT_EQ(first[0].stamp_s, 0.0);
  EXPECT_TRUE(first[0].T_odom_base.isApprox(Pose2::Identity()));
  EXPECT_EQ(first[0].true_level, 0);
  EXPECT_EQ(first[0].scan.ranges_m.size(), 720u);

  double max_pitch_deg = 0.0;
  double previous_fraction = 0.0;
  bool visited_level_1 = false;
  RobotFrame last = first[0];
  for (int i = 0; i < 20000 && !sim.done(); ++i) {
    last = sim.step()[0];
    max_pitch_deg = std::max(max_pitch_deg, std::abs(rollPitchYawOf(last.T_world_base).y()) *
                                                180.0 / M_PI);
    EXPECT_GE(last.route_done_fraction, previous_fraction);
    previous_fraction = last.route_done_fraction;
    visited_level_1 = visited_level_1 || last.true_level == 1;
  }
  ASSERT_TRUE(sim.done());
  EXPECT_EQ(sim.routeDoneFraction(), 1.0);
  EXPECT_EQ(last.route_done_fraction, 1.0);
  EXPECT_TRUE(visited_level_1);
  EXPECT_EQ(last.true_level, 1);
  EXPECT_NEAR(last.T_world_base.translation().z(), 1.0, 1e-9);
  EXPECT_NEAR(max_pitch_deg, 10.0, 0.05);
  EXPECT_NEAR(sim.timeS(), sim.drivers()[0].routeDurationS(), 2 * sim.config().dt_s);
  // Noisy odometry stays near the truth (both expressed relative to the start).
  const Pose2 T_odom_world = toPose2(first[0].T_world_base).inverse();
  const Pose2 truth = T_odom_world * toPose2(last.T_world_base);
  const double drift_m = (truth.translation() - last.T_odom_base.translation()).norm();
  EXPECT_LT(drift_m, 2.0);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_LT(elapsed_s, 30.0);
  RecordProperty("route_length_m", std::to_string(sim.drivers()[0].routeLengthM()));
  RecordProperty("sim_duration_s", std::to_string(sim.timeS()));
  RecordProperty("odometry_drift_m", std::to_string(drift_m));
}

TEST(SimulatorTest, RouteDriverTurnsInPlaceThenClimbsMeasuringAlongTheSurface) {
  // A 10 deg ramp from x = 2 to x = 2 + 1 / tan(10 deg) onto a solid platform 1 m up.
  const double run_m = 1.0 / std::tan(10.0 * M_PI / 180.0);
  World world;
  world.levels.push_back({0, 0.0, {{0, 0}, {20, 0}, {20, 4}, {0, 4}}, 0.2});
  world.levels.push_back({1, 1.0, {{2 + run_m, 0}, {20, 0}, {20, 4}, {2 + run_m, 4}}, 1.0});
  world.ramps.push_back({"r", 0, 1, {2.0, 2.0}, {2.0 + run_m, 2.0}, 1.6});
  RobotSpec robot;
  robot.name = "r";
  robot.start_xy = Vector2(1.0, 2.0);
  robot.start_yaw_rad = M_PI / 2;  // a quarter turn off the route
  robot.route = {Vector2(12.0, 2.0)};
  const RayCaster caster(buildWorldMesh(world));
  RouteDriver driver(robot, world, caster);
  const double dt_s = 0.1;
  driver.step(dt_s);  // turning in place at 0.6 rad/s
  EXPECT_NEAR(yawOf(driver.lastIncrement()), -0.06, 1e-12);
  EXPECT_NEAR(driver.lastIncrement().translation().norm(), 0.0, 1e-12);
  bool checked_ramp = false;
  while (!driver.done()) {
    driver.step(dt_s);
    const double x = driver.groundTruth().translation().x();
    if (x > 3.0 && x < 1.0 + run_m) {  // every contact on the ramp
      checked_ramp = true;
      EXPECT_NEAR(driver.lastIncrement().translation().x(),
                  robot.speed_mps * dt_s / std::cos(10.0 * M_PI / 180.0), 1e-9);
      EXPECT_NEAR(rollPitchYawOf(driver.groundTruth()).y(), -10.0 * M_PI / 180.0, 1e-9);
      EXPECT_EQ(driver.level(), 0);
    }
  }
  EXPECT_TRUE(checked_ramp);
  EXPECT_EQ(driver.level(), 1);
  EXPECT_NEAR(driver.groundTruth().translation().z(), 1.0, 1e-12);
  EXPECT_EQ(driver.routeDoneFraction(), 1.0);
  EXPECT_NEAR(driver.routeLengthM(), 11.0, 1e-12);
}

TEST(SimulatorTest, SameSeedGivesIdenticalFramesOtherSeedsDiffer) {
  const World world = loadWorld(kWorld);
  SimConfig config;
  config.seed = 42;
  Simulator a(world, config), b(world, config);
  SimConfig other = config;
  other.seed = 43;
  Simulator c(world, other);
  bool scans_differ = false;
  for (int i = 0; i < 150; ++i) {
    const auto frames_a = a.step();
    const auto frames_b = b.step();
    const auto frames_c = c.step();
    ASSERT_TRUE(sameFrames(frames_a, frames_b)) << "step " << i;
    scans_differ = scans_differ || !sameBits(frames_a[0].scan.ranges_m, frames_c[0].scan.ranges_m);
    // The ground truth does not depend on the seed.
    EXPECT_TRUE(frames_a[0].T_world_base.matrix() == frames_c[0].T_world_base.matrix());
  }
  EXPECT_TRUE(scans_differ);
}

TEST(SimulatorTest, LoadsConfigSections) {
  ConfigReader reader = ConfigReader::fromString(
      "dt_s: 0.05\nseed: 7\nlidar2d: {beams: 360, angle_increment_deg: 1.0}\n"
      "imu: {gyro_sigma_radps: 0.01}\n",
      "sim.yaml");
  SimConfig config;
  loadSimConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.dt_s, 0.05);
  EXPECT_EQ(config.seed, 7u);
  EXPECT_EQ(config.lidar2d.beams, 360);
  EXPECT_DOUBLE_EQ(config.imu.gyro_sigma_radps, 0.01);
  const auto fails = [](const std::string& yaml) {
    ConfigReader r = ConfigReader::fromString(yaml, "sim.yaml");
    SimConfig c;
    loadSimConfig(r, c);
  };
  EXPECT_THROW(fails("dt: 0.1\n"), InputError);
  EXPECT_THROW(fails("dt_s: 0\n"), InputError);
  EXPECT_THROW(fails("lidar2d: {beamz: 3}\n"), InputError);
  EXPECT_THROW(fails("imu: {accel: 3}\n"), InputError);
}

}  // namespace
}  // namespace mlm::sim
