// leader_node's parameters (config/leader.yaml), loaded without ROS so that a test can load
// the shipped file.
#pragma once

#include "multilevel_mapping/common/checkpoint_config.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/link_config.hpp"
#include "multilevel_mapping/leader/leader_mapper.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"

#include <string>

namespace mlm::leader {

struct LeaderNodeConfig {
  std::string robot_id = "leader";
  std::string map_frame;   ///< default <robot_id>/map
  std::string odom_frame;  ///< default <robot_id>/odom
  std::string base_frame;  ///< default <robot_id>/base_link
  double publish_period_s = 1.0;  ///< between LevelGrid publications [s, ROS time]
  /// Between SurfaceRamps publications [s, ROS time]; each derives the levels and ramps of the
  /// whole 2.5D map (LeaderMapper::deriveLevels).
  double ramps_period_s = 5.0;
  /// Where the 2.5D map goes at the end of a simulated run or on shutdown (map_25d.bt,
  /// map_25d.ply, map_25d.pcd, elevation_level_<k>.png); empty: nowhere.
  std::string export_dir;
  /// Clouds larger than this many points are cut to it, with a warning [points]. 10x a VLP-16
  /// turn is 288,000.
  int max_cloud_points = 300000;
  LeaderMapperConfig mapper;
  /// The camera's ramp detector (section `ramp_detector`: model, score_threshold, nms_iou,
  /// max_detections). An empty model turns it off; a model that fails to load turns it off
  /// with an error in the log, and the node maps on.
  RampDetectorConfig ramp_detector;
  /// A ramp detected again within this of a known ramp's entrance is that ramp [m].
  double ramp_match_m = 1.5;
  /// A ramp is new (its entrance sent as the follower's goal) at this many detections.
  int ramp_confirmations = 3;
  link::LinkSenderConfig link;  ///< section `link`: grids and poses to the base station
  /// Section `checkpoint`: the mapper (LiDAR odometry, voxel, surface and level maps), the
  /// cloud synchronizer, the ramp tracker and the link's bookkeeping, so that a leader killed
  /// mid-run (and respawned) goes on with its map.
  checkpoint::CheckpointConfig checkpoint;
};

/// Reads the keys above (section `mapper` as loadLeaderMapperConfig; the ramp detector's
/// values are checked when the model loads); throws InputError on an
/// unknown key or a bad value. `default_robot_id` names the robot when the file does not.
void loadLeaderNodeConfig(ConfigReader& reader, const std::string& default_robot_id,
                          LeaderNodeConfig& config);

}  // namespace mlm::leader
