// sim_node: runs the simulator core on ROS. Owns /clock; per robot publishes scan, odom, imu,
// ground_truth, a latched initial_pose and tf <robot>/odom -> <robot>/base_link (plus the
// static <robot>/base_link -> <robot>/lidar); /sim/status reports progress. In lockstep mode a
// step follows only once every robot's pipeline acknowledged the previous frame, so a slow
// machine produces the same maps as a fast one.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "multilevel_mapping/sim/link_model.hpp"
#include "multilevel_mapping/sim/node_config.hpp"
#include "ros_conversions.hpp"

#include <multilevel_mapping/LinkAck.h>
#include <multilevel_mapping/LinkUplink.h>
#include <multilevel_mapping/SimStatus.h>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/Header.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace mlm::sim {
namespace topics {
// Per robot, in /<robot>/.
constexpr char kScan[] = "scan";
constexpr char kOdom[] = "odom";
constexpr char kImu[] = "imu";
constexpr char kGroundTruth[] = "ground_truth";
constexpr char kInitialPose[] = "initial_pose";
constexpr char kFrameDone[] = "frame_done";
constexpr char kPoints[] = "points";
constexpr char kImage[] = "camera/image_raw";
constexpr char kCameraInfo[] = "camera/camera_info";
constexpr char kRampBoxes[] = "camera/ramp_boxes";
constexpr char kCmdVel[] = "cmd_vel";
// Global.
constexpr char kClock[] = "/clock";
constexpr char kStatus[] = "/sim/status";
}  // namespace topics

/// The wheel odometry's pose of a frame, as published: planar.
Pose3 odomPose(const RobotFrame& frame) {
  return makePose3(Vector3(frame.T_odom_base.translation().x(), frame.T_odom_base.translation().y(), 0.0),
                   0.0, 0.0, yawOf(frame.T_odom_base));
}

class SimNode {
 public:
  SimNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh) {
    loadConfig(private_nh);
    World world = loadWorld(config_.world_file);
    // The node's limit, when set, overrides the world's own.
    if (!(config_.max_sim_time_s > 0.0)) config_.max_sim_time_s = world.max_sim_time_s;
    simulator_ = std::make_unique<Simulator>(std::move(world), config_.sim);
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>(topics::kClock, 10);
    status_pub_ = advertise<multilevel_mapping::SimStatus>(topics::kStatus, 1, true);
    for (const RobotSpec& robot : simulator_->world().robots) advertiseRobot(robot);
    if (config_.lockstep_acks.empty()) {
      for (const RobotSpec& robot : simulator_->world().robots) {
        config_.lockstep_acks.push_back("/" + robot.name + "/" + topics::kFrameDone);
      }
    }
    if (config_.lockstep) {
      for (const std::string& topic : config_.lockstep_acks) {
        acks_[topic].sub = nh_.subscribe<std_msgs::Header>(
            topic, 100, [this, topic](const std_msgs::Header::ConstPtr& msg) {
              noteAck(topic, msg->stamp.toSec(), msg->frame_id);
            });
      }
    }
    setUpLinks();
  }

  /// Runs the world to the end of every route; returns when done or on shutdown.
  void run() {
    waitForSubscribers();
    const ros::WallTime start = ros::WallTime::now();
    ros::WallTime last_progress = start;
    while (ros::ok()) {
      const std::vector<RobotFrame> frames = simulator_->step();
      const double t = simulator_->timeS();
      logKidnaps(t);
      publishClock(t);
      for (const RobotFrame& frame : frames) {
        if (const auto link = links_.find(frame.robot); link != links_.end()) {
          link->second.position = frame.T_world_base.translation();
        }
      }
      deliverLinks(t, false);  // before the sensors: a robot has the frame's acks with its scan
      for (const RobotFrame& frame : frames) publishFrame(frame);
      publishStatus(t, false);
      if (config_.lockstep) {
        waitForAcks(t, frames);
      } else if (config_.realtime_factor > 0.0) {
        const ros::WallTime due = start + ros::WallDuration(t / config_.realtime_factor);
        if (due > ros::WallTime::now()) (due - ros::WallTime::now()).sleep();
      }
      ros::spinOnce();
      routeLinks(t, true);
      if ((ros::WallTime::now() - last_progress).toSec() >= config_.progress_period_s) {
        last_progress = ros::WallTime::now();
        printProgress(t, (last_progress - start).toSec());
      }
      if (simulator_->done() && hasWaypointRobot()) break;
      if (config_.max_sim_time_s > 0.0 && t >= config_.max_sim_time_s) {
        ROS_INFO("[sim] max_sim_time_s = %.1f s reached", config_.max_sim_time_s);
        break;
      }
    }
    const double t = simulator_->timeS();
    printProgress(t, (ros::WallTime::now() - start).toSec());
    publishStatus(t, true);
    ROS_INFO("[sim] run done at %.1f s sim time", t);
    // Latched status and /clock stay available for late subscribers for a while.
    // The links go on relaying (the robots resend what the base station still lacks), at once
    // and with the link as it was at the end.
    logLinks();
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(config_.linger_after_done_s);
    while (ros::ok() && ros::WallTime::now() < until) {
      ros::spinOnce();
      routeLinks(t, false);
      deliverLinks(t, true);
      ros::WallDuration(0.05).sleep();
    }
  }

 private:
  struct RobotIo {
    ros::Publisher scan, points, image, camera_info, ramp_boxes;  // only for carried sensors
    ros::Publisher odom, imu, ground_truth, initial_pose;
    ros::Subscriber cmd_vel;                                      // only for cmd_vel routes
    bool initial_pose_sent = false;
  };

  bool hasWaypointRobot() const {
    for (const RobotSpec& robot : simulator_->world().robots) {
      if (!robot.command_driven) return true;
    }
    return false;
  }

  void loadConfig(ros::NodeHandle& private_nh) {
    ConfigReader params = ros_conversions::privateParams(private_nh);
    loadSimNodeConfig(params, true, config_);
  }

  // Advertises a sim topic, noting which nodes connect to it (for `wait_for_nodes`).
  template <typename Message>
  ros::Publisher advertise(const std::string& topic, std::uint32_t queue_size, bool latch = false) {
    ros::Publisher pub = nh_.advertise<Message>(
        topic, queue_size,
        [this](const ros::SingleSubscriberPublisher& link) {
          connected_.emplace(link.getTopic(), link.getSubscriberName());
        },
        [this](const ros::SingleSubscriberPublisher& link) {
          connected_.erase({link.getTopic(), link.getSubscriberName()});
        },
        ros::VoidConstPtr(), latch);
    advertised_.insert(pub.getTopic());
    return pub;
  }

  // What each of `wait_for_nodes`, and each node that publishes an acknowledgement topic (a
  // lockstep consumer), still lacks: per the master, the sim topics the node subscribes to that
  // it is not yet connected to, or the node itself when it subscribes to none yet. Without the
  // consumers in it, another subscriber of their sensor topics (a rosbag recorder) let the run
  // start while a consumer that advertised its ack first was not yet connected: it missed the
  // first scan and mapped from the second frame on.
  std::vector<std::string> nodesNotConnected() const {
    std::vector<std::string> out;
    if (config_.wait_for_nodes.empty() && acks_.empty()) return out;
    XmlRpc::XmlRpcValue args, result, payload;
    args[0] = ros::this_node::getName();
    if (!ros::master::execute("getSystemState", args, result, payload, false)) {
      out.push_back("an answer from the ROS master (getSystemState)");
      return out;
    }
    std::set<std::string> consumers;  // nodes that publish an acknowledgement topic
    XmlRpc::XmlRpcValue& publishers = payload[0];
    for (int i = 0; i < publishers.size(); ++i) {
      if (acks_.count(static_cast<std::string>(publishers[i][0])) == 0) continue;
      for (int j = 0; j < publishers[i][1].size(); ++j) {
        consumers.insert(static_cast<std::string>(publishers[i][1][j]));
      }
    }
    std::map<std::string, std::vector<std::string>> topics_of;  // node -> sim topics it wants
    XmlRpc::XmlRpcValue& subscribers = payload[1];
    for (int i = 0; i < subscribers.size(); ++i) {
      const std::string topic = subscribers[i][0];
      if (advertised_.count(topic) == 0) continue;
      for (int j = 0; j < subscribers[i][1].size(); ++j) {
        topics_of[static_cast<std::string>(subscribers[i][1][j])].push_back(topic);
      }
    }
    consumers.insert(config_.wait_for_nodes.begin(), config_.wait_for_nodes.end());
    for (const std::string& node : consumers) {
      const auto it = topics_of.find(node);
      if (it == topics_of.end()) {
        out.push_back(node + " to subscribe to a sim topic");
        continue;
      }
      for (const std::string& topic : it->second) {
        if (connected_.count({topic, node}) == 0) out.push_back(node + " to connect to " + topic);
      }
    }
    return out;
  }

  void advertiseRobot(const RobotSpec& robot) {
    const std::string& name = robot.name;
    const std::string ns = "/" + name + "/";
    RobotIo& io = robots_[name];
    const SensorSet& sensors = robot.sensors;
    const auto mount = [&](const std::string& child, const Pose3& T_base_child) {
      geometry_msgs::TransformStamped tf;
      tf.header.frame_id = name + "/base_link";
      tf.child_frame_id = name + "/" + child;
      tf.transform = ros_conversions::toTransformMsg(T_base_child);
      static_mounts_.push_back(tf);
    };
    if (sensors.lidar2d) {
      io.scan = advertise<sensor_msgs::LaserScan>(ns + topics::kScan, 100);
      mount("lidar", makePose3(Vector3(0, 0, config_.sim.lidar2d.mount_height_m), 0, 0, 0));
    }
    if (sensors.lidar3d) {
      io.points = advertise<sensor_msgs::PointCloud2>(ns + topics::kPoints, 20);
      mount("lidar3d", makePose3(Vector3(0, 0, config_.sim.lidar3d.mount_height_m), 0, 0, 0));
    }
    if (sensors.camera) {
      io.image = advertise<sensor_msgs::Image>(ns + topics::kImage, 20);
      io.camera_info = advertise<sensor_msgs::CameraInfo>(ns + topics::kCameraInfo, 20);
      io.ramp_boxes = advertise<multilevel_mapping::ImageBoxArray>(ns + topics::kRampBoxes, 20);
      mount("camera_optical", cameraOpticalInBase(config_.sim.camera));
    }
    if (sensors.odometry) io.odom = advertise<nav_msgs::Odometry>(ns + topics::kOdom, 100);
    if (sensors.imu) io.imu = advertise<sensor_msgs::Imu>(ns + topics::kImu, 100);
    io.ground_truth = advertise<nav_msgs::Odometry>(ns + topics::kGroundTruth, 1000);
    io.initial_pose =
        advertise<geometry_msgs::PoseWithCovarianceStamped>(ns + topics::kInitialPose, 1, true);
    if (robot.command_driven) {
      io.cmd_vel = nh_.subscribe<geometry_msgs::Twist>(
          ns + topics::kCmdVel, 10, [this, name](const geometry_msgs::Twist::ConstPtr& msg) {
            if (!std::isfinite(msg->linear.x) || !std::isfinite(msg->angular.z)) {
              ROS_WARN_THROTTLE(5.0, "[sim] /%s/cmd_vel (%g m/s, %g rad/s) is not finite: "
                                "ignored, the robot keeps its last command", name.c_str(),
                                msg->linear.x, msg->angular.z);
              return;
            }
            simulator_->setCommand(name, msg->linear.x, msg->angular.z);
          });
    }
    static_broadcaster_.sendTransform(static_mounts_);
  }

  // Starts once every lockstep consumer is connected: its acknowledgement topic has a publisher,
  // that publisher is connected to every sim topic it subscribes to, and its robot's sensor
  // topics have a subscriber; `wait_for_topics` names other consumers (the
  // base station's ground truth) that must not miss the first frames, `wait_for_nodes` nodes
  // (a rosbag recorder) that must hear every sim topic they subscribe to from the first frame.
  // After the timeout the run starts anyway, without the consumers that never came.
  void waitForSubscribers() {
    std::vector<std::pair<std::string, const ros::Publisher*>> needed;
    for (const auto& [name, io] : robots_) {
      if (acks_.count("/" + name + "/" + topics::kFrameDone) == 0) continue;
      // Not the camera: a robot's pipeline may map without it (the leader's LiDAR pipeline
      // does), and a camera consumer that acknowledges frames is waited for by its own ack.
      for (const ros::Publisher* pub : {&io.scan, &io.points, &io.odom, &io.imu}) {
        if (*pub) needed.emplace_back(pub->getTopic(), pub);
      }
    }
    for (const auto& [name, link] : links_) {
      needed.emplace_back(link.to_station.getTopic(), &link.to_station);
      needed.emplace_back(link.to_robot.getTopic(), &link.to_robot);
    }
    const auto has_subscriber = [this](const std::string& topic) {
      for (const auto& [name, io] : robots_) {
        for (const ros::Publisher* pub : {&io.scan, &io.points, &io.image, &io.odom, &io.imu,
                                          &io.ground_truth}) {
          if (*pub && pub->getTopic() == topic) return pub->getNumSubscribers() > 0;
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
      for (std::string& what : nodesNotConnected()) out.push_back(std::move(what));
      return out;
    };
    while (ros::ok() && ros::WallTime::now() < deadline && !missing().empty()) {
      ros::spinOnce();
      ros::WallDuration(0.05).sleep();
    }
    for (const std::string& what : missing()) {
      ROS_WARN("[sim] still waiting for %s after %.0f s: starting without it", what.c_str(),
               config_.wait_for_subscribers_s);
    }
    // Lockstep waits only for consumers that are there.
    for (auto it = acks_.begin(); it != acks_.end();) {
      it = it->second.sub.getNumPublishers() == 0 ? acks_.erase(it) : std::next(it);
    }
  }

  // A consumer that dies while the step waits for it (a robot's pipeline killed and respawned)
  // missed the frame: once it acknowledges again, its robot's sensors of the frame go out once
  // more, so that it loses nothing and the step goes on without waiting out the timeout.
  void waitForAcks(double t, const std::vector<RobotFrame>& frames) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(config_.lockstep_timeout_s);
    std::set<std::string> resent;  // robots, once each
    while (ros::ok()) {
      ros::spinOnce();
      bool all = true;
      for (auto& [topic, ack] : acks_) {
        if (ack.stamp_s >= t - 1e-6) {
          ack.back = false;  // back with this frame done: it missed nothing
          continue;
        }
        all = false;
        if (ack.sub.getNumPublishers() == 0) ack.gone = true;
        if (ack.back) {
          ack.back = false;
          resendFrame(topic, t, frames, resent);
        }
      }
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
  /// The frame's sensor messages (not tf, ground truth or the initial pose).
  void publishSensors(const RobotFrame& frame, const std::string& prefix);

  /// The frames of the robot whose acknowledgement topic is `ack_topic` again, and an empty
  /// downlink for its link (the acknowledgements it missed come again with its resends).
  void resendFrame(const std::string& ack_topic, double t, const std::vector<RobotFrame>& frames,
                   std::set<std::string>& resent) {
    for (const RobotFrame& frame : frames) {
      if (ack_topic.rfind("/" + frame.robot + "/", 0) != 0 || !resent.insert(frame.robot).second) continue;
      ROS_INFO("[sim] %s acknowledges again after it was gone: the frame at %.2f s goes to %s again",
               ack_topic.c_str(), t, frame.robot.c_str());
      if (const auto link = links_.find(frame.robot); link != links_.end()) {
        multilevel_mapping::LinkAck down;
        down.header.stamp = ros::Time(t);
        down.header.frame_id = ros::this_node::getName();
        down.robot_id = frame.robot;
        link->second.to_robot.publish(down);
      }
      publishSensors(frame, frame.robot + "/");
    }
  }
  nav_msgs::Odometry groundTruth(const RobotFrame& frame, const std::string& base, double dt);

  void publishStatus(double t, bool done) {
    multilevel_mapping::SimStatus status;
    status.header.stamp = ros::Time(t);
    status.world = simulator_->world().name;
    status.seed = config_.sim.seed;
    status.route_done_fraction = simulator_->routeDoneFraction();
    status.done = done;
    status_pub_.publish(status);
  }

  // One line per robot that the last step kidnapped (a world file's `kidnap` key).
  void logKidnaps(double t) const {
    for (const RouteDriver& driver : simulator_->drivers()) {
      if (!driver.kidnappedInLastStep()) continue;
      const std::size_t waypoint = driver.spec().kidnap->to_waypoint;
      const Vector2& xy = driver.spec().route[waypoint];
      ROS_INFO("[sim] %s kidnapped to waypoint %zu (%.2f, %.2f) at %.1f s",
               driver.spec().name.c_str(), waypoint, xy.x(), xy.y(), t);
    }
  }

  void printProgress(double t, double wall_s) {
    ROS_INFO("[sim] t = %.1f s sim time, route %.0f %% done, %.1fx real time", t,
             100.0 * simulator_->routeDoneFraction(), wall_s > 0.0 ? t / wall_s : 0.0);
  }

  // ---- The robots' links to the base station (config_.link_robots) ----------------------
  struct LinkCounters {
    std::uint32_t queued = 0;
    std::uint64_t bytes_sent = 0, packets_resent = 0, raw_sensor_bytes = 0;
  };
  struct LinkIo {
    ros::Publisher to_station;  // /base_station/link/<robot>/uplink
    ros::Publisher to_robot;    // /<robot>/link/downlink
    ros::Subscriber uplink_sub, ack_sub;  // when not in lockstep (else in acks_)
    std::vector<multilevel_mapping::LinkUplink> uplinks;  // received, not yet on the link
    std::vector<multilevel_mapping::LinkAck> acks;
    std::multimap<double, multilevel_mapping::LinkPacket> packets_due;  // arrival time ->
    std::multimap<double, LinkCounters> counters_due;
    std::multimap<double, multilevel_mapping::LinkAck> acks_due;
    std::optional<LinkCounters> counters;  // the newest that got through
    Vector3 position = Vector3::Zero();
    std::uint64_t packets = 0, packets_lost = 0, acks_sent = 0, acks_lost = 0;
    double up_s = 0.0, down_s = 0.0;  // sim time with the link up and down
    bool was_up = true;
  };

  void setUpLinks() {
    if (config_.link_robots.empty()) return;
    if (simulator_->world().link) {
      link_model_.emplace(*simulator_->world().link, simulator_->rayCaster());
    }
    // Its own stream, so that a link never changes what the sensors draw.
    link_rng_.seed(static_cast<std::uint64_t>(config_.sim.seed) * 0x9E3779B97F4A7C15ull + 0x11);
    for (const std::string& name : config_.link_robots) {
      if (robots_.count(name) == 0) {
        throw InputError("sim_node: link_robots: no robot of " + simulator_->world().source +
                         " is named \"" + name + "\"");
      }
      LinkIo& link = links_[name];
      link.to_station = advertise<multilevel_mapping::LinkUplink>("/base_station/link/" + name + "/uplink", 100);
      link.to_robot = advertise<multilevel_mapping::LinkAck>("/" + name + "/link/downlink", 100);
      const std::string uplink_topic = "/" + name + "/link/uplink";
      const std::string ack_topic = "/base_station/link/" + name + "/ack";
      ros::Subscriber uplink_sub = nh_.subscribe<multilevel_mapping::LinkUplink>(
          uplink_topic, 1000, [this, name, uplink_topic](const multilevel_mapping::LinkUplink::ConstPtr& msg) {
            links_[name].uplinks.push_back(*msg);
            noteAck(uplink_topic, msg->header.stamp.toSec(), name + "'s link");
          });
      ros::Subscriber ack_sub = nh_.subscribe<multilevel_mapping::LinkAck>(
          ack_topic, 1000, [this, name, ack_topic](const multilevel_mapping::LinkAck::ConstPtr& msg) {
            links_[name].acks.push_back(*msg);
            noteAck(ack_topic, msg->header.stamp.toSec(), msg->header.frame_id);
          });
      if (config_.lockstep) {
        acks_[uplink_topic].sub = uplink_sub;
        acks_[ack_topic].sub = ack_sub;
      } else {
        link.uplink_sub = uplink_sub;
        link.ack_sub = ack_sub;
      }
    }
    ROS_INFO("[sim] relaying the links of %zu robots %s", links_.size(),
             link_model_ ? "through the world's link model" : "without loss (the world has no link)");
  }

  void noteAck(const std::string& topic, double stamp_s, const std::string& node) {
    const auto it = acks_.find(topic);
    if (it == acks_.end()) return;
    Ack& ack = it->second;
    ack.stamp_s = std::max(ack.stamp_s, stamp_s);
    ack.node = node;
    if (ack.gone) ack.back = true;
    ack.gone = false;
  }

  // Puts what was received at `t` on the link: each packet, each set of counters and each
  // acknowledgement is lost or delayed on its own. `step`: t is a new frame (the up and down
  // times count it); after the run, routing goes on at the last frame's t.
  void routeLinks(double t, bool step) {
    for (auto& [name, link] : links_) {
      LinkQuality quality;
      quality.delivery_probability = 1.0;
      if (link_model_) quality = link_model_->quality(name, link.position, t);
      const auto transmit = [&]() -> std::optional<double> {
        return link_model_ ? link_model_->transmit(quality, link_rng_) : std::optional<double>(0.0);
      };
      for (const multilevel_mapping::LinkUplink& uplink : link.uplinks) {
        for (const multilevel_mapping::LinkPacket& packet : uplink.packets) {
          ++link.packets;
          if (const auto delay = transmit()) {
            link.packets_due.emplace(t + *delay, packet);
          } else {
            ++link.packets_lost;
          }
        }
        if (const auto delay = transmit()) {
          link.counters_due.emplace(t + *delay, LinkCounters{uplink.queued, uplink.bytes_sent,
                                                             uplink.packets_resent, uplink.raw_sensor_bytes});
        }
      }
      for (const multilevel_mapping::LinkAck& ack : link.acks) {
        ++link.acks_sent;
        if (const auto delay = transmit()) {
          link.acks_due.emplace(t + *delay, ack);
        } else {
          ++link.acks_lost;
        }
      }
      link.uplinks.clear();
      link.acks.clear();
      if (!step) continue;
      if (quality.up() != link.was_up) {
        ROS_INFO("[sim] link of %s %s at %.1f s (%.1f m, %d walls, %d floors, margin %.1f dB%s)",
                 name.c_str(), quality.up() ? "back" : "lost", t, quality.distance_m, quality.walls,
                 quality.floors, quality.margin_db, quality.outage ? ", outage" : "");
        link.was_up = quality.up();
      }
      (quality.up() ? link.up_s : link.down_s) += config_.sim.dt_s;
    }
  }

  // Hands on what arrives by `t` (everything in flight when `all`), one message each way per
  // robot and frame, empty when nothing arrived: both ends count frames by them.
  void deliverLinks(double t, bool all) {
    const double until = all ? std::numeric_limits<double>::infinity() : t + 1e-9;
    for (auto& [name, link] : links_) {
      multilevel_mapping::LinkUplink up;
      up.header.stamp = ros::Time(t);
      up.robot_id = name;
      for (auto it = link.packets_due.begin(); it != link.packets_due.end() && it->first <= until;) {
        up.packets.push_back(std::move(it->second));
        it = link.packets_due.erase(it);
      }
      for (auto it = link.counters_due.begin(); it != link.counters_due.end() && it->first <= until;) {
        link.counters = it->second;
        it = link.counters_due.erase(it);
      }
      if (link.counters) {
        up.queued = link.counters->queued;
        up.bytes_sent = link.counters->bytes_sent;
        up.packets_resent = link.counters->packets_resent;
        up.raw_sensor_bytes = link.counters->raw_sensor_bytes;
      } else {
        up.queued = 1;  // not heard from: the base station must not take it as drained
      }
      multilevel_mapping::LinkAck down;
      down.header.stamp = ros::Time(t);
      down.header.frame_id = ros::this_node::getName();
      down.robot_id = name;
      std::set<std::uint64_t> also;
      for (auto it = link.acks_due.begin(); it != link.acks_due.end() && it->first <= until;) {
        down.through = std::max(down.through, it->second.through);
        also.insert(it->second.also.begin(), it->second.also.end());
        it = link.acks_due.erase(it);
      }
      for (const std::uint64_t seq : also) {
        if (seq > down.through) down.also.push_back(seq);
      }
      if (all && up.packets.empty() && down.through == 0 && down.also.empty()) continue;
      link.to_station.publish(up);
      link.to_robot.publish(down);
    }
  }

  void logLinks() const {
    for (const auto& [name, link] : links_) {
      ROS_INFO("[sim] link of %s: %llu packets, %llu lost; %llu acknowledgements, %llu lost; "
               "up %.1f s, down %.1f s", name.c_str(), static_cast<unsigned long long>(link.packets),
               static_cast<unsigned long long>(link.packets_lost),
               static_cast<unsigned long long>(link.acks_sent),
               static_cast<unsigned long long>(link.acks_lost), link.up_s, link.down_s);
    }
  }

  std::map<std::string, LinkIo> links_;
  std::optional<LinkModel> link_model_;
  std::mt19937_64 link_rng_;

  ros::NodeHandle nh_;
  SimNodeConfig config_;
  std::unique_ptr<Simulator> simulator_;
  std::map<std::string, RobotIo> robots_;
  struct Ack {
    ros::Subscriber sub;
    double stamp_s = -1.0;  // newest acknowledged frame
    std::string node;       // who acknowledged it, for warnings
    bool gone = false;      // its publisher went away while the step waited for it (it died)
    bool back = false;      // and has acknowledged again since: it restarted
  };
  std::map<std::string, Ack> acks_;
  std::vector<geometry_msgs::TransformStamped> static_mounts_;
  ros::Publisher clock_pub_, status_pub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  std::map<std::string, Pose3> previous_truth_;
  std::set<std::string> advertised_;                          // sim topics, resolved
  std::set<std::pair<std::string, std::string>> connected_;  // (topic, subscriber node)
};

void SimNode::publishFrame(const RobotFrame& frame) {
  RobotIo& io = robots_.at(frame.robot);
  const ros::Time stamp(frame.stamp_s);
  const std::string prefix = frame.robot + "/";
  const std::string base = prefix + "base_link";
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

  if (io.odom) {
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = stamp;
    tf.header.frame_id = prefix + "odom";
    tf.child_frame_id = base;
    tf.transform = ros_conversions::toTransformMsg(odomPose(frame));
    tf_broadcaster_.sendTransform(tf);
  }
  io.ground_truth.publish(groundTruth(frame, base, dt));
  publishSensors(frame, prefix);
}

void SimNode::publishSensors(const RobotFrame& frame, const std::string& prefix) {
  RobotIo& io = robots_.at(frame.robot);
  const std::string base = prefix + "base_link";
  const double dt = config_.sim.dt_s;
  if (io.odom) {
    nav_msgs::Odometry odom;
    odom.header.stamp = ros::Time(frame.stamp_s);
    odom.header.frame_id = prefix + "odom";
    odom.child_frame_id = base;
    odom.pose.pose = ros_conversions::toPoseMsg(odomPose(frame));
    io.odom.publish(odom);
  }
  if (io.imu) io.imu.publish(conversions::toImu(frame.imu, config_.sim.imu, base, frame.stamp_s));
  if (io.points && frame.scan3d) {
    io.points.publish(conversions::toPointCloud2(*frame.scan3d, prefix + "lidar3d"));
  }
  if (io.image && frame.camera) {
    const std::string optical = prefix + "camera_optical";
    io.image.publish(conversions::toImage(*frame.camera, optical));
    io.camera_info.publish(conversions::toCameraInfo(config_.sim.camera, optical, frame.stamp_s));
    io.ramp_boxes.publish(conversions::toImageBoxes(*frame.camera, optical));
  }
  // The scan last: a follower that has it has every other input of the frame too.
  if (io.scan && frame.scan) io.scan.publish(conversions::toLaserScan(*frame.scan, prefix + "lidar", dt));
}

nav_msgs::Odometry SimNode::groundTruth(const RobotFrame& frame, const std::string& base, double dt) {
  nav_msgs::Odometry truth;
  truth.header.stamp = ros::Time(frame.stamp_s);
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
  return truth;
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
