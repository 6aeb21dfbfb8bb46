// A planar scanning LiDAR fixed level on the robot: its beams lie in the robot's own x-y plane,
// so on a ramp the tilted beam plane hits the floor as it does on a real robot. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"

#include <cmath>
#include <random>
#include <vector>

namespace mlm::sim {

/// The scanner and its noise. The LiDAR frame sits at (0, 0, mount_height_m) in base_link with
/// the same orientation.
struct Lidar2dConfig {
  double angle_min_rad = -M_PI;                    ///< angle of beam 0 in the LiDAR frame [rad]
  double angle_increment_rad = 0.5 * M_PI / 180.0;  ///< between beams, > 0 [rad]
  int beams = 720;                                 ///< number of beams, > 0
  double range_min_m = 0.1;                        ///< closer returns read -infinity [m]
  double range_max_m = 30.0;                       ///< no return within this reads +infinity [m]
  double range_noise_sigma_m = 0.01;               ///< gaussian range noise [m]
  double dropout_probability = 0.0;                ///< chance that a beam gives no return
  double mount_height_m = 0.3;                     ///< above base_link [m]
};

/// Reads keys angle_min_rad or angle_min_deg, angle_increment_rad or angle_increment_deg,
/// beams, range_min_m, range_max_m, range_noise_sigma_m, dropout_probability, mount_height_m
/// (all optional). Throws InputError on an unknown key, both units of one angle, beams <= 0,
/// angle_increment <= 0, beams * angle_increment > 360 deg, 0 <= range_min_m < range_max_m
/// violated, a negative sigma or a dropout probability outside [0, 1].
void loadLidar2dConfig(ConfigReader& reader, Lidar2dConfig& config);

/// One sweep, as in sensor_msgs/LaserScan (REP 117 for the infinities).
struct Scan2d {
  double stamp_s = 0.0;              ///< sim time of the sweep [s]
  double angle_min_rad = 0.0;        ///< angle of ranges_m[0] [rad]
  double angle_increment_rad = 0.0;  ///< [rad]
  double range_min_m = 0.0;          ///< [m]
  double range_max_m = 0.0;          ///< [m]
  /// Measured ranges [m]: +infinity for no return (nothing within range_max_m, or a dropout),
  /// -infinity for a return closer than range_min_m.
  std::vector<float> ranges_m;
  /// For evaluation only: what each beam hit; meaningful only where ranges_m is finite (kWall
  /// elsewhere).
  std::vector<SurfaceClass> surfaces;
};

/// Casts every beam from the LiDAR at T_world_base * (0, 0, mount_height_m) along the robot's
/// own x-y plane. Draws 2 random numbers per beam whatever the outcome, so the stream of
/// draws does not depend on the geometry.
Scan2d simulateScan(const RayCaster& caster, const Pose3& T_world_base,
                    const Lidar2dConfig& config, double stamp_s, std::mt19937_64& rng);

}  // namespace mlm::sim
