#include "robot_localization_ros.hpp"

#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/follower/sensor_conversions.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"

#include <boost/make_shared.hpp>
#include <geometry_msgs/PoseArray.h>
#include <std_msgs/Int32.h>

#include <chrono>
#include <cmath>
#include <cstring>

namespace mlm::base_station {
namespace topics {
// Per robot, relative to /<robot>/.
constexpr char kScan[] = "scan";
constexpr char kOdom[] = "odom";
constexpr char kImu[] = "imu";
constexpr char kInitialPose[] = "initialpose";  // as rviz's "2D Pose Estimate"
constexpr char kPose[] = "mcl/pose";
constexpr char kParticles[] = "mcl/particles";
constexpr char kLevel[] = "mcl/level";
constexpr char kGlobalLocalization[] = "global_localization";
}  // namespace topics

// x, y, yaw in a 6x6 (x y z roll pitch yaw) pose covariance.
constexpr int kPlanar[3] = {0, 1, 5};

RobotLocalizationRos::RobotLocalizationRos(ros::NodeHandle& nh, const std::string& robot,
                                           const BaseStationNodeConfig& config,
                                           const LevelLayout& layout, BaseStation& station,
                                           tf2_ros::Buffer& tf_buffer,
                                           tf2_ros::TransformBroadcaster& tf_broadcaster,
                                           std::function<void()> on_consumed,
                                           ros_journal::InputJournal& journal)
    : robot_(robot),
      config_(config),
      layout_(layout),
      station_(station),
      tf_buffer_(tf_buffer),
      tf_broadcaster_(tf_broadcaster),
      localizer_(config.localization.localizer, layout),
      height_check_(config.localization.height_check),
      on_consumed_(std::move(on_consumed)) {
  const std::string ns = "/" + robot + "/";
  // Deep queues, as the follower's: lockstep waits for every scan to be consumed.
  // Each through the journal, so that a restarted base station replays them.
  const std::string scan = ns + topics::kScan, odom = ns + topics::kOdom, imu = ns + topics::kImu,
                    initial_pose = ns + topics::kInitialPose;
  scan_sub_ = nh.subscribe<sensor_msgs::LaserScan>(
      scan, 1000, journal.wrap<sensor_msgs::LaserScan>(scan, [this](const auto& msg) { onScan(msg); }));
  odom_sub_ = nh.subscribe<nav_msgs::Odometry>(
      odom, 2000, journal.wrap<nav_msgs::Odometry>(odom, [this](const auto& msg) { onOdometry(msg); }));
  imu_sub_ = nh.subscribe<sensor_msgs::Imu>(
      imu, 2000, journal.wrap<sensor_msgs::Imu>(imu, [this](const auto& msg) { onImu(msg); }));
  initial_pose_sub_ = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
      initial_pose, 1,
      journal.wrap<geometry_msgs::PoseWithCovarianceStamped>(
          initial_pose, [this](const auto& msg) { onInitialPose(msg); }));
  pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>(ns + topics::kPose, 10);
  particles_pub_ = nh.advertise<geometry_msgs::PoseArray>(ns + topics::kParticles, 2);
  level_pub_ = nh.advertise<std_msgs::Int32>(ns + topics::kLevel, 10, true);
  request_global_ = journal.wrap<std_msgs::Empty>(
      ns + topics::kGlobalLocalization, [this](const auto&) { localizer_.requestGlobalLocalization(); });
  global_srv_ = nh.advertiseService(ns + topics::kGlobalLocalization,
                                    &RobotLocalizationRos::onGlobalLocalization, this);
  if (config.localization.global_without_start_pose) localizer_.requestGlobalLocalization();
}

LevelId RobotLocalizationRos::levelAt(double z_m) const {
  if (!config_.localization.level_layout_file.empty()) {
    return nearestLevel(layout_, z_m).value_or(0);
  }
  // The merged levels' ids, which a layout from a robot's ramps uses too.
  return station_.levelAt(z_m);
}

void RobotLocalizationRos::setLayout(LevelLayout layout) {
  layout_ = layout;
  if (const std::optional<LevelId> moved = localizer_.setLayout(std::move(layout))) {
    ROS_INFO("[%s] localization: its path crossed a ramp that the layout holds only now: on level "
             "%d", robot_.c_str(), *moved);
  }
}

void RobotLocalizationRos::setMaps(const std::map<LevelId, MergedLevel>& merged) {
  for (const auto& [level, merged_level] : merged) {
    if (merged_level.grid.width() == 0 || merged_level.grid.height() == 0) continue;
    if (config_.localization.level_layout_file.empty()) {
      // No layout, or one from a robot's ramps: its ids are the merged levels'.
      localizer_.setLevelMap(level, merged_level.grid, merged_level.height_m);
      continue;
    }
    const LevelId id = levelAt(merged_level.height_m);
    const double dz = std::abs(layout_.find(id)->height_m - merged_level.height_m);
    if (dz <= config_.core.level_tolerance_m) {
      localizer_.setLevelMap(id, merged_level.grid, layout_.find(id)->height_m);
    } else {
      ROS_WARN_THROTTLE(10.0, "[%s] merged level %d at %.2f m is no level of the layout %s: not "
                        "used for localization", robot_.c_str(), level, merged_level.height_m,
                        config_.localization.level_layout_file.c_str());
    }
  }
  if (start_pose_ && localizer_.hasMap()) setStartPose(*start_pose_);
}

void RobotLocalizationRos::setStartPose(const Pose3& T_map_base) {
  const Eigen::Vector3d std(0.05, 0.05, 0.02);  // what a known start pose is good for [m, rad]
  const double z_m = T_map_base.translation().z();
  const LevelId level = levelAt(z_m);
  if (config_.localization.level_layout_file.empty() && layout_.find(level) == nullptr &&
      !localizer_.filter().hasMap(level)) {
    // The start level is known from the start pose itself: the filter starts now and follows
    // odometry until its map comes, instead of starting then at a pose the robot has left.
    layout_.levels.push_back({level, z_m, {}});
    localizer_.setLayout(layout_);
  }
  try {
    localizer_.setInitialPose(toPose2(T_map_base), std.cwiseAbs2().asDiagonal(), level);
    start_pose_.reset();
  } catch (const InputError&) {
    start_pose_ = T_map_base;  // no map of its level yet (and no layout): at the first map
  }
}

void RobotLocalizationRos::onInitialPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg) {
  if (!msg->header.frame_id.empty() && msg->header.frame_id != config_.map_frame) {
    ROS_ERROR("[%s] initialpose in frame '%s', expected '%s': ignored", robot_.c_str(),
              msg->header.frame_id.c_str(), config_.map_frame.c_str());
    return;
  }
  const Pose3 pose = ros_conversions::fromPoseMsg(msg->pose.pose);
  Eigen::Matrix3d covariance;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      covariance(r, c) = msg->pose.covariance[static_cast<std::size_t>(6 * kPlanar[r] + kPlanar[c])];
    }
  }
  try {
    localizer_.setInitialPose(toPose2(pose), covariance, levelAt(pose.translation().z()));
    ROS_INFO("[%s] localization reset to the initial pose given", robot_.c_str());
  } catch (const InputError& e) {
    ROS_ERROR("[%s] initialpose ignored: %s", robot_.c_str(), e.what());
  }
}

bool RobotLocalizationRos::onGlobalLocalization(std_srvs::Trigger::Request&,
                                                std_srvs::Trigger::Response& response) {
  request_global_(boost::make_shared<const std_msgs::Empty>());
  response.success = true;
  response.message = "global localization at the next scan that finds a map";
  return true;
}

bool RobotLocalizationRos::lookUpLidarMount(const std::string& lidar_frame) {
  try {
    const geometry_msgs::TransformStamped T = tf_buffer_.lookupTransform(
        robot_ + "/base_link", lidar_frame, ros::Time(0), ros::Duration(0.5));
    geometry_msgs::Pose pose;
    pose.position.x = T.transform.translation.x;
    pose.position.y = T.transform.translation.y;
    pose.position.z = T.transform.translation.z;
    pose.orientation = T.transform.rotation;
    T_base_lidar_ = ros_conversions::fromPoseMsg(pose);
  } catch (const tf2::TransformException& e) {
    ROS_WARN_THROTTLE(5.0, "[%s] localization: no tf %s/base_link -> %s yet (%s): scans wait for "
                      "the robot's static transform", robot_.c_str(), robot_.c_str(),
                      lidar_frame.c_str(), e.what());
  }
  return T_base_lidar_.has_value();
}

void RobotLocalizationRos::onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
  station_.addBytesReceived(robot_, ros::serialization::serializationLength(*msg));
  if (const auto problem = follower::scanShapeProblem(msg->angle_min, msg->angle_max,
                                                      msg->angle_increment, msg->ranges.size())) {
    ROS_WARN_THROTTLE(5.0, "[%s] localization: scan at %.3f s skipped: %s", robot_.c_str(),
                      msg->header.stamp.toSec(), problem->c_str());
    consumed(msg->header.stamp);
    return;
  }
  if (!T_base_lidar_ && !lookUpLidarMount(msg->header.frame_id)) {
    consumed(msg->header.stamp);
    return;
  }
  if (!sync_.addScan(follower::fromLaserScanMsg(*msg))) {
    ROS_WARN_THROTTLE(5.0, "[%s] localization: scan at %.3f s is older than the previous one: "
                      "dropped", robot_.c_str(), msg->header.stamp.toSec());
    consumed(msg->header.stamp);
  }
  processReady();
}

void RobotLocalizationRos::onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  station_.addBytesReceived(robot_, ros::serialization::serializationLength(*msg));
  sync_.addOdometry(msg->header.stamp.toSec(), toPose2(ros_conversions::fromPoseMsg(msg->pose.pose)));
  processReady();
}

void RobotLocalizationRos::onImu(const sensor_msgs::Imu::ConstPtr& msg) {
  station_.addBytesReceived(robot_, ros::serialization::serializationLength(*msg));
  sync_.addAttitude(msg->header.stamp.toSec(), follower::attitudeFromImuMsg(*msg, gyro_yaw_));
  processReady();
}

void RobotLocalizationRos::processReady() {
  for (const follower::SyncedScan& input : sync_.popReady()) {
    const auto start = std::chrono::steady_clock::now();
    Observation observation = observationFromScan(input.scan, input.attitude, *T_base_lidar_,
                                                  config_.localization.observation);
    // The filter runs on horizontal odometry ("hodom"); tf map -> odom uses the raw one.
    const Pose2 T_hodom_base = horizontal_odometry_.update(input.T_odom_base, input.attitude.pitch_rad);
    checkOwnHeight(input.scan.stamp_s, T_hodom_base, observation);
    const RobotLocalizerUpdate result = localizer_.update(input.scan.stamp_s, T_hodom_base, observation);
    const ros::Time stamp(input.scan.stamp_s);
    if (result.filter.status == UpdateStatus::kNonFiniteOdometry ||
        result.filter.status == UpdateStatus::kNonFiniteEndpoint) {
      ROS_WARN_THROTTLE(5.0, "[%s] localization: scan at %.3f s skipped: %s", robot_.c_str(),
                        input.scan.stamp_s, describe(result.filter.status));
    }
    if (result.global_seeded) {
      station_.addGlobalLocalization(robot_, input.scan.stamp_s);
      ROS_INFO("[%s] global localization from %zu scan-matched hypotheses", robot_.c_str(),
               result.hypotheses);
    }
    if (result.verified_reseed) {
      ROS_WARN("[%s] localization: the robot was not where the filter thought (kidnapped?); "
               "relocalized on a verified scan match", robot_.c_str());
    }
    station_.addTimings("base_station_localization",
                        {std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - start).count()});
    publish(stamp, input, T_hodom_base);
    consumed(stamp);
  }
}

// A robot that climbed onto a floor no known ramp joins yet sees that floor, not the one its
// estimate is on: odometry alone until a ramp (a leader's, or the one it drove) joins them.
void RobotLocalizationRos::checkOwnHeight(double stamp_s, const Pose2& T_hodom_base,
                                          Observation& observation) {
  if (!own_height_ || observation.endpoints_in_base.empty() ||
      std::abs(own_height_->first - stamp_s) > 1.0) {
    return;
  }
  const std::optional<Pose3> estimate = localizer_.poseInMap(T_hodom_base);
  if (!estimate) return;
  const bool gave_up = height_check_.gaveUp();
  if (height_check_.mismatch(stamp_s, own_height_->second, estimate->translation().z())) {
    ROS_INFO_THROTTLE(5.0, "[%s] localization: its own height %.2f m is %.2f m off its estimate's "
                      "(%.2f m): odometry only until a ramp joins the two", robot_.c_str(),
                      own_height_->second, own_height_->second - estimate->translation().z(),
                      estimate->translation().z());
    observation.endpoints_in_base.clear();
  } else if (height_check_.gaveUp() && !gave_up) {
    ROS_WARN("[%s] localization: its own height disagreed with its estimate's for %.0f s: taken "
             "as no height estimate, not checked again", robot_.c_str(),
             config_.localization.height_check.give_up_s);
  }
}

void RobotLocalizationRos::consumed(const ros::Time& stamp) {
  last_consumed_ = stamp;
  if (on_consumed_) on_consumed_();
}

void RobotLocalizationRos::publish(const ros::Time& stamp, const follower::SyncedScan& input,
                                   const Pose2& T_hodom_base) {
  const auto estimate = localizer_.estimate();
  const auto pose = localizer_.poseInMap(T_hodom_base);
  if (!estimate || !pose) return;
  station_.addLocalization(robot_, input.scan.stamp_s, *pose);
  geometry_msgs::PoseWithCovarianceStamped msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = config_.map_frame;
  msg.pose.pose = ros_conversions::toPoseMsg(*pose);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      msg.pose.covariance[static_cast<std::size_t>(6 * kPlanar[r] + kPlanar[c])] = estimate->covariance(r, c);
    }
  }
  pose_pub_.publish(msg);
  std_msgs::Int32 level;
  level.data = estimate->level;
  level_pub_.publish(level);
  if (particles_pub_.getNumSubscribers() > 0) {
    geometry_msgs::PoseArray particles;
    particles.header = msg.header;
    for (const Particle& p : localizer_.filter().particles()) {
      particles.poses.push_back(ros_conversions::toPoseMsg(
          makePose3(Vector3(p.x_m, p.y_m, localizer_.filter().heightOf(p)), 0, 0, p.yaw_rad)));
    }
    particles_pub_.publish(particles);
  }
  if (config_.localization.publish_tf) {
    const Pose2 T_map_odom = toPose2(*pose) * input.T_odom_base.inverse();
    geometry_msgs::TransformStamped tf;
    tf.header = msg.header;
    tf.child_frame_id = robot_ + "/odom";
    tf.transform = ros_conversions::toTransformMsg(makePose3(
        Vector3(T_map_odom.translation().x(), T_map_odom.translation().y(), estimate->z_m), 0, 0,
        yawOf(T_map_odom)));
    tf_broadcaster_.sendTransform(tf);
  }
}

namespace {

constexpr char kStateMagic[4] = {'M', 'L', 'R', 'L'};
constexpr std::uint32_t kStateFormat = 1;

}  // namespace

void RobotLocalizationRos::saveState(bytes::Writer& out) const {
  out.header(kStateMagic, kStateFormat);
  horizontal_odometry_.saveState(out);
  gyro_yaw_.saveState(out);
  sync_.saveState(out);
  bytes::writeOptionalPose(out, start_pose_);
  // The mount too: looking it up again in tf would wait for a simulator that waits for us.
  bytes::writeOptionalPose(out, T_base_lidar_);
  localizer_.saveState(out);
}

void RobotLocalizationRos::loadState(bytes::Reader& in) {
  in.expectHeader(kStateMagic, kStateFormat, "localization state");
  // Into copies, so that bad bytes change nothing.
  HorizontalOdometry odometry;
  odometry.loadState(in);
  follower::GyroYawIntegrator gyro;
  gyro.loadState(in);
  follower::ScanSynchronizer sync = sync_;
  sync.loadState(in);
  const std::optional<Pose3> start_pose = bytes::readOptionalPose<Pose3>(in, "the start pose");
  const std::optional<Pose3> T_base_lidar = bytes::readOptionalPose<Pose3>(in, "the lidar mount");
  localizer_.loadState(in);  // last: it throws before changing anything, and nothing above did
  horizontal_odometry_ = odometry;
  gyro_yaw_ = gyro;
  sync_ = std::move(sync);
  start_pose_ = start_pose;
  if (T_base_lidar) T_base_lidar_ = T_base_lidar;
  layout_ = localizer_.filter().layout();
}

}  // namespace mlm::base_station
