// A spinning multi-ring 3D LiDAR with the VLP-16's defaults: 16 rings over +-15 deg, 0.2 deg
// azimuth steps (28,800 beams per turn), returns only, fixed level on the robot. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

namespace mlm::sim {

/// The scanner and its noise. The LiDAR frame sits at (0, 0, mount_height_m) in base_link with
/// the same orientation; one scan is one full turn, taken at a single pose.
struct Lidar3dConfig {
  int rings = 16;                      ///< lasers, in [1, 65535]
  double vertical_min_deg = -15.0;     ///< elevation of ring 0, the lowest [deg]
  double vertical_max_deg = 15.0;      ///< elevation of ring rings - 1 [deg]
  double azimuth_increment_deg = 0.2;  ///< between columns, in (0, 360] [deg]
  /// Closer returns are dropped [m]; 0.4 m is the velodyne_pointcloud VLP16 launch default.
  double range_min_m = 0.4;
  double range_max_m = 100.0;          ///< no return at or beyond this [m]
  double range_noise_sigma_m = 0.02;   ///< gaussian range noise (datasheet: +-3 cm) [m]
  double dropout_probability = 0.01;   ///< chance that a beam gives no return
  double mount_height_m = 0.6;         ///< above base_link [m]
};

/// Reads keys rings, vertical_min_deg, vertical_max_deg, azimuth_increment_deg, range_min_m,
/// range_max_m, range_noise_sigma_m, dropout_probability, mount_height_m (all optional).
/// Throws InputError on an unknown key, rings outside [1, 65535], -90 <= vertical_min_deg <=
/// vertical_max_deg <= 90 violated, an azimuth increment outside (0, 360], 0 <= range_min_m <
/// range_max_m violated, a negative sigma or a dropout probability outside [0, 1].
void loadLidar3dConfig(ConfigReader& reader, Lidar3dConfig& config);

/// One turn as an unorganised cloud (the VLP-16 driver's organize_cloud = false): only beams
/// with a return, column by column (azimuth outer, ring inner). All vectors have one entry per
/// point.
struct Scan3d {
  double stamp_s = 0.0;                         ///< sim time of the turn [s]
  std::vector<Eigen::Vector3f> points_in_lidar;  ///< measured points in the LiDAR frame [m]
  /// 255 * reflectivity of the hit material * |cos(angle between beam and surface normal)|,
  /// in [0, 255].
  std::vector<float> intensity;
  std::vector<std::uint16_t> ring;      ///< 0 (lowest) to rings - 1, as the driver's `ring`
  std::vector<SurfaceClass> surface;    ///< for evaluation only: what each point hit
};

/// Number of columns of a turn: floor(360 / azimuth_increment_deg), at least 1.
int lidar3dColumns(const Lidar3dConfig& config);

/// Casts every beam from T_world_base * (0, 0, mount_height_m): column k at azimuth
/// k * azimuth_increment_deg counter-clockwise from the LiDAR's x axis, ring r at elevation
/// vertical_min + r * (vertical_max - vertical_min) / (rings - 1). A beam gives no point when it
/// hits nothing within range_max_m, drops out, or measures (with noise) outside
/// [range_min_m, range_max_m). Draws 2 random numbers per beam whatever the outcome, so a seed
/// gives the same stream of draws in every geometry. `materials` must hold every material
/// index of caster.triangles() (std::out_of_range otherwise).
Scan3d simulateScan3d(const RayCaster& caster, const Pose3& T_world_base,
                      const Lidar3dConfig& config, const std::vector<Material>& materials,
                      double stamp_s, std::mt19937_64& rng);

}  // namespace mlm::sim
