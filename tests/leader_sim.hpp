// Simulated leader runs for the leader's tests, benchmarks and tools: a built-in world in which a
// robot with the leader's sensors (3D LiDAR, IMU, odometry) drives a route, frame by frame.
// gtest-free, so that bench/ and tools/ can use it too.
#pragma once

#include "multilevel_mapping/sim/simulator.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mlm::test {

/// `sim/worlds/<name>.yaml` of the source tree.
inline std::string builtInWorldPath(const std::string& name) {
  return std::string(MLM_SOURCE_DIR) + "/sim/worlds/" + name + ".yaml";
}

/// Which route the simulated leader drives.
enum class LeaderRoute {
  kLeader,    ///< the world's own leader (four_ramps, mezzanine); throws if it has none
  kFollower,  ///< the follower's route with leader sensors: it climbs the ramps
};

/// `world` with exactly one robot, named "leader", carrying lidar3d, imu and odometry (no
/// camera: it costs time and the leader's LiDAR pipeline does not use it). Throws
/// std::invalid_argument when the world has no such route.
inline sim::World leaderWorldFrom(sim::World world, LeaderRoute route) {
  const sim::RobotKind wanted =
      route == LeaderRoute::kLeader ? sim::RobotKind::kLeader : sim::RobotKind::kFollower;
  std::optional<sim::RobotSpec> chosen;
  for (const sim::RobotSpec& robot : world.robots) {
    if (robot.kind == wanted && !robot.command_driven) {
      chosen = robot;
      break;
    }
  }
  if (!chosen) {
    throw std::invalid_argument("world " + world.name + " has no " +
                                (route == LeaderRoute::kLeader ? "leader" : "follower") +
                                " with a waypoint route");
  }
  chosen->name = "leader";
  chosen->kind = sim::RobotKind::kLeader;
  chosen->sensors = sim::SensorSet{};
  chosen->sensors.lidar3d = true;
  chosen->sensors.imu = true;
  chosen->sensors.odometry = true;
  world.robots = {*chosen};
  return world;
}

/// leaderWorldFrom of the built-in world `name`.
inline sim::World leaderWorld(const std::string& name, LeaderRoute route) {
  return leaderWorldFrom(sim::loadWorld(builtInWorldPath(name)), route);
}

/// Every `every`-th frame of the leader's whole run (the first one included).
inline std::vector<sim::RobotFrame> leaderFrames(const std::string& name, LeaderRoute route,
                                                 int every = 1, sim::SimConfig config = {}) {
  sim::Simulator simulator(leaderWorld(name, route), config);
  std::vector<sim::RobotFrame> frames;
  for (long step = 0; !simulator.done(); ++step) {
    std::vector<sim::RobotFrame> frame = simulator.step();
    if (step % every == 0) frames.push_back(std::move(frame.front()));
  }
  return frames;
}

}  // namespace mlm::test
