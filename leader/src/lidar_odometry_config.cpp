#include "multilevel_mapping/leader/lidar_odometry.hpp"

namespace mlm::leader {
namespace {

void requirePositive(const ConfigReader& reader, const char* key, double value) {
  if (!(value > 0.0)) reader.fail(key, "must be positive");
}

void requireNonNegative(const ConfigReader& reader, const char* key, double value) {
  if (!(value >= 0.0)) reader.fail(key, "must not be negative");
}

void requireFraction(const ConfigReader& reader, const char* key, double value) {
  if (!(value >= 0.0 && value <= 1.0)) reader.fail(key, "must be in [0, 1]");
}

}  // namespace

void loadIcpConfig(ConfigReader& reader, IcpConfig& config) {
  reader.get("max_iterations", config.max_iterations);
  reader.get("max_correspondence_m", config.max_correspondence_m);
  reader.get("fine_correspondence_m", config.fine_correspondence_m);
  reader.get("kernel_scale_m", config.kernel_scale_m);
  reader.get("coarse_kernel_scale_m", config.coarse_kernel_scale_m);
  reader.get("point_sigma_m", config.point_sigma_m);
  reader.get("convergence_m", config.convergence_m);
  reader.get("convergence_rad", config.convergence_rad);
  reader.get("inlier_kernel_scales", config.inlier_kernel_scales);
  reader.get("min_matches", config.min_matches);
  reader.get("min_inlier_fraction", config.min_inlier_fraction);
  reader.get("max_correction_m", config.max_correction_m);
  reader.get("max_correction_rad", config.max_correction_rad);
  reader.get("degeneracy_min_constraints", config.degeneracy_min_constraints);
  reader.rejectUnknownKeys();
  if (config.max_iterations < 1) reader.fail("max_iterations", "must be >= 1");
  requirePositive(reader, "max_correspondence_m", config.max_correspondence_m);
  requirePositive(reader, "fine_correspondence_m", config.fine_correspondence_m);
  requirePositive(reader, "kernel_scale_m", config.kernel_scale_m);
  requireNonNegative(reader, "coarse_kernel_scale_m", config.coarse_kernel_scale_m);
  requirePositive(reader, "point_sigma_m", config.point_sigma_m);
  requirePositive(reader, "convergence_m", config.convergence_m);
  requirePositive(reader, "convergence_rad", config.convergence_rad);
  requirePositive(reader, "inlier_kernel_scales", config.inlier_kernel_scales);
  if (config.min_matches < 6) reader.fail("min_matches", "must be >= 6");
  requireFraction(reader, "min_inlier_fraction", config.min_inlier_fraction);
  requirePositive(reader, "max_correction_m", config.max_correction_m);
  requirePositive(reader, "max_correction_rad", config.max_correction_rad);
  requireNonNegative(reader, "degeneracy_min_constraints", config.degeneracy_min_constraints);
}

void loadLoopClosureConfig(ConfigReader& reader, LoopClosureConfig& config) {
  reader.get("enabled", config.enabled);
  reader.get("search_radius_m", config.search_radius_m);
  reader.get("min_travel_m", config.min_travel_m);
  reader.get("min_travel_between_loops_m", config.min_travel_between_loops_m);
  reader.get("neighbour_keyframes", config.neighbour_keyframes);
  reader.get("min_inlier_fraction", config.min_inlier_fraction);
  reader.get("max_rms_m", config.max_rms_m);
  reader.get("loop_sigma_m", config.loop_sigma_m);
  reader.get("loop_sigma_rad", config.loop_sigma_rad);
  reader.get("odometry_sigma_m", config.odometry_sigma_m);
  reader.get("odometry_sigma_rad", config.odometry_sigma_rad);
  reader.get("rebuild_map_m", config.rebuild_map_m);
  reader.rejectUnknownKeys();
  requirePositive(reader, "search_radius_m", config.search_radius_m);
  requireNonNegative(reader, "min_travel_m", config.min_travel_m);
  requireNonNegative(reader, "min_travel_between_loops_m", config.min_travel_between_loops_m);
  if (config.neighbour_keyframes < 0) reader.fail("neighbour_keyframes", "must be >= 0");
  requireFraction(reader, "min_inlier_fraction", config.min_inlier_fraction);
  requirePositive(reader, "max_rms_m", config.max_rms_m);
  requirePositive(reader, "loop_sigma_m", config.loop_sigma_m);
  requirePositive(reader, "loop_sigma_rad", config.loop_sigma_rad);
  requirePositive(reader, "odometry_sigma_m", config.odometry_sigma_m);
  requirePositive(reader, "odometry_sigma_rad", config.odometry_sigma_rad);
  requireNonNegative(reader, "rebuild_map_m", config.rebuild_map_m);
}

void loadLidarOdometryConfig(ConfigReader& reader, LidarOdometryConfig& config) {
  reader.getArray("lidar_xyz_in_base_m", config.lidar_xyz_in_base_m);
  reader.getArray("lidar_rpy_in_base_rad", config.lidar_rpy_in_base_rad);
  reader.get("min_range_m", config.min_range_m);
  reader.get("max_range_m", config.max_range_m);
  reader.get("registration_voxel_m", config.registration_voxel_m);
  reader.get("min_points", config.min_points);
  reader.get("map_max_range_m", config.map_max_range_m);
  reader.get("seed_sigma_m", config.seed_sigma_m);
  reader.get("seed_yaw_sigma_rad", config.seed_yaw_sigma_rad);
  reader.get("imu_tilt_sigma_rad", config.imu_tilt_sigma_rad);
  reader.get("no_imu_tilt_sigma_rad", config.no_imu_tilt_sigma_rad);
  reader.get("keyframe_gravity_gain", config.keyframe_gravity_gain);
  reader.get("keyframe_distance_m", config.keyframe_distance_m);
  reader.get("keyframe_angle_rad", config.keyframe_angle_rad);
  reader.getSection("icp", config.icp, loadIcpConfig);
  reader.getSection("local_map", config.local_map, loadLocalMapConfig);
  reader.getSection("loop_closure", config.loop_closure, loadLoopClosureConfig);
  reader.getSection("pose_graph", config.pose_graph, loadPoseGraph3dConfig);
  reader.rejectUnknownKeys();
  requireNonNegative(reader, "min_range_m", config.min_range_m);
  if (!(config.max_range_m > config.min_range_m)) {
    reader.fail("max_range_m", "must be greater than min_range_m");
  }
  requireNonNegative(reader, "registration_voxel_m", config.registration_voxel_m);
  if (config.min_points < 1) reader.fail("min_points", "must be >= 1");
  requirePositive(reader, "map_max_range_m", config.map_max_range_m);
  requirePositive(reader, "seed_sigma_m", config.seed_sigma_m);
  requirePositive(reader, "seed_yaw_sigma_rad", config.seed_yaw_sigma_rad);
  requirePositive(reader, "imu_tilt_sigma_rad", config.imu_tilt_sigma_rad);
  requirePositive(reader, "no_imu_tilt_sigma_rad", config.no_imu_tilt_sigma_rad);
  requireFraction(reader, "keyframe_gravity_gain", config.keyframe_gravity_gain);
  requirePositive(reader, "keyframe_distance_m", config.keyframe_distance_m);
  requirePositive(reader, "keyframe_angle_rad", config.keyframe_angle_rad);
}

ImuTilt tiltOf(const Quaternion& q_world_base) {
  Pose3 pose = Pose3::Identity();
  pose.linear() = q_world_base.normalized().toRotationMatrix();
  const Vector3 rpy = rollPitchYawOf(pose);
  return {rpy.x(), rpy.y()};
}

const char* odometryStatusName(OdometryStatus status) {
  switch (status) {
    case OdometryStatus::kFirstScan:
      return "first_scan";
    case OdometryStatus::kRegistered:
      return "registered";
    case OdometryStatus::kTooFewPoints:
      return "too_few_points";
    case OdometryStatus::kTooFewMatches:
      return "too_few_matches";
    case OdometryStatus::kDiverged:
      return "diverged";
  }
  return "unknown";
}

}  // namespace mlm::leader
