// Sections of report.json that are computed from the trajectories of a run: the localization
// events (global localization and kidnap recovery times) and the paper's Tables 1-4. ROS-free.
#pragma once

#include "multilevel_mapping/base_station/json_writer.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/trajectory.hpp"

#include <map>
#include <string>
#include <vector>

namespace mlm::base_station {

/// What a run recorded of one robot, all in the map frame.
struct RobotRunTrajectories {
  Trajectory estimate;      ///< the robot's own estimate (its SLAM), in map
  Trajectory ground_truth;  ///< the simulator's ground truth
  Trajectory localization;  ///< the base station's Monte Carlo estimate
  /// Sim times at which the base station spread the robot's particles over the map (a global
  /// localization: at the start without a start pose, or on the service) [s].
  std::vector<double> global_localizations_s;
  bool leader = false;      ///< the paper's leader (3D LiDAR); every other robot is a follower
};

/// A ground-truth step longer than this in x-y is a kidnap, not driving: robots drive at most
/// 0.5 m/s and the ground truth comes at 10 Hz (0.05 m per sample) [m].
constexpr double kKidnapStepM = 1.0;

/// report.json's `localization`, written only when the run had a global localization or a
/// kidnap (a ground-truth jump, trajectoryJumps with kKidnapStepM):
/// `found_within {position_m, yaw_rad, hold_s}`; `events[]` of `{robot, kind ("global" or
/// "kidnap"), at_s, found_after_s}`, each event's window ending at the robot's next event;
/// `global_converge_s` and `kidnap_recover_s`, the longest found_after_s of their kind. A robot
/// not found within its window has found_after_s null, and makes its kind's figure null too.
/// `tracking.<robot> {ate_rmse_m {x, y}, samples}`: the localization's ATE outside the times
/// it was finding the robot (each event to the end of the hold that found it).
void writeLocalizationEvents(JsonWriter& json,
                             const std::map<std::string, RobotRunTrajectories>& robots,
                             const FoundTolerance& tolerance, double max_dt_s);

/// report.json's `paper_tables`, the layout of the paper's Tables 1-4 with the paper's figures
/// beside ours under `paper` (ATE RMSE [m], time [min]):
/// - `table1_scan_registration_rmse_m`: each robot's own estimate, x y z, per robot name;
/// - `table2_leader_localization`, `table3_follower_localization`: the base station's
///   localization of the leader (x y z) and of the follower (x y), with `time_min`, the span of
///   the robot's ground truth; when a run has several robots of a role, the first by name;
/// - `table4_multi_robot`: x y over every localized robot's poses together, `time_min` the sum.
/// A table whose robots the run does not have (or did not localize) is left out.
void writePaperTables(JsonWriter& json, const std::map<std::string, RobotRunTrajectories>& robots,
                      double max_dt_s);

}  // namespace mlm::base_station
