// Trajectory error and timing statistics for the run report. ROS-free.
#pragma once

#include "multilevel_mapping/common/trajectory.hpp"

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

namespace mlm {

/// Pairs (estimate index, ground-truth index): for each estimate pose the ground-truth pose
/// nearest in time (the earlier one on a tie), kept when |dt| <= max_dt_s [s]. Each estimate
/// index appears at most once, in increasing order; a ground-truth index may appear more than
/// once. Both trajectories must be in non-decreasing time order and max_dt_s >= 0; throws
/// std::invalid_argument otherwise.
std::vector<std::pair<std::size_t, std::size_t>> associateByTime(const Trajectory& estimate,
                                                                 const Trajectory& ground_truth,
                                                                 double max_dt_s);

/// Absolute trajectory error: root mean square of the position differences.
struct AteResult {
  double x_m = 0.0;         ///< [m] sqrt(mean(dx^2))
  double y_m = 0.0;         ///< [m] sqrt(mean(dy^2))
  double z_m = 0.0;         ///< [m] sqrt(mean(dz^2))
  double xyz_m = 0.0;       ///< [m] sqrt(mean(dx^2 + dy^2 + dz^2))
  std::size_t samples = 0;  ///< associated pose pairs
};

/// ATE over the pairs of `associateByTime(estimate, ground_truth, max_dt_s)`; nullopt when no
/// pair associates. No alignment is applied: both trajectories must be in the same frame (the
/// estimates are in the map frame, which equals the world frame because start poses are known).
/// Throws as `associateByTime`.
std::optional<AteResult> computeAte(const Trajectory& estimate, const Trajectory& ground_truth,
                                    double max_dt_s = 0.02);

/// When a localization counts as having found the robot: within position_m in x-y and yaw_rad
/// in heading of the ground truth, and staying so for hold_s of sim time.
struct FoundTolerance {
  double position_m = 0.25;  ///< [m] x-y distance
  double yaw_rad = 0.25;     ///< [rad] heading difference
  double hold_s = 2.0;       ///< [s] it must stay within both for this long
};

/// Stamps of the ground-truth poses that lie more than max_step_m in x-y from the pose before:
/// the robot was moved by something other than its wheels (the simulator's kidnap). Throws
/// std::invalid_argument when the stamps decrease or max_step_m is not positive.
std::vector<double> trajectoryJumps(const Trajectory& ground_truth, double max_step_m);

/// Sim time from `from_s` until the estimate found the robot: the first estimate pose at or
/// after from_s (and before until_s) that is within `tolerance` of the ground truth associated
/// with it (|dt| <= max_dt_s), as is every associated estimate pose of the next hold_s, which
/// must lie before until_s (or before the end of the estimate: a run that ends within hold_s of
/// the pose counts its last poses). nullopt when no such pose exists. Throws as
/// `associateByTime`.
std::optional<double> timeToFind(const Trajectory& estimate, const Trajectory& ground_truth,
                                 double from_s, double until_s, const FoundTolerance& tolerance,
                                 double max_dt_s = 0.02);

/// Median and 99th percentile of samples, in the samples' unit.
struct SummaryStats {
  double median = 0.0;     ///< middle value, or the mean of the two middle values
  double p99 = 0.0;        ///< nearest-rank 99th percentile: sorted[ceil(0.99 n) - 1]
  std::size_t count = 0;   ///< number of samples
};

/// Statistics of `samples`; nullopt when there are none. Throws std::invalid_argument on NaN.
std::optional<SummaryStats> summarize(std::vector<double> samples);

}  // namespace mlm
