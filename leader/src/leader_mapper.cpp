#include "multilevel_mapping/leader/leader_mapper.hpp"

#include <chrono>
#include <cmath>
#include <utility>

namespace mlm::leader {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// sim::SurfaceClass values, without the simulator's header: kFloor, kRamp, kWall, kObject.
constexpr std::uint8_t kFloorClass = 0;
constexpr std::uint8_t kRampClass = 1;

Pose3 mountOf(const LidarOdometryConfig& config) {
  const auto& t = config.lidar_xyz_in_base_m;
  const auto& r = config.lidar_rpy_in_base_rad;
  return makePose3(Vector3(t[0], t[1], t[2]), r[0], r[1], r[2]);
}

Points transformed(const Points& points, const Pose3& T) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  Points out;
  out.reserve(points.size());
  for (const Eigen::Vector3f& p : points) out.push_back(R * p + t);
  return out;
}

}  // namespace

void loadMotionFilterConfig(ConfigReader& reader, MotionFilterConfig& config) {
  reader.get("min_distance_m", config.min_distance_m);
  reader.get("min_angle_rad", config.min_angle_rad);
  reader.get("max_time_s", config.max_time_s);
  reader.rejectUnknownKeys();
  if (!(config.min_distance_m >= 0.0)) reader.fail("min_distance_m", "must not be negative");
  if (!(config.min_angle_rad >= 0.0)) reader.fail("min_angle_rad", "must not be negative");
  if (!(config.max_time_s >= 0.0)) reader.fail("max_time_s", "must not be negative");
}

void loadLeaderMapperConfig(ConfigReader& reader, LeaderMapperConfig& config) {
  reader.getSection("motion_filter", config.motion_filter, loadMotionFilterConfig);
  reader.getSection("preprocess", config.preprocess, loadPreprocessConfig);
  reader.getSection("odometry", config.odometry, loadLidarOdometryConfig);
  reader.getSection("floor_removal", config.floor, loadFloorRemovalConfig);
  reader.getSection("edge_features", config.features, loadEdgeFeatureConfig);
  reader.getSection("voxel_map", config.voxel_map, loadVoxelMapConfig);
  reader.getSection("surface_map", config.surface_map, loadSurfaceMapConfig);
  reader.getSection("grids", config.grids, loadLevelGridsConfig);
  reader.get("surface_headroom_m", config.surface_headroom_m);
  reader.rejectUnknownKeys();
  if (!(config.surface_headroom_m >= 0.0)) reader.fail("surface_headroom_m", "must not be negative");
}

void LeaderMapper::deriveLevels() {
  if (!(config_.surface_headroom_m > 0.0)) {
    surface_map_.deriveLevels();
    return;
  }
  const float voxel_m = static_cast<float>(config_.voxel_map.resolution_m);
  const auto headroom_m = static_cast<float>(config_.surface_headroom_m);
  surface_map_.deriveLevels([&](const SurfacePatch& patch) {
    for (float rise = 1.5f * voxel_m; rise <= headroom_m; rise += voxel_m) {
      const auto voxel = voxel_map_.voxelOf(
          Eigen::Vector3f(patch.mean_xy.x(), patch.mean_xy.y(), patch.height_m + rise));
      if (voxel && voxel_map_.isOccupied(*voxel)) return true;
    }
    return false;
  });
}

LeaderMapper::LeaderMapper(LeaderMapperConfig config)
    : config_(std::move(config)),
      T_base_lidar_(mountOf(config_.odometry)),
      odometry_(config_.odometry),
      voxel_map_(config_.voxel_map),
      surface_map_(config_.surface_map),
      grids_(config_.grids) {}

bool LeaderMapper::standingStill(const SyncedCloud& input) const {
  if (!last_moving_) return false;
  const MotionFilterConfig& filter = config_.motion_filter;
  const Pose2 step = last_moving_->T_odom_base.inverse() * input.T_odom_base;
  if (step.translation().norm() >= filter.min_distance_m) return false;
  if (std::abs(yawOf(step)) >= filter.min_angle_rad) return false;
  if (input.cloud.stamp_s - last_moving_->cloud.stamp_s >= filter.max_time_s) return false;
  if (input.attitude.has_value() != last_moving_->attitude.has_value()) return false;
  if (input.attitude &&
      (std::abs(input.attitude->roll_rad - last_moving_->attitude->roll_rad) >= filter.min_angle_rad ||
       std::abs(input.attitude->pitch_rad - last_moving_->attitude->pitch_rad) >= filter.min_angle_rad)) {
    return false;
  }
  return true;
}

LeaderScanResult LeaderMapper::processCloud(const SyncedCloud& input) {
  if (standingStill(input)) {
    // The pose and the maps stay; the pseudo-scan is the last moving turn's (same place).
    LeaderScanResult result = last_result_;
    result.stamp_s = input.cloud.stamp_s;
    result.stood_still = true;
    result.features.pseudo_scan.stamp_s = input.cloud.stamp_s;
    result.level.mapped = false;
    result.level.new_level = false;
    result.times_ms = {};
    return result;
  }
  last_moving_ = SyncedCloud{Cloud{input.cloud.stamp_s, {}, {}}, input.T_odom_base, input.attitude};
  last_result_ = processMovingCloud(input);
  return last_result_;
}

LeaderScanResult LeaderMapper::processMovingCloud(const SyncedCloud& input) {
  LeaderScanResult result;
  result.stamp_s = input.cloud.stamp_s;
  const Clock::time_point start = Clock::now();

  // 1. Preprocess: finite, in range, in the ROI, one point per voxel.
  const PreprocessResult voxelised = preprocess(input.cloud.points_in_lidar, config_.preprocess);
  result.preprocess = voxelised.stats;
  result.times_ms.preprocess = msSince(start);

  // 2. LiDAR odometry, seeded by the wheels and the IMU's roll and pitch.
  const Clock::time_point odometry_start = Clock::now();
  OdometryInput odometry_input;
  odometry_input.stamp_s = input.cloud.stamp_s;
  odometry_input.points_in_lidar = voxelised.points_in_lidar;
  odometry_input.T_wheel_base = input.T_odom_base;
  if (input.attitude) odometry_input.imu_tilt = ImuTilt{input.attitude->roll_rad, input.attitude->pitch_rad};
  result.odometry = odometry_.registerScan(odometry_input);
  result.T_map_base = result.odometry.T_odom_base;
  result.times_ms.odometry = msSince(odometry_start);
  mapVoxels(input, voxelised.points_in_lidar, result);
  return result;
}

LeaderScanResult LeaderMapper::mapAtPose(const SyncedCloud& input, const Pose3& T_map_base) {
  LeaderScanResult result;
  result.stamp_s = input.cloud.stamp_s;
  const Clock::time_point start = Clock::now();
  const PreprocessResult voxelised = preprocess(input.cloud.points_in_lidar, config_.preprocess);
  result.preprocess = voxelised.stats;
  result.times_ms.preprocess = msSince(start);
  result.T_map_base = T_map_base;
  mapVoxels(input, voxelised.points_in_lidar, result);
  return result;
}

void LeaderMapper::mapVoxels(const SyncedCloud& input, const Points& voxels_in_lidar,
                             LeaderScanResult& result) {
  if (voxels_in_lidar.empty()) return;

  // 3. Gravity alignment from the estimate (IMU-anchored roll and pitch), then floor and ramp
  //    planes fitted on the voxels and applied to every raw point.
  const Clock::time_point floor_start = Clock::now();
  const Pose3 T_map_lidar = result.T_map_base * T_base_lidar_;
  const Vector3 rpy = rollPitchYawOf(T_map_lidar);
  const Eigen::Matrix3f R_gravity_lidar = gravityAlignment(rpy.x(), rpy.y());
  const Points voxels_in_gravity = toGravity(voxels_in_lidar, R_gravity_lidar);
  const FloorRemovalResult floor = removeFloor(voxels_in_gravity, config_.floor);
  const Points raw_in_gravity = toGravity(input.cloud.points_in_lidar, R_gravity_lidar);
  const std::vector<std::uint8_t> ground = classify(raw_in_gravity, floor.planes, config_.floor);
  result.ground_planes = floor.planes.size();
  for (std::uint8_t g : ground) result.ground_points += g != 0;
  if (input.cloud.surface.size() == ground.size()) {
    for (std::size_t i = 0; i < ground.size(); ++i) {
      const std::uint8_t s = input.cloud.surface[i];
      if (s == kFloorClass || s == kRampClass) {
        ++floor_score_.ground_points;
        floor_score_.ground_removed += ground[i] != 0;
      } else {
        ++floor_score_.other_points;
        floor_score_.other_kept += ground[i] == 0;
      }
    }
  }
  result.times_ms.floor = msSince(floor_start);

  // 4. Edge features F_L:A and the pseudo-scan, from the raw points of the band.
  const Clock::time_point features_start = Clock::now();
  const double floor_z = -T_base_lidar_.translation().z();
  result.features = extractEdgeFeatures(raw_in_gravity, ground, floor_z, input.cloud.stamp_s,
                                        config_.features);
  result.times_ms.features = msSince(features_start);

  // 5. The 3D voxel map takes every voxel; the surface map the ground voxels (measured: the
  //    raw ground points gave a worse surface, 0.29 against 0.25 m RMS on two_level_ramp)
  //    with nothing right above them: a ramp's plane runs on into the wall beside it, and those
  //    wall points formed a sloped strip of "ramp" over the floor below.
  const Clock::time_point map_start = Clock::now();
  const Points voxels_in_map = transformed(voxels_in_lidar, T_map_lidar);
  voxel_map_.insert(voxels_in_map, T_map_lidar.translation().cast<float>());
  // Voxel centroids of one wall face lie up to a voxel apart: probe a voxel wide, from half a
  // voxel up (a 20 deg ramp rises 0.036 m over 0.1 m).
  FloorRemovalConfig voxel_probe = config_.floor;
  voxel_probe.structure_radius_m = config_.preprocess.voxel_m;
  voxel_probe.structure_rise_m = 0.5 * config_.preprocess.voxel_m;
  const std::vector<std::uint8_t> under_structure =
      groundUnderStructure(voxels_in_gravity, floor.ground, voxel_probe);
  Points ground_in_map;
  for (std::size_t i = 0; i < voxels_in_map.size(); ++i) {
    if (floor.ground[i] && !under_structure[i]) ground_in_map.push_back(voxels_in_map[i]);
  }
  surface_map_.insert(ground_in_map, result.T_map_base);
  result.times_ms.map = msSince(map_start);
  result.times_ms.scan = result.times_ms.preprocess + result.times_ms.floor +
                         result.times_ms.features + result.times_ms.map;

  // 6. OM_A: the pseudo-scan ray cast from the LiDAR into the grid of the current level.
  const Clock::time_point grid_start = Clock::now();
  const Pose2 T_map_lidar_2d = makePose2(T_map_lidar.translation().x(),
                                         T_map_lidar.translation().y(), rpy.z());
  result.level = grids_.insert(result.features.pseudo_scan, T_map_lidar_2d,
                               result.T_map_base.translation().z(), rpy.x(), rpy.y());
  result.times_ms.grid = msSince(grid_start);
}

}  // namespace mlm::leader
