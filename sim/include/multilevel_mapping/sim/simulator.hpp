// The whole simulation: every robot of a world driving its route, with wheel odometry, an IMU
// and a 2D LiDAR, stepped at a fixed rate. Deterministic for a seed. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/lidar2d.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/noise.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/robot_motion.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace mlm::sim {

/// Simulation settings (config/sim.yaml).
struct SimConfig {
  double dt_s = 0.1;       ///< step [s], > 0; every sensor is sampled once per step
  std::uint32_t seed = 1;  ///< seed of every noise draw
  Lidar2dConfig lidar2d;
  Lidar3dConfig lidar3d;
  CameraConfig camera;
  ImuNoise imu;
};

/// Reads keys dt_s, seed and the optional sections lidar2d, lidar3d, camera and imu (see
/// loadLidar2dConfig, loadLidar3dConfig, loadCameraConfig, loadImuNoise). Throws InputError on an unknown key or dt_s <= 0.
void loadSimConfig(ConfigReader& reader, SimConfig& config);

/// What one robot senses at one step, with the ground truth beside it.
struct RobotFrame {
  std::string robot;             ///< robot name
  std::string kind;              ///< "follower" or "leader"
  double stamp_s = 0.0;          ///< sim time [s]
  Pose3 T_world_base;            ///< ground truth
  Pose2 T_odom_base;             ///< noisy wheel odometry; identity at t = 0
  SensorSet sensors;             ///< what the robot carries: the fields below that are set
  ImuSample imu;
  std::optional<Scan2d> scan;    ///< 2D LiDAR sweep
  std::optional<Scan3d> scan3d;  ///< 3D LiDAR turn
  std::optional<CameraFrame> camera;  ///< RGB image with the ground-truth ramp boxes, at rate_hz
  LevelId true_level = 0;        ///< level of the floor under the robot (the lower on a ramp)
  double route_done_fraction = 0.0;  ///< [0, 1]
};

/// Steps every robot of a world. Each robot draws from its own three random streams (odometry,
/// IMU, LiDAR), seeded from (seed, robot index, stream), so a fixed seed gives identical frames
/// bit for bit and the streams do not depend on each other.
class Simulator {
 public:
  /// Builds the mesh and places the robots. Throws InputError when a robot has no floor under
  /// its start.
  Simulator(World world, SimConfig config);

  /// The first call returns every robot's frame at t = 0 before any motion; each later call
  /// advances all robots by dt_s and returns their frames. Robots that are done stand still.
  std::vector<RobotFrame> step();

  double timeS() const { return static_cast<double>(steps_) * config_.dt_s; }
  /// True once every waypoint route is finished (robots driven by velocity commands do not
  /// count: a run of only those never ends by itself).
  bool done() const;
  /// Velocity command for a robot with `route: cmd_vel` (clamped to its limits, held until the
  /// next). Throws std::invalid_argument for an unknown robot, std::logic_error for a robot
  /// that drives a waypoint route.
  void setCommand(const std::string& robot, double linear_mps, double angular_radps);
  /// Share of all routes done, weighted by each route's planned duration; 1 once done().
  double routeDoneFraction() const;
  const World& world() const { return world_; }
  const SimConfig& config() const { return config_; }
  const RayCaster& rayCaster() const { return *caster_; }
  const std::vector<RouteDriver>& drivers() const { return drivers_; }

 private:
  struct RobotState {
    Pose2 T_odom_base = Pose2::Identity();
    Pose3 T_world_base_prev = Pose3::Identity();
    std::mt19937_64 odometry_rng;
    std::mt19937_64 imu_rng;
    std::mt19937_64 lidar_rng;
    std::mt19937_64 lidar3d_rng;
    std::mt19937_64 camera_rng;
  };

  RobotFrame makeFrame(std::size_t index);
  std::uint64_t cameraPeriodSteps() const;

  World world_;
  SimConfig config_;
  std::unique_ptr<RayCaster> caster_;  ///< on the heap: drivers point to it across moves
  std::vector<RouteDriver> drivers_;
  std::vector<RobotState> states_;
  std::uint64_t steps_ = 0;
  bool started_ = false;
};

}  // namespace mlm::sim
