#include "multilevel_mapping/follower/follower_mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::follower {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Milliseconds since `start`, added to `total`.
void addElapsedMs(std::chrono::steady_clock::time_point start, double& total) {
  total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void loadOdometryNoiseModel(ConfigReader& reader, OdometryNoiseModel& model) {
  reader.get("translation_ratio", model.translation_ratio);
  reader.get("rotation_ratio", model.rotation_ratio);
  reader.get("rotation_per_m", model.rotation_per_m);
  reader.get("min_translation_m", model.min_translation_m);
  reader.get("min_rotation_rad", model.min_rotation_rad);
  reader.get("gyro_rotation_sigma_rad", model.gyro_rotation_sigma_rad);
  reader.rejectUnknownKeys();
  if (!(model.min_translation_m > 0.0) || !(model.min_rotation_rad > 0.0) ||
      !(model.gyro_rotation_sigma_rad > 0.0)) {
    reader.fail("min_translation_m", "the floors of the std-devs must be positive");
  }
}

void loadFollowerMapperConfig(ConfigReader& reader, FollowerMapperConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("max_tilt_deg", config.max_tilt_deg);
  reader.get("level_settle_scans", config.level_settle_scans);
  reader.get("level_tolerance_m", config.level_tolerance_m);
  reader.get("max_hit_range_m", config.max_hit_range_m);
  reader.get("no_return_clear_range_m", config.no_return_clear_range_m);
  reader.get("scan_matching", config.scan_matching);
  reader.get("merge_distance_m", config.merge_distance_m);
  reader.get("map_voxel_m", config.map_voxel_m);
  reader.get("min_map_points", config.min_map_points);
  reader.get("max_fused_observations", config.max_fused_observations);
  reader.get("filter_scans", config.filter_scans);
  reader.getSection("scan_filter", config.scan_filter, loadScanFilterConfig);
  reader.get("max_ramp_attitude_change_deg", config.max_ramp_attitude_change_deg);
  reader.get("bridge_ramp_ends", config.bridge_ramp_ends);
  reader.get("use_gyro_yaw", config.use_gyro_yaw);
  reader.get("bridge_max_tilt_difference_deg", config.bridge_max_tilt_difference_deg);
  reader.get("max_match_rms_m", config.max_match_rms_m);
  reader.get("lost_correspondence_ratio", config.lost_correspondence_ratio);
  reader.getSection("scan_points", config.scan_points, loadScanPointsConfig);
  reader.getSection("matcher", config.matcher, loadScanMatcherConfig);
  reader.getSection("odometry_noise", config.odometry_noise, loadOdometryNoiseModel);
  reader.getSection("log_odds", config.log_odds, loadLogOddsModel);
  reader.rejectUnknownKeys();
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (config.max_tilt_deg <= 0.0) reader.fail("max_tilt_deg", "must be positive");
  if (config.level_tolerance_m <= 0.0) reader.fail("level_tolerance_m", "must be positive");
  if (!(config.merge_distance_m > 0.0)) reader.fail("merge_distance_m", "must be positive");
  if (!(config.map_voxel_m >= config.matcher.coarse_correspondence_m / 4.0)) {
    reader.fail("map_voxel_m", "must be at least a quarter of matcher/coarse_correspondence_m "
                               "(smaller buckets make each neighbour search slow)");
  }
}

Eigen::Matrix3d odometryInformation(const Pose2& increment, const OdometryNoiseModel& model) {
  const double distance = increment.translation().norm();
  const double turn = std::abs(yawOf(increment));
  const double sigma_xy = std::max(model.min_translation_m, model.translation_ratio * distance);
  const double sigma_yaw = std::max(model.min_rotation_rad,
                                    model.rotation_ratio * turn + model.rotation_per_m * distance);
  return Eigen::Vector3d(1.0 / (sigma_xy * sigma_xy), 1.0 / (sigma_xy * sigma_xy),
                         1.0 / (sigma_yaw * sigma_yaw))
      .asDiagonal();
}

FollowerMapper::FollowerMapper(FollowerMapperConfig config)
    : config_(std::move(config)), level_scans_(config_.level_settle_scans) {
  // The first scan defines the map frame, so level 0 is mapped from it on, without settling:
  // a map anchored a few dead-reckoned scans later would be rotated by their heading error.
  grids_.emplace(0, OccupancyGrid(config_.resolution_m, 0, 0, Pose2::Identity(), 0, 0.0));
  point_maps_.emplace(0, PointMap2d(config_.map_voxel_m));
  ramp_map_ = PointMap2d(config_.map_voxel_m);
}

ScanResult FollowerMapper::processScan(const SyncedScan& input) {
  // 1. Predict with the slope-corrected odometry and the gyro; uncertainty grows until a match.
  predict(input);
  // 2. Level gating: no mapping while tilted, a new or known level once flat again.
  const Attitude previous_attitude = previous_attitude_;
  previous_attitude_ = input.attitude;
  const LevelStep step = updateLevel(input.attitude);
  ScanResult result;
  result.level = level_;
  result.new_level = step == LevelStep::kEnteredNewLevel;
  // A scan without a single return in range is a blinded or failed scanner, not open space:
  // it would clear every wall within no_return_clear_range_m.
  result.no_returns = !hasReturnInRange(input.scan);
  if (!result.no_returns) {
    // 3. Drop spurious returns, 4. correct the pose by extended ICP against the map that fits
    // the robot's tilt, 5. merge the new points into M^i and update OM_B.
    const std::vector<std::uint8_t> keep = filterReturns(input.scan, result);
    if (step == LevelStep::kTilted && onSteadySlope(input.attitude, previous_attitude)) {
      registerOnSlope(input, keep, result);
    } else if (step == LevelStep::kTilted || step == LevelStep::kSettling) {
      bridgeRampEnd(input, keep, result);
    } else {
      mapOnLevel(input, keep, result);
    }
  }
  result.T_map_base = T_map_base_;
  return result;
}

void FollowerMapper::predict(const SyncedScan& input) {
  const Pose2 increment = integrateOdometry(input);
  Eigen::Matrix3d increment_covariance =
      odometryInformation(increment, config_.odometry_noise).inverse();
  if (gyro_turn_) {
    increment_covariance(2, 2) = std::pow(config_.odometry_noise.gyro_rotation_sigma_rad, 2);
  }
  unmatched_covariance_ += increment_covariance;
}

bool FollowerMapper::hasReturnInRange(const Scan& scan) {
  return std::any_of(scan.ranges_m.begin(), scan.ranges_m.end(), [&](float range) {
    return std::isfinite(range) && range >= scan.range_min_m && range <= scan.range_max_m;
  });
}

std::vector<std::uint8_t> FollowerMapper::filterReturns(const Scan& scan, ScanResult& result) {
  if (!config_.filter_scans) return {};
  const auto start = std::chrono::steady_clock::now();
  ScanFilterResult filtered = filterScan(scan, config_.scan_filter);
  addElapsedMs(start, result.times.filter_ms);
  result.filtered = filtered.isolated + filtered.cluster + filtered.mixed_pixel + filtered.thinned;
  return std::move(filtered.keep);
}

void FollowerMapper::registerOnSlope(const SyncedScan& input,
                                     const std::vector<std::uint8_t>& keep, ScanResult& result) {
  // On a constant slope the scan plane slides along itself: scans of one ramp agree with each
  // other, so they are matched against a map of that ramp alone.
  if (!last_map_is_ramp_) {
    ramp_map_ = PointMap2d(config_.map_voxel_m);
    ramp_attitude_ = input.attitude;
  }
  last_map_is_ramp_ = true;
  registerScan(input, keep, ramp_map_, true, result);
}

void FollowerMapper::bridgeRampEnd(const SyncedScan& input,
                                   const std::vector<std::uint8_t>& keep, ScanResult& result) {
  // At the foot and the top of a ramp the scan plane tilts from scan to scan; walls still line
  // up with the map used last (only floor returns do not), so the pose is held to that map,
  // without adding to it, while the tilt is close to the map's own: further off, the scan
  // plane cuts the floor.
  if (!config_.bridge_ramp_ends) return;
  const Attitude& map_attitude = last_map_is_ramp_ ? ramp_attitude_ : Attitude{};
  const double tilt_difference =
      std::max(std::abs(input.attitude.roll_rad - map_attitude.roll_rad),
               std::abs(input.attitude.pitch_rad - map_attitude.pitch_rad));
  if (tilt_difference > config_.bridge_max_tilt_difference_deg * kDegToRad) return;
  PointMap2d& last_map = last_map_is_ramp_ ? ramp_map_ : point_maps_.at(last_level_);
  registerScan(input, keep, last_map, false, result);
}

void FollowerMapper::mapOnLevel(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                                ScanResult& result) {
  last_map_is_ramp_ = false;
  last_level_ = level_;
  registerScan(input, keep, point_maps_.at(level_), true, result);
  if (result.lost) return;
  const auto start = std::chrono::steady_clock::now();
  insertScan(input.scan, keep);
  addElapsedMs(start, result.times.grid_ms);
  result.inserted = true;
}

bool FollowerMapper::onSteadySlope(const Attitude& attitude, const Attitude& previous) const {
  const double change = std::max(std::abs(attitude.roll_rad - previous.roll_rad),
                                 std::abs(attitude.pitch_rad - previous.pitch_rad));
  return change <= config_.max_ramp_attitude_change_deg * kDegToRad;
}

void FollowerMapper::registerScan(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                                  PointMap2d& map, bool merge, ScanResult& result) {
  ScanPointsConfig all_returns = config_.scan_points;
  all_returns.voxel_size_m = 0.0;
  const std::vector<ScanPoint> points =
      scanToPoints(input.scan, config_.T_base_lidar, input.attitude, all_returns, keep);
  const bool tried =
      config_.scan_matching && map.size() >= static_cast<std::size_t>(config_.min_map_points);
  if (tried) {
    const std::vector<ScanPoint> sparse =
        config_.scan_points.voxel_size_m > 0.0
            ? voxelSubsample(points, config_.scan_points.voxel_size_m) : points;
    const auto start = std::chrono::steady_clock::now();
    result.match = matchScan(sparse, map, toPose2(T_map_base_), unmatched_covariance_.inverse(),
                             config_.matcher);
    addElapsedMs(start, result.times.match_ms);
    // A match that leaves large residuals found no consistent pose: the prediction stands.
    if (result.match.ok() && result.match.rms_m <= config_.max_match_rms_m) {
      result.matched = true;
      lost_ = false;
      last_good_correspondences_ = result.match.correspondences;
      unmatched_covariance_.setZero();
      position_.head<2>() = result.match.T_map_base.translation();
      yaw_rad_ = yawOf(result.match.T_map_base);
      T_map_base_ = makePose3(position_, input.attitude.roll_rad, input.attitude.pitch_rad,
                              yaw_rad_);
    }
  }
  // Only a pose the scan pinned down in every direction may refine the points already there.
  if (!merge) return;
  if (collapsed(result, tried)) lost_ = true;
  result.lost = lost_;
  if (lost_) return;
  const bool refine = result.matched && !result.match.degenerate;
  result.points_added = mergeIntoMap(points, map, refine);
}

bool FollowerMapper::collapsed(const ScanResult& result, bool tried) const {
  return config_.lost_correspondence_ratio > 0.0 && tried && !result.matched &&
         last_good_correspondences_ > 0 &&
         static_cast<double>(result.match.correspondences) <
             config_.lost_correspondence_ratio * static_cast<double>(last_good_correspondences_);
}

std::size_t FollowerMapper::mergeIntoMap(const std::vector<ScanPoint>& points_in_base,
                                         PointMap2d& map, bool refine) const {
  // The paper's Eq. 5: only returns with no map point inside the threshold circle d_th are
  // added, so M^i stays sparse and free of duplicates.
  const Pose2 T_map_base = toPose2(T_map_base_);
  std::size_t added = 0;
  for (const ScanPoint& point : points_in_base) {
    const MapPoint observation{T_map_base * point.position, T_map_base.linear() * point.normal};
    const auto neighbour = map.nearest(observation.position, config_.merge_distance_m);
    if (neighbour) {
      if (refine && config_.max_fused_observations > 0) {
        map.fuse(neighbour->index, observation, config_.max_fused_observations);
      }
      continue;
    }
    map.add(observation);
    ++added;
  }
  return added;
}

Pose2 FollowerMapper::integrateOdometry(const SyncedScan& input) {
  if (!initialized_) {
    initialized_ = true;
    T_odom_base_prev_ = input.T_odom_base;
    gyro_yaw_prev_ = input.attitude.gyro_yaw_rad;
    gyro_span_prev_ = input.attitude.gyro_span;
  }
  const Pose2 increment = T_odom_base_prev_.inverse() * input.T_odom_base;
  T_odom_base_prev_ = input.T_odom_base;
  // A gyro turns far more exactly than the wheels (no slip, no track-width error): its heading
  // change, when there is one (no gap in the gyro's samples between the two scans), replaces
  // the wheels'.
  double turn = yawOf(increment);
  gyro_turn_ = false;
  if (config_.use_gyro_yaw && input.attitude.gyro_yaw_rad && gyro_yaw_prev_ &&
      input.attitude.gyro_span == gyro_span_prev_) {
    turn = wrapAngle(*input.attitude.gyro_yaw_rad - *gyro_yaw_prev_);
    gyro_turn_ = true;
  }
  gyro_yaw_prev_ = input.attitude.gyro_yaw_rad;
  gyro_span_prev_ = input.attitude.gyro_span;
  // Wheels measure the distance along the surface; on a slope of pitch p only cos(p) of it is
  // horizontal and -sin(p) of it is climb (REP 103: positive pitch is nose down).
  const double pitch = input.attitude.pitch_rad;
  const Vector2 step_in_base = increment.translation();
  const Vector2 horizontal = Eigen::Rotation2Dd(yaw_rad_) * (step_in_base * std::cos(pitch));
  position_.head<2>() += horizontal;
  position_.z() += -std::sin(pitch) * step_in_base.x();
  yaw_rad_ = wrapAngle(yaw_rad_ + turn);
  T_map_base_ = makePose3(position_, input.attitude.roll_rad, pitch, yaw_rad_);
  return makePose2(step_in_base.x() * std::cos(pitch), step_in_base.y() * std::cos(pitch), turn);
}

FollowerMapper::LevelStep FollowerMapper::updateLevel(const Attitude& attitude) {
  const double tilt = std::max(std::abs(attitude.roll_rad), std::abs(attitude.pitch_rad));
  if (tilt > config_.max_tilt_deg * kDegToRad) {
    level_scans_ = 0;
    return LevelStep::kTilted;
  }
  if (level_scans_ < config_.level_settle_scans) {
    ++level_scans_;
    if (level_scans_ < config_.level_settle_scans) return LevelStep::kSettling;
  } else {
    return LevelStep::kMapping;
  }
  // Just settled on a flat floor: the same level as before, another known one, or a new one.
  const double z = position_.z();
  LevelId best = -1;
  double best_dz = std::numeric_limits<double>::infinity();
  for (const auto& [id, grid] : grids_) {
    const double dz = std::abs(grid.levelHeight() - z);
    if (dz < best_dz) {
      best_dz = dz;
      best = id;
    }
  }
  if (best >= 0 && best_dz <= config_.level_tolerance_m) {
    level_ = best;
    return LevelStep::kMapping;
  }
  level_ = grids_.rbegin()->first + 1;
  grids_.emplace(level_, OccupancyGrid(config_.resolution_m, 0, 0, Pose2::Identity(), level_, z));
  point_maps_.emplace(level_, PointMap2d(config_.map_voxel_m));
  return LevelStep::kEnteredNewLevel;
}

void FollowerMapper::insertScan(const Scan& scan, const std::vector<std::uint8_t>& keep) {
  GridMappingConfig grid_config;
  grid_config.resolution_m = config_.resolution_m;
  grid_config.max_hit_range_m = config_.max_hit_range_m;
  grid_config.no_return_clear_range_m = config_.no_return_clear_range_m;
  grid_config.log_odds = config_.log_odds;
  follower::insertScan(grids_.at(level_), scan, toPose2(T_map_base_ * config_.T_base_lidar),
                       grid_config, keep);
}

}  // namespace mlm::follower
