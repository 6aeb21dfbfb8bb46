#include "multilevel_mapping/follower/node_config.hpp"

namespace mlm::follower {

void loadFollowerNodeConfig(ConfigReader& reader, const std::string& default_robot_id,
                            FollowerNodeConfig& config) {
  config.robot_id = default_robot_id;
  reader.get("robot_id", config.robot_id);
  if (config.robot_id.empty()) reader.fail("robot_id", "must not be empty");
  config.map_frame = config.robot_id + "/map";
  config.odom_frame = config.robot_id + "/odom";
  config.base_frame = config.robot_id + "/base_link";
  reader.get("map_frame", config.map_frame);
  reader.get("odom_frame", config.odom_frame);
  reader.get("base_frame", config.base_frame);
  reader.get("publish_period_s", config.publish_period_s);
  reader.getSection("mapper", config.mapper, loadFollowerMapperConfig);
  reader.get("drive", config.drive);
  reader.get("ramp_goal_drive_through_m", config.ramp_goal_drive_through_m);
  reader.getSection("navigation", config.navigation, loadNavigationConfig);
  reader.getSection("link", config.link, link::loadLinkSenderConfig);
  reader.getSection("checkpoint", config.checkpoint, checkpoint::loadCheckpointConfig);
  reader.rejectUnknownKeys();
  if (!(config.publish_period_s > 0.0)) reader.fail("publish_period_s", "must be positive");
  if (!(config.ramp_goal_drive_through_m >= 0.0)) {
    reader.fail("ramp_goal_drive_through_m", "must not be negative");
  }
}

}  // namespace mlm::follower
