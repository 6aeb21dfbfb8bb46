#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <set>
#include <stdexcept>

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
        a[i].scan.has_value() != b[i].scan.has_value() ||
        a[i].scan3d.has_value() != b[i].scan3d.has_value() ||
        a[i].camera.has_value() != b[i].camera.has_value()) {
      return false;
    }
    if (a[i].scan && (!sameBits(a[i].scan->ranges_m, b[i].scan->ranges_m) ||
                      a[i].scan->surfaces != b[i].scan->surfaces)) {
      return false;
    }
    if (a[i].scan3d && (a[i].scan3d->points_in_lidar != b[i].scan3d->points_in_lidar ||
                        a[i].scan3d->intensity != b[i].scan3d->intensity)) {
      return false;
    }
    if (a[i].camera && a[i].camera->rgb != b[i].camera->rgb) return false;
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
  EXPECT_EQ(first[0].scan->ranges_m.size(), 720u);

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
  const EmbreeRayCaster caster(buildWorldMesh(world));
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
    scans_differ = scans_differ || !sameBits(frames_a[0].scan->ranges_m, frames_c[0].scan->ranges_m);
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

// What a run shows of one robot.
struct Track {
  double max_pitch_deg = 0.0;
  double steepest_ramp_deg = 0.0;  ///< of the ramps it drove on with every wheel on the ramp
  std::set<LevelId> levels;
};

// Whether every wheel contact of a robot at `xy` lies on the ramp.
bool wheelsOnRamp(const Vector2& xy, const RampSpec& ramp) {
  const double margin = RouteDriver::kContactOffsetM + 0.05;
  const Vector2 along = (ramp.end - ramp.start).normalized();
  const double s = (xy - ramp.start).dot(along);
  const double t = cross2(along, xy - ramp.start);
  return s > margin && s < (ramp.end - ramp.start).norm() - margin &&
         std::abs(t) < 0.5 * ramp.width_m - margin;
}

struct WorldRun {
  std::string file;
  std::size_t follower_levels;  ///< levels the follower's route visits
};

class BuiltInWorldRunTest : public ::testing::TestWithParam<WorldRun> {};

TEST_P(BuiltInWorldRunTest, EveryRobotDrivesItsRouteToTheEndWithoutFalling) {
  World world = loadWorld(MLM_SOURCE_DIR "/sim/worlds/" + GetParam().file);
  // Motion only: rendering the leaders' 3D LiDAR and camera would take most of the time.
  for (RobotSpec& robot : world.robots) robot.sensors = SensorSet{};
  Simulator sim(world, SimConfig{});
  const double dt_s = sim.config().dt_s;
  double longest_s = 0.0;
  for (const RouteDriver& driver : sim.drivers()) {
    longest_s = std::max(longest_s, driver.routeDurationS());
  }
  std::vector<Track> tracks(world.robots.size());
  std::vector<RobotFrame> frames = sim.step();
  const int max_steps = static_cast<int>(longest_s / dt_s) + 100;
  for (int i = 0; i < max_steps && !sim.done(); ++i) {
    const std::vector<RobotFrame> previous = frames;
    frames = sim.step();
    for (std::size_t r = 0; r < frames.size(); ++r) {
      const Vector3 position = frames[r].T_world_base.translation();
      const Vector2 xy = position.head<2>();
      // Never falls: a walkable surface right under the wheels, no jump in height.
      const auto surface_m = sim.rayCaster().surfaceHeight(xy, position.z(), 0.01);
      ASSERT_TRUE(surface_m.has_value()) << frames[r].robot << " over a hole at " << xy.transpose();
      ASSERT_NEAR(*surface_m, position.z(), 1e-6) << frames[r].robot << " at " << xy.transpose();
      ASSERT_LT(std::abs(position.z() - previous[r].T_world_base.translation().z()), 0.05);
      Track& track = tracks[r];
      track.max_pitch_deg = std::max(
          track.max_pitch_deg, std::abs(rollPitchYawOf(frames[r].T_world_base).y()) * 180 / M_PI);
      track.levels.insert(frames[r].true_level);
      for (const RampSpec& ramp : world.ramps) {
        if (!wheelsOnRamp(xy, ramp)) continue;
        const double slope_deg = ramp.slopeRad(world.findLevel(ramp.from_level)->height_m,
                                               world.findLevel(ramp.to_level)->height_m) *
                                 180 / M_PI;
        track.steepest_ramp_deg = std::max(track.steepest_ramp_deg, slope_deg);
      }
    }
  }
  ASSERT_TRUE(sim.done()) << "not done after " << sim.timeS() << " s";
  EXPECT_LE(sim.timeS(), longest_s + 2 * dt_s);
  for (std::size_t r = 0; r < world.robots.size(); ++r) {
    const RobotSpec& robot = world.robots[r];
    const Vector3 end = frames[r].T_world_base.translation();
    EXPECT_LT((end.head<2>() - robot.route.back()).norm(), 1e-9) << robot.name;
    EXPECT_EQ(frames[r].route_done_fraction, 1.0);
    // The steepest pitch is that of the steepest ramp driven on (0 for none).
    EXPECT_NEAR(tracks[r].max_pitch_deg, tracks[r].steepest_ramp_deg, 0.1) << robot.name;
    const std::string name = robot.name + "_";
    RecordProperty(name + "route_length_m", std::to_string(sim.drivers()[r].routeLengthM()));
    RecordProperty(name + "route_duration_s", std::to_string(sim.drivers()[r].routeDurationS()));
    RecordProperty(name + "levels", std::to_string(tracks[r].levels.size()));
    RecordProperty(name + "max_pitch_deg", std::to_string(tracks[r].max_pitch_deg));
  }
  ASSERT_EQ(world.robots[0].kind, RobotKind::kFollower);
  EXPECT_EQ(tracks[0].levels.size(), GetParam().follower_levels);
  RecordProperty("sim_duration_s", std::to_string(sim.timeS()));
}

INSTANTIATE_TEST_SUITE_P(Worlds, BuiltInWorldRunTest,
                         ::testing::Values(WorldRun{"two_level_ramp.yaml", 2},
                                           WorldRun{"four_ramps.yaml", 4},
                                           WorldRun{"mezzanine.yaml", 2},
                                           WorldRun{"long_corridor.yaml", 1},
                                           WorldRun{"kidnap_rooms.yaml", 1},
                                           WorldRun{"four_robots.yaml", 4},
                                           WorldRun{"eight_robots.yaml", 4}),
                         [](const ::testing::TestParamInfo<WorldRun>& run) {
                           return run.param.file.substr(0, run.param.file.find('.'));
                         });

// A 12 m x 4 m floor that ends at x = 12 (nothing beyond), with a solid 0.5 m step (higher
// than kStepUpM) over x 6-8, y 0-2.
World commandWorld() {
  World world;
  world.source = "command world";
  world.levels.push_back({0, 0.0, {{0, 0}, {12, 0}, {12, 4}, {0, 4}}, 0.2});
  world.levels.push_back({1, 0.5, {{6, 0}, {8, 0}, {8, 2}, {6, 2}}, 0.5});
  RobotSpec robot;
  robot.name = "joy";
  robot.kind = RobotKind::kLeader;
  robot.command_driven = true;
  robot.start_xy = Vector2(2.0, 3.0);
  world.robots.push_back(robot);
  return world;
}

TEST(SimulatorTest, ACommandDrivenRobotDrivesItsClampedCommand) {
  const Simulator sim(commandWorld(), SimConfig{});  // for its caster
  RouteDriver driver(sim.world().robots[0], sim.world(), sim.rayCaster());
  EXPECT_TRUE(driver.commandDriven());
  const double dt_s = 0.1;
  driver.step(dt_s);  // no command yet: stands still
  EXPECT_TRUE(driver.lastIncrement().isApprox(Pose2::Identity()));

  driver.setCommand(2.0, 0.0);  // clamped to 0.5 m/s
  EXPECT_DOUBLE_EQ(driver.command().x(), 0.5);
  for (int i = 0; i < 10; ++i) {
    EXPECT_FALSE(driver.step(dt_s));
    EXPECT_NEAR(driver.lastIncrement().translation().x(), 0.05, 1e-12);
  }
  EXPECT_NEAR(driver.groundTruth().translation().x(), 2.5, 1e-9);

  driver.setCommand(0.0, -5.0);  // clamped to -1 rad/s
  driver.step(dt_s);
  EXPECT_NEAR(yawOf(driver.lastIncrement()), -0.1, 1e-12);
  EXPECT_NEAR(yawOf(toPose2(driver.groundTruth())), -0.1, 1e-12);

  // An arc of radius v / w: the increment is exactly the arc's chord and turn.
  driver.setCommand(0.4, 0.5);
  const Pose2 before = toPose2(driver.groundTruth());
  for (int i = 0; i < 10; ++i) driver.step(dt_s);
  const Pose2 moved = before.inverse() * toPose2(driver.groundTruth());
  const double radius_m = 0.4 / 0.5;
  EXPECT_NEAR(moved.translation().x(), radius_m * std::sin(0.5), 1e-9);
  EXPECT_NEAR(moved.translation().y(), radius_m * (1.0 - std::cos(0.5)), 1e-9);
  EXPECT_NEAR(yawOf(moved), 0.5, 1e-9);
  EXPECT_FALSE(driver.blocked());
  EXPECT_FALSE(driver.done());
  EXPECT_EQ(driver.routeDoneFraction(), 0.0);
  EXPECT_EQ(driver.routeDurationS(), 0.0);
  EXPECT_THROW(driver.setCommand(std::nan(""), 0.0), std::invalid_argument);
}

TEST(SimulatorTest, ACommandDrivenRobotStopsAtTheFloorEdgeAndAtAStepUp) {
  const Simulator sim(commandWorld(), SimConfig{});
  const double dt_s = 0.1;
  const auto drive_east = [&](double y, double until_x) {
    RobotSpec robot = sim.world().robots[0];
    robot.start_xy = Vector2(2.0, y);
    RouteDriver driver(robot, sim.world(), sim.rayCaster());
    driver.setCommand(0.5, 0.0);
    for (int i = 0; i < 400 && !driver.blocked(); ++i) driver.step(dt_s);
    EXPECT_TRUE(driver.blocked());
    const Vector3 stop = driver.groundTruth().translation();
    EXPECT_LE(stop.x(), until_x);
    EXPECT_GT(stop.x(), until_x - RouteDriver::kCommandPieceM - 1e-9);
    EXPECT_NEAR(stop.z(), 0.0, 1e-12);
    // The command holds: it stays blocked where it is.
    driver.step(dt_s);
    EXPECT_TRUE(driver.blocked());
    EXPECT_NEAR(driver.groundTruth().translation().x(), stop.x(), 1e-12);
    EXPECT_NEAR(driver.lastIncrement().translation().norm(), 0.0, 1e-12);
    // Backing away is free again.
    driver.setCommand(-0.5, 0.0);
    driver.step(dt_s);
    EXPECT_FALSE(driver.blocked());
    EXPECT_NEAR(driver.groundTruth().translation().x(), stop.x() - 0.05, 1e-9);
    EXPECT_FALSE(driver.done());
  };
  drive_east(3.0, 12.0);  // past the step, to the end of the floor
  drive_east(1.0, 6.0);   // into the side of the 0.5 m step
}

TEST(SimulatorTest, ARouteDriverRefusesCommands) {
  const World world = loadWorld(kWorld);
  const Simulator sim(world, SimConfig{});
  RouteDriver driver(world.robots[0], sim.world(), sim.rayCaster());
  EXPECT_FALSE(driver.commandDriven());
  EXPECT_THROW(driver.setCommand(0.1, 0.0), std::logic_error);
}

// A 20 x 4 m floor with a 10 deg ramp along y = 2 from x = 2 onto a solid platform 1 m up at
// x >= 7.67. The robot turns to waypoint 0 on the floor, goes back to y = 2, up the ramp to
// waypoint 2 on the platform and turns north to waypoint 3; at 44 s, on that last leg, it is
// lifted back to waypoint 0. No noise, so the frames show the true increments and rates.
const std::string kKidnapWorld = R"(
name: kidnap
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [20, 0], [20, 4], [0, 4]]}
  - {id: 1, height_m: 1.0, outline: [[7.6713, 0], [20, 0], [20, 4], [7.6713, 4]], thickness_m: 1.0}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [2, 2], end: [7.6713, 2], width_m: 1.6}
robots:
  - {name: k, kind: follower, sensors: [imu, odometry], start: [1, 2, 0],
     route: [[1.5, 3], [1.5, 2], [12, 2], [12, 3]],
     odometry_noise: {alpha1: 0, alpha2: 0, alpha3: 0, alpha4: 0},
     kidnap: {at_s: 44.0, to_waypoint: 0}}
)";

SimConfig noiselessConfig() {
  SimConfig config;
  config.imu = ImuNoise{0.0, 0.0, 0.0, 0.0};
  return config;
}

TEST(SimulatorTest, PlansEachWaypointsArrival) {
  const RobotSpec robot = parseWorld(kKidnapWorld, "kidnap.yaml").robots[0];
  const RoutePlan plan = planRoute(robot);
  ASSERT_EQ(plan.arrival_s.size(), 4u);
  const double turn0_s = std::atan2(1.0, 0.5) / 0.6;
  const double leg0_s = std::hypot(0.5, 1.0) / 0.4;
  EXPECT_NEAR(plan.arrival_s[0], turn0_s + leg0_s, 1e-12);
  const double turn1_s = (std::atan2(1.0, 0.5) + M_PI / 2) / 0.6;
  EXPECT_NEAR(plan.arrival_s[1], plan.arrival_s[0] + turn1_s + 1.0 / 0.4, 1e-12);
  EXPECT_NEAR(plan.arrival_s[2], plan.arrival_s[1] + M_PI / 2 / 0.6 + 10.5 / 0.4, 1e-12);
  EXPECT_NEAR(plan.duration_s, plan.arrival_s[2] + M_PI / 2 / 0.6 + 1.0 / 0.4, 1e-12);
  EXPECT_EQ(plan.arrival_s[3], plan.duration_s);
  EXPECT_NEAR(plan.length_m, std::hypot(0.5, 1.0) + 1.0 + 10.5 + 1.0, 1e-12);
}

TEST(SimulatorTest, AKidnapJumpsTheGroundTruthButNotTheOdometryOrTheGyro) {
  const World world = parseWorld(kKidnapWorld, "kidnap.yaml");
  const RoutePlan plan = planRoute(world.robots[0]);
  const double at_s = 44.0;
  ASSERT_GT(at_s, plan.arrival_s[2]);  // on the platform, driving to waypoint 3
  Simulator sim(world, noiselessConfig());
  const RouteDriver& driver = sim.drivers()[0];
  EXPECT_NEAR(driver.routeDurationS(), at_s + plan.duration_s - plan.arrival_s[0], 1e-12);
  RobotFrame previous = sim.step()[0];
  double previous_fraction = 0.0;
  int kidnaps = 0;
  for (int i = 0; i < 20000 && !sim.done(); ++i) {
    const RobotFrame frame = sim.step()[0];
    EXPECT_GE(frame.route_done_fraction, previous_fraction) << "t = " << frame.stamp_s;
    EXPECT_LE(frame.route_done_fraction, 1.0);
    previous_fraction = frame.route_done_fraction;
    const Pose2 odometry = previous.T_odom_base.inverse() * frame.T_odom_base;
    EXPECT_TRUE(odometry.isApprox(driver.lastIncrement(), 1e-12));
    const bool due = frame.stamp_s >= at_s - 1e-9 && previous.stamp_s < at_s - 1e-9;
    EXPECT_EQ(driver.kidnappedInLastStep(), due) << "t = " << frame.stamp_s;
    if (!due) {
      // Between steps the ground truth moves by at most one step's driving.
      const double moved_m =
          (frame.T_world_base.translation() - previous.T_world_base.translation()).norm();
      EXPECT_LT(moved_m, 0.4 * sim.config().dt_s / std::cos(10.0 * M_PI / 180.0) + 1e-9);
      previous = frame;
      continue;
    }
    ++kidnaps;
    // The ground truth is on waypoint 0 as it reached it: on the floor, facing along leg 0.
    EXPECT_NEAR((frame.T_world_base.translation() - Vector3(1.5, 3.0, 0.0)).norm(), 0.0, 1e-9);
    EXPECT_NEAR(rollPitchYawOf(frame.T_world_base).z(), std::atan2(1.0, 0.5), 1e-9);
    EXPECT_EQ(frame.true_level, 0);
    EXPECT_EQ(previous.true_level, 1);
    ASSERT_TRUE(driver.kidnappedAtS().has_value());
    EXPECT_NEAR(*driver.kidnappedAtS(), frame.stamp_s, 1e-9);
    // The wheels drove 4 cm north on the platform; the lift is only in the ground truth.
    EXPECT_NEAR(odometry.translation().x(), 0.4 * sim.config().dt_s, 1e-9);
    EXPECT_NEAR(odometry.translation().y(), 0.0, 1e-9);
    EXPECT_NEAR(yawOf(odometry), 0.0, 1e-9);
    EXPECT_NEAR(frame.imu.angular_velocity_radps.norm(), 0.0, 1e-9);
    EXPECT_FALSE(driver.lastJump().isApprox(Pose3::Identity()));
    // From there on the rest of the route (from waypoint 0's arrival on) is driven again.
    EXPECT_NEAR(driver.routeDurationS(), frame.stamp_s + plan.duration_s - plan.arrival_s[0],
                1e-6);
    previous = frame;
  }
  EXPECT_EQ(kidnaps, 1);
  ASSERT_TRUE(sim.done());
  EXPECT_TRUE(driver.done());
  EXPECT_TRUE(driver.kidnapped());
  EXPECT_EQ(driver.routeDoneFraction(), 1.0);
  EXPECT_EQ(sim.routeDoneFraction(), 1.0);
  EXPECT_EQ(previous.route_done_fraction, 1.0);
  // It ends on waypoint 3, on the platform, having climbed the ramp twice.
  EXPECT_NEAR((previous.T_world_base.translation() - Vector3(12.0, 3.0, 1.0)).norm(), 0.0, 1e-9);
  EXPECT_EQ(previous.true_level, 1);
  EXPECT_NEAR(sim.timeS(), driver.routeDurationS(), 2 * sim.config().dt_s);
}

TEST(SimulatorTest, ARouteDriverRefusesAKidnapThatCannotHappen) {
  const World world = parseWorld(kKidnapWorld, "kidnap.yaml");
  const Simulator sim(world, noiselessConfig());  // for its caster
  const auto errorOf = [&](const Kidnap& kidnap) {
    RobotSpec robot = world.robots[0];
    robot.kidnap = kidnap;
    try {
      RouteDriver driver(robot, sim.world(), sim.rayCaster());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<no InputError thrown>");
  };
  EXPECT_EQ(errorOf({-1.0, 0}), "kidnap.yaml: robot k: kidnap: at_s: must be positive and finite, "
                                "got -1");
  EXPECT_EQ(errorOf({44.0, 4}), "kidnap.yaml: robot k: kidnap: to_waypoint: must be a waypoint "
                                "index in [0, 3], got 4");
  EXPECT_NE(errorOf({44.0, 3}).find("waypoint 3 (12, 3) is reached only at 45.59 s"),
            std::string::npos);
  EXPECT_NE(errorOf({50.0, 0}).find("at_s: 50 s is not before the planned route's end"),
            std::string::npos);
  RobotSpec command = world.robots[0];
  command.command_driven = true;
  command.route.clear();
  command.kidnap = Kidnap{44.0, 0};
  EXPECT_THROW(RouteDriver(command, sim.world(), sim.rayCaster()), InputError);
}

}  // namespace
}  // namespace mlm::sim
