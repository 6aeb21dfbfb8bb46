// mlm_localize_offline: the base station's Monte Carlo localizer on a simulated world without
// ROS. The follower core maps the world first (as the base station would have merged it); the
// localizer then runs over the same scans three ways and prints what the issue asks of it:
//   tracking  from the known start pose: ATE RMSE per axis against ground truth;
//   global    from no prior at several start times: sim time until within 0.25 m / 0.25 rad;
//   kidnap    the filter's belief displaced several metres while it tracks (what a robot
//             teleported behind the filter's back looks like to it): time until found again.
//
//   mlm_localize_offline --world two_level_ramp [--seed 1] [--starts 5] [--kidnaps 5]
//                        [--config config/base_station.yaml] [--follower-config F]
//                        [--sim-config F] [--robot follower]
#include "multilevel_mapping/base_station/grid_merger.hpp"
#include "multilevel_mapping/base_station/node_config.hpp"
#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/sim/node_config.hpp"
#include "sim_scan_input.hpp"

#include <chrono>
#include <cstdio>
#include <random>
#include <string>

namespace {

using namespace mlm;

struct Options {
  std::string world;
  std::uint32_t seed = 1;
  int starts = 5;
  int kidnaps = 5;
  std::string config = MLM_SOURCE_DIR "/config/base_station.yaml";
  std::string follower_config = MLM_SOURCE_DIR "/config/follower.yaml";
  std::string sim_config = MLM_SOURCE_DIR "/config/sim.yaml";
  std::string robot = "follower";
};

constexpr double kFoundPositionM = 0.25;  // the bound for a global fix
constexpr double kFoundYawRad = 0.25;
constexpr double kWindowS = 60.0;         // how long one global or kidnap run may take

int usage(const char* message) {
  std::fprintf(stderr,
               "mlm_localize_offline: %s\nusage: mlm_localize_offline --world NAME_OR_FILE "
               "[--seed N] [--starts N] [--kidnaps N] [--config FILE] [--follower-config FILE] "
               "[--sim-config FILE] [--robot NAME]\n",
               message);
  return 2;
}

struct Record {
  follower::SyncedScan input;  // T_odom_base: horizontal odometry (see HorizontalOdometry)
  Pose3 truth;
};

struct MappedRun {
  std::vector<Record> records;
  std::vector<std::pair<OccupancyGrid, double>> levels_in_world;  // grid, floor height
  Pose3 T_base_lidar = Pose3::Identity();
};

// The follower maps the world; its grids are placed in the world frame by its start pose.
MappedRun mapWorld(const Options& options, sim::World world) {
  ConfigReader sim_reader = ConfigReader::fromFile(options.sim_config);
  sim::SimNodeConfig sim_node;
  sim::loadSimNodeConfig(sim_reader, false, sim_node);
  sim_node.sim.seed = options.seed;
  for (sim::RobotSpec& spec : world.robots) {
    if (spec.name != options.robot) spec.sensors.lidar3d = spec.sensors.camera = spec.sensors.lidar2d = false;
  }
  ConfigReader follower_reader = ConfigReader::fromFile(options.follower_config);
  follower::FollowerNodeConfig node;
  follower::loadFollowerNodeConfig(follower_reader, options.robot, node);
  MappedRun run;
  run.T_base_lidar = makePose3(Vector3(0, 0, sim_node.sim.lidar2d.mount_height_m), 0, 0, 0);
  node.mapper.T_base_lidar = run.T_base_lidar;
  follower::FollowerMapper mapper(node.mapper);
  sim::Simulator simulator(world, sim_node.sim);
  follower::GyroYawIntegrator gyro_yaw;
  base_station::HorizontalOdometry horizontal;
  std::optional<Pose3> T_world_map;
  while (!simulator.done()) {
    for (const sim::RobotFrame& frame : simulator.step()) {
      if (frame.robot != options.robot || !frame.scan) continue;
      if (!T_world_map) {
        const Vector3 rpy = rollPitchYawOf(frame.T_world_base);
        T_world_map = makePose3(frame.T_world_base.translation(), 0.0, 0.0, rpy.z());
      }
      Record record{tools::syncedScanOf(frame, gyro_yaw), frame.T_world_base};
      mapper.processScan(record.input);
      record.input.T_odom_base =
          horizontal.update(record.input.T_odom_base, record.input.attitude.pitch_rad);
      run.records.push_back(std::move(record));
    }
  }
  for (const auto& [level, grid] : mapper.grids()) {
    run.levels_in_world.emplace_back(
        base_station::mergeGrids({{&grid, toPose2(*T_world_map)}}, grid.resolution()),
        T_world_map->translation().z() + grid.levelHeight());
  }
  return run;
}

// The localizer with every level's grid, matched to the layout's levels by height.
base_station::RobotLocalizer makeLocalizer(const base_station::RobotLocalizerConfig& config,
                                           const base_station::LevelLayout& layout,
                                           const MappedRun& run) {
  base_station::RobotLocalizer localizer(config, layout);
  for (const auto& [grid, height_m] : run.levels_in_world) {
    for (const base_station::LevelOutline& level : layout.levels) {
      if (std::abs(level.height_m - height_m) < 0.3) localizer.setLevelMap(level.id, grid, level.height_m);
    }
  }
  return localizer;
}

LevelId layoutLevelAt(const base_station::LevelLayout& layout, double z_m) {
  return base_station::nearestLevel(layout, z_m).value_or(0);
}

bool found(const Pose3& estimate, const Pose3& truth) {
  const double dxy = (estimate.translation() - truth.translation()).head<2>().norm();
  const double dyaw = std::abs(wrapAngle(yawOf(toPose2(estimate)) - yawOf(toPose2(truth))));
  return dxy <= kFoundPositionM && dyaw <= kFoundYawRad;
}

// Runs the localizer from record `first` until it has found the robot (or the window ends);
// returns the sim time it took, nullopt when it did not within the window.
std::optional<double> timeToFind(base_station::RobotLocalizer& localizer, const MappedRun& run,
                                 std::size_t first,
                                 const base_station::ScanObservationConfig& observation) {
  for (std::size_t i = first; i < run.records.size(); ++i) {
    const Record& record = run.records[i];
    const double elapsed_s = record.input.scan.stamp_s - run.records[first].input.scan.stamp_s;
    if (elapsed_s > kWindowS) return std::nullopt;
    localizer.update(record.input.scan.stamp_s, record.input.T_odom_base,
                     base_station::observationFromScan(record.input.scan, record.input.attitude,
                                                       run.T_base_lidar, observation));
    const auto estimate = localizer.estimate();
    const auto pose = localizer.poseInMap(record.input.T_odom_base);
    if (estimate && pose && estimate->converged && found(*pose, record.truth)) return elapsed_s;
  }
  return std::nullopt;
}

void printTimes(const char* what, const std::vector<std::optional<double>>& times) {
  std::vector<double> ok;
  for (const auto& t : times) {
    if (t) ok.push_back(*t);
  }
  std::size_t within_30 = 0;
  for (double t : ok) within_30 += t <= 30.0;
  std::printf("%s: %zu of %zu found within 30 s", what, within_30, times.size());
  if (const auto stats = summarize(ok)) {
    std::printf("; time to find [s]: median %.1f max %.1f", stats->median,
                *std::max_element(ok.begin(), ok.end()));
  }
  std::printf("\n");
}

int run(const Options& options) {
  const std::string world_path = mlm::tools::worldPath(options.world);
  const sim::World world = sim::loadWorld(world_path);
  const base_station::LevelLayout layout = base_station::loadLevelLayout(world_path);
  ConfigReader reader = ConfigReader::fromFile(options.config);
  base_station::BaseStationNodeConfig node;
  base_station::loadBaseStationNodeConfig(reader, node);
  const base_station::LocalizationNodeConfig& config = node.localization;

  const MappedRun run = mapWorld(options, world);
  if (run.records.size() < 2) return usage("the robot produced no scans");

  // Tracking from the known start pose.
  base_station::RobotLocalizer tracker = makeLocalizer(config.localizer, layout, run);
  const Pose3& start = run.records.front().truth;
  tracker.setInitialPose(toPose2(start), Eigen::Vector3d(0.05, 0.05, 0.02).cwiseAbs2().asDiagonal(),
                         layoutLevelAt(layout, start.translation().z()));
  Trajectory estimate, truth;
  std::vector<double> update_ms;
  std::size_t wrong_level = 0, relocalizations = 0;
  for (const Record& record : run.records) {
    const auto t0 = std::chrono::steady_clock::now();
    const base_station::RobotLocalizerUpdate result = tracker.update(
        record.input.scan.stamp_s, record.input.T_odom_base,
        base_station::observationFromScan(record.input.scan, record.input.attitude,
                                          run.T_base_lidar, config.observation));
    if (result.filter.status == base_station::UpdateStatus::kUpdated) {
      update_ms.push_back(std::chrono::duration<double, std::milli>(
                              std::chrono::steady_clock::now() - t0).count());
    }
    relocalizations += result.hypotheses > 0;
    const Pose3 pose = *tracker.poseInMap(record.input.T_odom_base);
    estimate.push_back({record.input.scan.stamp_s, pose});
    truth.push_back({record.input.scan.stamp_s, record.truth});
    wrong_level += std::abs(pose.translation().z() - record.truth.translation().z()) > 0.5;
  }
  const auto ate = computeAte(estimate, truth);
  const auto time = summarize(update_ms);
  std::printf("world %s seed %u robot %s: %zu scans, %zu filter updates, %zu scan matches over "
              "the whole map\n", world.name.c_str(), options.seed, options.robot.c_str(),
              run.records.size(), update_ms.size(), relocalizations);
  std::printf("tracking ATE RMSE [m]: x %.4f y %.4f z %.4f xyz %.4f; %zu scans more than 0.5 m "
              "off in height\n", ate->x_m, ate->y_m, ate->z_m, ate->xyz_m, wrong_level);
  if (time) std::printf("time per update [ms]: median %.3f p99 %.3f\n", time->median, time->p99);

  // Global localization from no prior, at evenly spread start times.
  std::vector<std::optional<double>> global_times;
  for (int k = 0; k < options.starts; ++k) {
    const std::size_t first = run.records.size() * static_cast<std::size_t>(k) /
                              static_cast<std::size_t>(options.starts);
    base_station::RobotLocalizerConfig seeded = config.localizer;
    seeded.mcl.seed = config.localizer.mcl.seed + static_cast<std::uint64_t>(k);
    base_station::RobotLocalizer localizer = makeLocalizer(seeded, layout, run);
    localizer.requestGlobalLocalization();
    global_times.push_back(timeToFind(localizer, run, first, config.observation));
  }
  printTimes("global localization", global_times);

  // Kidnapping: the filter tracks, then its belief is moved 3-8 m and turned.
  std::vector<std::optional<double>> kidnap_times;
  std::mt19937_64 rng(options.seed);
  for (int k = 0; k < options.kidnaps; ++k) {
    const std::size_t at = run.records.size() * static_cast<std::size_t>(2 * k + 1) /
                           static_cast<std::size_t>(2 * options.kidnaps);
    base_station::RobotLocalizerConfig seeded = config.localizer;
    seeded.mcl.seed = config.localizer.mcl.seed + 100 + static_cast<std::uint64_t>(k);
    base_station::RobotLocalizer localizer = makeLocalizer(seeded, layout, run);
    const Pose3& here = run.records[at].truth;
    const double distance = std::uniform_real_distribution<double>(3.0, 8.0)(rng);
    const double bearing = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const double turn = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const Pose2 wrong = makePose2(here.translation().x() + distance * std::cos(bearing),
                                  here.translation().y() + distance * std::sin(bearing),
                                  yawOf(toPose2(here)) + turn);
    localizer.setInitialPose(wrong, Eigen::Vector3d(0.05, 0.05, 0.02).cwiseAbs2().asDiagonal(),
                             layoutLevelAt(layout, here.translation().z()));
    kidnap_times.push_back(timeToFind(localizer, run, at, config.observation));
  }
  printTimes("kidnap recovery", kidnap_times);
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
      else if (arg == "--starts") options.starts = std::stoi(value());
      else if (arg == "--kidnaps") options.kidnaps = std::stoi(value());
      else if (arg == "--config") options.config = value();
      else if (arg == "--follower-config") options.follower_config = value();
      else if (arg == "--sim-config") options.sim_config = value();
      else if (arg == "--robot") options.robot = value();
      else return usage(("unknown argument " + arg).c_str());
    } catch (const std::exception& e) {
      return usage(e.what());
    }
  }
  if (options.world.empty()) return usage("--world is required");
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mlm_localize_offline: %s\n", e.what());
    return 1;
  }
}
