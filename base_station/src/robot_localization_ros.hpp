// The base station's localization of one robot, wired to ROS: the robot's scan, odometry and
// IMU in, its pose in the merged map, its particles and level out; an initial-pose topic and a
// global-localization service. The algorithm is RobotLocalizer (ROS-free).
#pragma once

#include "multilevel_mapping/base_station/base_station.hpp"
#include "multilevel_mapping/base_station/node_config.hpp"
#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"
#include "multilevel_mapping/ros/input_journal.hpp"

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>

#include <functional>
#include <map>
#include <optional>
#include <string>

namespace mlm::base_station {

class RobotLocalizationRos {
 public:
  /// Subscribes /<robot>/{scan, odom, imu, initialpose}, advertises /<robot>/mcl/{pose,
  /// particles, level} and the service /<robot>/global_localization. Each localized pose is
  /// handed to `station` (for the report) and timed as module `base_station_localization`; the
  /// bytes of the sensor messages count as sent by the robot. The four inputs go through
  /// `journal`, which must outlive this.
  RobotLocalizationRos(ros::NodeHandle& nh, const std::string& robot,
                       const BaseStationNodeConfig& config, const LevelLayout& layout,
                       BaseStation& station, tf2_ros::Buffer& tf_buffer,
                       tf2_ros::TransformBroadcaster& tf_broadcaster,
                       std::function<void()> on_consumed, ros_journal::InputJournal& journal);

  /// The merged maps, after each merge: matched to the file layout's levels by height (without
  /// one, each merged level is its own, and a layout from a robot's ramps names them by the
  /// merged ids).
  void setMaps(const std::map<LevelId, MergedLevel>& merged);
  /// A new layout from a robot's ramps (localization/ramps_robot), in `map`, with merged ids.
  void setLayout(LevelLayout layout);
  /// The robot's known start pose in `map` (from <robot>/initial_pose): the filter starts there.
  void setStartPose(const Pose3& T_map_base);
  /// The robot's own height estimate in `map` at `stamp_s` (its pose moved by its placement).
  void setOwnHeight(double stamp_s, double z_m) { own_height_ = {stamp_s, z_m}; }
  /// The stamp of the newest scan consumed (localized, or skipped with a warning).
  std::optional<ros::Time> lastConsumedStamp() const { return last_consumed_; }
  bool scanConnected() const { return scan_sub_.getNumPublishers() > 0; }

  /// The filter, its odometry integration and a start pose still waiting for its map, for the
  /// base station's checkpoint (the maps come from the merge, the lidar mount from tf).
  void saveState(bytes::Writer& out) const;
  /// Restores saveState's bytes; throws InputError, changing nothing, when they are bad.
  void loadState(bytes::Reader& in);

 private:
  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg);
  void onOdometry(const nav_msgs::Odometry::ConstPtr& msg);
  void onImu(const sensor_msgs::Imu::ConstPtr& msg);
  void onInitialPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg);
  bool onGlobalLocalization(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response);
  bool lookUpLidarMount(const std::string& lidar_frame);
  void processReady();
  void consumed(const ros::Time& stamp);
  void checkOwnHeight(double stamp_s, const Pose2& T_hodom_base, Observation& observation);
  void publish(const ros::Time& stamp, const follower::SyncedScan& input,
               const Pose2& T_hodom_base);
  LevelId levelAt(double z_m) const;

  std::string robot_;
  const BaseStationNodeConfig& config_;
  LevelLayout layout_;
  BaseStation& station_;
  tf2_ros::Buffer& tf_buffer_;
  tf2_ros::TransformBroadcaster& tf_broadcaster_;
  RobotLocalizer localizer_;
  std::optional<std::pair<double, double>> own_height_;  // (stamp [s], z in map [m])
  HeightCheck height_check_;
  follower::ScanSynchronizer sync_;
  follower::GyroYawIntegrator gyro_yaw_;
  HorizontalOdometry horizontal_odometry_;
  std::optional<Pose3> T_base_lidar_;
  std::optional<Pose3> start_pose_;  // applied once the first map is there
  std::optional<ros::Time> last_consumed_;
  std::function<void()> on_consumed_;  // the node's lockstep acknowledgement
  ros::Subscriber scan_sub_, odom_sub_, imu_sub_, initial_pose_sub_;
  ros::Publisher pose_pub_, particles_pub_, level_pub_;
  ros::ServiceServer global_srv_;
  // A call of the service, as a journaled message: a restarted base station replays it in order.
  boost::function<void(const std_msgs::Empty::ConstPtr&)> request_global_;
};

}  // namespace mlm::base_station
