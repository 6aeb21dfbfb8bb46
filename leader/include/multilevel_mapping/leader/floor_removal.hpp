// Floor and ramp removal for the leader's 3D LiDAR: finds the ground-like planes of one turn
// (the floor under the robot, ramps, the floors of other levels in view) and labels the points
// on them. ROS-free; PCL stays inside floor_removal.cpp.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mlm::leader {

/// Floor removal settings. Points are in the gravity frame: z up, origin at the LiDAR.
///
/// Fit: the points are binned in x-y cells of cell_m. A cell is a candidate when no point up to
/// probe_height_m above its lowest point rises more than a steepest ramp could within the cell
/// (walls and boxes do), and its lowest point lies below max_candidate_z_m, or, within
/// near_radius_m of the LiDAR, below the height a steepest ramp reaches from the floor
/// mount_height_m below it. RANSAC finds the first plane among all candidates, each further
/// one within the largest group of remaining candidates linked through link_m cells.
///
/// Labels: a point is ground when it lies within ground_distance_m of a plane, in that plane's
/// footprint; a point farther off than the floor's own range noise (near_distance_m +
/// noise_sigmas * range_noise_m * |cos(beam, normal)|) only if no point lies structure_rise_m
/// to probe_height_m above it within structure_radius_m in x-y (a wall's or a box's foot).
/// Never a point with another structure_rise_m to probe_height_m right below it, within
/// structure_radius_m in x-y: a floor hides what is under it, so that is a wall's face.
struct FloorRemovalConfig {
  int max_planes = 4;                ///< ground planes at most, in [1, 8]
  double max_slope_deg = 20.0;       ///< steepest ramp [deg], in [0, 60]
  double slope_margin_deg = 5.0;     ///< added to max_slope_deg for IMU error [deg], >= 0
  double cell_m = 0.2;               ///< candidate and footprint cell [m], > 0
  double probe_height_m = 2.0;       ///< rises count up to this height above a point [m], >= 0
  double max_candidate_z_m = 0.0;    ///< candidates lie lower (LiDAR at 0) [m], finite
  double near_radius_m = 6.0;        ///< where ramps may rise above that [m], >= 0
  double mount_height_m = 0.6;       ///< the LiDAR above the robot's floor [m], >= 0
  double fit_distance_m = 0.03;      ///< RANSAC inlier distance [m], > 0
  int max_iterations = 200;          ///< RANSAC iterations per plane, >= 1
  int min_plane_cells = 12;          ///< candidate inliers a plane needs, >= 3
  double link_m = 1.6;               ///< cell linking candidates into groups [m], > 0
  double min_clearance_m = 0.05;     ///< the LiDAR lies this far above a plane at least [m], >= 0
  double ground_distance_m = 0.05;   ///< [m], > 0
  int footprint_margin_cells = 1;    ///< the footprint grows by this many cells, in [0, 8]
  double near_distance_m = 0.001;    ///< [m], >= 0
  double range_noise_m = 0.02;       ///< 1-sigma range noise of the LiDAR [m], >= 0
  double noise_sigmas = 2.0;         ///< >= 0
  double structure_radius_m = 0.06;  ///< [m], > 0
  double structure_rise_m = 0.1;     ///< [m], > 0
};

/// Reads every key of FloorRemovalConfig by its field name (all optional). Throws InputError
/// naming the key on an unknown key or a value outside the ranges above.
void loadFloorRemovalConfig(ConfigReader& reader, FloorRemovalConfig& config);

/// One ground-like plane, in the gravity frame: normal . p + offset_m = 0.
struct GroundPlane {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  ///< unit, pointing up (z > 0)
  float offset_m = 0.0f;    ///< height of the LiDAR above the plane [m], > 0
  float tilt_deg = 0.0f;    ///< angle between the normal and gravity's up [deg]
  std::size_t inliers = 0;  ///< points labelled with this plane by removeFloor
  /// x-y cells (cell = floor(p / cell_m)) whose lowest point lies within fit_distance_m of
  /// this plane and closest to it, grown by footprint_margin_cells: the plane holds there
  /// only, so that it cuts no wall or box far away.
  std::vector<CellIndex> footprint;
};

/// Planes and labels of one cloud.
struct FloorRemovalResult {
  std::vector<std::uint8_t> ground;  ///< per input point: 0 not ground, k + 1 on planes[k]
  std::vector<GroundPlane> planes;   ///< in the order found: the dominant one first
  std::size_t ground_points = 0;     ///< non-zero entries of `ground`
};

/// Lidar points rotated into the gravity frame by R_gravity_lidar (see gravityAlignment).
Points toGravity(const Points& points_in_lidar, const Eigen::Matrix3f& R_gravity_lidar);

/// Finds up to max_planes ground planes in a (preprocessed) cloud and labels its points.
/// Deterministic (RANSAC with PCL's fixed seed). Empty or all-NaN input gives no planes and an
/// all-zero mask; non-finite points, and points 1e6 m or more away in x or y, are never ground
/// and take no part in the fit. `config` must pass the loader's checks.
/// Thread-safe. @warning Mutes PCL's console output (process-wide, restored afterwards) while
/// its RANSAC runs: a group of candidates that admits no plane is normal here, and PCL would
/// print an error for it.
FloorRemovalResult removeFloor(const Points& points_in_gravity, const FloorRemovalConfig& config);

/// Labels any cloud in the same gravity frame (such as the raw full-resolution turn) against
/// planes from removeFloor, by the same rule and with the same config.
std::vector<std::uint8_t> classify(const Points& points_in_gravity,
                                   const std::vector<GroundPlane>& planes,
                                   const FloorRemovalConfig& config);

/// Per point: 1 where `ground` labels it and something rises structure_rise_m to
/// probe_height_m right above it (within structure_radius_m in x-y), 0 elsewhere. Such a point
/// is a wall's face that lies on a plane's extension (a ramp's plane running into the wall
/// beside it) or a wall's foot: ground for the 2D features, but no walkable surface for the
/// 2.5D map. `ground` must have one entry per point.
std::vector<std::uint8_t> groundUnderStructure(const Points& points_in_gravity,
                                               const std::vector<std::uint8_t>& ground,
                                               const FloorRemovalConfig& config);

}  // namespace mlm::leader
