// leader_node: the leader's pipeline core on ROS topics. Subscribes to its 3D LiDAR clouds,
// wheel odometry and IMU; publishes its pose, tf <robot>/map -> <robot>/odom, the edge features
// F_L:A and their pseudo-scan, one LevelGrid (OM_A) per level, the ramps of its 2.5D map (where
// the base station lets a robot change level), its processing times and a frame_done
// acknowledgement per cloud for the simulator's lockstep. With a ramp detector model it also
// detects ramps in the camera's images, measures them with the LiDAR turn of the same time,
// publishes every detection and, for each new ramp, its entrance as a goal for the follower.
// At the end of a simulated run (and on shutdown) it writes the 2.5D map to export_dir.
// With checkpoint/dir set it checkpoints its map every checkpoint/period_s and journals its
// inputs, and a restarted node (respawn) resumes from the two.
#include "multilevel_mapping/follower/sensor_conversions.hpp"
#include "multilevel_mapping/leader/cloud_conversions.hpp"
#include "multilevel_mapping/leader/leader_export.hpp"
#include "multilevel_mapping/leader/node_config.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/ros/link_ros.hpp"
#include "multilevel_mapping/ros/node_checkpoint.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "multilevel_mapping/ros/team_member.hpp"

#include <multilevel_mapping/EdgeFeatures.h>
#include <multilevel_mapping/LevelGrid.h>
#include <multilevel_mapping/RampDetections.h>
#include <multilevel_mapping/SimStatus.h>
#include <multilevel_mapping/SurfaceRamps.h>
#include <multilevel_mapping/Timing.h>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>

namespace mlm::leader {
namespace topics {
constexpr char kPoints[] = "points";
constexpr char kOdom[] = "odom";
constexpr char kImu[] = "imu";
constexpr char kSimStatus[] = "/sim/status";
constexpr char kPose[] = "pose";
constexpr char kScan[] = "scan";  // the pseudo-scan: what the base station localizes with
constexpr char kEdgeFeatures[] = "edge_features";
constexpr char kLevelGrid[] = "level_grid";
constexpr char kSurfaceRamps[] = "surface_ramps";
constexpr char kTiming[] = "timing";
constexpr char kFrameDone[] = "frame_done";
constexpr char kImage[] = "camera/image_raw";
constexpr char kCameraInfo[] = "camera/camera_info";
constexpr char kRampDetections[] = "ramp_detections";
constexpr char kRampGoal[] = "ramp_goal";  // the entrance of each new ramp, for the follower
}  // namespace topics

Pose3 poseOf(const geometry_msgs::TransformStamped& T) {
  geometry_msgs::Pose pose;
  pose.position.x = T.transform.translation.x;
  pose.position.y = T.transform.translation.y;
  pose.position.z = T.transform.translation.z;
  pose.orientation = T.transform.rotation;
  return ros_conversions::fromPoseMsg(pose);
}

geometry_msgs::Point pointMsg(const Vector3& p) {
  geometry_msgs::Point msg;
  msg.x = p.x();
  msg.y = p.y();
  msg.z = p.z();
  return msg;
}

class LeaderNode {
  /// One mapped LiDAR turn, kept for the camera images around it.
  struct RecentCloud {
    double stamp_s = 0.0;
    Pose3 T_map_base = Pose3::Identity();
    Points points_in_map;
  };
 public:
  LeaderNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh), tf_listener_(tf_buffer_) {
    ConfigReader params = ros_conversions::privateParams(private_nh);
    std::string ns = nh_.getNamespace();
    ns.erase(std::remove(ns.begin(), ns.end(), '/'), ns.end());
    loadLeaderNodeConfig(params, ns.empty() ? "leader" : ns, config_);
    checkpoint_.configure(config_.robot_id, config_.checkpoint);
    // A resumed map needs the link queue it fed: without a folder of its own the queue lives in
    // the checkpoint's. Either goes with a checkpoint not resumed, so that an old map's packets
    // never reach this run; only the checkpoint's own is removed with it at the end.
    if (checkpoint_.enabled() && config_.link.enabled) {
      const bool owned = config_.link.queue_dir.empty();
      if (owned) {
        config_.link.queue_dir = (std::filesystem::path(config_.checkpoint.dir) / kLinkQueueFolder).string();
      }
      checkpoint_.setCompanion(config_.link.queue_dir, owned);
    }
    pose_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(topics::kPose, 100);
    scan_pub_ = nh_.advertise<sensor_msgs::LaserScan>(topics::kScan, 100);
    features_pub_ = nh_.advertise<multilevel_mapping::EdgeFeatures>(topics::kEdgeFeatures, 10);
    grid_pub_ = nh_.advertise<multilevel_mapping::LevelGrid>(topics::kLevelGrid, 10, true);
    ramps_pub_ = nh_.advertise<multilevel_mapping::SurfaceRamps>(topics::kSurfaceRamps, 1, true);
    timing_pub_ = nh_.advertise<multilevel_mapping::Timing>(topics::kTiming, 10);
    // Deep queues: a mapper would rather lag than lose turns.
    points_sub_ = subscribe<sensor_msgs::PointCloud2>(topics::kPoints, 100, &LeaderNode::onCloud);
    odom_sub_ = subscribe<nav_msgs::Odometry>(topics::kOdom, 2000, &LeaderNode::onOdometry);
    imu_sub_ = subscribe<sensor_msgs::Imu>(topics::kImu, 2000, &LeaderNode::onImu);
    status_sub_ = subscribe<multilevel_mapping::SimStatus>(topics::kSimStatus, 1, &LeaderNode::onSimStatus);
    // After the subscriptions: a lockstep simulator starts once this topic has a publisher and
    // its publisher is connected to the sensor topics it subscribes to (per the master).
    done_pub_ = nh_.advertise<std_msgs::Header>(topics::kFrameDone, 100);
    startRampDetector();
    std::optional<checkpoint::Sections> resumed;
    if (checkpoint_.enabled()) resumed = loadCheckpoint();
    if (config_.link.enabled) {
      link_.emplace(nh_, config_.robot_id, config_.link);
      if (resumed) {
        checkpoint_.loadPart(*resumed, "link", [this](bytes::Reader& in) { link_->loadState(in); });
      }
    }
    if (checkpoint_.enabled()) resume(resumed.has_value());
    // Last: a base station that discovers robots subscribes to what is advertised by now.
    team_pub_ = team::announce(nh_, multilevel_mapping::TeamMember::LEADER, config_.link.enabled);
  }

  ~LeaderNode() { exportMap(); }

  /// At the end of the run (the simulator said done) the checkpoint is not needed any more.
  void finish() {
    if (!checkpoint_.enabled() || !final_stamp_) return;
    checkpoint_.remove(link_ && link_->reportUnsent());  // the queue (a companion) kept then
  }

 private:
  // Every input but the camera goes through the journal (once the checkpoint folder is set): a
  // restarted leader replays what came after its checkpoint.
  template <typename Message>
  ros::Subscriber subscribe(const std::string& topic, std::uint32_t queue,
                            void (LeaderNode::*handle)(const boost::shared_ptr<const Message>&)) {
    return ros_checkpoint::subscribeJournaled(nh_, checkpoint_, topic, queue, this, handle);
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& msg) {
    const ros::Time stamp = msg->header.stamp;
    if (link_) link_->countRawSensorBytes(ros::serialization::serializationLength(*msg));
    if (const auto problem = cloudProblem(*msg)) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud at %.3f s on %s skipped: %s", config_.robot_id.c_str(),
                        stamp.toSec(), points_sub_.getTopic().c_str(), problem->c_str());
      acknowledge(stamp);
      return;
    }
    if (!mountKnown(msg->header.frame_id)) {
      acknowledge(stamp);
      return;
    }
    const std::size_t points = static_cast<std::size_t>(msg->width) * msg->height;
    if (points > static_cast<std::size_t>(config_.max_cloud_points)) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud at %.3f s has %zu points, more than max_cloud_points "
                        "%d: only the first %d are used (is this the right sensor?)",
                        config_.robot_id.c_str(), stamp.toSec(), points,
                        config_.max_cloud_points, config_.max_cloud_points);
    }
    if (!sync_.addCloud(fromPointCloud2(*msg))) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud at %.3f s is older than the previous one: dropped",
                        config_.robot_id.c_str(), stamp.toSec());
      acknowledge(stamp);
    }
    processReady();
  }

  void onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
    sync_.addOdometry(msg->header.stamp.toSec(), toPose2(ros_conversions::fromPoseMsg(msg->pose.pose)));
    processReady();
  }

  void onImu(const sensor_msgs::Imu::ConstPtr& msg) {
    sync_.addAttitude(msg->header.stamp.toSec(), follower::attitudeFromImuMsg(*msg, gyro_yaw_));
    processReady();
  }

  void onSimStatus(const multilevel_mapping::SimStatus::ConstPtr& msg) {
    if (msg->done && link_) link_->setRunDone();
    if (msg->done && !final_stamp_) {
      final_stamp_ = msg->header.stamp;
      finishIfDue();
    }
  }

  /// The LiDAR mount from tf, once; a cloud in a frame tf does not know is skipped.
  bool mountKnown(const std::string& frame_id) {
    if (mapper_ && frame_id == lidar_frame_) return true;
    if (mapper_) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud in frame '%s' skipped: this node maps clouds of '%s' "
                        "(one LiDAR per leader)", config_.robot_id.c_str(), frame_id.c_str(),
                        lidar_frame_.c_str());
      return false;
    }
    try {
      const Pose3 T_base_lidar = poseOf(tf_buffer_.lookupTransform(
          config_.base_frame, frame_id, ros::Time(0), ros::Duration(0.5)));
      const Vector3 rpy = rollPitchYawOf(T_base_lidar);
      for (int i = 0; i < 3; ++i) {
        config_.mapper.odometry.lidar_xyz_in_base_m[static_cast<std::size_t>(i)] = T_base_lidar.translation()[i];
        config_.mapper.odometry.lidar_rpy_in_base_rad[static_cast<std::size_t>(i)] = rpy[i];
      }
      mapper_.emplace(config_.mapper);
      lidar_frame_ = frame_id;
      T_base_lidar_ = T_base_lidar;
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud in frame '%s' skipped: no tf %s -> %s (%s); publish the "
                        "LiDAR's mount (robot_state_publisher or the simulator)",
                        config_.robot_id.c_str(), frame_id.c_str(), config_.base_frame.c_str(),
                        frame_id.c_str(), e.what());
    }
    return mapper_.has_value();
  }

  void processReady() {
    if (!mapper_) return;
    // A replay waits for the IMU as the live run did (the checkpoint holds whether it did).
    if (!checkpoint_.replaying()) sync_.setImuExpected(imu_sub_.getNumPublishers() > 0);
    for (const SyncedCloud& input : sync_.popReady()) {
      const LeaderScanResult result = mapper_->processCloud(input);
      const ros::Time stamp(input.cloud.stamp_s);
      last_stamp_ = stamp;
      warnAbout(result, input);
      if (!checkpoint_.replaying()) {  // replayed turns were timed before the crash
        scan_timings_ms_.push_back(result.times_ms.scan + result.times_ms.grid);
        odometry_timings_ms_.push_back(result.times_ms.odometry);
      }
      publishPose(result, input, stamp);
      rememberCloud(input, result.T_map_base);
      scan_pub_.publish(toLaserScanMsg(result.features.pseudo_scan, lidar_frame_));
      features_pub_.publish(toEdgeFeaturesMsg(result.features, input.cloud.stamp_s, lidar_frame_));
      if (result.level.new_level) {
        ROS_INFO("[%s] entered new level %d at height %.2f m", config_.robot_id.c_str(),
                 result.level.level, result.T_map_base.translation().z());
      }
      if ((stamp - last_grid_publish_).toSec() >= config_.publish_period_s) publishGrids();
      if ((stamp - last_ramps_publish_).toSec() >= config_.ramps_period_s) publishRamps();
      finishIfDue();
      acknowledge(stamp);
      if (checkpoint_.enabled() && !checkpoint_.replaying() &&
          (!last_checkpoint_stamp_ || (stamp - *last_checkpoint_stamp_).toSec() >= config_.checkpoint.period_s)) {
        last_checkpoint_stamp_ = stamp;
        writeCheckpoint();
      }
    }
    if (sync_.droppedClouds() > reported_dropped_) {
      reported_dropped_ = sync_.droppedClouds();
      ROS_WARN_THROTTLE(5.0, "[%s] %zu clouds dropped so far: no odometry around their stamps "
                        "(is %s published?)", config_.robot_id.c_str(), reported_dropped_,
                        odom_sub_.getTopic().c_str());
    }
  }

  /// Loads the detector; a model that does not load turns detection off, never the node.
  void startRampDetector() {
    ramps_ = RampTracker(config_.ramp_match_m, config_.ramp_confirmations);
    if (config_.ramp_detector.model_path.empty()) {
      ROS_INFO("[%s] no ramp_detector/model: no ramp detection", config_.robot_id.c_str());
      return;
    }
    // The images are subscribed to either way, so that one arriving for a detector that is off
    // says why it is not searched.
    image_sub_ = nh_.subscribe(topics::kImage, 10, &LeaderNode::onImage, this);
    try {
      detector_.emplace(config_.ramp_detector);
    } catch (const InputError& e) {
      detector_error_ = e.what();
      ROS_ERROR("[%s] ramp detector off: %s; mapping goes on without ramp detections",
                config_.robot_id.c_str(), e.what());
      return;
    }
    ROS_INFO("[%s] ramp detector %s loaded", config_.robot_id.c_str(),
             config_.ramp_detector.model_path.c_str());
    detections_pub_ = nh_.advertise<multilevel_mapping::RampDetections>(topics::kRampDetections, 20);
    ramp_goal_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(topics::kRampGoal, 10, true);
    info_sub_ = nh_.subscribe(topics::kCameraInfo, 1, &LeaderNode::onCameraInfo, this);
  }

  void onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
    if (msg->width == 0 || msg->height == 0 || !(msg->K[0] > 0.0) || !(msg->K[4] > 0.0)) {
      ROS_WARN_THROTTLE(5.0, "[%s] camera_info on %s has no intrinsics (%ux%u, fx %.1f, fy %.1f): "
                        "ramps are detected but not measured", config_.robot_id.c_str(),
                        info_sub_.getTopic().c_str(), msg->width, msg->height, msg->K[0], msg->K[4]);
      return;
    }
    camera_ = PinholeCamera{static_cast<int>(msg->width), static_cast<int>(msg->height),
                            msg->K[0], msg->K[4], msg->K[2], msg->K[5]};
  }

  void onImage(const sensor_msgs::Image::ConstPtr& msg) {
    if (!detector_) {
      ROS_WARN_THROTTLE(10.0, "[%s] images on %s are not searched for ramps: the ramp detector is "
                        "off (%s)", config_.robot_id.c_str(), image_sub_.getTopic().c_str(),
                        detector_error_.c_str());
      return;
    }
    pending_images_.push_back(msg);
    detectPendingImages();
  }

  /// Each waiting image, once a LiDAR turn at or after its stamp is mapped (or, when the turns
  /// stopped coming and kMaxPendingImages wait, at once), with the turn nearest to it in time.
  void detectPendingImages() {
    while (!pending_images_.empty()) {
      const sensor_msgs::Image& image = *pending_images_.front();
      const double stamp = image.header.stamp.toSec();
      const bool turn_after = !recent_clouds_.empty() && recent_clouds_.back().stamp_s >= stamp - 1e-6;
      if (!turn_after && pending_images_.size() < kMaxPendingImages) return;
      const RecentCloud* nearest = nullptr;
      for (const RecentCloud& cloud : recent_clouds_) {
        if (!nearest || std::abs(cloud.stamp_s - stamp) < std::abs(nearest->stamp_s - stamp)) {
          nearest = &cloud;
        }
      }
      if (nearest && std::abs(nearest->stamp_s - stamp) > kMaxImageCloudGapS) nearest = nullptr;
      detectRamps(image, nearest);
      pending_images_.pop_front();
    }
  }

  /// The image as contiguous RGB bytes; nullopt (with a warning) for an encoding we cannot read.
  std::optional<std::vector<std::uint8_t>> rgbOf(const sensor_msgs::Image& image) {
    const bool bgr = image.encoding == "bgr8";
    if (image.encoding != "rgb8" && !bgr) {
      ROS_WARN_THROTTLE(5.0, "[%s] image at %.3f s on %s has encoding '%s': the ramp detector "
                        "takes rgb8 or bgr8; skipped", config_.robot_id.c_str(),
                        image.header.stamp.toSec(), image_sub_.getTopic().c_str(),
                        image.encoding.c_str());
      return std::nullopt;
    }
    const std::size_t row = static_cast<std::size_t>(image.width) * 3;
    if (image.step < row || image.data.size() < static_cast<std::size_t>(image.step) * image.height) {
      ROS_WARN_THROTTLE(5.0, "[%s] image at %.3f s on %s: %zu bytes, step %u for %ux%u %s: "
                        "skipped", config_.robot_id.c_str(), image.header.stamp.toSec(),
                        image_sub_.getTopic().c_str(), image.data.size(), image.step, image.width,
                        image.height, image.encoding.c_str());
      return std::nullopt;
    }
    std::vector<std::uint8_t> rgb(row * image.height);
    for (std::size_t y = 0; y < image.height; ++y) {
      const std::uint8_t* in = image.data.data() + y * image.step;
      std::uint8_t* out = rgb.data() + y * row;
      for (std::size_t x = 0; x < image.width; ++x) {
        out[3 * x] = in[3 * x + (bgr ? 2 : 0)];
        out[3 * x + 1] = in[3 * x + 1];
        out[3 * x + 2] = in[3 * x + (bgr ? 0 : 2)];
      }
    }
    return rgb;
  }

  std::optional<Pose3> opticalInBase(const std::string& frame_id) {
    if (const auto it = optical_in_base_.find(frame_id); it != optical_in_base_.end()) return it->second;
    try {
      return optical_in_base_[frame_id] = poseOf(tf_buffer_.lookupTransform(
                 config_.base_frame, frame_id, ros::Time(0), ros::Duration(0.2)));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "[%s] no tf %s -> %s (%s): ramps are detected but not measured",
                        config_.robot_id.c_str(), config_.base_frame.c_str(), frame_id.c_str(),
                        e.what());
      return std::nullopt;
    }
  }

  /// The leader's level whose height is within 0.25 m of `z`, or -1.
  int levelAtHeight(double z) const {
    for (const SurfaceLevel& level : mapper_->surfaceMap().levels()) {
      if (std::abs(level.height_m - z) < 0.25) return level.id;
    }
    return -1;
  }

  void detectRamps(const sensor_msgs::Image& image, const RecentCloud* cloud) {
    const std::optional<std::vector<std::uint8_t>> rgb = rgbOf(image);
    if (!rgb) return;
    const auto start = std::chrono::steady_clock::now();
    std::vector<RampDetection> found;
    try {
      found = detector_->detect({static_cast<int>(image.width), static_cast<int>(image.height),
                                 rgb->data(), rgb->size()}, image_sub_.getTopic());
    } catch (const InputError& e) {
      ROS_WARN_THROTTLE(5.0, "[%s] image at %.3f s skipped: %s", config_.robot_id.c_str(),
                        image.header.stamp.toSec(), e.what());
      return;
    }
    multilevel_mapping::RampDetections msg;
    msg.header.stamp = image.header.stamp;
    msg.header.frame_id = config_.map_frame;
    msg.image_frame = image.header.frame_id;
    std::string unmeasured;
    std::optional<Pose3> T_base_optical;
    if (!camera_) unmeasured = "no camera_info yet";
    else if (!cloud) unmeasured = "no LiDAR turn within 0.15 s of the image";
    else if (!(T_base_optical = opticalInBase(image.header.frame_id))) unmeasured = "no tf to the camera";
    // The floor under the robot (none while it is tilted, on a ramp) and its map's levels.
    KnownFloors floors;
    if (cloud && std::abs(rollPitchYawOf(cloud->T_map_base).y()) < kLevelPitchRad) {
      floors.under_robot = cloud->T_map_base.translation().z();
    }
    if (mapper_) {  // images that came before the first turn have no map yet
      for (const SurfaceLevel& level : mapper_->surfaceMap().levels()) {
        floors.levels.push_back(level.height_m);
      }
    }
    // The points of the turns from kRampFusionWindowS before the image to the nearest after it.
    Points points;
    if (unmeasured.empty() && !found.empty()) {
      const double stamp = image.header.stamp.toSec();
      const double last = std::max(stamp, cloud->stamp_s);
      for (const RecentCloud& recent : recent_clouds_) {
        if (recent.stamp_s < stamp - kRampFusionWindowS || recent.stamp_s > last + 1e-6) continue;
        points.insert(points.end(), recent.points_in_map.begin(), recent.points_in_map.end());
      }
    }
    for (const RampDetection& detection : found) {
      multilevel_mapping::RampDetection d;
      d.x_min = static_cast<float>(detection.x_min);
      d.y_min = static_cast<float>(detection.y_min);
      d.x_max = static_cast<float>(detection.x_max);
      d.y_max = static_cast<float>(detection.y_max);
      d.score = static_cast<float>(detection.score);
      d.ramp_id = -1;
      d.from_level = d.to_level = -1;
      if (!unmeasured.empty()) {
        d.rejection = unmeasured;
        msg.detections.push_back(d);
        continue;
      }
      const RampFusionResult fused =
          fuseRampDetection(detection, *camera_, cloud->T_map_base * *T_base_optical, points,
                            floors, {});
      d.accepted = fused.accepted;
      d.rejection = fused.rejection;
      if (fused.accepted) describeRamp(fused.ramp, image.header.stamp, d);
      msg.detections.push_back(d);
    }
    detector_timings_ms_.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (detector_timings_ms_.size() >= 20) publishTiming("leader_ramp_detector", detector_timings_ms_);
    detections_pub_.publish(msg);
  }

  /// Fills the geometry of an accepted detection and gives it to the ramp tracker; the entrance
  /// of a ramp confirmed by it goes out as the follower's goal.
  void describeRamp(const FusedRamp& ramp, const ros::Time& stamp,
                    multilevel_mapping::RampDetection& d) {
    d.slope_deg = static_cast<float>(ramp.slope_rad * 180.0 / M_PI);
    d.width_m = static_cast<float>(ramp.width_m);
    d.foot = pointMsg(ramp.foot);
    d.top = pointMsg(ramp.top);
    const Pose2 entrance = ramp.entrance();
    d.entrance = ros_conversions::toPoseMsg(
        makePose3(Vector3(entrance.translation().x(), entrance.translation().y(),
                          ramp.entrance_at_top ? ramp.top.z() : ramp.foot.z()),
                  0.0, 0.0, yawOf(entrance)));
    d.from_level = levelAtHeight(ramp.foot.z());
    d.to_level = levelAtHeight(ramp.top.z());
    const RampTracker::Update update = ramps_.add(ramp);
    d.ramp_id = update.id;
    d.new_ramp = update.confirmed_now;
    if (!update.confirmed_now) return;
    const FusedRamp& estimate = ramps_.ramps()[static_cast<std::size_t>(update.id)].estimate;
    const Vector2 at = update.entrance.translation();
    const double z = ramp.entrance_at_top ? estimate.top.z() : estimate.foot.z();
    ROS_INFO("[%s] new ramp %d: entrance at its %s (%.2f, %.2f, %.2f), slope %.1f deg, %.2f m "
             "wide seen", config_.robot_id.c_str(), update.id, ramp.entrance_at_top ? "top" : "foot",
             at.x(), at.y(), z, estimate.slope_rad * 180.0 / M_PI, estimate.width_m);
    geometry_msgs::PoseStamped goal;
    goal.header.stamp = stamp;
    goal.header.frame_id = config_.map_frame;
    goal.pose = ros_conversions::toPoseMsg(
        makePose3(Vector3(at.x(), at.y(), z), 0.0, 0.0, yawOf(update.entrance)));
    ramp_goal_pub_.publish(goal);
  }

  /// The turn's points in the map frame, for measuring the ramps of the images around it.
  void rememberCloud(const SyncedCloud& input, const Pose3& T_map_base) {
    if (!detector_) return;
    RecentCloud cloud{input.cloud.stamp_s, T_map_base, {}};
    const Eigen::Isometry3f T_map_lidar = (T_map_base * T_base_lidar_).cast<float>();
    cloud.points_in_map.reserve(input.cloud.points_in_lidar.size());
    for (const Eigen::Vector3f& p : input.cloud.points_in_lidar) {
      if (p.allFinite()) cloud.points_in_map.push_back(T_map_lidar * p);
    }
    recent_clouds_.push_back(std::move(cloud));
    if (recent_clouds_.size() > 4) recent_clouds_.pop_front();
    detectPendingImages();
  }

  void warnAbout(const LeaderScanResult& result, const SyncedCloud& input) {
    const PreprocessStats& s = result.preprocess;
    if (s.output == 0) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud at %.3f s has no usable point (%zu given: %zu NaN or "
                        "infinite, %zu out of range, %zu outside the ROI): nothing mapped, the "
                        "pose follows odometry", config_.robot_id.c_str(), input.cloud.stamp_s,
                        s.input, s.non_finite, s.out_of_range, s.outside_roi);
    } else if (!result.odometry.registered()) {
      ROS_WARN_THROTTLE(5.0, "[%s] cloud at %.3f s (%zu voxels): LiDAR odometry %s, the pose "
                        "follows wheel odometry and IMU for this turn", config_.robot_id.c_str(),
                        input.cloud.stamp_s, s.output, odometryStatusName(result.odometry.status));
    }
    if (!input.attitude) {
      ROS_WARN_THROTTLE(5.0, "[%s] no IMU sample around %.3f s (%zu turns so far without): roll "
                        "and pitch come from the LiDAR odometry alone (is %s published?)",
                        config_.robot_id.c_str(), input.cloud.stamp_s,
                        sync_.cloudsWithoutAttitude(), imu_sub_.getTopic().c_str());
    }
  }

  /// Tells the simulator's lockstep that the frame at `stamp` was consumed.
  void acknowledge(const ros::Time& stamp) {
    last_ack_stamp_ = stamp;
    // A replayed frame was acknowledged before the crash; resume() acknowledges the last.
    if (checkpoint_.replaying()) return;
    if (link_) link_->sendFrame(stamp);  // the frame's packets go out before it is done
    publishFrameDone(stamp);
  }

  void publishFrameDone(const ros::Time& stamp) {
    std_msgs::Header done;
    done.stamp = stamp;
    done.frame_id = ros::this_node::getName();
    done_pub_.publish(done);
  }

  void publishPose(const LeaderScanResult& result, const SyncedCloud& input, const ros::Time& stamp) {
    geometry_msgs::PoseStamped pose;
    pose.header.stamp = stamp;
    pose.header.frame_id = config_.map_frame;
    pose.pose = ros_conversions::toPoseMsg(result.T_map_base);
    pose_pub_.publish(pose);
    if (link_) link_->queuePose(pose);
    // map -> odom such that map -> odom -> base_link gives the estimate (odom -> base_link is
    // the wheels' planar pose, as the simulator and a base driver publish it).
    const Pose2& w = input.T_odom_base;
    const Pose3 T_odom_base = makePose3(Vector3(w.translation().x(), w.translation().y(), 0.0),
                                        0.0, 0.0, yawOf(w));
    geometry_msgs::TransformStamped tf;
    tf.header = pose.header;
    tf.child_frame_id = config_.odom_frame;
    tf.transform = ros_conversions::toTransformMsg(result.T_map_base * T_odom_base.inverse());
    tf_broadcaster_.sendTransform(tf);
  }

  void publishGrids() {
    last_grid_publish_ = last_stamp_;
    for (const auto& [level, grid] : mapper_->grids()) {
      if (grid.width() == 0) continue;
      multilevel_mapping::LevelGrid msg;
      msg.header.stamp = last_stamp_;
      msg.header.frame_id = config_.map_frame;
      msg.robot_id = config_.robot_id;
      msg.level_id = level;
      msg.level_height_m = grid.levelHeight();
      msg.grid = ros_conversions::toOccupancyGridMsg(grid, config_.map_frame, last_stamp_,
                                                     grid.levelHeight());
      grid_pub_.publish(msg);
      if (link_) link_->queueGrid(msg);
    }
    publishTiming("leader_scan", scan_timings_ms_);
    publishTiming("leader_odometry", odometry_timings_ms_);
  }

  /// The levels and ramps of the whole 2.5D map, derived anew, and the ramps that have a
  /// rectangle.
  void publishRamps() {
    last_ramps_publish_ = last_stamp_;
    const auto start = std::chrono::steady_clock::now();
    mapper_->deriveLevels();
    const multilevel_mapping::SurfaceRamps msg = toSurfaceRampsMsg(
        mapper_->surfaceMap(), last_stamp_.toSec(), config_.map_frame, config_.robot_id);
    levels_timings_ms_.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    publishTiming("leader_levels", levels_timings_ms_);
    if (msg.ramps.size() != published_ramps_) {
      ROS_INFO("[%s] 2.5D map: %zu levels, %zu ramps with a rectangle", config_.robot_id.c_str(),
               mapper_->surfaceMap().levels().size(), msg.ramps.size());
      published_ramps_ = msg.ramps.size();
    }
    ramps_pub_.publish(msg);
  }

  void publishTiming(const char* module, std::vector<double>& samples_ms) {
    ros_conversions::publishTimings(timing_pub_, config_.robot_id, module, last_stamp_, samples_ms);
  }

  /// At the end of a simulated run, once the last turn is in: the grids once more, the export.
  void finishIfDue() {
    if (!final_stamp_ || finished_ || !mapper_ || last_stamp_ < *final_stamp_) return;
    finished_ = true;
    publishGrids();
    publishRamps();
    exportMap();
  }

  void exportMap() {
    if (config_.export_dir.empty() || !mapper_ || exported_) return;
    exported_ = true;
    try {
      mapper_->deriveLevels();
      const MapExportSummary summary = exportMap25d(*mapper_, config_.export_dir);
      ROS_INFO("[%s] 2.5D map written to %s: %s", config_.robot_id.c_str(),
               config_.export_dir.c_str(), summary.describe().c_str());
    } catch (const std::exception& e) {
      ROS_ERROR("[%s] 2.5D map export to %s failed: %s", config_.robot_id.c_str(),
                config_.export_dir.c_str(), e.what());
    }
  }

  // --- Checkpoints -------------------------------------------------------------------------
  // <dir>/leader.ckpt holds the mapper, the cloud synchronizer, the gyro integrator, the ramp
  // tracker, the node's bookkeeping and the link sender's as of a turn; <dir>/inputs.journal
  // every cloud, odometry, IMU and sim status message taken in since (not the camera: ramps
  // seen in the images between the checkpoint and the crash are seen again as the robot goes
  // on). The link queue (<dir>/link_queue unless link/queue_dir is set) holds what was queued
  // for the base station, also since the checkpoint: the replay does not queue it twice
  // (LinkSender::loadState).

  /// The sections of the checkpoint to resume, or nothing (then the run starts empty).
  std::optional<checkpoint::Sections> loadCheckpoint() {
    std::optional<checkpoint::Sections> resumed;
    checkpoint_.load([this, &resumed](const checkpoint::Sections& sections, const std::string& where) {
      loadCoreState(sections, where);
      resumed = sections;
    });
    return resumed;
  }

  /// The mapper, synchronizer, gyro, ramp tracker and node state, all or nothing (InputError:
  /// none changed).
  void loadCoreState(const checkpoint::Sections& sections, const std::string& where) {
    const auto reader = [&](const std::string& name) {
      return ros_checkpoint::NodeCheckpoint::section(sections, name, where);
    };
    bytes::Reader node_in = reader("node");
    const NodeState node = readNodeState(node_in);
    std::optional<LeaderMapper> mapper;
    LeaderMapperConfig mapper_config = config_.mapper;
    if (node.T_base_lidar) {  // the mount was known: the mapper had started
      const Vector3 rpy = rollPitchYawOf(*node.T_base_lidar);
      for (int i = 0; i < 3; ++i) {
        mapper_config.odometry.lidar_xyz_in_base_m[static_cast<std::size_t>(i)] = node.T_base_lidar->translation()[i];
        mapper_config.odometry.lidar_rpy_in_base_rad[static_cast<std::size_t>(i)] = rpy[i];
      }
      mapper.emplace(mapper_config);
      bytes::Reader mapper_in = reader("mapper");
      mapper->loadState(mapper_in);
    }
    CloudSynchronizer sync;
    bytes::Reader sync_in = reader("sync");
    sync.loadState(sync_in);
    follower::GyroYawIntegrator gyro;
    bytes::Reader gyro_in = reader("gyro");
    gyro.loadState(gyro_in);
    RampTracker ramps(config_.ramp_match_m, config_.ramp_confirmations);
    bytes::Reader ramps_in = reader("ramps");
    ramps.loadState(ramps_in);
    config_.mapper = mapper_config;
    if (mapper) {
      mapper_.emplace(std::move(*mapper));
      lidar_frame_ = node.lidar_frame;
      T_base_lidar_ = *node.T_base_lidar;
    }
    sync_ = std::move(sync);
    gyro_yaw_ = std::move(gyro);
    ramps_ = std::move(ramps);
    final_stamp_ = node.final_stamp;
    finished_ = node.finished;
    last_stamp_ = node.last_stamp;
    last_grid_publish_ = node.last_grid_publish;
    last_ramps_publish_ = node.last_ramps_publish;
    last_ack_stamp_ = node.last_ack_stamp;
    published_ramps_ = node.published_ramps;
    reported_dropped_ = node.reported_dropped;
  }

  /// Replays the journal, then writes the starting checkpoint and tells the simulator's
  /// lockstep which frame was done last.
  void resume(bool resumed) {
    reacknowledge_timer_ = ros_checkpoint::resumeRobot(
        nh_, checkpoint_, resumed, config_.robot_id, last_stamp_, last_ack_stamp_,
        link_ ? &*link_ : nullptr, {points_sub_, odom_sub_, imu_sub_}, done_pub_,
        [this] {
          last_checkpoint_stamp_ = last_stamp_;
          writeCheckpoint();
        },
        [this](const ros::Time& stamp) { publishFrameDone(stamp); });
  }

  void writeCheckpoint() {
    using ros_checkpoint::NodeCheckpoint;
    const auto started = std::chrono::steady_clock::now();  // the state's serialisation counts too
    checkpoint::Sections sections;
    NodeCheckpoint::addPart(sections, "node", [this](bytes::Writer& out) { writeNodeState(out); });
    if (mapper_) {
      NodeCheckpoint::addPart(sections, "mapper", [this](bytes::Writer& out) { mapper_->saveState(out); });
    }
    NodeCheckpoint::addPart(sections, "sync", [this](bytes::Writer& out) { sync_.saveState(out); });
    NodeCheckpoint::addPart(sections, "gyro", [this](bytes::Writer& out) { gyro_yaw_.saveState(out); });
    NodeCheckpoint::addPart(sections, "ramps", [this](bytes::Writer& out) { ramps_.saveState(out); });
    if (link_) NodeCheckpoint::addPart(sections, "link", [this](bytes::Writer& out) { link_->saveState(out); });
    if (const std::optional<double> ms = checkpoint_.write(std::move(sections), started)) {
      checkpoint_timings_ms_.push_back(*ms);
      publishTiming("leader_checkpoint", checkpoint_timings_ms_);
    }
  }

  struct NodeState {
    std::optional<Pose3> T_base_lidar;  // known: the LiDAR mount was looked up, the mapper started
    std::string lidar_frame;
    std::optional<ros::Time> final_stamp;
    bool finished = false;
    ros::Time last_stamp, last_grid_publish, last_ramps_publish;
    std::optional<ros::Time> last_ack_stamp;
    std::uint64_t published_ramps = 0;
    std::uint64_t reported_dropped = 0;
  };

  void writeNodeState(bytes::Writer& out) const {
    using namespace ros_checkpoint;
    out.header(kNodeStateMagic, kNodeStateFormat);
    bytes::writeOptionalPose(out, mapper_ ? std::optional<Pose3>(T_base_lidar_) : std::nullopt);
    out.str(lidar_frame_);
    writeOptionalTime(out, final_stamp_);
    out.u8(finished_);
    writeTime(out, last_stamp_);
    writeTime(out, last_grid_publish_);
    writeTime(out, last_ramps_publish_);
    writeOptionalTime(out, last_ack_stamp_);
    out.u64(published_ramps_);
    out.u64(reported_dropped_);
  }

  static NodeState readNodeState(bytes::Reader& in) {
    using namespace ros_checkpoint;
    in.expectHeader(kNodeStateMagic, kNodeStateFormat, "leader node state");
    NodeState state;
    state.T_base_lidar = bytes::readOptionalPose<Pose3>(in, "LiDAR mount");
    state.lidar_frame = in.str(1024);
    state.final_stamp = readOptionalTime(in);
    state.finished = bytes::readFlag(in, "finished");
    state.last_stamp = readTime(in);
    state.last_grid_publish = readTime(in);
    state.last_ramps_publish = readTime(in);
    state.last_ack_stamp = readOptionalTime(in);
    state.published_ramps = in.u64();
    state.reported_dropped = in.u64();
    return state;
  }

  static constexpr char kLinkQueueFolder[] = "link_queue";
  static constexpr char kNodeStateMagic[4] = {'M', 'L', 'L', 'N'};
  static constexpr std::uint32_t kNodeStateFormat = 1;

  static constexpr std::size_t kMaxPendingImages = 8;
  static constexpr double kMaxImageCloudGapS = 0.15;
  static constexpr double kLevelPitchRad = 2.0 * M_PI / 180.0;  // flatter: standing on a floor

  ros::NodeHandle nh_;
  LeaderNodeConfig config_;
  std::optional<LeaderMapper> mapper_;  // once the LiDAR mount is known
  std::string lidar_frame_;
  Pose3 T_base_lidar_ = Pose3::Identity();
  std::optional<RampDetector> detector_;  // when its model loaded
  std::string detector_error_;            // why it did not
  std::optional<PinholeCamera> camera_;   // from camera_info
  std::map<std::string, Pose3> optical_in_base_;
  std::deque<RecentCloud> recent_clouds_;
  std::deque<sensor_msgs::Image::ConstPtr> pending_images_;
  RampTracker ramps_;                     // set up with the config in startRampDetector
  std::vector<double> detector_timings_ms_;
  CloudSynchronizer sync_;
  follower::GyroYawIntegrator gyro_yaw_;
  std::optional<ros::Time> final_stamp_;
  bool finished_ = false;
  bool exported_ = false;
  ros::Time last_stamp_;
  ros::Time last_grid_publish_;
  ros::Time last_ramps_publish_;
  std::size_t published_ramps_ = 0;
  std::vector<double> levels_timings_ms_;
  std::vector<double> scan_timings_ms_;
  std::vector<double> odometry_timings_ms_;
  std::size_t reported_dropped_ = 0;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  ros::Publisher pose_pub_, scan_pub_, features_pub_, grid_pub_, ramps_pub_, timing_pub_, done_pub_;
  std::optional<link_ros::LinkSender> link_;  // config_.link.enabled
  ros::Publisher team_pub_;  // this robot on /team/members, latched
  ros_checkpoint::NodeCheckpoint checkpoint_{"leader.ckpt"};
  std::optional<ros::Time> last_checkpoint_stamp_;
  std::optional<ros::Time> last_ack_stamp_;
  std::vector<double> checkpoint_timings_ms_;
  ros::WallTimer reacknowledge_timer_;
  ros::Publisher detections_pub_, ramp_goal_pub_;
  ros::Subscriber points_sub_, odom_sub_, imu_sub_, status_sub_, image_sub_, info_sub_;
};

}  // namespace mlm::leader

int main(int argc, char** argv) {
  ros::init(argc, argv, "leader");
  // Line by line to roslaunch: a node killed mid-run keeps its last log lines.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    mlm::leader::LeaderNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    ros::spin();
    node.finish();
  } catch (const mlm::InputError& e) {
    ROS_FATAL("leader: %s", e.what());
    return 1;
  }
  return 0;
}
