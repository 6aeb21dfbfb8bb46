// The base station's core: collects what each robot sends, merges the grids per level with known
// start poses, and exports a run (maps, trajectories, report.json). ROS-free.
#pragma once

#include "multilevel_mapping/base_station/level_registry.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/trajectory.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mlm::base_station {

struct BaseStationConfig {
  double resolution_m = 0.05;       ///< cell size of the merged grids
  double level_tolerance_m = 0.3;   ///< floors closer in height than this are one level
  double ate_max_dt_s = 0.02;       ///< estimate/ground-truth association window
  LogOddsModel log_odds;            ///< clamping of the fused log-odds
};

/// Reads the keys of BaseStationConfig; unknown keys are rejected by the caller, which may add
/// its own.
void loadBaseStationConfig(ConfigReader& reader, BaseStationConfig& config);

/// One level of the merged map.
struct MergedLevel {
  double height_m = 0.0;  ///< floor height in `map`
  OccupancyGrid grid;     ///< axis-aligned, in `map`
};

/// What the exported report states besides what the base station measured itself.
struct RunInfo {
  std::string world;                 ///< world name ("" when unknown: the key is left out)
  std::optional<std::uint32_t> seed;  ///< the simulator's seed, when known
  std::optional<double> sim_time_s;   ///< sim time at the end of the run
  double wall_time_s = 0.0;          ///< wall time the base station ran
};

class BaseStation {
 public:
  explicit BaseStation(BaseStationConfig config);

  /// Known start pose: where the robot's own map frame lies in `map`.
  void setRobotPose(const std::string& robot, const Pose3& T_map_robotmap);
  /// T_map_robotmap of a robot; nullopt before its start pose is known.
  std::optional<Pose3> robotPose(const std::string& robot) const;
  /// A robot's latest grid of one of its levels, in its own map frame.
  void updateGrid(const std::string& robot, LevelId robot_level, OccupancyGrid grid);
  /// A pose estimate of the robot in its own map frame.
  void addEstimate(const std::string& robot, double stamp_s, const Pose3& T_robotmap_base);
  void addGroundTruth(const std::string& robot, double stamp_s, const Pose3& T_map_base);
  /// The base station's own Monte Carlo estimate of the robot in `map`.
  void addLocalization(const std::string& robot, double stamp_s, const Pose3& T_map_base);
  void addTimings(const std::string& module, const std::vector<double>& samples_ms);
  void addBytesReceived(const std::string& robot, std::uint64_t bytes);

  /// The merged map per global level; robots without a start pose are left out.
  std::map<LevelId, MergedLevel> mergeLevels();

  /// Writes into `output_dir` (created): map_level_<k>.{pgm,yaml}, trajectories/<robot>_
  /// {estimate,localization,ground_truth}.tum, report.json and the PNG figures
  /// figures/map_level_<k>.png (merged map with every trajectory), figures/<robot>_map_level_<k>
  /// .png (the robot's own grid) and figures/error_over_time.png. Throws InputError when it
  /// cannot write.
  void exportRun(const std::string& output_dir, const RunInfo& info);

  std::vector<std::string> robots() const;

 private:
  struct Robot {
    std::optional<Pose3> T_map_robotmap;
    std::map<LevelId, OccupancyGrid> grids;   // robot-local level ids, robot map frame
    Trajectory estimate_in_robotmap;
    Trajectory ground_truth_in_map;
    Trajectory localization_in_map;
    std::uint64_t bytes_received = 0;
  };
  Trajectory estimateInMap(const Robot& robot) const;
  /// Global level of a robot's level, registering it when new; nullopt without a start pose.
  std::optional<LevelId> globalLevel(const Robot& robot, const OccupancyGrid& grid);
  std::string reportJson(const RunInfo& info);
  void writeFigures(const std::string& folder, const std::map<LevelId, MergedLevel>& merged);

  BaseStationConfig config_;
  LevelRegistry levels_;
  std::map<std::string, Robot> robots_;
  std::map<std::string, std::vector<double>> timings_ms_;
};

}  // namespace mlm::base_station
