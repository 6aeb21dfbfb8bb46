// Parameters of follower_node, loaded from its private parameters (config/follower.yaml).
// ROS-free so that a unit test can load the shipped file.
#pragma once

#include "multilevel_mapping/follower/follower_mapper.hpp"

#include <string>

namespace mlm::follower {

struct FollowerNodeConfig {
  std::string robot_id;           ///< names frames and messages; default: the namespace
  std::string map_frame;          ///< default <robot_id>/map
  std::string odom_frame;         ///< default <robot_id>/odom
  std::string base_frame;         ///< default <robot_id>/base_link
  double publish_period_s = 1.0;  ///< ROS time between grid publications [s]
  FollowerMapperConfig mapper;    ///< section `mapper`
};

/// Reads every key; `default_robot_id` is used when `robot_id` is absent. Throws InputError on
/// an unknown key or a bad value.
void loadFollowerNodeConfig(ConfigReader& reader, const std::string& default_robot_id,
                            FollowerNodeConfig& config);

}  // namespace mlm::follower
