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

/// Median and 99th percentile of samples, in the samples' unit.
struct SummaryStats {
  double median = 0.0;     ///< middle value, or the mean of the two middle values
  double p99 = 0.0;        ///< nearest-rank 99th percentile: sorted[ceil(0.99 n) - 1]
  std::size_t count = 0;   ///< number of samples
};

/// Statistics of `samples`; nullopt when there are none. Throws std::invalid_argument on NaN.
std::optional<SummaryStats> summarize(std::vector<double> samples);

}  // namespace mlm
