// How a robot joins the team: its mapping node announces itself, latched, on /team/members, and
// the base station (discovery) subscribes to its topics from then on. A latched topic with one
// publisher per robot hands a subscriber every robot's announcement, whenever it connects.
#pragma once

#include <multilevel_mapping/TeamMember.h>
#include <ros/names.h>
#include <ros/ros.h>

#include <string>

namespace mlm::team {

constexpr char kMembersTopic[] = "/team/members";

/// The robot of node handle `nh`'s namespace: its name without the leading slash.
inline std::string robotOfNamespace(const ros::NodeHandle& nh) {
  std::string ns = nh.getNamespace();
  while (!ns.empty() && ns.front() == '/') ns.erase(0, 1);
  return ns;
}

/// Whether `robot` can be a robot's name: a valid ROS name without the leading slash (why not in
/// `*problem`, when ROS says).
inline bool isRobotName(const std::string& robot, std::string* problem) {
  std::string why;
  const bool ok = !robot.empty() && robot.front() != '/' && ros::names::validate(robot, why);
  if (problem != nullptr) *problem = why;
  return ok;
}

/// Announces `nh`'s robot in `role` (TeamMember::LEADER or FOLLOWER); keep the publisher for as
/// long as the node runs, the announcement lasts as long as it.
inline ros::Publisher announce(ros::NodeHandle& nh, const std::string& role, bool linked) {
  ros::Publisher pub = nh.advertise<multilevel_mapping::TeamMember>(kMembersTopic, 1, true);
  multilevel_mapping::TeamMember member;
  member.robot = robotOfNamespace(nh);
  member.role = role;
  member.linked = linked;
  member.node = ros::this_node::getName();
  pub.publish(member);
  return pub;
}

}  // namespace mlm::team
