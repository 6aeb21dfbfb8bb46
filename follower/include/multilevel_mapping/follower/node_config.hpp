// Parameters of follower_node, loaded from its private parameters (config/follower.yaml).
// ROS-free so that a unit test can load the shipped file.
#pragma once

#include "multilevel_mapping/common/checkpoint_config.hpp"
#include "multilevel_mapping/common/link_config.hpp"
#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "multilevel_mapping/follower/navigator.hpp"

#include <string>

namespace mlm::follower {

struct FollowerNodeConfig {
  std::string robot_id;           ///< names frames and messages; default: the namespace
  std::string map_frame;          ///< default <robot_id>/map
  std::string odom_frame;         ///< default <robot_id>/odom
  std::string base_frame;         ///< default <robot_id>/base_link
  double publish_period_s = 1.0;  ///< ROS time between grid publications [s]
  FollowerMapperConfig mapper;    ///< section `mapper`
  /// Publish the navigator's cmd_vel (frontier exploration, goals from `ramp_goal`); false:
  /// the robot is driven otherwise (a simulated waypoint route, a joystick) and no navigation
  /// runs.
  bool drive = false;
  /// A `ramp_goal` is driven to, then this far straight on along its heading, up the ramp and
  /// onto the level above, without looking at the map (0: stop at the goal) [m].
  double ramp_goal_drive_through_m = 7.0;
  NavigationConfig navigation;    ///< section `navigation`
  link::LinkSenderConfig link;    ///< section `link`: grids and poses to the base station
  /// Section `checkpoint`: the map, the scan synchronizer, the navigator and the link's
  /// bookkeeping, so that a follower killed mid-run (and respawned) goes on with its map and
  /// its way.
  checkpoint::CheckpointConfig checkpoint;
};

/// Reads every key; `default_robot_id` is used when `robot_id` is absent. Throws InputError on
/// an unknown key or a bad value.
void loadFollowerNodeConfig(ConfigReader& reader, const std::string& default_robot_id,
                            FollowerNodeConfig& config);

}  // namespace mlm::follower
