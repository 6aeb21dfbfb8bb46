// mlm_leader_offline: the leader's whole pipeline on a simulated world, without ROS, measured
// against the simulator's ground truth.
//   mlm_leader_offline --world <name or file> [--route leader|follower] [--config leader.yaml]
//                      [--output DIR] [--ramps-period S]
// --route follower: a leader drives the follower's route (up and down the ramps). Prints one
// JSON object: trajectory ATE per axis (LiDAR odometry, and wheel+IMU dead reckoning beside
// it), floor removal shares on the raw points, OM_A's occupied cells near the world's walls
// (those of the edge features' height band),
// the 2.5D map's surface height error and cross-level overwrites, stage times and map memory.
// --ramps-period S: the levels and ramps are derived every S s of sim time, as leader_node's
// ramps_period_s, and `ramps_found` says per world ramp when the leader first drove onto it
// and when the map first held a ramp with a rectangle there (null: never).
// --output writes the 2.5D map exports and the TUM trajectories there. Exit 1 on bad input.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "multilevel_mapping/leader/leader_export.hpp"
#include "multilevel_mapping/leader/leader_mapper.hpp"
#include "multilevel_mapping/leader/surface_map_eval.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/segment_distance.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include "../tests/leader_sim.hpp"
#include "../tests/leader_input.hpp"
#include "sim_scan_input.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

namespace {

using namespace mlm;

struct Options {
  std::string world;
  test::LeaderRoute route = test::LeaderRoute::kLeader;
  std::string config = MLM_SOURCE_DIR "/config/leader.yaml";
  std::string output;
  double ramps_period_s = 0.0;  ///< 0: levels derived once, at the end
};

Options parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(arg + ": needs a value");
      return argv[++i];
    };
    if (arg == "--world") {
      options.world = value();
    } else if (arg == "--route") {
      const std::string route = value();
      if (route != "leader" && route != "follower") throw InputError("--route: leader or follower");
      options.route = route == "leader" ? test::LeaderRoute::kLeader : test::LeaderRoute::kFollower;
    } else if (arg == "--config") {
      options.config = value();
    } else if (arg == "--output") {
      options.output = value();
    } else if (arg == "--ramps-period") {
      options.ramps_period_s = std::stod(value());
      if (!(options.ramps_period_s > 0.0)) throw InputError("--ramps-period: must be positive");
    } else {
      throw InputError(arg + ": unknown option");
    }
  }
  if (options.world.empty()) {
    throw InputError("usage: mlm_leader_offline --world <name or file> [--route leader|follower] "
                     "[--config leader.yaml] [--output DIR] [--ramps-period S]");
  }
  return options;
}


void printAte(const char* key, const std::optional<AteResult>& ate, bool comma = true) {
  if (!ate) return;
  std::printf("  \"%s\": {\"x\": %.4f, \"y\": %.4f, \"z\": %.4f, \"xyz\": %.4f, \"samples\": %zu}%s\n",
              key, ate->x_m, ate->y_m, ate->z_m, ate->xyz_m, ate->samples, comma ? "," : "");
}

void printTimes(const char* key, const std::vector<double>& samples_ms) {
  const auto stats = summarize(samples_ms);
  if (stats) std::printf("    \"%s\": {\"median\": %.3f, \"p99\": %.3f},\n", key, stats->median, stats->p99);
}

// Share of a level grid's occupied cells within 0.1 m of the world's walls, `cut` being the
// walls of the height band the grid was built from.
double occupiedNearWalls(const OccupancyGrid& grid, const sim::SegmentDistance& cut, std::size_t& occupied) {
  std::size_t near = 0;
  occupied = 0;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      if (grid.state(CellIndex(col, row)) != CellState::kOccupied) continue;
      ++occupied;
      near += cut.distanceM(grid.cellCenter(CellIndex(col, row))) <= 0.1;
    }
  }
  return occupied ? static_cast<double>(near) / static_cast<double>(occupied) : 0.0;
}

// Whether a point lies on a world ramp's rectangle.
bool onRamp(const sim::RampSpec& ramp, const Vector2& xy) {
  const Vector2 axis = ramp.end - ramp.start;
  const double along = (xy - ramp.start).dot(axis) / axis.squaredNorm();
  const double across = std::abs((xy - ramp.start).dot(Vector2(-axis.y(), axis.x()))) / axis.norm();
  return along >= 0.0 && along <= 1.0 && across <= 0.5 * ramp.width_m;
}

// Per world ramp: when the leader first drove onto it, and when the map first had a ramp with a
// rectangle whose centre lies on it [s of sim time].
struct RampDiscovery {
  std::optional<double> entered_s;
  std::optional<double> found_s;
};

// Wheel odometry with the IMU's roll and pitch, integrated in 3D: the baseline that the LiDAR
// odometry has to beat. The wheels count distance along the surface: on a slope of pitch p,
// cos(p) of it is horizontal and -sin(p) of it climb (REP 103: nose down is positive pitch).
class DeadReckoning {
 public:
  Pose3 update(const Pose2& T_wheel_base, double roll_rad, double pitch_rad) {
    if (!previous_) previous_ = T_wheel_base;
    const Pose2 step = previous_->inverse() * T_wheel_base;
    previous_ = T_wheel_base;
    yaw_rad_ = wrapAngle(yaw_rad_ + yawOf(step));
    const double forward = step.translation().x();
    position_.head<2>() += Eigen::Rotation2Dd(yaw_rad_) * Vector2(forward * std::cos(pitch_rad), 0.0);
    position_.z() += -std::sin(pitch_rad) * forward;
    return makePose3(position_, roll_rad, pitch_rad, yaw_rad_);
  }

 private:
  std::optional<Pose2> previous_;
  Vector3 position_ = Vector3::Zero();
  double yaw_rad_ = 0.0;
};

int run(int argc, char** argv) {
  const Options options = parse(argc, argv);
  const sim::World world = test::leaderWorldFrom(sim::loadWorld(tools::worldPath(options.world)), options.route);
  ConfigReader reader = ConfigReader::fromFile(options.config);
  leader::LeaderMapperConfig config;
  if (reader.has("mapper")) {
    ConfigReader section = reader.child("mapper");
    leader::loadLeaderMapperConfig(section, config);
  }
  leader::LeaderMapper mapper(config);
  sim::Simulator simulator(world, sim::SimConfig{});

  Trajectory estimate, dead_reckoning, truth;
  DeadReckoning wheels_and_imu;
  std::optional<Pose3> T_world_start;
  std::vector<double> t_pre, t_odo, t_floor, t_feat, t_map, t_scan, t_grid;
  std::size_t ramp_ground = 0, ramp_removed = 0, ramp_other = 0, ramp_kept = 0;
  std::size_t peak_map_bytes = 0;
  std::vector<RampDiscovery> discovery(world.ramps.size());
  std::optional<double> last_derive_s;
  while (!simulator.done()) {
    const sim::RobotFrame frame = simulator.step().front();
    // The map frame is the start pose as the leader knows it: level (the odometry starts at
    // identity), at the true position and heading.
    if (!T_world_start) {
      T_world_start = makePose3(frame.T_world_base.translation(), 0.0, 0.0,
                                rollPitchYawOf(frame.T_world_base).z());
    }
    const leader::FloorRemovalScore before = mapper.floorScore();
    const leader::SyncedCloud input = test::syncedCloudOf(frame);
    const leader::LeaderScanResult result = mapper.processCloud(input);
    const leader::FloorRemovalScore& after = mapper.floorScore();
    if (std::abs(rollPitchYawOf(frame.T_world_base).y()) > 3.0 * M_PI / 180.0) {
      ramp_ground += after.ground_points - before.ground_points;
      ramp_removed += after.ground_removed - before.ground_removed;
      ramp_other += after.other_points - before.other_points;
      ramp_kept += after.other_kept - before.other_kept;
    }
    estimate.push_back({frame.stamp_s, *T_world_start * result.T_map_base});
    dead_reckoning.push_back({frame.stamp_s, *T_world_start * wheels_and_imu.update(
        input.T_odom_base, input.attitude->roll_rad, input.attitude->pitch_rad)});
    truth.push_back({frame.stamp_s, frame.T_world_base});
    t_pre.push_back(result.times_ms.preprocess);
    t_odo.push_back(result.times_ms.odometry);
    t_floor.push_back(result.times_ms.floor);
    t_feat.push_back(result.times_ms.features);
    t_map.push_back(result.times_ms.map);
    t_scan.push_back(result.times_ms.scan);
    t_grid.push_back(result.times_ms.grid);
    peak_map_bytes = std::max(peak_map_bytes, mapper.voxelMap().memoryBytes() +
                                                  mapper.surfaceMap().memoryBytes());
    for (std::size_t r = 0; r < world.ramps.size(); ++r) {
      if (!discovery[r].entered_s && onRamp(world.ramps[r], frame.T_world_base.translation().head<2>())) {
        discovery[r].entered_s = frame.stamp_s;
      }
    }
    if (options.ramps_period_s > 0.0 &&
        (!last_derive_s || frame.stamp_s - *last_derive_s >= options.ramps_period_s)) {
      last_derive_s = frame.stamp_s;
      mapper.deriveLevels();
      for (const leader::SurfaceRamp& ramp : mapper.surfaceMap().ramps()) {
        if (!ramp.hasRectangle()) continue;
        const Vector3 center = *T_world_start * Vector3(0.5 * (ramp.start_xy.x() + ramp.end_xy.x()),
                                                        0.5 * (ramp.start_xy.y() + ramp.end_xy.y()), 0.0);
        for (std::size_t r = 0; r < world.ramps.size(); ++r) {
          if (!discovery[r].found_s && onRamp(world.ramps[r], center.head<2>())) {
            discovery[r].found_s = frame.stamp_s;
          }
        }
      }
    }
  }
  mapper.deriveLevels();

  std::printf("{\n  \"world\": \"%s\", \"route\": \"%s\", \"scans\": %zu,\n", world.name.c_str(),
              options.route == test::LeaderRoute::kLeader ? "leader" : "follower", truth.size());
  printAte("ate_rmse_m", computeAte(estimate, truth));
  printAte("dead_reckoning_ate_rmse_m", computeAte(dead_reckoning, truth));
  const leader::FloorRemovalScore& floor = mapper.floorScore();
  std::printf("  \"floor_removal\": {\"ground_removed\": %.5f, \"other_kept\": %.5f, "
              "\"ground_points\": %zu, \"other_points\": %zu",
              floor.removedShare(), floor.keptShare(), floor.ground_points, floor.other_points);
  if (ramp_ground + ramp_other > 0) {
    std::printf(", \"on_ramp_ground_removed\": %.5f, \"on_ramp_other_kept\": %.5f",
                ramp_ground ? double(ramp_removed) / ramp_ground : 0.0,
                ramp_other ? double(ramp_kept) / ramp_other : 0.0);
  }
  std::printf("},\n");

  // OM_A per level, against the world's surfaces in the edge features' height band above the
  // level's floor (the leader's map frame is the world frame moved to its start pose): the
  // world cut every 0.1 m across the band. One cut at one height would miss what the band
  // sees of walls that end inside it: on four_ramps' 2.0 m platform, the band (2.1-4.0 m)
  // holds the last 0.1 m of the 1.2 m platform's guard walls, which a cut at 2.3 m misses.
  const auto mesh = sim::buildWorldMesh(world);
  const double band_min = config.features.band_min_m;
  const double band_max = config.features.band_max_m;
  std::printf("  \"om_a\": {");
  bool first = true;
  for (const auto& [level, grid] : mapper.grids()) {
    OccupancyGrid in_world = grid;
    const Pose2 T_world_start_2d = toPose2(*T_world_start);
    in_world.setOrigin(T_world_start_2d * grid.origin());
    const double floor_z = T_world_start->translation().z() + grid.levelHeight();
    std::vector<sim::Segment2> walls;
    for (double dz = band_min; dz <= band_max + 1e-9; dz += 0.1) {
      const std::vector<sim::Segment2> slice = sim::sliceMesh(mesh, floor_z + dz);
      walls.insert(walls.end(), slice.begin(), slice.end());
    }
    const sim::SegmentDistance cut(std::move(walls));
    std::size_t occupied = 0;
    const double share = occupiedNearWalls(in_world, cut, occupied);
    std::printf("%s\"%d\": {\"height_m\": %.3f, \"occupied_cells\": %zu, "
                "\"occupied_within_0_1m_of_wall\": %.4f}", first ? "" : ", ", level, floor_z,
                occupied, share);
    first = false;
  }
  std::printf("},\n");

  // The headline scores the surfaces the map claims (on a level or a ramp); `all_patches`
  // beside it scores every patch, its noise included.
  const leader::SurfaceMapErrors map = leader::evaluateSurfaceMap(
      mapper.surfaceMap(), world, *T_world_start, 0.1, leader::ScoredPatches::kOnLevelOrRamp);
  const leader::SurfaceMapErrors all = leader::evaluateSurfaceMap(
      mapper.surfaceMap(), world, *T_world_start, 0.1, leader::ScoredPatches::kAll);
  std::printf("  \"map\": {%s, \"all_patches\": {%s}},\n", map.json().c_str(), all.json().c_str());
  // The levels and ramps the surface map derived, against the world's.
  std::printf("  \"surface_levels\": [");
  const std::vector<leader::LevelMatch> matches =
      leader::matchLevels(mapper.surfaceMap(), world, *T_world_start);
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const leader::LevelMatch& match = matches[i];
    std::printf("%s{\"id\": %d, \"height_m\": %.3f, \"cells\": %zu, \"world_level\": %s, "
                "\"error_m\": %.4f}", i ? ", " : "", match.map_level, match.map_height_m,
                mapper.surfaceMap().findLevel(match.map_level)->cells,
                match.world_level ? std::to_string(*match.world_level).c_str() : "null",
                match.error_m);
  }
  std::printf("],\n  \"surface_ramps\": [");
  const std::vector<leader::SurfaceRamp>& ramps = mapper.surfaceMap().ramps();
  for (std::size_t i = 0; i < ramps.size(); ++i) {
    const Vector3 center = *T_world_start * Vector3(ramps[i].center_xy.x(), ramps[i].center_xy.y(), 0.0);
    // The rectangle a localizer changes level through, in the world frame.
    const Vector3 foot = *T_world_start * Vector3(ramps[i].start_xy.x(), ramps[i].start_xy.y(), 0.0);
    const Vector3 top = *T_world_start * Vector3(ramps[i].end_xy.x(), ramps[i].end_xy.y(), 0.0);
    std::printf("%s{\"levels\": [%d, %d], \"slope_deg\": %.2f, \"cells\": %zu, "
                "\"center_xy\": [%.2f, %.2f], \"foot_xy\": [%.2f, %.2f], \"top_xy\": [%.2f, %.2f], "
                "\"width_m\": %.2f}", i ? ", " : "", ramps[i].levels[0],
                ramps[i].levels[1], ramps[i].slope_rad * 180.0 / M_PI, ramps[i].cells,
                center.x(), center.y(), foot.x(), foot.y(), top.x(), top.y(), ramps[i].width_m);
  }
  std::printf("],\n");
  if (options.ramps_period_s > 0.0) {
    auto orNull = [](const std::optional<double>& t) {
      return t ? std::to_string(*t) : std::string("null");
    };
    std::printf("  \"ramps_found\": {\"period_s\": %.2f, \"ramps\": [", options.ramps_period_s);
    for (std::size_t r = 0; r < world.ramps.size(); ++r) {
      std::printf("%s{\"name\": \"%s\", \"entered_s\": %s, \"found_s\": %s}", r ? ", " : "",
                  world.ramps[r].name.c_str(), orNull(discovery[r].entered_s).c_str(),
                  orNull(discovery[r].found_s).c_str());
    }
    std::printf("]},\n");
  }
  std::printf("  \"timings_ms\": {\n");
  printTimes("leader_preprocess", t_pre);
  printTimes("leader_floor_removal", t_floor);
  printTimes("leader_edge_features", t_feat);
  printTimes("leader_map_insert", t_map);
  printTimes("leader_grid", t_grid);
  printTimes("leader_odometry", t_odo);
  const auto scan = summarize(t_scan);
  std::printf("    \"leader_scan\": {\"median\": %.3f, \"p99\": %.3f}\n  },\n", scan->median, scan->p99);
  std::printf("  \"loop_closures\": %zu,\n", mapper.odometry().loopClosures());
  std::printf("  \"peak_map_memory_bytes\": %zu\n}\n", peak_map_bytes);

  if (!options.output.empty()) {
    const leader::MapExportSummary summary = leader::exportMap25d(mapper, options.output);
    writeTum(estimate, (std::filesystem::path(options.output) / "leader_estimate.tum").string());
    writeTum(truth, (std::filesystem::path(options.output) / "leader_ground_truth.tum").string());
    std::cerr << "mlm_leader_offline: " << summary.describe() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "mlm_leader_offline: " << e.what() << "\n";
    return 1;
  }
}
