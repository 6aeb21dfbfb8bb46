// mlm_follower_offline: runs the follower core on a simulated world without ROS, and prints its
// trajectory error against the simulator's ground truth, per level, with the time per scan.
// The same sensors, noise and seed as `make demo`, in a fraction of the time: the tool for
// tuning the scan matcher.
//
//   mlm_follower_offline --world four_ramps [--seed 1] [--config config/follower.yaml]
//                        [--sim-config config/sim.yaml] [--robot follower] [--csv FILE]
//                        [--dead-reckoning]
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/sim/node_config.hpp"
#include "multilevel_mapping/sim/simulator.hpp"
#include "sim_scan_input.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

namespace {

struct Options {
  std::string world;
  std::uint32_t seed = 1;
  std::string config = MLM_SOURCE_DIR "/config/follower.yaml";
  std::string sim_config = MLM_SOURCE_DIR "/config/sim.yaml";
  std::string robot = "follower";
  std::string csv;
  bool dead_reckoning = false;
};

int usage(const char* message) {
  std::fprintf(stderr,
               "mlm_follower_offline: %s\nusage: mlm_follower_offline --world NAME_OR_FILE "
               "[--seed N] [--config FILE] [--sim-config FILE] [--robot NAME] [--csv FILE] "
               "[--dead-reckoning]\n",
               message);
  return 2;
}

struct LevelError {
  double sum_dx2 = 0.0, sum_dy2 = 0.0;
  std::size_t count = 0;
};

int run(const Options& options) {
  mlm::ConfigReader sim_reader = mlm::ConfigReader::fromFile(options.sim_config);
  mlm::sim::SimNodeConfig sim_node;
  mlm::sim::loadSimNodeConfig(sim_reader, false, sim_node);
  sim_node.sim.seed = options.seed;
  mlm::sim::World world = mlm::sim::loadWorld(mlm::tools::worldPath(options.world));
  // Other robots keep their place (their index seeds the noise streams) but sense nothing.
  bool found = false;
  for (mlm::sim::RobotSpec& spec : world.robots) {
    if (spec.name == options.robot) {
      found = true;
    } else {
      spec.sensors.lidar3d = spec.sensors.camera = spec.sensors.lidar2d = false;
    }
  }
  if (!found) return usage(("the world has no robot " + options.robot).c_str());

  mlm::ConfigReader follower_reader = mlm::ConfigReader::fromFile(options.config);
  mlm::follower::FollowerNodeConfig node;
  mlm::follower::loadFollowerNodeConfig(follower_reader, options.robot, node);
  node.mapper.T_base_lidar =
      mlm::makePose3(mlm::Vector3(0, 0, sim_node.sim.lidar2d.mount_height_m), 0, 0, 0);
  if (options.dead_reckoning) node.mapper.scan_matching = false;
  mlm::follower::FollowerMapper mapper(node.mapper);

  mlm::sim::Simulator simulator(world, sim_node.sim);
  std::ofstream csv;
  if (!options.csv.empty()) {
    csv.open(options.csv);
    csv << "stamp_s,level,true_level,dx_m,dy_m,dz_m,dyaw_rad,matched,degenerate,min_constraints,"
           "correspondences,iterations,rms_m,points_added,time_ms,inserted,roll_rad,pitch_rad\n";
  }
  std::optional<mlm::Pose3> T_world_map;
  mlm::Trajectory estimate, truth;
  std::vector<double> times_ms, match_ms, filter_ms;
  std::map<mlm::LevelId, LevelError> per_level;
  std::size_t matched = 0, degenerate = 0, mapped = 0;
  mlm::follower::GyroYawIntegrator gyro_yaw;
  // A robot driven by cmd_vel gets no commands here and stands still: such a world ends at its
  // max_sim_time_s.
  const bool command_driven = std::any_of(world.robots.begin(), world.robots.end(),
                                          [](const auto& spec) { return spec.command_driven; });
  if (command_driven && !(world.max_sim_time_s > 0.0)) {
    return usage("a robot drives by cmd_vel and the world sets no max_sim_time_s");
  }
  const auto finished = [&] {
    if (world.max_sim_time_s > 0.0 && simulator.timeS() >= world.max_sim_time_s) return true;
    return !command_driven && simulator.done();
  };
  while (!finished()) {
    for (const mlm::sim::RobotFrame& frame : simulator.step()) {
      if (frame.robot != options.robot || !frame.scan) continue;
      if (!T_world_map) {
        // The follower's map frame is its start pose, level 0 at the start floor's height.
        const mlm::Vector3 rpy = mlm::rollPitchYawOf(frame.T_world_base);
        T_world_map = mlm::makePose3(frame.T_world_base.translation(), 0.0, 0.0, rpy.z());
      }
      const mlm::follower::SyncedScan input = mlm::tools::syncedScanOf(frame, gyro_yaw);
      const mlm::Vector3 rpy(input.attitude.roll_rad, input.attitude.pitch_rad, 0.0);
      const auto start = std::chrono::steady_clock::now();
      const mlm::follower::ScanResult result = mapper.processScan(input);
      times_ms.push_back(std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - start).count());
      if (result.matched) match_ms.push_back(result.times.match_ms);
      if (result.times.filter_ms > 0.0) filter_ms.push_back(result.times.filter_ms);
      const mlm::Pose3 T_world_base = *T_world_map * result.T_map_base;
      estimate.push_back({frame.stamp_s, T_world_base});
      truth.push_back({frame.stamp_s, frame.T_world_base});
      const mlm::Vector3 error = T_world_base.translation() - frame.T_world_base.translation();
      LevelError& level = per_level[frame.true_level];
      level.sum_dx2 += error.x() * error.x();
      level.sum_dy2 += error.y() * error.y();
      ++level.count;
      mapped += result.inserted;
      matched += result.matched;
      degenerate += result.matched && result.match.degenerate;
      if (csv) {
        csv << frame.stamp_s << ',' << result.level << ',' << frame.true_level << ','
            << error.x() << ',' << error.y() << ',' << error.z() << ','
            << mlm::wrapAngle(mlm::yawOf(mlm::toPose2(T_world_base)) -
                              mlm::yawOf(mlm::toPose2(frame.T_world_base)))
            << ',' << result.matched << ','
            << result.match.degenerate << ',' << result.match.min_constraints << ','
            << result.match.correspondences << ',' << result.match.iterations << ','
            << result.match.rms_m << ',' << result.points_added << ',' << times_ms.back()
            << ',' << result.inserted << ',' << rpy.x() << ',' << rpy.y() << '\n';
      }
    }
  }
  const auto ate = mlm::computeAte(estimate, truth);
  const auto time = mlm::summarize(times_ms);
  if (!ate || !time) return usage("the robot produced no scans");
  std::printf("world %s seed %u robot %s: %zu scans, %zu mapped, %zu matched, %zu degenerate\n",
              world.name.c_str(), options.seed, options.robot.c_str(), estimate.size(), mapped,
              matched, degenerate);
  std::printf("ATE RMSE [m]: x %.4f y %.4f z %.4f xyz %.4f\n", ate->x_m, ate->y_m, ate->z_m,
              ate->xyz_m);
  for (const auto& [level, error] : per_level) {
    std::printf("  on level %d: x %.4f y %.4f over %zu scans\n", level,
                std::sqrt(error.sum_dx2 / error.count), std::sqrt(error.sum_dy2 / error.count),
                error.count);
  }
  std::size_t map_points = 0;
  for (const auto& entry : mapper.pointMaps()) map_points += entry.second.size();
  std::printf("time per scan [ms]: median %.3f p99 %.3f; point maps hold %zu points\n",
              time->median, time->p99, map_points);
  const auto match = mlm::summarize(match_ms);
  const auto filter = mlm::summarize(filter_ms);
  if (match && filter) {
    std::printf("  of which ICP (matched scans): median %.3f p99 %.3f; filter: median %.3f p99 "
                "%.3f\n", match->median, match->p99, filter->median, filter->p99);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    try {
      if (arg == "--world") options.world = value();
      else if (arg == "--seed") options.seed = static_cast<std::uint32_t>(std::stoul(value()));
      else if (arg == "--config") options.config = value();
      else if (arg == "--sim-config") options.sim_config = value();
      else if (arg == "--robot") options.robot = value();
      else if (arg == "--csv") options.csv = value();
      else if (arg == "--dead-reckoning") options.dead_reckoning = true;
      else return usage(("unknown argument " + arg).c_str());
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (options.world.empty()) return usage("--world is required");
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mlm_follower_offline: %s\n", e.what());
    return 1;
  }
}
