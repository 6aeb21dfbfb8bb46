// sim_node: runs the simulator core on ROS. Owns /clock; per robot publishes scan, odom, imu,
// ground_truth, a latched initial_pose and tf <robot>/odom -> <robot>/base_link (plus the
// static <robot>/base_link -> <robot>/lidar); /sim/status reports progress. In lockstep mode a
// step follows only once every robot's pipeline acknowledged the previous frame, so a slow
// machine produces the same maps as a fast one.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "multilevel_mapping/sim/node_config.hpp"

#include <multilevel_mapping/SimStatus.h>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <map>
#include <memory>

namespace mlm::sim {
namespace topics {
// Per robot, in /<robot>/.
constexpr char kScan[] = "scan";
constexpr char kOdom[] = "odom";
constexpr char kImu[] = "imu";
constexpr char kGroundTruth[] = "ground_truth";
constexpr char kInitialPose[] = "initial_pose";
constexpr char kFrameDone[] = "frame_done";
// Global.
constexpr char kClock[] = "/clock";
constexpr char kStatus[] = "/sim/status";
}  // namespace topics

class SimNode {
 public:
  SimNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh) {
    loadConfig(private_nh);
    World world = loadWorld(config_.world_file);
    simulator_ = std::make_unique<Simulator>(std::move(world), config_.sim);
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>(topics::kClock, 10);
    status_pub_ = nh_.advertise<multilevel_mapping::SimStatus>(topics::kStatus, 1, true);
    for (const RobotSpec& robot : simulator_->world().robots) advertiseRobot(robot.name);
    if (config_.lockstep_acks.empty()) {
      for (const RobotSpec& robot : simulator_->world().robots) {
        config_.lockstep_acks.push_back("/" + robot.name + "/" + topics::kFrameDone);
      }
    }
    if (config_.lockstep) {
      for (const std::string& topic : config_.lockstep_acks) {
        acks_[topic].sub = nh_.subscribe<std_msgs::Header>(
            topic, 100, [this, topic](const std_msgs::Header::ConstPtr& msg) {
              Ack& ack = acks_[topic];
              ack.stamp_s = std::max(ack.stamp_s, msg->stamp.toSec());
              ack.node = msg->frame_id;
            });
      }
    }
  }

  /// Runs the world to the end of every route; returns when done or on shutdown.
  void run() {
    waitForSubscribers();
    const ros::WallTime start = ros::WallTime::now();
    ros::WallTime last_progress = start;
    while (ros::ok()) {
      const std::vector<RobotFrame> frames = simulator_->step();
      const double t = simulator_->timeS();
      publishClock(t);
      for (const RobotFrame& frame : frames) publishFrame(frame);
      publishStatus(t, false);
      if (config_.lockstep) {
        waitForAcks(t);
      } else if (config_.realtime_factor > 0.0) {
        const ros::WallTime due = start + ros::WallDuration(t / config_.realtime_factor);
        if (due > ros::WallTime::now()) (due - ros::WallTime::now()).sleep();
      }
      ros::spinOnce();
      if ((ros::WallTime::now() - last_progress).toSec() >= config_.progress_period_s) {
        last_progress = ros::WallTime::now();
        printProgress(t, (last_progress - start).toSec());
      }
      if (simulator_->done()) break;
    }
    const double t = simulator_->timeS();
    printProgress(t, (ros::WallTime::now() - start).toSec());
    publishStatus(t, true);
    ROS_INFO("[sim] every route is done at %.1f s sim time", t);
    // Latched status and /clock stay available for late subscribers for a while.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(config_.linger_after_done_s);
    while (ros::ok() && ros::WallTime::now() < until) {
      ros::spinOnce();
      ros::WallDuration(0.05).sleep();
    }
  }

 private:
  struct RobotIo {
    ros::Publisher scan, odom, imu, ground_truth, initial_pose;
    bool initial_pose_sent = false;
  };

  void loadConfig(ros::NodeHandle& private_nh) {
    ConfigReader params = ros_conversions::privateParams(private_nh);
    loadSimNodeConfig(params, true, config_);
  }

  void advertiseRobot(const std::string& name) {
    const std::string ns = "/" + name + "/";
    RobotIo& io = robots_[name];
    io.scan = nh_.advertise<sensor_msgs::LaserScan>(ns + topics::kScan, 100);
    io.odom = nh_.advertise<nav_msgs::Odometry>(ns + topics::kOdom, 100);
    io.imu = nh_.advertise<sensor_msgs::Imu>(ns + topics::kImu, 100);
    io.ground_truth = nh_.advertise<nav_msgs::Odometry>(ns + topics::kGroundTruth, 1000);
    io.initial_pose = nh_.advertise<geometry_msgs::PoseWithCovarianceStamped>(
        ns + topics::kInitialPose, 1, true);
    geometry_msgs::TransformStamped mount;
    mount.header.frame_id = name + "/base_link";
    mount.child_frame_id = name + "/lidar";
    mount.transform = ros_conversions::toTransformMsg(
        makePose3(Vector3(0.0, 0.0, config_.sim.lidar2d.mount_height_m), 0.0, 0.0, 0.0));
    static_mounts_.push_back(mount);
    static_broadcaster_.sendTransform(static_mounts_);
  }

  // Starts once every lockstep consumer is connected: its acknowledgement topic has a publisher
  // and its robot's sensor topics a subscriber; `wait_for_topics` names other consumers (the
  // base station's ground truth) that must not miss the first frames. After the timeout the
  // run starts anyway, without the consumers that never came.
  void waitForSubscribers() {
    std::vector<std::pair<std::string, const ros::Publisher*>> needed;
    for (const auto& [name, io] : robots_) {
      if (acks_.count("/" + name + "/" + topics::kFrameDone) == 0) continue;
      for (const ros::Publisher* pub : {&io.scan, &io.odom, &io.imu}) needed.emplace_back(pub->getTopic(), pub);
    }
    const auto has_subscriber = [this](const std::string& topic) {
      for (const auto& [name, io] : robots_) {
        for (const ros::Publisher* pub : {&io.scan, &io.odom, &io.imu, &io.ground_truth}) {
          if (pub->getTopic() == topic) return pub->getNumSubscribers() > 0;
        }
      }
      return false;
    };
    const ros::WallTime deadline =
        ros::WallTime::now() + ros::WallDuration(config_.wait_for_subscribers_s);
    const auto missing = [&] {
      std::vector<std::string> out;
      for (const auto& [topic, ack] : acks_) {
        if (ack.sub.getNumPublishers() == 0) out.push_back("a publisher of " + topic);
      }
      for (const auto& [topic, pub] : needed) {
        if (pub->getNumSubscribers() == 0) out.push_back("a subscriber of " + topic);
      }
      for (const std::string& topic : config_.wait_for_topics) {
        if (!has_subscriber(topic)) out.push_back("a subscriber of " + topic);
      }
      return out;
    };
    while (ros::ok() && ros::WallTime::now() < deadline && !missing().empty()) {
      ros::spinOnce();
      ros::WallDuration(0.05).sleep();
    }
    for (const std::string& what : missing()) {
      ROS_WARN("[sim] no %s after %.0f s: starting without it", what.c_str(),
               config_.wait_for_subscribers_s);
    }
    // Lockstep waits only for consumers that are there.
    for (auto it = acks_.begin(); it != acks_.end();) {
      it = it->second.sub.getNumPublishers() == 0 ? acks_.erase(it) : std::next(it);
    }
  }

  void waitForAcks(double t) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(config_.lockstep_timeout_s);
    while (ros::ok()) {
      ros::spinOnce();
      bool all = true;
      for (const auto& [topic, ack] : acks_) all = all && ack.stamp_s >= t - 1e-6;
      if (all) return;
      if (ros::WallTime::now() > deadline) {
        for (const auto& [topic, ack] : acks_) {
          if (ack.stamp_s < t - 1e-6) {
            ROS_WARN("[sim] %s sent no acknowledgement on %s for t = %.2f s within %.0f s: "
                     "going on without waiting", ack.node.empty() ? "its consumer" : ack.node.c_str(),
                     topic.c_str(), t, config_.lockstep_timeout_s);
          }
        }
        return;
      }
      ros::WallDuration(0.0002).sleep();
    }
  }

  void publishClock(double t) {
    rosgraph_msgs::Clock clock;
    clock.clock = ros::Time(t);
    clock_pub_.publish(clock);
  }

  void publishFrame(const RobotFrame& frame);

  void publishStatus(double t, bool done) {
    multilevel_mapping::SimStatus status;
    status.header.stamp = ros::Time(t);
    status.world = simulator_->world().name;
    status.seed = config_.sim.seed;
    status.route_done_fraction = simulator_->routeDoneFraction();
    status.done = done;
    status_pub_.publish(status);
  }

  void printProgress(double t, double wall_s) {
    ROS_INFO("[sim] t = %.1f s sim time, route %.0f %% done, %.1fx real time", t,
             100.0 * simulator_->routeDoneFraction(), wall_s > 0.0 ? t / wall_s : 0.0);
  }

  ros::NodeHandle nh_;
  SimNodeConfig config_;
  std::unique_ptr<Simulator> simulator_;
  std::map<std::string, RobotIo> robots_;
  struct Ack {
    ros::Subscriber sub;
    double stamp_s = -1.0;  // newest acknowledged frame
    std::string node;       // who acknowledged it, for warnings
  };
  std::map<std::string, Ack> acks_;
  std::vector<geometry_msgs::TransformStamped> static_mounts_;
  ros::Publisher clock_pub_, status_pub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  std::map<std::string, Pose3> previous_truth_;
};

void SimNode::publishFrame(const RobotFrame& frame) {
  RobotIo& io = robots_.at(frame.robot);
  const ros::Time stamp(frame.stamp_s);
  const std::string base = frame.robot + "/base_link";
  const double dt = config_.sim.dt_s;

  if (!io.initial_pose_sent) {
    // The known start pose, as a user would give it in rviz: planar pose and floor height.
    geometry_msgs::PoseWithCovarianceStamped initial;
    initial.header.stamp = stamp;
    initial.header.frame_id = "map";
    const Vector3 rpy = rollPitchYawOf(frame.T_world_base);
    initial.pose.pose = ros_conversions::toPoseMsg(
        makePose3(frame.T_world_base.translation(), 0.0, 0.0, rpy.z()));
    io.initial_pose.publish(initial);
    io.initial_pose_sent = true;
  }

  const Pose3 T_odom_base = makePose3(
      Vector3(frame.T_odom_base.translation().x(), frame.T_odom_base.translation().y(), 0.0), 0.0,
      0.0, yawOf(frame.T_odom_base));
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = frame.robot + "/odom";
  tf.child_frame_id = base;
  tf.transform = ros_conversions::toTransformMsg(T_odom_base);
  tf_broadcaster_.sendTransform(tf);

  nav_msgs::Odometry odom;
  odom.header = tf.header;
  odom.child_frame_id = base;
  odom.pose.pose = ros_conversions::toPoseMsg(T_odom_base);
  io.odom.publish(odom);

  sensor_msgs::Imu imu;
  imu.header.stamp = stamp;
  imu.header.frame_id = base;
  imu.orientation.x = frame.imu.orientation.x();
  imu.orientation.y = frame.imu.orientation.y();
  imu.orientation.z = frame.imu.orientation.z();
  imu.orientation.w = frame.imu.orientation.w();
  imu.angular_velocity.x = frame.imu.angular_velocity_radps.x();
  imu.angular_velocity.y = frame.imu.angular_velocity_radps.y();
  imu.angular_velocity.z = frame.imu.angular_velocity_radps.z();
  imu.linear_acceleration.x = frame.imu.linear_acceleration_mps2.x();
  imu.linear_acceleration.y = frame.imu.linear_acceleration_mps2.y();
  imu.linear_acceleration.z = frame.imu.linear_acceleration_mps2.z();
  const ImuNoise& noise = config_.sim.imu;
  imu.orientation_covariance = {std::pow(noise.orientation_sigma_rad, 2), 0, 0, 0,
                                std::pow(noise.orientation_sigma_rad, 2), 0, 0, 0,
                                std::pow(noise.yaw_sigma_rad, 2)};
  for (int i = 0; i < 3; ++i) {
    imu.angular_velocity_covariance[4 * i] = std::pow(noise.gyro_sigma_radps, 2);
    imu.linear_acceleration_covariance[4 * i] = std::pow(noise.accel_sigma_mps2, 2);
  }
  io.imu.publish(imu);

  nav_msgs::Odometry truth;
  truth.header.stamp = stamp;
  truth.header.frame_id = "map";
  truth.child_frame_id = base;
  truth.pose.pose = ros_conversions::toPoseMsg(frame.T_world_base);
  const auto previous = previous_truth_.find(frame.robot);
  if (previous != previous_truth_.end() && dt > 0.0) {
    // Velocity in base_link by finite difference over the step.
    const Pose3 delta = previous->second.inverse() * frame.T_world_base;
    const Eigen::AngleAxisd rotation(delta.linear());
    truth.twist.twist.linear.x = delta.translation().x() / dt;
    truth.twist.twist.linear.y = delta.translation().y() / dt;
    truth.twist.twist.linear.z = delta.translation().z() / dt;
    truth.twist.twist.angular.x = rotation.axis().x() * rotation.angle() / dt;
    truth.twist.twist.angular.y = rotation.axis().y() * rotation.angle() / dt;
    truth.twist.twist.angular.z = rotation.axis().z() * rotation.angle() / dt;
  }
  previous_truth_[frame.robot] = frame.T_world_base;
  io.ground_truth.publish(truth);

  sensor_msgs::LaserScan scan;
  scan.header.stamp = stamp;
  scan.header.frame_id = frame.robot + "/lidar";
  scan.angle_min = static_cast<float>(frame.scan.angle_min_rad);
  scan.angle_increment = static_cast<float>(frame.scan.angle_increment_rad);
  scan.angle_max = static_cast<float>(frame.scan.angle_min_rad +
                                      frame.scan.angle_increment_rad *
                                          static_cast<double>(frame.scan.ranges_m.size() - 1));
  scan.scan_time = static_cast<float>(dt);
  scan.range_min = static_cast<float>(frame.scan.range_min_m);
  scan.range_max = static_cast<float>(frame.scan.range_max_m);
  scan.ranges = frame.scan.ranges_m;
  io.scan.publish(scan);
}

}  // namespace mlm::sim

int main(int argc, char** argv) {
  ros::init(argc, argv, "sim");
  try {
    mlm::sim::SimNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    node.run();
  } catch (const mlm::InputError& e) {
    ROS_FATAL("sim: %s", e.what());
    return 1;
  }
  return 0;
}
