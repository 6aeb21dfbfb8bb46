// The base station's core: collects what each robot sends, merges the grids per level (robots
// with a known start pose, and robots without one once their map aligns with the merged map),
// and exports a run (maps, trajectories, report.json). ROS-free.
#pragma once

#include "multilevel_mapping/base_station/level_registry.hpp"
#include "multilevel_mapping/base_station/map_alignment.hpp"
#include "multilevel_mapping/base_station/robot_alignment.hpp"
#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/store_forward.hpp"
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
  /// A level whose merged grid would be larger (a grid placed far from the others) keeps its
  /// previous merge, with a warning (200 M cells: 800 MB of floats, 700 m x 700 m at 0.05 m).
  std::size_t max_merged_cells = 200'000'000;
  bool align_unknown_starts = true;  ///< place robots without a start pose by aligning their
                                     ///< start-level grid with the merged map
  bool verify_known_starts = false;  ///< with align_unknown_starts, also align robots with a
                                     ///< known start and record the error against it (eval)
  double align_retry_period_s = 10.0;  ///< a rejected robot is tried again at most this often,
                                       ///< on the caller's clock (sim time) [s]
  MapAlignmentConfig alignment;        ///< settings of alignMaps (section `alignment`)
};

/// Reads the keys of BaseStationConfig (`alignment` as a nested section, whose unknown keys are
/// rejected there); unknown keys of this level are rejected by the caller, which may add its own.
void loadBaseStationConfig(ConfigReader& reader, BaseStationConfig& config);

/// What the exported report states besides what the base station measured itself.
struct RunInfo {
  std::string world;                 ///< world name ("" when unknown: the key is left out)
  std::optional<std::uint32_t> seed;  ///< the simulator's seed, when known
  std::optional<double> sim_time_s;   ///< sim time at the end of the run
  double wall_time_s = 0.0;          ///< wall time the base station ran
  /// CPU time the base station's process used (all its threads, all its restarts) [s]; with
  /// sim_time_s it goes into the report as base_station_cpu. < 0: not measured, left out.
  double cpu_time_s = -1.0;
  /// Robots in the paper's leader role (3D LiDAR), for the report's paper_tables; every other
  /// robot is a follower there.
  std::vector<std::string> leaders;
};

class BaseStation {
 public:
  explicit BaseStation(BaseStationConfig config);

  /// Known start pose: where the robot's own map frame lies in `map`. Replaces a pose found by
  /// alignment and drops the robot's alignment status (a check may run again, see
  /// verify_known_starts).
  void setRobotPose(const std::string& robot, const Pose3& T_map_robotmap);
  /// T_map_robotmap of a robot: the known start pose, or the one found by alignUnknownRobots;
  /// nullopt while neither exists.
  std::optional<Pose3> robotPose(const std::string& robot) const;
  /// The merged level of a floor at `height_in_map_m` (levels are matched by height within
  /// level_tolerance_m), registering a new one when no level is that near: the id its grids
  /// will be merged under.
  LevelId levelAt(double height_in_map_m) { return levels_.levelAt(height_in_map_m); }
  /// The merged levels known so far (ids 0..size-1 and their floor heights).
  const LevelRegistry& levels() const { return levels_; }
  /// A robot's latest grid of one of its levels, in its own map frame. Robot level 0 is the level
  /// it starts on: the one aligned when the start pose is unknown.
  void updateGrid(const std::string& robot, LevelId robot_level, OccupancyGrid grid);
  /// A pose estimate of the robot in its own map frame; kept in stamp order (a late one is
  /// put in its place). One of a stamp already held (a robot that queued it again, as after a
  /// restart without its link bookkeeping) is dropped: returns whether it was taken.
  bool addEstimate(const std::string& robot, double stamp_s, const Pose3& T_robotmap_base);
  void addGroundTruth(const std::string& robot, double stamp_s, const Pose3& T_map_base);
  /// The base station's own Monte Carlo estimate of the robot in `map`.
  void addLocalization(const std::string& robot, double stamp_s, const Pose3& T_map_base);
  /// The robot's particles were spread over the whole map at this sim time (a global
  /// localization); the report measures how long the localization took to find the robot.
  void addGlobalLocalization(const std::string& robot, double stamp_s);
  void addTimings(const std::string& module, const std::vector<double>& samples_ms);
  void addBytesReceived(const std::string& robot, std::uint64_t bytes);
  /// What one robot's store-and-forward link carried (report.json's `link.<robot>`).
  void setLinkFigures(const std::string& robot, const link::LinkFigures& figures);

  /// The merged map per global level: robots with a known or an aligned start pose; the others
  /// are left out. Runs no alignment. A level too large to merge (max_merged_cells) keeps its
  /// previous merge, and a warning is queued for takeWarnings().
  std::map<LevelId, MergedLevel> mergeLevels();
  /// The warnings queued since the last call, for the node's log.
  std::vector<std::string> takeWarnings();

  /// Aligns the robot-level 0 grid of each robot without a start pose against every level of
  /// the merged map of the robots placed in `map` (alignMaps; up to ~0.5 s per 1000 x 1000
  /// pair). An accepted alignment sets the robot's T_map_robotmap and is final: it is never
  /// re-run. A rejected one is kept as the robot's status, the robot stays out of the merge, and
  /// it is tried again only once `align_retry_period_s` passed since the last try and its level 0
  /// grid changed. With verify_known_starts, robots with a known start are aligned the same way
  /// against the others (not changing their pose) and the error is recorded. Nothing to align
  /// against (no other placed robot) is not a try. Does nothing unless align_unknown_starts.
  /// `now_s` is the caller's clock (sim time) [s].
  void alignUnknownRobots(double now_s);
  /// The status of every robot for which an alignment was tried, in robot-name order.
  std::vector<MergeStatus> mergeStatus() const;

  /// Writes into `output_dir` (created): map_level_<k>.{pgm,yaml}, trajectories/<robot>_
  /// {estimate,localization,ground_truth}.tum, report.json (with the sections of run_report.hpp)
  /// and the PNG figures
  /// figures/map_level_<k>.png (merged map with every trajectory), figures/<robot>_map_level_<k>
  /// .png (the robot's own grid) and figures/error_over_time.png. Throws InputError when it
  /// cannot write.
  void exportRun(const std::string& output_dir, const RunInfo& info);

  std::vector<std::string> robots() const;

  /// Writes everything gathered (levels, every robot's start pose, grids, alignment,
  /// trajectories, byte counts and link figures, the timings) for a checkpoint; not the config.
  void saveState(bytes::Writer& out) const;
  /// Replaces what was gathered with a state saveState wrote, bit for bit, for a station made
  /// with the same config. Throws InputError ("<where>: byte N: <problem>") on a truncated,
  /// corrupt or other-format state, and then changes nothing.
  void loadState(bytes::Reader& in);

 private:
  struct Robot {
    std::optional<Pose3> T_map_robotmap;
    bool start_known = false;                 // T_map_robotmap given, not aligned
    std::map<LevelId, OccupancyGrid> grids;   // robot-local level ids, robot map frame
    std::uint64_t start_grid_version = 0;     // updates of grids[0]
    std::optional<RobotAlignment> alignment;
    Trajectory estimate_in_robotmap;
    Trajectory ground_truth_in_map;
    Trajectory localization_in_map;
    std::vector<double> global_localizations_s;
    std::uint64_t bytes_received = 0;
    std::optional<link::LinkFigures> link;
  };
  Trajectory estimateInMap(const Robot& robot) const;
  /// Global level of a robot's level, registering it when new; nullopt without a start pose.
  std::optional<LevelId> globalLevel(const Robot& robot, const OccupancyGrid& grid);
  /// The merged map of the placed robots other than `excluded` ("" for none); with
  /// `known_only`, of those with a known start only.
  std::map<LevelId, MergedLevel> mergePlaced(const std::string& excluded, bool known_only);
  void alignRobot(const std::string& name, Robot& robot, double now_s);
  std::string reportJson(const RunInfo& info);
  void writeFigures(const std::string& folder, const std::map<LevelId, MergedLevel>& merged);

  BaseStationConfig config_;
  LevelRegistry levels_;
  std::map<std::string, Robot> robots_;
  std::map<std::string, std::vector<double>> timings_ms_;
  std::map<LevelId, MergedLevel> last_merged_;  // the last complete merge, per level
  std::vector<std::string> warnings_;
};

}  // namespace mlm::base_station
