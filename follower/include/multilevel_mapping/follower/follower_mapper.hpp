// The follower's mapping core (the paper's Algorithm 1): odometry and IMU attitude predict, level
// gating on ramps, extended ICP against the level's point map corrects, the scan's new points are
// merged into that map, and one log-odds occupancy grid per level (OM_B) is built. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/follower/grid_mapping.hpp"
#include "multilevel_mapping/follower/point_map.hpp"
#include "multilevel_mapping/follower/scan_filter.hpp"
#include "multilevel_mapping/follower/scan_matcher.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <map>
#include <optional>

namespace mlm::follower {

/// Standard deviations of one odometry increment, the prior of the scan match.
struct OdometryNoiseModel {
  double translation_ratio = 0.05;   ///< [m per m travelled]
  double rotation_ratio = 0.05;      ///< [rad per rad turned]
  double rotation_per_m = 0.015;     ///< [rad per m travelled]
  double min_translation_m = 0.002;  ///< floor of the translation std-dev [m]
  double min_rotation_rad = 0.001;   ///< floor of the rotation std-dev [rad]
  double gyro_rotation_sigma_rad = 0.0005;  ///< rotation std-dev of a gyro increment [rad]
};

struct FollowerMapperConfig {
  double resolution_m = 0.05;          ///< grid cell size
  double max_tilt_deg = 3.0;           ///< |roll| or |pitch| above this: on a ramp, no mapping
  int level_settle_scans = 5;          ///< scans level again before a level is (re)entered
  double level_tolerance_m = 0.3;      ///< a floor within this height of a known one is that one
  double max_hit_range_m = 20.0;       ///< returns beyond this only clear space up to it
  double no_return_clear_range_m = 5.0;  ///< free space along beams without return (0: none)
  bool scan_matching = true;           ///< false: dead reckoning only (the baseline)
  double merge_distance_m = 0.05;      ///< d_th: a return with no map point this close is added
  double map_voxel_m = 0.25;           ///< bucket size of the point map's neighbour search
  /// Returns within d_th of a map point refine it: the mean of its first this many returns
  /// (0: the paper's rule, the first return stays as it was).
  unsigned max_fused_observations = 100;
  int min_map_points = 50;             ///< a level's map smaller than this is not matched against
  /// On a ramp, scans are matched against the ramp's own map while roll and pitch change by at
  /// most this between scans (a steady slope); at the foot and the top they are not.
  double max_ramp_attitude_change_deg = 0.5;
  /// Between a level and a ramp (and while settling), scans are matched against the map used
  /// last, without adding to it, instead of dead reckoning.
  bool bridge_ramp_ends = true;
  /// The heading change between scans from the IMU's gyro (Attitude::gyro_yaw_rad) instead of
  /// the wheels, when the IMU gives one.
  bool use_gyro_yaw = true;
  /// ... while roll and pitch differ by at most this from those the map was made at [deg].
  double bridge_max_tilt_difference_deg = 3.0;
  /// A match whose residual RMS is above this is not used: the prediction stands [m].
  double max_match_rms_m = 0.025;
  /// Lost track: a failed match on a level whose correspondences collapse below this share of
  /// the last good match's in one scan is no gradual walk into new space but a robot that is
  /// not where its odometry says (carried off, kidnapped). Its scans are then neither added to
  /// the maps nor ray-cast into the grid, so that nothing is mapped in the wrong place, until
  /// a scan matches again (0: off).
  double lost_correspondence_ratio = 0.1;
  bool filter_scans = true;            ///< Delaunay filter before matching and mapping
  ScanFilterConfig scan_filter;        ///< its thresholds
  ScanPointsConfig scan_points;        ///< returns -> points with normals
  ScanMatcherConfig matcher;           ///< extended ICP
  OdometryNoiseModel odometry_noise;   ///< prior of the match
  LogOddsModel log_odds;               ///< inverse sensor model
  Pose3 T_base_lidar = Pose3::Identity();  ///< LiDAR mount, set by the node from tf
};

/// Reads the keys of OdometryNoiseModel; the floors of the std-devs must be positive.
void loadOdometryNoiseModel(ConfigReader& reader, OdometryNoiseModel& model);

/// Reads the keys of FollowerMapperConfig (sections `scan_filter`, `scan_points`, `matcher`,
/// `odometry_noise` and `log_odds`).
void loadFollowerMapperConfig(ConfigReader& reader, FollowerMapperConfig& config);

/// What one scan did.
struct ScanResult {
  Pose3 T_map_base = Pose3::Identity();  ///< the estimate at the scan stamp, in the map frame
  LevelId level = 0;      ///< the level the robot is on (the last one while on a ramp)
  bool inserted = false;  ///< false while tilted on a ramp or settling after it
  bool new_level = false; ///< this scan opened a new level
  bool matched = false;   ///< the scan was registered to a map (the level's, or the ramp's)
  MatchResult match;      ///< the registration, when one was tried
  std::size_t points_added = 0;  ///< returns merged into the level's point map
  std::size_t filtered = 0;      ///< returns the scan filter removed
  bool no_returns = false;       ///< not one return in range: neither matched nor mapped
  bool lost = false;             ///< lost track (lost_correspondence_ratio): not mapped
  struct Times {
    double filter_ms = 0.0;      ///< the Delaunay filter
    double match_ms = 0.0;       ///< extended ICP (both maps, when bridging)
    double grid_ms = 0.0;        ///< ray casting into OM_B
  } times;                       ///< wall time of the steps [ms]
};

/// Information matrix over (x, y, yaw), in the frame of the increment's start, of an odometry
/// increment under `model`.
Eigen::Matrix3d odometryInformation(const Pose2& increment, const OdometryNoiseModel& model);

/// Builds the per-level point maps and grids of one follower. The map frame is the pose at the
/// first scan, z = 0 on level 0. The prediction integrates the odometry increments, scaled to the
/// horizontal by the IMU pitch, and height from the distance travelled along the slope; on a
/// level floor the scan match against that level's map corrects x, y and yaw.
class FollowerMapper {
 public:
  explicit FollowerMapper(FollowerMapperConfig config);

  /// Processes scans in time order; a scan older than the previous one is a programming error.
  ScanResult processScan(const SyncedScan& input);

  const Pose3& pose() const { return T_map_base_; }
  LevelId level() const { return level_; }
  const std::map<LevelId, OccupancyGrid>& grids() const { return grids_; }
  const std::map<LevelId, PointMap2d>& pointMaps() const { return point_maps_; }
  const FollowerMapperConfig& config() const { return config_; }

  /// Everything the next scans depend on but the config: the pose, the odometry and attitude of
  /// the last scan, each level's grid and point map, the ramp's map, the tracking state. For a
  /// checkpoint: a mapper with the same config that loads it maps the next scans bit for bit as
  /// this one would.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the state is cut short, of
  /// another format or inconsistent; the mapper is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  void predict(const SyncedScan& input);
  Pose2 integrateOdometry(const SyncedScan& input);
  static bool hasReturnInRange(const Scan& scan);
  std::vector<std::uint8_t> filterReturns(const Scan& scan, ScanResult& result);
  void registerOnSlope(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                       ScanResult& result);
  void bridgeRampEnd(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                     ScanResult& result);
  void mapOnLevel(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                  ScanResult& result);
  bool onSteadySlope(const Attitude& attitude, const Attitude& previous) const;
  void registerScan(const SyncedScan& input, const std::vector<std::uint8_t>& keep,
                    PointMap2d& map, bool merge, ScanResult& result);
  /// Whether a match that was `tried` and failed collapsed (lost_correspondence_ratio).
  bool collapsed(const ScanResult& result, bool tried) const;
  std::size_t mergeIntoMap(const std::vector<ScanPoint>& points_in_base, PointMap2d& map,
                           bool refine) const;
  enum class LevelStep { kTilted, kSettling, kMapping, kEnteredNewLevel };
  LevelStep updateLevel(const Attitude& attitude);
  void insertScan(const Scan& scan, const std::vector<std::uint8_t>& keep);

  FollowerMapperConfig config_;
  bool initialized_ = false;
  Pose2 T_odom_base_prev_ = Pose2::Identity();
  std::optional<double> gyro_yaw_prev_;
  std::uint32_t gyro_span_prev_ = 0;
  bool gyro_turn_ = false;  // the last increment turned by the gyro
  Pose3 T_map_base_ = Pose3::Identity();
  Vector3 position_ = Vector3::Zero();
  double yaw_rad_ = 0.0;
  LevelId level_ = 0;
  int level_scans_ = 0;  // consecutive untilted scans
  std::map<LevelId, OccupancyGrid> grids_;
  std::map<LevelId, PointMap2d> point_maps_;
  PointMap2d ramp_map_;  // of the slope the robot is on or came from last
  bool lost_ = false;  // see lost_correspondence_ratio
  std::size_t last_good_correspondences_ = 0;  // of the last accepted match
  bool last_map_is_ramp_ = false;  // the map matched last: ramp_map_ or that of last_level_
  Attitude ramp_attitude_;         // at the first scan of ramp_map_
  LevelId last_level_ = 0;
  Attitude previous_attitude_;
  // Covariance of (x, y, yaw) gathered by the odometry since the last successful match: a pose
  // dead-reckoned over a ramp is trusted less than one matched a scan ago.
  Eigen::Matrix3d unmatched_covariance_ = Eigen::Matrix3d::Zero();
};

}  // namespace mlm::follower
