#include "multilevel_mapping/sim/simulator.hpp"

#include "multilevel_mapping/sim/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <future>
#include <stdexcept>

namespace mlm::sim {
namespace {

enum class Stream : std::uint32_t { kOdometry = 0, kImu = 1, kLidar = 2, kLidar3d = 3, kCamera = 4 };

std::mt19937_64 makeRng(std::uint32_t seed, std::size_t robot, Stream stream) {
  std::seed_seq sequence{seed, static_cast<std::uint32_t>(robot),
                         static_cast<std::uint32_t>(stream)};
  return std::mt19937_64(sequence);
}

}  // namespace

void loadSimConfig(ConfigReader& reader, SimConfig& config) {
  reader.get("dt_s", config.dt_s);
  reader.get("seed", config.seed);
  reader.getSection("lidar2d", config.lidar2d, loadLidar2dConfig);
  reader.getSection("lidar3d", config.lidar3d, loadLidar3dConfig);
  reader.getSection("camera", config.camera, loadCameraConfig);
  reader.getSection("imu", config.imu, loadImuNoise);
  reader.rejectUnknownKeys();
  if (!(config.dt_s > 0.0)) reader.fail("dt_s", "must be positive");
}

Simulator::Simulator(World world, SimConfig config)
    : world_(std::move(world)),
      config_(std::move(config)),
      caster_(makeRayCaster(buildWorldMesh(world_))) {
  for (std::size_t i = 0; i < world_.robots.size(); ++i) {
    drivers_.emplace_back(world_.robots[i], world_, *caster_);
    RobotState state;
    state.T_world_base_prev = drivers_.back().groundTruth();
    state.odometry_rng = makeRng(config_.seed, i, Stream::kOdometry);
    state.imu_rng = makeRng(config_.seed, i, Stream::kImu);
    state.lidar_rng = makeRng(config_.seed, i, Stream::kLidar);
    state.lidar3d_rng = makeRng(config_.seed, i, Stream::kLidar3d);
    state.camera_rng = makeRng(config_.seed, i, Stream::kCamera);
    states_.push_back(std::move(state));
  }
}

std::vector<RobotFrame> Simulator::step() {
  if (started_) {
    ++steps_;
    for (std::size_t i = 0; i < drivers_.size(); ++i) {
      RobotState& state = states_[i];
      state.T_world_base_prev = drivers_[i].groundTruth();
      drivers_[i].step(config_.dt_s);
      // A kidnap lifts the robot without turning its wheels or its gyro: the IMU compares the
      // landing pose with the step's start moved by the same lift.
      if (drivers_[i].kidnappedInLastStep()) {
        state.T_world_base_prev = drivers_[i].lastJump() * state.T_world_base_prev;
      }
      const Pose2 measured = sampleOdometryIncrement(
          drivers_[i].lastIncrement(), drivers_[i].spec().odometry_noise, state.odometry_rng);
      state.T_odom_base = state.T_odom_base * measured;
    }
  }
  started_ = true;
  std::vector<RobotFrame> frames;
  for (std::size_t i = 0; i < drivers_.size(); ++i) frames.push_back(makeFrame(i));
  return frames;
}

RobotFrame Simulator::makeFrame(std::size_t index) {
  const RouteDriver& driver = drivers_[index];
  RobotState& state = states_[index];
  RobotFrame frame;
  frame.robot = driver.spec().name;
  frame.kind = robotKindName(driver.spec().kind);
  frame.stamp_s = timeS();
  frame.T_world_base = driver.groundTruth();
  frame.T_odom_base = state.T_odom_base;
  frame.sensors = driver.spec().sensors;
  // Every stream draws only for its own sensor: adding a camera to a robot leaves its LiDAR
  // noise as it was.
  frame.imu = sampleImu(state.T_world_base_prev, frame.T_world_base, config_.dt_s, config_.imu,
                        state.imu_rng);
  if (frame.sensors.lidar2d) {
    frame.scan = simulateScan(*caster_, frame.T_world_base, config_.lidar2d, frame.stamp_s,
                              state.lidar_rng);
  }
  // The camera renders on a second thread while the 3D LiDAR casts on this one: both only
  // read the caster, and each draws from its own stream, so the frames stay bit-identical.
  std::future<CameraFrame> camera;
  if (frame.sensors.camera && steps_ % cameraPeriodSteps() == 0) {
    camera = std::async(std::launch::async, [this, &frame, &state] {
      return renderCamera(*caster_, world_, frame.T_world_base, config_.camera, frame.stamp_s,
                          state.camera_rng);
    });
  }
  if (frame.sensors.lidar3d) {
    frame.scan3d = simulateScan3d(*caster_, frame.T_world_base, config_.lidar3d,
                                  world_.materials, frame.stamp_s, state.lidar3d_rng);
  }
  if (camera.valid()) frame.camera = camera.get();
  frame.true_level = driver.level();
  frame.route_done_fraction = driver.routeDoneFraction();
  return frame;
}

std::uint64_t Simulator::cameraPeriodSteps() const {
  return std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1.0 / (config_.camera.rate_hz * config_.dt_s))));
}

bool Simulator::done() const {
  for (const RouteDriver& driver : drivers_) {
    if (!driver.commandDriven() && !driver.done()) return false;
  }
  return true;
}

void Simulator::setCommand(const std::string& robot, double linear_mps, double angular_radps) {
  for (RouteDriver& driver : drivers_) {
    if (driver.spec().name == robot) {
      driver.setCommand(linear_mps, angular_radps);
      return;
    }
  }
  throw std::invalid_argument("Simulator::setCommand: no robot named '" + robot + "'");
}

double Simulator::routeDoneFraction() const {
  double done_s = 0.0;
  double total_s = 0.0;
  for (const RouteDriver& driver : drivers_) {
    if (driver.commandDriven()) continue;
    done_s += driver.routeDoneFraction() * driver.routeDurationS();
    total_s += driver.routeDurationS();
  }
  // Only waypoint routes have a duration; a run of command-driven robots reports 0.
  return total_s > 0.0 ? std::clamp(done_s / total_s, 0.0, 1.0) : 0.0;
}

}  // namespace mlm::sim
