// The follower's extended ICP (the paper's Eqs. 2-4, extended): scan-to-map registration with a
// point-to-line metric, a Cauchy kernel, the odometry increment as a prior, a covariance
// estimate, and a fall-back on odometry along directions the scan leaves unconstrained (a
// corridor). ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/follower/point_map.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <Eigen/Core>

#include <vector>

namespace mlm::follower {

/// A scan return in the robot's base frame, projected onto the horizontal plane.
struct ScanPoint {
  Vector2 position = Vector2::Zero();  ///< in base_link (gravity-aligned, yaw-free) [m]
  Vector2 normal = Vector2::Zero();    ///< unit, towards the sensor; zero where unknown
};

/// How scan returns become ScanPoints.
struct ScanPointsConfig {
  double max_range_m = 20.0;          ///< returns beyond this are dropped
  double normal_radius_m = 0.25;      ///< neighbours along the scan used for a normal
  int normal_half_window = 6;         ///< beams on each side searched for neighbours
  double max_line_thickness = 0.15;   ///< sqrt(minor/major eigenvalue) above this: no normal
  double voxel_size_m = 0.1;          ///< one matching point per voxel (0: every return)
};

/// The finite returns of `scan` in base_link, tilted by `attitude` and projected to the
/// horizontal, with normals from the neighbouring returns. `keep` (one entry per beam, or empty)
/// drops beams a filter rejected.
std::vector<ScanPoint> scanToPoints(const Scan& scan, const Pose3& T_base_lidar,
                                    const Attitude& attitude, const ScanPointsConfig& config,
                                    const std::vector<std::uint8_t>& keep = {});

/// One point per voxel of `voxel_size_m` (the one nearest the voxel centre), order kept.
std::vector<ScanPoint> voxelSubsample(const std::vector<ScanPoint>& points, double voxel_size_m);

struct ScanMatcherConfig {
  int max_iterations = 30;                 ///< per stage
  double coarse_correspondence_m = 0.5;    ///< stage 1: pairs farther apart are not used
  double fine_correspondence_m = 0.2;      ///< stage 2, from the stage-1 result
  double point_sigma_m = 0.015;            ///< std-dev of one point-to-line residual
  double cauchy_scale_m = 0.05;            ///< Cauchy kernel width, stage 2
  double coarse_cauchy_scale_m = 0.2;      ///< Cauchy kernel width, stage 1
  double max_normal_angle_deg = 45.0;      ///< scan and map normals further apart: no pair
  bool point_to_line = true;               ///< false: the paper's point-to-point metric
  /// Stage 1 also pairs with map points that have no normal (far, grazing returns), point to
  /// point; stage 2 never does.
  bool coarse_point_to_point = true;
  int min_correspondences = 20;            ///< fewer: the match fails, odometry is kept
  double convergence_step_m = 1e-4;        ///< stop when the step is below this ...
  double convergence_step_rad = 1e-5;      ///< ... and this
  /// A translation direction whose information from the scan is below this many ideal
  /// perpendicular constraints (eigenvalue * point_sigma^2) is degenerate: odometry holds it.
  double degeneracy_min_constraints = 15.0;
};

/// Reads the keys of ScanMatcherConfig / ScanPointsConfig.
void loadScanMatcherConfig(ConfigReader& reader, ScanMatcherConfig& config);
void loadScanPointsConfig(ConfigReader& reader, ScanPointsConfig& config);

enum class MatchStatus { kConverged, kMaxIterations, kTooFewCorrespondences };

struct MatchResult {
  Pose2 T_map_base = Pose2::Identity();  ///< the estimate; the prior when the match failed
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  ///< of (x, y, yaw) in map
  MatchStatus status = MatchStatus::kTooFewCorrespondences;
  int iterations = 0;                    ///< both stages together
  std::size_t correspondences = 0;       ///< in the last iteration
  double rms_m = 0.0;                    ///< of the residuals of the last iteration
  bool degenerate = false;               ///< some direction was held by the odometry
  Vector2 degenerate_direction_in_map = Vector2::Zero();  ///< unit, when degenerate
  double min_constraints = 0.0;          ///< smallest translation eigenvalue * sigma^2

  bool ok() const { return status != MatchStatus::kTooFewCorrespondences; }
};

/// Registers `points_in_base` to `map` starting from and anchored to the odometry prediction
/// `T_map_base_prior`, whose uncertainty is `prior_information` over (x, y, yaw) in the prior's
/// own base frame. Gauss-Newton with a Cauchy kernel, coarse then fine correspondences.
MatchResult matchScan(const std::vector<ScanPoint>& points_in_base, const PointMap2d& map,
                      const Pose2& T_map_base_prior, const Eigen::Matrix3d& prior_information,
                      const ScanMatcherConfig& config);

}  // namespace mlm::follower
