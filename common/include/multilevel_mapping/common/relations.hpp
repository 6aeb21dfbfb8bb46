// The relation-based SLAM error of Kuemmerle et al. 2009 ("On measuring the accuracy of SLAM
// algorithms"): ground-truth relative poses between pairs of scans, compared with the same
// relative poses of an estimated trajectory. Frame-free: no alignment is needed. ROS-free.
#pragma once

#include "multilevel_mapping/common/trajectory.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace mlm {

/// One line of a `.relations` file: the pose of the scan at `stamp2_s` in the frame of the scan
/// at `stamp1_s`.
struct Relation {
  double stamp1_s = 0.0;                  ///< [s] stamp of the first scan
  double stamp2_s = 0.0;                  ///< [s] stamp of the second scan
  Pose3 T_scan1_scan2 = Pose3::Identity();  ///< [m] from x y z and roll pitch yaw [rad]
};

/// Reads "t1 t2 x y z roll pitch yaw" lines (blank lines and lines starting with '#' skipped).
/// Throws InputError "<path>: line <n>: <problem>" on a line without exactly 8 fields or with a
/// field that is not a finite number, and "<path>: ..." when the file cannot be read.
std::vector<Relation> readRelations(const std::string& path);

/// How relation stamps find the poses of a trajectory.
struct RelationMatching {
  /// [s] a relation stamp takes the pose nearest in time within this. The default asks for the
  /// same stamp up to the microseconds the logs print: Intel relation stamps lie 0.8-5 ms from
  /// other scans of the GMapping log, and pairing them gives wrong errors.
  double max_dt_s = 1e-5;
  /// [s] added to the trajectory's stamps to reach the clock of the relation file (a log in
  /// relative time: the start time of the original log).
  double stamp_offset_s = 0.0;
};

/// Mean and sample standard deviation (n - 1 in the denominator; 0 for one sample).
struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
};

/// The error of a trajectory over the relations whose two stamps both match a pose.
struct RelationScore {
  std::size_t scored = 0;   ///< relations with both stamps on the trajectory
  std::size_t skipped = 0;  ///< relations with a stamp that matches no pose
  /// Per scored relation, in file order: E = (x_t1^-1 x_t2) d^-1 with x the trajectory's poses
  /// and d the relation; |translation(E)| [m] and |rotation angle(E)| [deg].
  std::vector<double> translation_errors_m;
  std::vector<double> rotation_errors_deg;
  std::optional<MeanStd> translation_m;  ///< [m] nullopt when nothing was scored
  std::optional<MeanStd> rotation_deg;   ///< [deg] nullopt when nothing was scored
};

/// Scores `trajectory` (the poses of the scans, in any fixed frame) on `relations`. Throws
/// std::invalid_argument when the trajectory's stamps decrease or max_dt_s < 0.
RelationScore scoreRelations(const std::vector<Relation>& relations, const Trajectory& trajectory,
                             const RelationMatching& matching = {});

}  // namespace mlm
