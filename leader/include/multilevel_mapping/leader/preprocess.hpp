// The leader's first stage on each 3D LiDAR turn: drop invalid and far returns, crop to the
// region of interest and thin the cloud on a voxel grid. ROS-free and PCL-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <array>
#include <cstddef>

namespace mlm::leader {

/// Preprocessing settings; every length is in the LiDAR frame.
struct PreprocessConfig {
  double range_min_m = 0.4;   ///< closer returns are dropped (the robot itself) [m], >= 0
  double range_max_m = 50.0;  ///< farther returns are dropped [m], > range_min_m
  /// Region of interest, an axis-aligned box in the LiDAR frame [m]: kept when
  /// roi_min_m <= p <= roi_max_m on every axis; min < max on each axis. The z range reaches
  /// 5 m down so that a floor seen from a mezzanine (3.6 m below the sensor) stays in.
  std::array<double, 3> roi_min_m{-40.0, -40.0, -5.0};
  std::array<double, 3> roi_max_m{40.0, 40.0, 5.0};
  /// Edge of the cubic voxels [m], >= 0; one point per occupied voxel, the centroid of its
  /// points (as PCL's VoxelGrid). 0 keeps every point. The ROI must span at most 2^21 voxels
  /// per axis.
  double voxel_m = 0.1;
  /// Only the first max_points input points are used, >= 1; the rest count as over_limit.
  int max_points = 300000;
};

/// Reads keys range_min_m, range_max_m, roi_min_m, roi_max_m ([x, y, z] lists), voxel_m and
/// max_points (all optional). Throws InputError naming the key on an unknown key, a value
/// outside the ranges above, or a voxel grid too fine for the ROI.
void loadPreprocessConfig(ConfigReader& reader, PreprocessConfig& config);

/// What happened to the points of one cloud. input = over_limit + non_finite + out_of_range +
/// outside_roi + the points that went into the voxels.
struct PreprocessStats {
  std::size_t input = 0;         ///< points given
  std::size_t non_finite = 0;    ///< NaN or infinite coordinates
  std::size_t out_of_range = 0;  ///< range outside [range_min_m, range_max_m]
  std::size_t outside_roi = 0;   ///< in range but outside the ROI box
  std::size_t over_limit = 0;    ///< beyond max_points, not looked at
  std::size_t output = 0;        ///< points returned (occupied voxels)
};

/// The thinned cloud, in the LiDAR frame, and its stats.
struct PreprocessResult {
  Points points_in_lidar;  ///< voxel centroids, in the order their voxels were first hit [m]
  PreprocessStats stats;
};

/// Filters one cloud. Never throws on content: empty, all-NaN or oversized clouds give an
/// empty or cut result with the stats saying why. `config` must satisfy loadPreprocessConfig's
/// checks (unchecked values give unspecified output). Deterministic.
PreprocessResult preprocess(const Points& points_in_lidar, const PreprocessConfig& config);

}  // namespace mlm::leader
