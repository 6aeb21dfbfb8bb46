// Conversions between the cores' types and ROS messages, and loading node parameters into the
// cores' config structs. Free functions, testable without roscore.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <string>
#include <vector>

namespace mlm::ros_conversions {

geometry_msgs::Pose toPoseMsg(const Pose3& pose);
Pose3 fromPoseMsg(const geometry_msgs::Pose& msg);
geometry_msgs::Transform toTransformMsg(const Pose3& pose);

/// The grid as map_server would publish it: 0..100 from the cell probability, -1 unknown.
/// `frame_id`/`stamp` go into the header; the origin carries the grid's yaw and `origin_z_m`.
nav_msgs::OccupancyGrid toOccupancyGridMsg(const OccupancyGrid& grid, const std::string& frame_id,
                                           const ros::Time& stamp, double origin_z_m = 0.0);
/// The inverse of `toOccupancyGridMsg` up to the 1 % quantisation of the message, clamped to
/// `model`. Throws InputError naming `where` when the data size does not match the info.
OccupancyGrid fromOccupancyGridMsg(const nav_msgs::OccupancyGrid& msg, const LogOddsModel& model,
                                   const std::string& where);

/// The private parameters of a node (everything under `~`) as a ConfigReader, so that unknown
/// parameters are rejected with their name, like unknown keys of a config file.
ConfigReader privateParams(const ros::NodeHandle& private_nh);
/// XmlRpc value to YAML text (for ConfigReader).
std::string toYamlText(const XmlRpc::XmlRpcValue& value);

/// Publishes the processing times gathered since the last call (when there are any) on `pub`,
/// a multilevel_mapping/Timing topic, as `module` of `robot_id`, and empties them.
void publishTimings(const ros::Publisher& pub, const std::string& robot_id, const char* module,
                    const ros::Time& stamp, std::vector<double>& samples_ms);

}  // namespace mlm::ros_conversions
