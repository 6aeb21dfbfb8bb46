// follower_node: the follower's mapping core on ROS topics. Subscribes to its 2D scans, wheel
// odometry and IMU, publishes its pose estimate, tf <robot>/map -> <robot>/odom, one
// LevelGrid and one point map (M^i) per level, its processing times, and a frame_done
// acknowledgement per scan for the simulator's lockstep mode.
// With `drive: true` it also drives the robot: frontier exploration of the current level, or
// a goal from `ramp_goal`, through cmd_vel (see Navigator).
// With `checkpoint/dir` set it checkpoints its map every `checkpoint/period_s` and journals its
// inputs, so that a follower killed mid-run and respawned goes on with the map it had.
#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/follower/sensor_conversions.hpp"
#include "multilevel_mapping/ros/link_ros.hpp"
#include "multilevel_mapping/ros/node_checkpoint.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "multilevel_mapping/ros/team_member.hpp"

#include <multilevel_mapping/LevelGrid.h>
#include <multilevel_mapping/SimStatus.h>
#include <multilevel_mapping/Timing.h>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Header.h>
#include <std_msgs/String.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <optional>
#include <variant>

namespace mlm::follower {
namespace topics {
constexpr char kScan[] = "scan";
constexpr char kOdom[] = "odom";
constexpr char kImu[] = "imu";
constexpr char kSimStatus[] = "/sim/status";
constexpr char kPose[] = "pose";
constexpr char kLevelGrid[] = "level_grid";
constexpr char kPointMap[] = "point_map";
constexpr char kTiming[] = "timing";
constexpr char kFrameDone[] = "frame_done";
// Driving (drive: true).
constexpr char kCmdVel[] = "cmd_vel";
constexpr char kRampGoal[] = "ramp_goal";
constexpr char kPlan[] = "plan";
constexpr char kNavigationState[] = "navigation_state";
}  // namespace topics

class FollowerNode {
 public:
  FollowerNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
      : nh_(nh), tf_listener_(tf_buffer_) {
    loadConfig(private_nh);
    mapper_.emplace(config_.mapper);
    pose_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(topics::kPose, 100);
    grid_pub_ = nh_.advertise<multilevel_mapping::LevelGrid>(topics::kLevelGrid, 10, true);
    point_map_pub_ = nh_.advertise<sensor_msgs::PointCloud2>(topics::kPointMap, 10, true);
    timing_pub_ = nh_.advertise<multilevel_mapping::Timing>(topics::kTiming, 10);
    // Deep queues: a mapper would rather lag than lose scans (a bag replayed fast, a busy CPU).
    scan_sub_ = subscribe<sensor_msgs::LaserScan>(topics::kScan, 1000, &FollowerNode::onScan);
    odom_sub_ = subscribe<nav_msgs::Odometry>(topics::kOdom, 2000, &FollowerNode::onOdometry);
    imu_sub_ = subscribe<sensor_msgs::Imu>(topics::kImu, 2000, &FollowerNode::onImu);
    status_sub_ = subscribe<multilevel_mapping::SimStatus>(topics::kSimStatus, 1, &FollowerNode::onSimStatus);
    // After the subscriptions: a lockstep simulator starts once this topic has a publisher and
    // its publisher is connected to the sensor topics it subscribes to (per the master).
    done_pub_ = nh_.advertise<std_msgs::Header>(topics::kFrameDone, 100);
    if (config_.drive) setUpDriving();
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
    team_pub_ = team::announce(nh_, multilevel_mapping::TeamMember::FOLLOWER, config_.link.enabled);
  }

  /// At the end of the run (the simulator said done) the checkpoint is not needed any more.
  void finish() {
    if (!checkpoint_.enabled() || !final_stamp_) return;
    checkpoint_.remove(link_ && link_->reportUnsent());  // the queue (a companion) kept then
  }

 private:
  void loadConfig(ros::NodeHandle& private_nh) {
    ConfigReader params = ros_conversions::privateParams(private_nh);
    std::string ns = nh_.getNamespace();
    ns.erase(std::remove(ns.begin(), ns.end(), '/'), ns.end());
    loadFollowerNodeConfig(params, ns.empty() ? "follower" : ns, config_);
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
  }

  // Every input goes through the journal (once the checkpoint folder is set): a restarted
  // follower replays what came after its checkpoint.
  template <typename Message>
  ros::Subscriber subscribe(const std::string& topic, std::uint32_t queue,
                            void (FollowerNode::*handle)(const boost::shared_ptr<const Message>&)) {
    return ros_checkpoint::subscribeJournaled(nh_, checkpoint_, topic, queue, this, handle);
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    if (link_) link_->countRawSensorBytes(ros::serialization::serializationLength(*msg));
    if (!lidar_mount_ && !lookUpLidarMount(msg->header)) {
      hold(msg);
      acknowledge(msg->header.stamp);  // consumed: lockstep goes on
      return;
    }
    releaseHeld();
    addScan(msg);
  }

  // Until the lidar mount is known, scans, odometry and IMU are held in arrival order (a
  // replayed bag's first scans may come before its /tf_static, and a map that starts later than
  // the robot did is placed wrong), then fed on as if the mount had been known all along.
  using HeldMessage = std::variant<sensor_msgs::LaserScan::ConstPtr, nav_msgs::Odometry::ConstPtr,
                                   sensor_msgs::Imu::ConstPtr>;

  void hold(HeldMessage msg) {
    if (held_before_mount_.size() == kMaxHeldBeforeMount) {
      held_before_mount_.pop_front();
      ROS_WARN_THROTTLE(5.0, "[%s] still no lidar mount after %zu messages: the oldest is dropped",
                        config_.robot_id.c_str(), kMaxHeldBeforeMount);
    }
    held_before_mount_.push_back(std::move(msg));
  }

  void releaseHeld() {
    std::deque<HeldMessage> held;
    held.swap(held_before_mount_);
    for (const HeldMessage& msg : held) {
      if (const auto* scan = std::get_if<sensor_msgs::LaserScan::ConstPtr>(&msg)) {
        addScan(*scan);
      } else if (const auto* odom = std::get_if<nav_msgs::Odometry::ConstPtr>(&msg)) {
        addOdometry(*odom);
      } else {
        addImu(std::get<sensor_msgs::Imu::ConstPtr>(msg));
      }
    }
  }

  void addScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    if (const auto problem = scanShapeProblem(msg->angle_min, msg->angle_max,
                                              msg->angle_increment, msg->ranges.size())) {
      ROS_WARN_THROTTLE(5.0, "[%s] scan at %.3f s skipped: %s (check the driver)",
                        config_.robot_id.c_str(), msg->header.stamp.toSec(), problem->c_str());
      acknowledge(msg->header.stamp);
      return;
    }
    Scan scan = fromLaserScanMsg(*msg);
    if (!sync_.addScan(std::move(scan))) {
      ROS_WARN_THROTTLE(5.0, "[%s] scan at %.3f s is older than the previous one: dropped",
                        config_.robot_id.c_str(), msg->header.stamp.toSec());
      acknowledge(msg->header.stamp);  // consumed: a lockstep player goes on
    }
    processReady();
    if (sync_.droppedScans() > reported_dropped_) {
      reported_dropped_ = sync_.droppedScans();
      ROS_WARN_THROTTLE(5.0, "[%s] %zu scans dropped so far: %zu found no odometry (%s) and "
                        "%zu no IMU attitude (%s) around their stamps; is that topic published?",
                        config_.robot_id.c_str(), reported_dropped_,
                        sync_.droppedWithoutOdometry(), odom_sub_.getTopic().c_str(),
                        sync_.droppedWithoutAttitude(), imu_sub_.getTopic().c_str());
    }
  }

  void onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
    if (!lidar_mount_) {
      hold(msg);
      return;
    }
    addOdometry(msg);
  }

  void addOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
    sync_.addOdometry(msg->header.stamp.toSec(),
                      toPose2(ros_conversions::fromPoseMsg(msg->pose.pose)));
    processReady();
  }

  void onImu(const sensor_msgs::Imu::ConstPtr& msg) {
    if (!lidar_mount_) {
      hold(msg);
      return;
    }
    addImu(msg);
  }

  void addImu(const sensor_msgs::Imu::ConstPtr& msg) {
    sync_.addAttitude(msg->header.stamp.toSec(), attitudeFromImuMsg(*msg, gyro_yaw_));
    if (const std::optional<double> gap = gyro_yaw_.lastGapS()) {
      ROS_WARN("[%s] IMU gap of %.2f s before %.3f s on %s: the turn across it comes from the "
               "wheels", config_.robot_id.c_str(), *gap, msg->header.stamp.toSec(),
               imu_sub_.getTopic().c_str());
    }
    processReady();
  }

  void onSimStatus(const multilevel_mapping::SimStatus::ConstPtr& msg) {
    if (msg->done) stopDriving();
    if (msg->done && link_) link_->setRunDone();
    // At the end of a simulated run every grid goes out once the last scan is in, so the base
    // station's export holds every scan.
    if (msg->done && !final_stamp_) {
      final_stamp_ = msg->header.stamp;
      publishFinalGridsIfDue();
    }
  }

  void publishFinalGridsIfDue() {
    if (final_stamp_ && !final_published_ && last_stamp_ >= *final_stamp_) {
      final_published_ = true;
      publishGrids();
    }
  }

  bool lookUpLidarMount(const std_msgs::Header& header) {
    try {
      const geometry_msgs::TransformStamped T = tf_buffer_.lookupTransform(
          config_.base_frame, header.frame_id, ros::Time(0), ros::Duration(0.5));
      geometry_msgs::Pose pose;
      pose.position.x = T.transform.translation.x;
      pose.position.y = T.transform.translation.y;
      pose.position.z = T.transform.translation.z;
      pose.orientation = T.transform.rotation;
      config_.mapper.T_base_lidar = ros_conversions::fromPoseMsg(pose);
      mapper_.emplace(config_.mapper);
      lidar_mount_ = true;
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "[%s] no tf %s -> %s yet (%s): scans, odometry and IMU are held "
                        "(the last %zu) for the robot's static transform "
                        "(robot_state_publisher or the simulator)",
                        config_.robot_id.c_str(), config_.base_frame.c_str(),
                        header.frame_id.c_str(), e.what(), kMaxHeldBeforeMount);
    }
    return lidar_mount_;
  }

  void processReady() {
    for (const SyncedScan& input : sync_.popReady()) {
      const auto start = std::chrono::steady_clock::now();
      const ScanResult result = mapper_->processScan(input);
      if (!checkpoint_.replaying()) {  // replayed scans were timed before the crash
        timings_ms_.push_back(std::chrono::duration<double, std::milli>(
                                  std::chrono::steady_clock::now() - start).count());
      }
      const ros::Time stamp(input.scan.stamp_s);
      last_stamp_ = stamp;
      publishPose(result, input, stamp);
      if (result.no_returns) {
        ROS_WARN_THROTTLE(5.0, "[%s] scan at %.3f s has no return within [%.2f, %.2f] m: not "
                          "mapped (a blinded or failing scanner clears no walls); the pose "
                          "follows odometry", config_.robot_id.c_str(), input.scan.stamp_s,
                          input.scan.range_min_m, input.scan.range_max_m);
      }
      if (result.lost) {
        ROS_WARN_THROTTLE(5.0, "[%s] lost track at %.3f s: the scan matches nothing of the map "
                          "around the odometry's pose (carried off, kidnapped?); mapping stops "
                          "until a scan matches again, the pose follows odometry",
                          config_.robot_id.c_str(), input.scan.stamp_s);
      }
      if (result.new_level) {
        ROS_INFO("[%s] entered new level %d at height %.2f m", config_.robot_id.c_str(),
                 result.level, result.T_map_base.translation().z());
      }
      if ((stamp - last_grid_publish_).toSec() >= config_.publish_period_s) publishGrids();
      publishFinalGridsIfDue();
      drive(result, stamp);  // before the acknowledgement: lockstep steps with this command
      acknowledge(stamp);
      if (checkpoint_.enabled() && !checkpoint_.replaying() &&
          (!last_checkpoint_stamp_ || (stamp - *last_checkpoint_stamp_).toSec() >= config_.checkpoint.period_s)) {
        last_checkpoint_stamp_ = stamp;
        writeCheckpoint();
      }
    }
  }

  // --- Checkpoints -------------------------------------------------------------------------
  // <dir>/follower.ckpt holds the mapper, the scan synchronizer, the gyro integrator, the
  // navigator (drive: true), the node's bookkeeping and the link sender's as of a scan; <dir>/inputs.journal every message
  // taken in since. The link queue (<dir>/link_queue unless link/queue_dir is set) holds what
  // was queued for the base station, also since the checkpoint: the replay does not queue it
  // twice (LinkSender::loadState).

  /// The sections of the checkpoint to resume, or nothing (then the run starts empty).
  std::optional<checkpoint::Sections> loadCheckpoint() {
    std::optional<checkpoint::Sections> resumed;
    checkpoint_.load([this, &resumed](const checkpoint::Sections& sections, const std::string& where) {
      loadCoreState(sections, where);
      resumed = sections;
    });
    return resumed;
  }

  /// The mapper, synchronizer, gyro, navigator and node state, all or nothing (InputError: none
  /// changed). The plan and navigation state are published again at the next scan (latched).
  void loadCoreState(const checkpoint::Sections& sections, const std::string& where) {
    const auto reader = [&](const std::string& name) {
      return ros_checkpoint::NodeCheckpoint::section(sections, name, where);
    };
    bytes::Reader node_in = reader("node");
    NodeState node = readNodeState(node_in);
    FollowerMapperConfig mapper_config = config_.mapper;
    if (node.T_base_lidar) mapper_config.T_base_lidar = *node.T_base_lidar;
    FollowerMapper mapper(mapper_config);
    bytes::Reader mapper_in = reader("mapper");
    mapper.loadState(mapper_in);
    ScanSynchronizer sync;
    bytes::Reader sync_in = reader("sync");
    sync.loadState(sync_in);
    GyroYawIntegrator gyro;
    bytes::Reader gyro_in = reader("gyro");
    gyro.loadState(gyro_in);
    std::optional<Navigator> navigator;
    if (navigator_) {  // drive: true
      navigator.emplace(config_.navigation);
      bytes::Reader navigator_in = reader("navigator");
      navigator->loadState(navigator_in);
    }
    config_.mapper = mapper_config;
    lidar_mount_ = node.T_base_lidar.has_value();
    mapper_.emplace(std::move(mapper));
    sync_ = std::move(sync);
    gyro_yaw_ = std::move(gyro);
    if (navigator) navigator_ = std::move(navigator);
    final_stamp_ = node.final_stamp;
    final_published_ = node.final_published;
    last_stamp_ = node.last_stamp;
    last_grid_publish_ = node.last_grid_publish;
    last_ack_stamp_ = node.last_ack_stamp;
    last_checkpoint_stamp_ = node.last_stamp;
    reported_dropped_ = node.reported_dropped;
    driving_stopped_ = node.driving_stopped;
  }

  /// Replays the journal, then writes the starting checkpoint and tells the simulator's
  /// lockstep which frame was done last.
  void resume(bool resumed) {
    reacknowledge_timer_ = ros_checkpoint::resumeRobot(
        nh_, checkpoint_, resumed, config_.robot_id, last_stamp_, last_ack_stamp_,
        link_ ? &*link_ : nullptr, {scan_sub_, odom_sub_, imu_sub_}, done_pub_,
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
    NodeCheckpoint::addPart(sections, "mapper", [this](bytes::Writer& out) { mapper_->saveState(out); });
    NodeCheckpoint::addPart(sections, "sync", [this](bytes::Writer& out) { sync_.saveState(out); });
    NodeCheckpoint::addPart(sections, "gyro", [this](bytes::Writer& out) { gyro_yaw_.saveState(out); });
    if (link_) NodeCheckpoint::addPart(sections, "link", [this](bytes::Writer& out) { link_->saveState(out); });
    if (navigator_) {
      NodeCheckpoint::addPart(sections, "navigator", [this](bytes::Writer& out) { navigator_->saveState(out); });
    }
    if (const std::optional<double> ms = checkpoint_.write(std::move(sections), started)) {
      checkpoint_timings_ms_.push_back(*ms);
    }
  }

  struct NodeState {
    std::optional<Pose3> T_base_lidar;  // known: the lidar mount was looked up
    std::optional<ros::Time> final_stamp;
    bool final_published = false;
    ros::Time last_stamp, last_grid_publish;
    std::optional<ros::Time> last_ack_stamp;
    std::uint64_t reported_dropped = 0;
    bool driving_stopped = false;
  };

  void writeNodeState(bytes::Writer& out) const {
    using namespace ros_checkpoint;
    out.header(kNodeStateMagic, kNodeStateFormat);
    bytes::writeOptionalPose(out, lidar_mount_ ? std::optional<Pose3>(config_.mapper.T_base_lidar) : std::nullopt);
    writeOptionalTime(out, final_stamp_);
    out.u8(final_published_);
    writeTime(out, last_stamp_);
    writeTime(out, last_grid_publish_);
    writeOptionalTime(out, last_ack_stamp_);
    out.u64(reported_dropped_);
    out.u8(driving_stopped_);
  }

  static NodeState readNodeState(bytes::Reader& in) {
    using namespace ros_checkpoint;
    in.expectHeader(kNodeStateMagic, kNodeStateFormat, "follower node state");
    NodeState state;
    state.T_base_lidar = bytes::readOptionalPose<Pose3>(in, "lidar mount");
    state.final_stamp = readOptionalTime(in);
    state.final_published = bytes::readFlag(in, "final grids published");
    state.last_stamp = readTime(in);
    state.last_grid_publish = readTime(in);
    state.last_ack_stamp = readOptionalTime(in);
    state.reported_dropped = in.u64();
    state.driving_stopped = bytes::readFlag(in, "driving stopped");
    return state;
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

  void publishPose(const ScanResult& result, const SyncedScan& input, const ros::Time& stamp) {
    geometry_msgs::PoseStamped pose;
    pose.header.stamp = stamp;
    pose.header.frame_id = config_.map_frame;
    pose.pose = ros_conversions::toPoseMsg(result.T_map_base);
    pose_pub_.publish(pose);
    if (link_) link_->queuePose(pose);
    // map -> odom such that map -> odom -> base_link gives the estimate.
    const Pose2& T_odom_base_2d = input.T_odom_base;
    const Pose3 T_odom_base = makePose3(
        Vector3(T_odom_base_2d.translation().x(), T_odom_base_2d.translation().y(), 0.0),
        input.attitude.roll_rad, input.attitude.pitch_rad, yawOf(T_odom_base_2d));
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
    for (const auto& [level, points] : mapper_->pointMaps()) {
      if (points.empty()) continue;
      point_map_pub_.publish(pointMapMessage(level, points));
    }
    publishTimings("follower_scan", last_stamp_, timings_ms_);
    publishTimings("follower_checkpoint", last_stamp_, checkpoint_timings_ms_);
  }

  void publishTimings(const char* module, const ros::Time& stamp, std::vector<double>& samples_ms) {
    ros_conversions::publishTimings(timing_pub_, config_.robot_id, module, stamp, samples_ms);
  }

  /// M^i of one level as x y z (z: the level's height) and `level`, in the follower's map frame.
  sensor_msgs::PointCloud2 pointMapMessage(LevelId level, const PointMap2d& points) const {
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = last_stamp_;
    cloud.header.frame_id = config_.map_frame;
    sensor_msgs::PointCloud2Modifier modifier(cloud);
    modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1,
                                  sensor_msgs::PointField::FLOAT32, "z", 1,
                                  sensor_msgs::PointField::FLOAT32, "level", 1,
                                  sensor_msgs::PointField::INT32);
    modifier.resize(points.size());
    const auto height = static_cast<float>(mapper_->grids().at(level).levelHeight());
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    sensor_msgs::PointCloud2Iterator<std::int32_t> level_it(cloud, "level");
    for (const MapPoint& point : points.points()) {
      *x = static_cast<float>(point.position.x());
      *y = static_cast<float>(point.position.y());
      *z = height;
      *level_it = level;
      ++x, ++y, ++z, ++level_it;
    }
    return cloud;
  }

  // ---- Driving (drive: true): the navigator on the current level's grid, cmd_vel out. ----

  void setUpDriving() {
    navigator_.emplace(config_.navigation);
    cmd_vel_pub_ = nh_.advertise<geometry_msgs::Twist>(topics::kCmdVel, 10);
    plan_pub_ = nh_.advertise<nav_msgs::Path>(topics::kPlan, 1, true);
    navigation_state_pub_ = nh_.advertise<std_msgs::String>(topics::kNavigationState, 10, true);
    ramp_goal_sub_ = subscribe<geometry_msgs::PoseStamped>(topics::kRampGoal, 10, &FollowerNode::onRampGoal);
  }

  /// One navigation step at the scan's pose estimate, on the grid of the level it was mapped
  /// into; publishes the command, the state when it changes and the path when it changes.
  void drive(const ScanResult& result, const ros::Time& stamp) {
    if (!navigator_ || driving_stopped_) return;
    const auto grid = mapper_->grids().find(result.level);
    if (grid == mapper_->grids().end()) {
      publishCommand({});  // no grid of this level yet: nothing to plan on
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    const NavigationOutput out =
        navigator_->update(grid->second, toPose2(result.T_map_base), stamp.toSec());
    navigation_timings_ms_.push_back(std::chrono::duration<double, std::milli>(
                                         std::chrono::steady_clock::now() - start).count());
    publishCommand(out.command);
    publishNavigationState(out, stamp);
    publishPlan(stamp, grid->second.levelHeight());
    if ((stamp - last_navigation_timing_).toSec() >= config_.publish_period_s) {
      publishNavigationTimings(stamp);
    }
  }

  void onRampGoal(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    if (driving_stopped_) {
      ROS_WARN_THROTTLE(5.0, "[%s] ramp goal ignored: the simulation is done, the robot stays",
                        config_.robot_id.c_str());
      return;
    }
    // tf2 takes frame ids without a leading slash; accept both spellings.
    const std::string& frame = msg->header.frame_id;
    if (frame != config_.map_frame && frame != "/" + config_.map_frame) {
      ROS_WARN_THROTTLE(5.0, "[%s] ramp goal in frame '%s' ignored: goals must be given in the "
                        "follower's map frame '%s'", config_.robot_id.c_str(), frame.c_str(),
                        config_.map_frame.c_str());
      return;
    }
    const Pose2 T_map_goal = toPose2(ros_conversions::fromPoseMsg(msg->pose));
    navigator_->setGoal(T_map_goal, config_.ramp_goal_drive_through_m);
    ROS_INFO("[%s] ramp goal (%.2f, %.2f, yaw %.2f rad): driving there, then %.1f m on",
             config_.robot_id.c_str(), T_map_goal.translation().x(),
             T_map_goal.translation().y(), yawOf(T_map_goal), config_.ramp_goal_drive_through_m);
  }

  /// The run is over: one zero command, and no more.
  void stopDriving() {
    if (!navigator_ || driving_stopped_) return;
    driving_stopped_ = true;
    publishCommand({});
    ROS_INFO("[%s] simulation done: stopped driving", config_.robot_id.c_str());
  }

  void publishCommand(const VelocityCommand& command) {
    if (checkpoint_.replaying()) return;  // commands of the past
    geometry_msgs::Twist twist;
    twist.linear.x = command.linear_mps;
    twist.angular.z = command.angular_radps;
    cmd_vel_pub_.publish(twist);
  }

  void publishNavigationState(const NavigationOutput& out, const ros::Time& stamp) {
    if (published_state_ == out.state) return;
    published_state_ = out.state;
    std_msgs::String state;
    state.data = toString(out.state);
    navigation_state_pub_.publish(state);
    if (out.state == NavigationState::kGoalUnreachable) {
      ROS_WARN("[%s] %.1f s: ramp goal unreachable (%s); planning again every %.1f s",
               config_.robot_id.c_str(), stamp.toSec(), toString(out.plan_status),
               config_.navigation.replan_period_s);
    } else {
      ROS_INFO("[%s] %.1f s: navigation %s", config_.robot_id.c_str(), stamp.toSec(),
               state.data.c_str());
    }
  }

  /// The navigator's path, in the map frame at the level's height, each time it changes.
  void publishPlan(const ros::Time& stamp, double level_height_m) {
    const std::vector<Vector2>& points = navigator_->path().points_in_map;
    if (points == published_plan_) return;
    published_plan_ = points;
    nav_msgs::Path plan;
    plan.header.stamp = stamp;
    plan.header.frame_id = config_.map_frame;
    for (const Vector2& point : points) {
      geometry_msgs::PoseStamped pose;
      pose.header = plan.header;
      pose.pose.position.x = point.x();
      pose.pose.position.y = point.y();
      pose.pose.position.z = level_height_m;
      pose.pose.orientation.w = 1.0;
      plan.poses.push_back(pose);
    }
    plan_pub_.publish(plan);
  }

  void publishNavigationTimings(const ros::Time& stamp) {
    last_navigation_timing_ = stamp;
    publishTimings("follower_navigation", stamp, navigation_timings_ms_);
  }

  // ---- end of driving ----

  static constexpr char kLinkQueueFolder[] = "link_queue";
  static constexpr char kNodeStateMagic[4] = {'M', 'L', 'F', 'N'};
  static constexpr std::uint32_t kNodeStateFormat = 1;

  ros::NodeHandle nh_;
  FollowerNodeConfig config_;
  // Before every subscriber that writes to its journal.
  ros_checkpoint::NodeCheckpoint checkpoint_{"follower.ckpt"};
  std::optional<ros::Time> last_checkpoint_stamp_;
  std::optional<ros::Time> last_ack_stamp_;
  std::vector<double> checkpoint_timings_ms_;
  ros::WallTimer reacknowledge_timer_;
  std::optional<FollowerMapper> mapper_;
  ScanSynchronizer sync_;
  GyroYawIntegrator gyro_yaw_;
  bool lidar_mount_ = false;
  // About 15 s of a 10 Hz scanner, 100 Hz odometry and 200 Hz IMU.
  static constexpr std::size_t kMaxHeldBeforeMount = 5000;
  std::deque<HeldMessage> held_before_mount_;
  std::optional<ros::Time> final_stamp_;  // end of the simulated run, once reported
  bool final_published_ = false;
  ros::Time last_stamp_;
  ros::Time last_grid_publish_;
  std::vector<double> timings_ms_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  std::size_t reported_dropped_ = 0;
  ros::Publisher pose_pub_, grid_pub_, point_map_pub_, timing_pub_, done_pub_;
  std::optional<link_ros::LinkSender> link_;  // config_.link.enabled
  ros::Publisher team_pub_;  // this robot on /team/members, latched
  ros::Subscriber scan_sub_, odom_sub_, imu_sub_, status_sub_;
  // Driving (drive: true).
  std::optional<Navigator> navigator_;
  bool driving_stopped_ = false;  // the simulation is done
  std::optional<NavigationState> published_state_;
  std::vector<Vector2> published_plan_;
  std::vector<double> navigation_timings_ms_;
  ros::Time last_navigation_timing_;
  ros::Publisher cmd_vel_pub_, plan_pub_, navigation_state_pub_;
  ros::Subscriber ramp_goal_sub_;
};

}  // namespace mlm::follower

int main(int argc, char** argv) {
  ros::init(argc, argv, "follower");
  // Line by line to roslaunch: a node killed mid-run keeps its last log lines.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    mlm::follower::FollowerNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    ros::spin();
    node.finish();
  } catch (const mlm::InputError& e) {
    ROS_FATAL("follower: %s", e.what());
    return 1;
  }
  return 0;
}
