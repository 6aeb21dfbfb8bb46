// The follower's mapping core: dead reckoning from wheel odometry and IMU attitude, level gating
// on ramps, and one log-odds occupancy grid per level. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <map>

namespace mlm::follower {

struct FollowerMapperConfig {
  double resolution_m = 0.05;          ///< grid cell size
  double max_tilt_deg = 3.0;           ///< |roll| or |pitch| above this: on a ramp, no mapping
  int level_settle_scans = 5;          ///< scans level again before a level is (re)entered
  double level_tolerance_m = 0.3;      ///< a floor within this height of a known one is that one
  double max_hit_range_m = 20.0;       ///< returns beyond this only clear space up to it
  double no_return_clear_range_m = 5.0;  ///< free space along beams without return (0: none)
  LogOddsModel log_odds;               ///< inverse sensor model
  Pose3 T_base_lidar = Pose3::Identity();  ///< LiDAR mount, set by the node from tf
};

/// Reads the keys of FollowerMapperConfig (section `log_odds` for the sensor model).
void loadFollowerMapperConfig(ConfigReader& reader, FollowerMapperConfig& config);

/// What one scan did.
struct ScanResult {
  Pose3 T_map_base;       ///< the estimate at the scan stamp, in the follower's own map frame
  LevelId level;          ///< the level the robot is on (the last one while on a ramp)
  bool inserted;          ///< false while tilted on a ramp or settling after it
  bool new_level;         ///< this scan opened a new level
};

/// Builds the per-level grids of one follower. The map frame is the pose at the first scan,
/// z = 0 on level 0. The estimate integrates the odometry increments, scaled to the horizontal
/// by the IMU pitch, and integrates height from the distance travelled along the slope.
class FollowerMapper {
 public:
  explicit FollowerMapper(FollowerMapperConfig config);

  /// Processes scans in time order; a scan older than the previous one is a programming error.
  ScanResult processScan(const SyncedScan& input);

  const Pose3& pose() const { return T_map_base_; }
  LevelId level() const { return level_; }
  const std::map<LevelId, OccupancyGrid>& grids() const { return grids_; }
  const FollowerMapperConfig& config() const { return config_; }

 private:
  void integrateOdometry(const SyncedScan& input);
  enum class LevelStep { kTilted, kSettling, kMapping, kEnteredNewLevel };
  LevelStep updateLevel(const Attitude& attitude);
  void insertScan(const Scan& scan);

  FollowerMapperConfig config_;
  bool initialized_ = false;
  Pose2 T_odom_base_prev_ = Pose2::Identity();
  Pose3 T_map_base_ = Pose3::Identity();
  Vector3 position_ = Vector3::Zero();
  double yaw_rad_ = 0.0;
  LevelId level_ = 0;
  int level_scans_ = 0;  // consecutive untilted scans
  std::map<LevelId, OccupancyGrid> grids_;
};

}  // namespace mlm::follower
