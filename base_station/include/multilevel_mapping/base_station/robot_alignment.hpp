// Unknown-start merging: aligning one robot's start-level grid against the merged map of the
// robots already placed in `map`, and the bookkeeping of those tries. ROS-free.
#pragma once

#include "multilevel_mapping/base_station/json_writer.hpp"
#include "multilevel_mapping/base_station/map_alignment.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mlm::base_station {

/// One level of the merged map.
struct MergedLevel {
  double height_m = 0.0;  ///< floor height in `map`
  OccupancyGrid grid;     ///< axis-aligned, in `map`
};

/// What the base station knows of one robot's alignment against the merged map (one per robot
/// for which `alignMaps` was tried).
struct MergeStatus {
  std::string robot;
  bool merged = false;       ///< unknown start: the robot is placed in `map` by the alignment;
                             ///< known start (verification): the alignment was accepted (the
                             ///< robot is merged by its known pose either way)
  bool known_start = false;  ///< the start pose was given (setRobotPose): this was a check
  double acceptance_index = 0.0;  ///< w of the best transform found
  int hypotheses = 0;             ///< candidates alignMaps ranked
  std::string reason;             ///< why not merged; empty when merged
  std::optional<double> rotation_error_deg;       ///< known start, accepted: |yaw error| [deg]
  std::optional<double> translation_error_cells;  ///< known start, accepted: shift of the robot
                                                  ///< grid's centre [cells of the merged grid]
  LevelId level = 0;  ///< merged level of the best result (0 when no level could be tried)
};

/// The best of the alignments of a robot grid against the merged levels.
struct LevelAlignment {
  LevelId level = 0;       ///< merged level that gave `alignment`
  double height_m = 0.0;   ///< that level's floor height in `map` [m]
  MapAlignment alignment;  ///< T_a_b: the robot's map frame in `map`
};

/// Runs `alignMaps(merged level grid, robot_grid)` against every non-empty merged level. Returns
/// the accepted result with the highest acceptance index; when none is accepted, the rejected
/// one with the highest index. Bad input (no merged level, a resolution other than
/// `merged_resolution_m`, an empty robot grid) gives merged = false with the reason; never
/// throws on data. Cost: one alignMaps per merged level (up to ~0.5 s per 1000 x 1000 pair).
LevelAlignment alignToMergedLevels(const std::map<LevelId, MergedLevel>& merged,
                                   const OccupancyGrid& robot_grid, double merged_resolution_m,
                                   const MapAlignmentConfig& config);

/// T_map_robotmap from an accepted alignment: x, y, yaw of T_a_b, and z such that the robot
/// grid's level height lands on the merged level's (z = level height - grid level height).
Pose3 robotMapInMap(const LevelAlignment& aligned, const OccupancyGrid& robot_grid);

/// Error of an alignment against a known T_map_robotmap.
struct StartPoseError {
  double rotation_deg = 0.0;       ///< |yaw(T_known^-1 T_aligned)| [deg]
  double translation_cells = 0.0;  ///< distance between where the two put the centre of the
                                   ///< robot grid [cells of `resolution_m`]
};
StartPoseError startPoseError(const Pose2& T_map_robotmap_aligned,
                              const Pose2& T_map_robotmap_known, const OccupancyGrid& robot_grid,
                              double resolution_m);

/// The alignment tries of one robot.
struct RobotAlignment {
  double last_try_s = 0.0;            ///< time of the last try (the caller's clock) [s]
  std::uint64_t grid_version = 0;     ///< version of the start-level grid at the last try
  bool known_start = false;           ///< tried to verify a known start pose
  LevelAlignment best;                ///< result of the last try
  std::optional<StartPoseError> error;  ///< known start and accepted: error against it
};

/// Whether a robot is due another try at `now_s`: never tried, or not yet accepted, its grid
/// changed since (`grid_version`) and at least `retry_period_s` passed. Accepted ones are final.
bool alignmentDue(const std::optional<RobotAlignment>& previous, double now_s,
                  std::uint64_t grid_version, double retry_period_s);

MergeStatus toMergeStatus(const std::string& robot, const RobotAlignment& alignment);

/// Writes the report's `merge` object: `pairs`, `merged` and `robots.<name>` with
/// `acceptance_index`, `hypotheses`, `known_start`, `merged`, the errors when measured and the
/// reason when not merged. Writes nothing when `statuses` is empty.
void writeMergeReport(JsonWriter& json, const std::vector<MergeStatus>& statuses);

}  // namespace mlm::base_station
