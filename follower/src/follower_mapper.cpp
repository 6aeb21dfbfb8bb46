#include "multilevel_mapping/follower/follower_mapper.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::follower {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

void loadFollowerMapperConfig(ConfigReader& reader, FollowerMapperConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("max_tilt_deg", config.max_tilt_deg);
  reader.get("level_settle_scans", config.level_settle_scans);
  reader.get("level_tolerance_m", config.level_tolerance_m);
  reader.get("max_hit_range_m", config.max_hit_range_m);
  reader.get("no_return_clear_range_m", config.no_return_clear_range_m);
  if (reader.has("log_odds")) {
    ConfigReader log_odds = reader.child("log_odds");
    log_odds.get("hit", config.log_odds.hit);
    log_odds.get("miss", config.log_odds.miss);
    log_odds.get("clamp_min", config.log_odds.clamp_min);
    log_odds.get("clamp_max", config.log_odds.clamp_max);
    log_odds.rejectUnknownKeys();
  }
  reader.rejectUnknownKeys();
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (config.max_tilt_deg <= 0.0) reader.fail("max_tilt_deg", "must be positive");
  if (config.level_tolerance_m <= 0.0) reader.fail("level_tolerance_m", "must be positive");
  if (config.log_odds.hit <= 0.0f || config.log_odds.miss >= 0.0f) {
    reader.fail("log_odds", "hit must be positive and miss negative");
  }
}

FollowerMapper::FollowerMapper(FollowerMapperConfig config) : config_(std::move(config)) {
  grids_.emplace(0, OccupancyGrid(config_.resolution_m, 0, 0, Pose2::Identity(), 0, 0.0));
}

ScanResult FollowerMapper::processScan(const SyncedScan& input) {
  // 1. Dead reckoning on the slope-corrected odometry.
  integrateOdometry(input);
  // 2. Level gating: no mapping while tilted, a new or known level once flat again.
  const LevelStep step = updateLevel(input.attitude);
  // 3. Integrate the scan into the current level's grid.
  const bool insert = step == LevelStep::kMapping || step == LevelStep::kEnteredNewLevel;
  if (insert) insertScan(input.scan);
  return {T_map_base_, level_, insert, step == LevelStep::kEnteredNewLevel};
}

void FollowerMapper::integrateOdometry(const SyncedScan& input) {
  if (!initialized_) {
    initialized_ = true;
    T_odom_base_prev_ = input.T_odom_base;
  }
  const Pose2 increment = T_odom_base_prev_.inverse() * input.T_odom_base;
  T_odom_base_prev_ = input.T_odom_base;
  // Wheels measure the distance along the surface; on a slope of pitch p only cos(p) of it is
  // horizontal and -sin(p) of it is climb (REP 103: positive pitch is nose down).
  const double pitch = input.attitude.pitch_rad;
  const Vector2 step_in_base = increment.translation();
  const Vector2 horizontal = Eigen::Rotation2Dd(yaw_rad_) * (step_in_base * std::cos(pitch));
  position_.head<2>() += horizontal;
  position_.z() += -std::sin(pitch) * step_in_base.x();
  yaw_rad_ = wrapAngle(yaw_rad_ + yawOf(increment));
  T_map_base_ = makePose3(position_, input.attitude.roll_rad, pitch, yaw_rad_);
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
  return LevelStep::kEnteredNewLevel;
}

void FollowerMapper::insertScan(const Scan& scan) {
  OccupancyGrid& grid = grids_.at(level_);
  const Pose2 T_map_lidar = toPose2(T_map_base_ * config_.T_base_lidar);
  const Vector2 sensor = T_map_lidar.translation();
  const double hit_range = std::min(config_.max_hit_range_m, scan.range_max_m);

  // Beams as (end point, is a hit), then grow the grid once to hold all of them.
  std::vector<std::pair<Vector2, bool>> beams;
  beams.reserve(scan.ranges_m.size());
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double range = scan.ranges_m[i];
    const double angle = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Vector2 direction = T_map_lidar.linear() * Vector2(std::cos(angle), std::sin(angle));
    if (std::isnan(range) || range < scan.range_min_m) continue;  // invalid or too close
    if (std::isinf(range)) {
      if (config_.no_return_clear_range_m > 0.0) {
        beams.emplace_back(sensor + config_.no_return_clear_range_m * direction, false);
      }
    } else if (range > hit_range) {
      beams.emplace_back(sensor + hit_range * direction, false);
    } else {
      beams.emplace_back(sensor + range * direction, true);
    }
  }
  if (beams.empty()) return;
  Vector2 min_in_map = sensor;
  Vector2 max_in_map = sensor;
  for (const auto& beam : beams) {
    min_in_map = min_in_map.cwiseMin(beam.first);
    max_in_map = max_in_map.cwiseMax(beam.first);
  }
  // The grid frame has no rotation against the map frame: only the translation differs.
  const Vector2 offset = grid.origin().translation();
  grid.growToInclude(min_in_map - offset, max_in_map - offset, 2);
  for (const auto& [end, is_hit] : beams) grid.insertBeam(sensor, end, is_hit, config_.log_odds);
}

}  // namespace mlm::follower
