#include "robot_localization_ros.hpp"

#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/pose_bytes.hpp"
#include "multilevel_mapping/follower/sensor_conversions.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"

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
  localizer_.requestGlobalLocalization();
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
    const Observation observation = observationFromScan(input.scan, input.attitude, *T_base_lidar_,
                                                        config_.localization.observation);
    // The filter runs on horizontal odometry ("hodom"); tf map -> odom uses the raw one.
    const Pose2 T_hodom_base = horizontal_odometry_.update(input.T_odom_base, input.attitude.pitch_rad);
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

void writeAttitude(bytes::Writer& out, const follower::Attitude& attitude) {
  out.f64(attitude.roll_rad);
  out.f64(attitude.pitch_rad);
  out.u8(attitude.gyro_yaw_rad.has_value());
  out.f64(attitude.gyro_yaw_rad.value_or(0.0));
}

follower::Attitude readAttitude(bytes::Reader& in) {
  follower::Attitude attitude;
  attitude.roll_rad = in.f64();
  attitude.pitch_rad = in.f64();
  const bool has_gyro = bytes::readFlag(in, "has a gyro yaw");
  const double gyro = in.f64();
  if (has_gyro) attitude.gyro_yaw_rad = gyro;
  return attitude;
}

// The samples and scans waiting to be matched: without them the first scan after a restart
// would find no odometry before its stamp.
void writeSyncState(bytes::Writer& out, const follower::ScanSynchronizer::State& sync) {
  out.u64(sync.odometry.size());
  for (const auto& sample : sync.odometry) {
    out.f64(sample.stamp_s);
    bytes::writePose(out, sample.T_odom_base);
  }
  out.u64(sync.attitude.size());
  for (const auto& sample : sync.attitude) {
    out.f64(sample.stamp_s);
    writeAttitude(out, sample.attitude);
  }
  out.u64(sync.scans.size());
  for (const follower::Scan& scan : sync.scans) {
    out.f64(scan.stamp_s);
    out.f64(scan.angle_min_rad);
    out.f64(scan.angle_increment_rad);
    out.f64(scan.range_min_m);
    out.f64(scan.range_max_m);
    out.u64(scan.ranges_m.size());
    out.raw(scan.ranges_m.data(), scan.ranges_m.size() * sizeof(float));
  }
  out.u64(sync.dropped_scans);
  out.u64(sync.dropped_without_odometry);
  out.u64(sync.dropped_without_attitude);
}

follower::ScanSynchronizer::State readSyncState(bytes::Reader& in) {
  follower::ScanSynchronizer::State sync;
  for (std::uint64_t i = bytes::readCount(in, 56, "odometry samples"); i > 0; --i) {
    const double stamp_s = in.f64();
    sync.odometry.push_back({stamp_s, bytes::readPose<Pose2>(in, "an odometry sample")});
  }
  for (std::uint64_t i = bytes::readCount(in, 33, "attitude samples"); i > 0; --i) {
    const double stamp_s = in.f64();
    sync.attitude.push_back({stamp_s, readAttitude(in)});
  }
  for (std::uint64_t i = bytes::readCount(in, 48, "scans"); i > 0; --i) {
    follower::Scan scan;
    scan.stamp_s = in.f64();
    scan.angle_min_rad = in.f64();
    scan.angle_increment_rad = in.f64();
    scan.range_min_m = in.f64();
    scan.range_max_m = in.f64();
    const std::uint64_t ranges = bytes::readCount(in, sizeof(float), "ranges");
    scan.ranges_m.resize(ranges);
    std::memcpy(scan.ranges_m.data(), in.raw(ranges * sizeof(float)), ranges * sizeof(float));
    sync.scans.push_back(std::move(scan));
  }
  sync.dropped_scans = in.u64();
  sync.dropped_without_odometry = in.u64();
  sync.dropped_without_attitude = in.u64();
  return sync;
}

}  // namespace

void RobotLocalizationRos::saveState(bytes::Writer& out) const {
  out.raw(kStateMagic, 4);
  out.u32(kStateFormat);
  const HorizontalOdometry::State odometry = horizontal_odometry_.state();
  bytes::writeOptionalPose(out, odometry.last_raw);
  bytes::writePose(out, odometry.horizontal);
  const follower::GyroYawIntegrator::State gyro = gyro_yaw_.state();
  out.u8(gyro.last_stamp_s.has_value());
  out.f64(gyro.last_stamp_s.value_or(0.0));
  out.f64(gyro.yaw_rad);
  writeSyncState(out, sync_.state());
  bytes::writeOptionalPose(out, start_pose_);
  // The mount too: looking it up again in tf would wait for a simulator that waits for us.
  bytes::writeOptionalPose(out, T_base_lidar_);
  localizer_.saveState(out);
}

void RobotLocalizationRos::loadState(bytes::Reader& in) {
  in.expectMagic(kStateMagic, "localization state");
  if (const std::uint32_t format = in.u32(); format != kStateFormat) {
    in.fail("localization state format " + std::to_string(format) + ", this build reads " +
            std::to_string(kStateFormat));
  }
  HorizontalOdometry::State odometry;
  odometry.last_raw = bytes::readOptionalPose<Pose2>(in, "the last odometry pose");
  odometry.horizontal = bytes::readPose<Pose2>(in, "the horizontal odometry pose");
  follower::GyroYawIntegrator::State gyro;
  const bool has_stamp = in.u8() != 0;
  const double stamp_s = in.f64();
  if (has_stamp) gyro.last_stamp_s = stamp_s;
  gyro.yaw_rad = in.f64();
  follower::ScanSynchronizer::State sync = readSyncState(in);
  const std::optional<Pose3> start_pose = bytes::readOptionalPose<Pose3>(in, "the start pose");
  const std::optional<Pose3> T_base_lidar = bytes::readOptionalPose<Pose3>(in, "the lidar mount");
  localizer_.loadState(in);  // last: it throws before changing anything, and nothing above did
  horizontal_odometry_.restore(odometry);
  gyro_yaw_.restore(gyro);
  sync_.restore(std::move(sync));
  start_pose_ = start_pose;
  if (T_base_lidar) T_base_lidar_ = T_base_lidar;
  layout_ = localizer_.filter().layout();
}

}  // namespace mlm::base_station
