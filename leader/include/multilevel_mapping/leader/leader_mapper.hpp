// The leader's pipeline per 3D LiDAR turn (Section 2.2 of the paper, and beyond it): voxelise,
// register 6-DoF against the local map (LiDAR odometry with loop closures), align with
// gravity, remove floor and ramp surfaces, extract the edge features F_L:A and their
// pseudo-scan, insert into the 3D voxel map and the multi-level surface map, and ray cast the
// pseudo-scan into OM_A. ROS-free; leader_node wires it to topics.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/leader/cloud_sync.hpp"
#include "multilevel_mapping/leader/edge_features.hpp"
#include "multilevel_mapping/leader/floor_removal.hpp"
#include "multilevel_mapping/leader/level_grids.hpp"
#include "multilevel_mapping/leader/lidar_odometry.hpp"
#include "multilevel_mapping/leader/preprocess.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mlm::leader {

/// Turns taken while the robot stands still add nothing to the maps but cost the whole
/// pipeline (cartographer's motion filter does the same for its scans): such a turn keeps the
/// pose, maps nothing and returns the last processed turn's features and pseudo-scan again
/// (restamped); one turn in max_time_s is processed anyway, so a changed scene shows up.
struct MotionFilterConfig {
  double min_distance_m = 0.01;  ///< wheel odometry moved less than this ... [m]
  double min_angle_rad = 0.003;  ///< ... and turned less than this, roll and pitch too [rad]
  double max_time_s = 5.0;       ///< but one turn in this many seconds is processed anyway [s]
};

struct LeaderMapperConfig {
  MotionFilterConfig motion_filter;
  PreprocessConfig preprocess;
  LidarOdometryConfig odometry;  ///< its lidar_xyz_in_base_m / lidar_rpy_in_base_rad: the mount
  FloorRemovalConfig floor;
  EdgeFeatureConfig features;
  VoxelMapConfig voxel_map;
  SurfaceMapConfig surface_map;
  LevelGridsConfig grids;
  /// Headroom of a walkable surface: a surface patch takes part in levels and ramps only if the
  /// voxel map holds no occupied voxel from 1.5 voxels to this above it. A wall's face that a
  /// floor's or a ramp's plane runs into (points at the plane's height, labelled ground) has
  /// the wall above it; a floor has open air (0: off) [m], >= 0.
  double surface_headroom_m = 1.0;
};

/// Reads the sections motion_filter, preprocess, odometry, floor_removal, edge_features, voxel_map,
/// surface_map and grids (each optional); throws InputError on an unknown key or a bad value.
void loadLeaderMapperConfig(ConfigReader& reader, LeaderMapperConfig& config);

/// How well the floor removal did on clouds that carry the simulator's surface class (for
/// evaluation only), counted over the raw points.
struct FloorRemovalScore {
  std::size_t ground_points = 0;   ///< floor and ramp points seen
  std::size_t ground_removed = 0;  ///< of those, marked ground
  std::size_t other_points = 0;    ///< wall and object points seen
  std::size_t other_kept = 0;      ///< of those, not marked ground
  double removedShare() const { return ground_points ? double(ground_removed) / ground_points : 0; }
  double keptShare() const { return other_points ? double(other_kept) / other_points : 0; }
};

/// What one turn gave.
struct LeaderScanResult {
  double stamp_s = 0.0;
  Pose3 T_map_base = Pose3::Identity();  ///< the LiDAR odometry's estimate (map = its odom frame)
  OdometryResult odometry;
  PreprocessStats preprocess;
  std::size_t ground_points = 0;         ///< raw points removed as floor or ramp
  std::size_t ground_planes = 0;
  EdgeFeatures features;                 ///< in the gravity frame at the LiDAR
  LevelGridUpdate level;
  bool stood_still = false;  ///< the motion filter held the pose and mapped nothing
  /// Milliseconds of each stage; `scan` is preprocess + floor + features + map insertion (the
  /// issue's per-scan budget), odometry is apart.
  struct Times {
    double preprocess = 0, odometry = 0, floor = 0, features = 0, map = 0, grid = 0, scan = 0;
  } times_ms;
};

class LeaderMapper {
 public:
  explicit LeaderMapper(LeaderMapperConfig config);

  /// Runs the pipeline on one synced turn (unless the motion filter holds it: see
  /// MotionFilterConfig and result.stood_still). A turn with no usable point (empty, all NaN, all
  /// out of range) changes no map and leaves the pose to the odometry's fallback; see
  /// result.preprocess and result.odometry.status for why.
  LeaderScanResult processCloud(const SyncedCloud& input);

  /// The pipeline without the LiDAR odometry, at a pose given from elsewhere (ground truth, an
  /// external localization): preprocess, floor removal, features and every map. No motion
  /// filter; result.odometry is left default.
  LeaderScanResult mapAtPose(const SyncedCloud& input, const Pose3& T_map_base);

  const std::map<LevelId, OccupancyGrid>& grids() const { return grids_.grids(); }
  const VoxelMap& voxelMap() const { return voxel_map_; }
  /// The surface map with its levels and ramps derived as of the last deriveLevels().
  const SurfaceMap& surfaceMap() const { return surface_map_; }
  /// Derives the surface map's levels and ramps (O(patches); call it before exporting), from
  /// the patches with headroom in the voxel map (surface_headroom_m).
  void deriveLevels();
  const FloorRemovalScore& floorScore() const { return floor_score_; }
  const LidarOdometry& odometry() const { return odometry_; }
  const LeaderMapperConfig& config() const { return config_; }

  /// Everything the next turns depend on but the config: the LiDAR odometry (its local map,
  /// keyframes and pose graph), the voxel map, the surface map, the level grids, the motion
  /// filter's last moving turn and its result, the floor removal's score. For a checkpoint: a
  /// mapper with the same config that loads it maps the next turns bit for bit as this one would.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the state is cut short, of
  /// another format or inconsistent; the mapper is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  bool standingStill(const SyncedCloud& input) const;
  LeaderScanResult processMovingCloud(const SyncedCloud& input);
  /// Steps 3-6 of the pipeline on a turn's voxels at result.T_map_base; fills result.
  void mapVoxels(const SyncedCloud& input, const Points& voxels_in_lidar, LeaderScanResult& result);

  LeaderMapperConfig config_;
  Pose3 T_base_lidar_ = Pose3::Identity();
  /// The last turn the motion filter let through, and its result.
  std::optional<SyncedCloud> last_moving_;
  LeaderScanResult last_result_;
  LidarOdometry odometry_;
  VoxelMap voxel_map_;
  SurfaceMap surface_map_;
  LevelGrids grids_;
  FloorRemovalScore floor_score_;
};

}  // namespace mlm::leader
