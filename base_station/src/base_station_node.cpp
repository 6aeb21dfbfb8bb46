// base_station_node: collects every robot's grids, poses and timings, merges the grids per level
// (known start poses from <robot>/initial_pose), publishes the merged maps and tf
// map -> <robot>/map, localizes the robots in the merged map by Monte Carlo (one
// RobotLocalizationRos each; where robots change level from localization/ramps_robot's 2.5D map
// or a world file), relays each leader's new ramp entrances (/<leader>/ramp_goal) into a
// follower's map frame as that follower's /<follower>/ramp_goal, and exports the run when the
// simulator is done, on the ~export service, or at shutdown. The robots are those listed in
// `robots` and, with discovery, those that announce themselves on /team/members.
#include "robot_localization_ros.hpp"

#include "multilevel_mapping/base_station/node_config.hpp"
#include "multilevel_mapping/base_station/ramp_goals.hpp"
#include "multilevel_mapping/base_station/traversed_ramps.hpp"
#include "multilevel_mapping/common/checkpoint_file.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/ros/node_checkpoint.hpp"
#include "multilevel_mapping/ros/link_ros.hpp"
#include "multilevel_mapping/ros/message_bytes.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "multilevel_mapping/ros/team_member.hpp"

#include <multilevel_mapping/LevelGrid.h>
#include <multilevel_mapping/MergeStatus.h>
#include <multilevel_mapping/SimStatus.h>
#include <multilevel_mapping/SurfaceRamps.h>
#include <multilevel_mapping/TeamMember.h>
#include <multilevel_mapping/Timing.h>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_msgs/Header.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>

namespace mlm::base_station {

using ros_checkpoint::readOptionalTime;
using ros_checkpoint::readTime;
using ros_checkpoint::writeOptionalTime;
using ros_checkpoint::writeTime;

namespace topics {
// Per robot, relative to its namespace.
constexpr char kLevelGrid[] = "level_grid";
constexpr char kPose[] = "pose";
constexpr char kTiming[] = "timing";
constexpr char kGroundTruth[] = "ground_truth";
constexpr char kInitialPose[] = "initial_pose";
constexpr char kSurfaceRamps[] = "surface_ramps";
constexpr char kRampGoal[] = "ramp_goal";  // a leader's out, a follower's in
// Global.
constexpr char kSimStatus[] = "/sim/status";
constexpr char kMergedGrid[] = "merged_grid";
constexpr char kFrameDone[] = "frame_done";  // in ~
constexpr char kMergeStatus[] = "merge_status";  // in ~
constexpr char kRunExported[] = "run_exported";  // in ~
constexpr char kMapLevelPrefix[] = "map_level_";
}  // namespace topics

class BaseStationNode {
 public:
  BaseStationNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
      : nh_(nh), private_nh_(private_nh), start_(std::chrono::steady_clock::now()) {
    loadConfig(private_nh);
    station_.emplace(config_.core);
    std::vector<std::string> followers;  // in the order listed: who wins a tie
    for (const std::string& robot : config_.robots) {
      if (!listed(config_.leaders, robot)) followers.push_back(robot);
    }
    ramp_goals_.emplace(std::move(followers), config_.ramp_goals);
    if (config_.localization.enabled) setUpLocalization();
    for (const std::string& robot : config_.robots) {
      addRobot(robot, listed(config_.leaders, robot), listed(config_.linked_robots, robot), false);
    }
    // Listed or not, every robot's announcement is checked (a listed one against its list).
    team_sub_ = subscribe<multilevel_mapping::TeamMember>(
        team::kMembersTopic, 100,
        [this](const multilevel_mapping::TeamMember::ConstPtr& msg) { onTeamMember(*msg); });
    status_sub_ = subscribe<multilevel_mapping::SimStatus>(
        topics::kSimStatus, 1,
        [this](const multilevel_mapping::SimStatus::ConstPtr& msg) { onSimStatus(msg); });
    merged_pub_ = nh_.advertise<multilevel_mapping::LevelGrid>(topics::kMergedGrid, 10, true);
    merge_status_pub_ = private_nh.advertise<multilevel_mapping::MergeStatus>(topics::kMergeStatus, 10, true);
    export_srv_ = private_nh.advertiseService("export", &BaseStationNode::onExport, this);
    // Merges follow sim time (in onPose), so that a run's maps, and the localization in them,
    // do not depend on the machine; the wall timer only keeps tf fresh and finishes the run.
    run_exported_pub_ = private_nh.advertise<std_msgs::String>(topics::kRunExported, 1, true);
    if (checkpoint_.enabled()) resumeFromCheckpoint();
    merge_timer_ = nh_.createWallTimer(ros::WallDuration(0.5), &BaseStationNode::onWallTimer, this);
    ready_timer_ = nh_.createWallTimer(ros::WallDuration(0.05), &BaseStationNode::onReadyCheck, this);
  }

  /// Exports what has been gathered unless a finished run was exported already. A finished run
  /// needs its checkpoint no more: it is removed, so that the next run does not resume it.
  void exportAtShutdown() {
    if (!exported_) exportRun("shutdown");
    if (sim_done_ && exported_) checkpoint_.remove();
  }

 private:
  struct RobotState {
    ros::Time last_grid_stamp;
    ros::Time last_pose_stamp;
    bool has_pose = false;
    std::vector<std::uint8_t> initial_pose;  // the last start pose taken, serialized
    ros::Subscriber pose_sub;
  };

  // Every input goes through the journal (once the checkpoint folder is set): a restarted base
  // station replays what came after its checkpoint.
  template <typename Message, typename Handler>
  ros::Subscriber subscribe(const std::string& topic, std::uint32_t queue, Handler handle) {
    return nh_.subscribe<Message>(
        topic, queue,
        checkpoint_.journal().wrap<Message>(topic, std::function<void(const boost::shared_ptr<const Message>&)>(handle)));
  }

  void loadConfig(ros::NodeHandle& private_nh) {
    ConfigReader params = ros_conversions::privateParams(private_nh);
    loadBaseStationNodeConfig(params, config_);
    checkpoint_.configure("base_station", config_.checkpoint);
  }

  static bool listed(const std::vector<std::string>& list, const std::string& robot) {
    return std::find(list.begin(), list.end(), robot) != list.end();
  }

  /// Where robots change level: a world file's layout, or ramps_robot's ramps as they come (with
  /// discovery and neither set: those of the first leader to join), and without a world file
  /// the ramps robots drove (traversed_ramps). The localizers come with their robots (addRobot).
  void setUpLocalization() {
    const LocalizationNodeConfig& localization = config_.localization;
    if (!localization.level_layout_file.empty()) {
      mapped_layout_ = loadLevelLayout(localization.level_layout_file);  // InputError: fatal
      layout_ = mapped_layout_;
      ramp_goals_->setKnownRamps(layout_.ramps);
      return;
    }
    if (localization.traversed_ramps.enabled) traversed_.emplace(localization.traversed_ramps);
    if (!localization.ramps_robot.empty()) {
      subscribeRamps(localization.ramps_robot);
    } else if (!config_.discovery.enabled) {
      ROS_WARN("base_station: no localization/level_layout_file or ramps_robot: robots change level "
               "in the localization only %s", traversed_ ? "on the ramps they drove" : "nowhere");
    }
  }

  void subscribeRamps(const std::string& ramps_robot) {
    ramps_sub_ = subscribe<multilevel_mapping::SurfaceRamps>(
        "/" + ramps_robot + "/" + topics::kSurfaceRamps, 2,
        [this, ramps_robot](const multilevel_mapping::SurfaceRamps::ConstPtr& msg) {
          station_->addBytesReceived(ramps_robot, ros::serialization::serializationLength(*msg));
          pending_ramps_ = msg;
          updateLayout();  // at once: a robot may be on the new ramp now
        });
    ROS_INFO("base_station: robots change level in the localization only on the ramps of %s's "
             "2.5D map (/%s/%s)", ramps_robot.c_str(), ramps_robot.c_str(), topics::kSurfaceRamps);
  }

  /// Takes a robot into the team: its topics, its ramp goals (a leader's out, a follower's in),
  /// and its localization when localization/robots lists it or, for a discovered robot, with
  /// discovery/localize. A robot already in the team is left as it is.
  void addRobot(const std::string& robot, bool leader, bool linked, bool discovered) {
    if (robot_state_.count(robot) != 0) return;
    const auto add = [&robot](std::vector<std::string>& list) {
      if (!listed(list, robot)) list.push_back(robot);
    };
    add(config_.robots);
    if (leader) add(config_.leaders);
    if (linked) add(config_.linked_robots);
    subscribeRobot(robot);
    if (leader) {
      subs_.push_back(subscribe<geometry_msgs::PoseStamped>(
          "/" + robot + "/" + topics::kRampGoal, 10,
          [this, robot](const geometry_msgs::PoseStamped::ConstPtr& msg) {
            // A restarted base station hears the last (latched) goal again.
            if (relayed_goals_.count({robot, msg->header.stamp.toNSec()}) != 0) return;
            pending_goals_.push_back({robot, *msg});
            relayRampGoals();
          }));
    } else {
      goal_pubs_[robot] = nh_.advertise<geometry_msgs::PoseStamped>(
          "/" + robot + "/" + topics::kRampGoal, 10, true);
      ramp_goals_->addFollower(robot);
    }
    const LocalizationNodeConfig& localization = config_.localization;
    if (localization.enabled && (listed(localization.robots, robot) ||
                                 (discovered && config_.discovery.localize))) {
      // Its maps come with the next merge.
      localizers_.emplace(robot, std::make_unique<RobotLocalizationRos>(
                                     nh_, robot, config_, layout_, *station_, tf_buffer_,
                                     tf_broadcaster_, [this] { acknowledge(); }, checkpoint_.journal()));
    }
    if (leader && discovered && localization.enabled && localization.ramps_robot.empty() &&
        localization.level_layout_file.empty()) {
      config_.localization.ramps_robot = robot;
      subscribeRamps(robot);
    }
    if (discovered) discovered_.push_back({robot, leader, linked});
  }

  /// An announcement on /team/members: a new robot joins (with discovery); a known one is
  /// checked against how it is listed. A bad one is named and ignored.
  void onTeamMember(const multilevel_mapping::TeamMember& msg) {
    using multilevel_mapping::TeamMember;
    const std::string from = std::string(team::kMembersTopic) + " from " +
                             (msg.node.empty() ? std::string("a node without a name") : msg.node);
    std::string problem;
    if (!team::isRobotName(msg.robot, &problem)) {
      ROS_ERROR("base_station: %s: robot '%s' is not a namespace without its leading slash%s%s: "
                "ignored", from.c_str(), msg.robot.c_str(), problem.empty() ? "" : ": ",
                problem.c_str());
      return;
    }
    if (msg.role != TeamMember::LEADER && msg.role != TeamMember::FOLLOWER) {
      ROS_ERROR("base_station: %s: robot %s has role '%s', neither '%s' nor '%s': ignored",
                from.c_str(), msg.robot.c_str(), msg.role.c_str(), TeamMember::LEADER.c_str(),
                TeamMember::FOLLOWER.c_str());
      return;
    }
    const bool leader = msg.role == TeamMember::LEADER;
    if (robot_state_.count(msg.robot) != 0) {
      if (listed(config_.leaders, msg.robot) != leader || listed(config_.linked_robots, msg.robot) != msg.linked) {
        ROS_WARN("base_station: %s: %s says it is a%s %s, but it is taken in as a%s %s: "
                 "check the lists robots, leaders and linked_robots", from.c_str(), msg.robot.c_str(),
                 msg.linked ? " linked" : "", msg.role.c_str(),
                 listed(config_.linked_robots, msg.robot) ? " linked" : "",
                 listed(config_.leaders, msg.robot) ? "leader" : "follower");
      }
      return;
    }
    if (!config_.discovery.enabled) {
      ROS_WARN("base_station: %s: %s is not in robots and discovery/enabled is false: ignored",
               from.c_str(), msg.robot.c_str());
      return;
    }
    addRobot(msg.robot, leader, msg.linked, true);
    ROS_INFO("base_station: %s joined the team (%s%s%s, announced by %s), %zu robots now",
             msg.robot.c_str(), msg.linked ? "linked " : "", msg.role.c_str(),
             localizers_.count(msg.robot) != 0 ? ", localized" : "", msg.node.c_str(),
             robot_state_.size());
  }

  /// Moves each waiting goal from its leader's map into the map of the follower that
  /// RampGoalAssigner picks (the one sent the fewest so far, the first in `robots` on a tie),
  /// once both maps are placed. An entrance of a ramp already sent (by this leader or another)
  /// goes to nobody; a goal in another frame than the leader's map is dropped with a warning.
  void relayRampGoals() {
    for (auto it = pending_goals_.begin(); it != pending_goals_.end();) {
      const auto& [leader, goal] = *it;
      std::string frame = goal.header.frame_id;
      if (!frame.empty() && frame[0] == '/') frame.erase(0, 1);
      if (frame != leader + "/map") {
        ROS_WARN("base_station: /%s/%s in frame '%s' dropped: a leader's ramp goals must be in "
                 "its map frame '%s/map'", leader.c_str(), topics::kRampGoal, frame.c_str(),
                 leader.c_str());
        it = pending_goals_.erase(it);
        continue;
      }
      const std::optional<Pose3> T_map_leadermap = station_->robotPose(leader);
      if (!T_map_leadermap) {  // kept until the leader's map is placed
        ++it;
        continue;
      }
      const Pose3 T_map_goal = *T_map_leadermap * ros_conversions::fromPoseMsg(goal.pose);
      const RampGoalAssigner::Decision decision = ramp_goals_->assign(
          leader, T_map_goal,
          [this](const std::string& follower) { return station_->robotPose(follower).has_value(); });
      using Kind = RampGoalAssigner::Decision::Kind;
      if (decision.kind == Kind::kWait) {  // kept until a follower's map is placed
        ++it;
        continue;
      }
      const RampGoalAssigner::Ramp& ramp = ramp_goals_->ramps()[decision.ramp];
      if (decision.kind == Kind::kSameRamp) {
        const Pose2 at = toPose2(T_map_goal);
        const Pose2 first = toPose2(ramp.T_map_entrance);
        ROS_INFO("base_station: %s's ramp entrance (%.2f, %.2f, yaw %.2f) in map is %s's "
                 "(%.2f, %.2f, yaw %.2f), already sent to %s: not sent again", leader.c_str(),
                 at.translation().x(), at.translation().y(), yawOf(at), ramp.leader.c_str(),
                 first.translation().x(), first.translation().y(), yawOf(first),
                 ramp.follower.c_str());
      } else {
        const Pose3 T_followermap_goal = station_->robotPose(decision.follower)->inverse() * T_map_goal;
        geometry_msgs::PoseStamped out;
        out.header.stamp = goal.header.stamp;
        out.header.frame_id = decision.follower + "/map";
        out.pose = ros_conversions::toPoseMsg(T_followermap_goal);
        goal_pubs_.at(decision.follower).publish(out);
        ROS_INFO("base_station: %s's ramp entrance (%.2f, %.2f) sent to %s as (%.2f, %.2f) in %s, "
                 "(%.2f, %.2f, %.2f) in map, yaw %.2f", leader.c_str(), goal.pose.position.x,
                 goal.pose.position.y, decision.follower.c_str(), out.pose.position.x,
                 out.pose.position.y, out.header.frame_id.c_str(), T_map_goal.translation().x(),
                 T_map_goal.translation().y(), T_map_goal.translation().z(),
                 yawOf(toPose2(T_map_goal)));
      }
      relayed_goals_.insert({leader, goal.header.stamp.toNSec()});
      it = pending_goals_.erase(it);
    }
  }

  void subscribeRobot(const std::string& robot) {
    const std::string ns = "/" + robot + "/";
    const auto& linked = config_.linked_robots;
    if (std::find(linked.begin(), linked.end(), robot) != linked.end()) {
      // Grids and poses come over the store-and-forward link; a frame is done once its uplink is.
      const std::string uplink = config_.link_via_relay
                                     ? private_nh_.resolveName("link/" + robot + "/uplink")
                                     : ns + link_ros::topics::kUplink;
      const std::string ack = config_.link_via_relay
                                  ? private_nh_.resolveName("link/" + robot + "/ack")
                                  : ns + link_ros::topics::kDownlink;
      link_receivers_[robot] = std::make_unique<link_ros::LinkReceiver>(
          nh_, robot, uplink, ack,
          [this, robot](const multilevel_mapping::LevelGrid& msg) { onGrid(robot, msg, false); },
          [this, robot](const geometry_msgs::PoseStamped& msg) { takePose(robot, msg); },
          [this, robot](const ros::Time& stamp) { onUplink(robot, stamp); }, &checkpoint_.journal());
    } else {
      subs_.push_back(subscribe<multilevel_mapping::LevelGrid>(
          ns + topics::kLevelGrid, 20,
          [this, robot](const multilevel_mapping::LevelGrid::ConstPtr& msg) { onGrid(robot, *msg, true); }));
      robot_state_[robot].pose_sub = subscribe<geometry_msgs::PoseStamped>(
          ns + topics::kPose, 1000,
          [this, robot](const geometry_msgs::PoseStamped::ConstPtr& msg) { onPose(robot, *msg); });
    }
    subs_.push_back(subscribe<multilevel_mapping::Timing>(
        ns + topics::kTiming, 20,
        [this, robot](const multilevel_mapping::Timing::ConstPtr& msg) { onTiming(robot, *msg); }));
    subs_.push_back(subscribe<nav_msgs::Odometry>(
        ns + topics::kGroundTruth, 1000, [this, robot](const nav_msgs::Odometry::ConstPtr& msg) {
          station_->addGroundTruth(robot, msg->header.stamp.toSec(),
                                   ros_conversions::fromPoseMsg(msg->pose.pose));
        }));
    subs_.push_back(subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        ns + topics::kInitialPose, 1,
        [this, robot](const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg) {
          onInitialPose(robot, *msg);
        }));
    robot_state_[robot];
  }

  void onGrid(const std::string& robot, const multilevel_mapping::LevelGrid& msg, bool direct) {
    if (direct) station_->addBytesReceived(robot, ros::serialization::serializationLength(msg));
    try {
      OccupancyGrid grid = ros_conversions::fromOccupancyGridMsg(
          msg.grid, config_.core.log_odds, "/" + robot + "/" + topics::kLevelGrid);
      grid.setLevel(msg.level_id);
      grid.setLevelHeight(msg.level_height_m);
      station_->updateGrid(robot, msg.level_id, std::move(grid));
      robot_state_[robot].last_grid_stamp = msg.header.stamp;
    } catch (const InputError& e) {
      ROS_ERROR_THROTTLE(5.0, "base_station: grid dropped: %s", e.what());
    }
  }

  void onPose(const std::string& robot, const geometry_msgs::PoseStamped& msg) {
    station_->addBytesReceived(robot, ros::serialization::serializationLength(msg));
    robot_state_[robot].last_pose_stamp = msg.header.stamp;
    robot_state_[robot].has_pose = true;
    takePose(robot, msg);
    mergeIfDue(msg.header.stamp);
    acknowledge();
  }

  void takePose(const std::string& robot, const geometry_msgs::PoseStamped& msg) {
    const Pose3 T_robotmap_base = ros_conversions::fromPoseMsg(msg.pose);
    if (!station_->addEstimate(robot, msg.header.stamp.toSec(), T_robotmap_base)) {
      ROS_WARN_THROTTLE(10.0, "base_station: %s sent its pose at %.3f s again: the one taken first "
                        "stays", robot.c_str(), msg.header.stamp.toSec());
      return;
    }
    last_sim_stamp_ = std::max(last_sim_stamp_, msg.header.stamp);
    // The robot's own position in `map`: the ramps it drives, and a check of its localization.
    const std::optional<Pose3> T_map_robotmap = station_->robotPose(robot);
    if (!T_map_robotmap) return;
    const Vector3 p_map = (*T_map_robotmap * T_robotmap_base).translation();
    if (const auto localizer = localizers_.find(robot); localizer != localizers_.end()) {
      localizer->second->setOwnHeight(msg.header.stamp.toSec(), p_map.z());
    }
    if (traversed_) traceRamps(robot, p_map);
  }

  /// The robot's own position estimate in `map` against the merged levels' floors: a ramp it
  /// drove goes into every localizer's layout at once.
  void traceRamps(const std::string& robot, const Vector3& p_map) {
    const std::vector<LevelFloor> floors = knownFloors();
    const std::optional<std::size_t> found = traversed_->addPosition(robot, p_map, floors);
    if (!found) return;
    const Ramp& ramp = traversed_->ramps()[*found];
    ROS_INFO("base_station: %s drove a ramp from level %d to level %d, (%.2f, %.2f) to (%.2f, %.2f) "
             "in map: robots change level there until a leader's map holds it", robot.c_str(),
             ramp.from_level, ramp.to_level, ramp.start.x(), ramp.start.y(), ramp.end.x(), ramp.end.y());
    publishLayout();
  }

  std::vector<LevelFloor> knownFloors() const {
    std::vector<LevelFloor> floors;
    const LevelRegistry& levels = station_->levels();
    for (std::size_t i = 0; i < levels.size(); ++i) {
      const auto id = static_cast<LevelId>(i);
      floors.push_back({id, levels.heightOf(id)});
    }
    return floors;
  }

  /// Every localizer's layout: the mapped one (a leader's ramps or the world file's) with the
  /// driven ramps that no mapped ramp lies at.
  void publishLayout() {
    ramp_goals_->setKnownRamps(mapped_layout_.ramps);
    layout_ = combinedLayout();  // also for the localizers of robots that join later
    for (auto& [name, localizer] : localizers_) localizer->setLayout(layout_);
  }

  LevelLayout combinedLayout() const {
    return traversed_ ? withRampsAdded(mapped_layout_, traversed_->ramps(), knownFloors()) : mapped_layout_;
  }

  // A linked robot's uplink of the frame at `stamp` was delivered (its packets applied): for
  // lockstep it stands for the frame's pose.
  void onUplink(const std::string& robot, const ros::Time& stamp) {
    station_->setLinkFigures(robot, link_receivers_.at(robot)->figures());
    RobotState& state = robot_state_[robot];
    state.last_pose_stamp = std::max(state.last_pose_stamp, stamp);
    state.has_pose = true;
    last_sim_stamp_ = std::max(last_sim_stamp_, stamp);
    mergeIfDue(stamp);
    acknowledge();
  }

  void mergeIfDue(const ros::Time& stamp) {
    if (!last_merge_stamp_ || (stamp - *last_merge_stamp_).toSec() >= config_.merge_period_s) {
      last_merge_stamp_ = stamp;
      mergeAndPublish();
      // Only right after a merge: merging the restored grids again then gives a resumed base
      // station's localizers the very maps the live ones had.
      if (checkpoint_.enabled() && !checkpoint_.replaying() &&
          (!last_checkpoint_stamp_ ||
           (stamp - *last_checkpoint_stamp_).toSec() >= config_.checkpoint.period_s)) {
        last_checkpoint_stamp_ = stamp;
        writeCheckpoint();
      }
    }
  }

  // Lockstep: the simulator may step on once the base station holds every robot's pose of the
  // last frame. The acknowledgement topic is advertised only once every robot's pose topic is
  // connected, so a simulator that waits for its publisher never starts before the base
  // station can hear the first poses.
  void onReadyCheck(const ros::WallTimerEvent&) {
    if (robot_state_.size() < static_cast<std::size_t>(config_.discovery.wait_for_robots)) return;
    for (const auto& [robot, state] : robot_state_) {
      const auto link = link_receivers_.find(robot);
      const std::uint32_t publishers = link != link_receivers_.end() ? link->second->numPublishers()
                                                                     : state.pose_sub.getNumPublishers();
      if (publishers == 0) return;
    }
    for (const auto& [robot, localizer] : localizers_) {
      if (!localizer->scanConnected()) return;
    }
    ack_pub_ = private_nh_.advertise<std_msgs::Header>(topics::kFrameDone, 100);
    ready_timer_.stop();
  }

  void acknowledge() {
    if (!ack_pub_) return;
    std::optional<ros::Time> oldest;
    for (const auto& [robot, state] : robot_state_) {
      if (!state.has_pose) return;  // a robot not heard from yet holds the frame back
      oldest = oldest ? std::min(*oldest, state.last_pose_stamp) : state.last_pose_stamp;
    }
    // A localized robot's frame is done once its scan is consumed too.
    for (const auto& [robot, localizer] : localizers_) {
      const std::optional<ros::Time> consumed = localizer->lastConsumedStamp();
      if (!consumed) return;
      oldest = std::min(*oldest, *consumed);
    }
    if (!oldest || (last_ack_stamp_ && *oldest <= *last_ack_stamp_)) return;
    last_ack_stamp_ = *oldest;
    std_msgs::Header ack;
    ack.stamp = *oldest;
    ack.frame_id = ros::this_node::getName();
    ack_pub_.publish(ack);
  }

  void onTiming(const std::string& robot, const multilevel_mapping::Timing& msg) {
    station_->addBytesReceived(robot, ros::serialization::serializationLength(msg));
    station_->addTimings(msg.module, std::vector<double>(msg.samples_ms.begin(), msg.samples_ms.end()));
  }

  void onInitialPose(const std::string& robot, const geometry_msgs::PoseWithCovarianceStamped& msg) {
    // A restarted base station hears the latched start pose again: taken already, and taking it
    // again would put the localization back at the start. The sequence number does not count:
    // rospy numbers a latched message anew for each subscriber it sends it to.
    geometry_msgs::PoseWithCovarianceStamped unnumbered = msg;
    unnumbered.header.seq = 0;
    std::vector<std::uint8_t> bytes = ros_bytes::serialize(unnumbered);
    if (bytes == robot_state_[robot].initial_pose) return;
    robot_state_[robot].initial_pose = std::move(bytes);
    if (!msg.header.frame_id.empty() && msg.header.frame_id != config_.map_frame) {
      ROS_ERROR("base_station: initial pose of %s is in frame '%s', expected '%s': ignored",
                robot.c_str(), msg.header.frame_id.c_str(), config_.map_frame.c_str());
      return;
    }
    station_->setRobotPose(robot, ros_conversions::fromPoseMsg(msg.pose.pose));
    if (const auto it = localizers_.find(robot); it != localizers_.end()) {
      it->second->setStartPose(ros_conversions::fromPoseMsg(msg.pose.pose));
    }
    ROS_INFO("base_station: start pose of %s set", robot.c_str());
    relayRampGoals();
  }

  void onSimStatus(const multilevel_mapping::SimStatus::ConstPtr& msg) {
    last_sim_stamp_ = msg->header.stamp;
    if (config_.world.empty()) config_.world = msg->world;
    if (config_.seed < 0) config_.seed = static_cast<int>(msg->seed);
    if (msg->done && config_.finish_on_sim_done && !sim_done_) {
      sim_done_ = true;
      sim_done_wall_ = ros::WallTime::now();
      ROS_INFO("base_station: simulation done at %.1f s sim time, waiting for the last grids",
               msg->header.stamp.toSec());
    }
  }

  void onWallTimer(const ros::WallTimerEvent&) {
    publishTransforms();
    if (sim_done_ && !exported_) {
      mergeAndPublish();  // the last grids, after the final pose
      finishIfComplete();
    }
  }

  void mergeAndPublish() {
    const auto start = std::chrono::steady_clock::now();
    station_->alignUnknownRobots(last_sim_stamp_.toSec());
    const auto merged_levels = station_->mergeLevels();
    for (const std::string& warning : station_->takeWarnings()) {
      ROS_WARN_THROTTLE(10.0, "base_station: %s", warning.c_str());
    }
    const auto& merged = merged_levels;
    station_->addTimings("base_station_merge",
                         {std::chrono::duration<double, std::milli>(
                              std::chrono::steady_clock::now() - start).count()});
    for (const auto& [level, merged_level] : merged) {
      multilevel_mapping::LevelGrid msg;
      msg.header.stamp = last_sim_stamp_;
      msg.header.frame_id = config_.map_frame;
      msg.level_id = level;
      msg.level_height_m = merged_level.height_m;
      msg.grid = ros_conversions::toOccupancyGridMsg(merged_level.grid, config_.map_frame,
                                                     last_sim_stamp_, merged_level.height_m);
      merged_pub_.publish(msg);
      mapPublisher(level).publish(msg.grid);
    }
    updateLayout();
    relayRampGoals();
    for (auto& [robot, localizer] : localizers_) localizer->setMaps(merged);
    publishMergeStatus();
  }

  /// The ramps last heard from ramps_robot, moved into `map` once that robot is placed (here or,
  /// when it is not yet, at a later merge), become every localizer's level layout.
  void updateLayout() {
    if (!pending_ramps_) return;
    const std::string& robot = config_.localization.ramps_robot;
    const std::optional<Pose3> T_map_robotmap = station_->robotPose(robot);
    if (!T_map_robotmap) return;  // kept until the robot's map is placed
    std::vector<MappedRamp> mapped;
    for (const multilevel_mapping::SurfaceRamp& ramp : pending_ramps_->ramps) {
      mapped.push_back({Vector3(ramp.start.x, ramp.start.y, ramp.start.z),
                        Vector3(ramp.end.x, ramp.end.y, ramp.end.z), ramp.width_m});
    }
    pending_ramps_.reset();
    std::vector<std::string> problems;
    LevelLayout layout = layoutFromMappedRamps(
        mapped, *T_map_robotmap, [this](double z_m) { return station_->levelAt(z_m); }, &problems);
    for (const std::string& problem : problems) {
      ROS_WARN_THROTTLE(10.0, "base_station: /%s/%s: %s: not used", robot.c_str(),
                        topics::kSurfaceRamps, problem.c_str());
    }
    if (layout.ramps.size() != layout_ramps_) {
      layout_ramps_ = layout.ramps.size();
      ROS_INFO("base_station: %zu ramps from %s's 2.5D map join %zu levels", layout_ramps_,
               robot.c_str(), layout.levels.size());
    }
    mapped_layout_ = std::move(layout);
    publishLayout();
  }

  void publishMergeStatus() {
    for (const MergeStatus& status : station_->mergeStatus()) {
      multilevel_mapping::MergeStatus msg;
      msg.header.stamp = last_sim_stamp_;
      msg.robot = status.robot;
      msg.merged = status.merged;
      msg.known_start = status.known_start;
      msg.acceptance_index = status.acceptance_index;
      msg.hypotheses = status.hypotheses;
      msg.level = status.level;
      msg.reason = status.reason;
      const auto previous = last_merge_status_.find(status.robot);
      if (previous == last_merge_status_.end() || previous->second != msg.merged) {
        if (status.merged) {
          ROS_INFO("base_station: %s's map merged (acceptance index %.3f, %d hypotheses)",
                   status.robot.c_str(), status.acceptance_index, status.hypotheses);
        } else {
          ROS_WARN("base_station: %s's map not merged: %s", status.robot.c_str(), status.reason.c_str());
        }
      }
      last_merge_status_[status.robot] = msg.merged;
      merge_status_pub_.publish(msg);
    }
  }

  // map_level_<k>: the merged grid of level k as a plain OccupancyGrid, for rviz and
  // map_server users; advertised when the level first appears.
  ros::Publisher& mapPublisher(LevelId level) {
    auto it = map_pubs_.find(level);
    if (it == map_pubs_.end()) {
      it = map_pubs_.emplace(level, nh_.advertise<nav_msgs::OccupancyGrid>(
                                        std::string(topics::kMapLevelPrefix) + std::to_string(level),
                                        1, true)).first;
    }
    return it->second;
  }

  void finishIfComplete() {
    std::vector<std::string> waiting;
    for (const auto& [robot, state] : robot_state_) {
      const auto link = link_receivers_.find(robot);
      // A linked robot is complete once it said its queue is empty: all it sent is here.
      const bool link_waiting = link != link_receivers_.end() && link->second->figures().queued_at_end > 0;
      if (state.last_grid_stamp < last_sim_stamp_ || state.last_pose_stamp < last_sim_stamp_ ||
          link_waiting) {
        waiting.push_back(robot);
      }
    }
    const double waited_s = (ros::WallTime::now() - sim_done_wall_).toSec();
    if (!waiting.empty() && waited_s < config_.final_data_timeout_s) return;
    for (const std::string& robot : waiting) {
      ROS_WARN("base_station: %s sent nothing for the last sim time %.1f s within %.0f s: "
               "exporting what it sent", robot.c_str(), last_sim_stamp_.toSec(),
               config_.final_data_timeout_s);
    }
    exportRun("simulation done");
    if (config_.exit_when_done) ros::shutdown();
  }

  /// Once per sim stamp: tf drops (and every listener warns about) a transform sent again with
  /// the stamp it has, which the wall timer would do while lockstep waits on a slow frame.
  void publishTransforms() {
    if (last_tf_stamp_ && *last_tf_stamp_ == last_sim_stamp_) return;
    last_tf_stamp_ = last_sim_stamp_;
    for (const std::string& robot : station_->robots()) {
      const std::optional<Pose3> T_map_robotmap = station_->robotPose(robot);
      if (!T_map_robotmap) continue;
      geometry_msgs::TransformStamped tf;
      tf.header.stamp = last_sim_stamp_;
      tf.header.frame_id = config_.map_frame;
      tf.child_frame_id = robot + "/map";
      tf.transform = ros_conversions::toTransformMsg(*T_map_robotmap);
      tf_broadcaster_.sendTransform(tf);
    }
  }

  bool onExport(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    response.success = exportRun("service call");
    response.message = response.success ? config_.output_dir : "export failed, see the log";
    return true;
  }

  // --- Checkpoints -------------------------------------------------------------------------
  // <dir>/base_station.ckpt holds everything gathered (station, node bookkeeping, localizers,
  // link receivers) as of a merge; <dir>/inputs.journal every message taken in since, in the
  // order taken in, each appended before it is handled (so before its uplink is acknowledged).
  // Resuming loads the first and replays the second.

  double wallTimeS() const {
    return wall_time_before_s_ +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  /// CPU time of this process, plus that of the runs before a restart [s].
  double cpuTimeS() const { return cpu_time_before_s_ + processCpuS() - cpu_at_start_s_; }

  static double processCpuS() {
    timespec now{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
  }

  void resumeFromCheckpoint() {
    const bool resumed = checkpoint_.load(
        [this](const checkpoint::Sections& sections, const std::string& where) { loadCheckpoint(sections, where); });
    if (resumed) mergeAndPublish();  // the maps again, and the localizers' maps, as they were
    const std::size_t replayed = checkpoint_.replayJournal();
    if (resumed) {
      ROS_INFO("base_station: resumed from %s (sim time %.1f s) and %zu messages journaled since",
               checkpoint_.path().c_str(), last_sim_stamp_.toSec(), replayed);
    }
    last_checkpoint_stamp_ = last_sim_stamp_;
    writeCheckpoint();  // the starting point; empties the journal
  }

  void loadCheckpoint(const checkpoint::Sections& sections, const std::string& where) {
    const auto station = sections.find("station");
    if (station == sections.end()) throw InputError(where + ": no station section");
    bytes::Reader station_bytes(station->second, where + " [station]");
    station_->loadState(station_bytes);  // changes nothing when it throws
    // The discovered robots first: the other parts hold their state. (Those that announce
    // themselves again are known then; those gone for good are not lost.)
    checkpoint_.loadPart(sections, "team", [this](bytes::Reader& in) { loadTeam(in); });
    // The rest is each on its own: a part that fails starts fresh, the others resume.
    checkpoint_.loadPart(sections, "node", [this](bytes::Reader& in) { loadNodeState(in); });
    // The localizers keep their layouts in their own parts.
    if (traversed_) {
      checkpoint_.loadPart(sections, "traversed_ramps", [this](bytes::Reader& in) {
        TraversedRamps traversed = *traversed_;
        traversed.load(in);
        LevelLayout mapped = readLayout(in);
        *traversed_ = std::move(traversed);
        mapped_layout_ = std::move(mapped);
        layout_ = combinedLayout();
      });
    }
    for (auto& [robot, localizer] : localizers_) {
      checkpoint_.loadPart(sections, "localizer/" + robot,
                           [&localizer = localizer](bytes::Reader& in) { localizer->loadState(in); });
    }
    for (auto& [robot, receiver] : link_receivers_) {
      checkpoint_.loadPart(sections, "link/" + robot,
                           [&receiver = receiver](bytes::Reader& in) { receiver->loadState(in); });
      station_->setLinkFigures(robot, receiver->figures());
    }
  }

  void writeCheckpoint() {
    using ros_checkpoint::NodeCheckpoint;
    const auto started = std::chrono::steady_clock::now();  // the state's serialisation counts too
    checkpoint::Sections sections;
    NodeCheckpoint::addPart(sections, "station", [this](bytes::Writer& out) { station_->saveState(out); });
    NodeCheckpoint::addPart(sections, "team", [this](bytes::Writer& out) { saveTeam(out); });
    if (traversed_) {
      NodeCheckpoint::addPart(sections, "traversed_ramps", [this](bytes::Writer& out) {
        traversed_->save(out);
        writeLayout(out, mapped_layout_);  // a ramp found before the leader's ramps are heard again
      });
    }
    NodeCheckpoint::addPart(sections, "node", [this](bytes::Writer& out) { saveNodeState(out); });
    for (const auto& [robot, localizer] : localizers_) {
      NodeCheckpoint::addPart(sections, "localizer/" + robot,
                              [&localizer = localizer](bytes::Writer& out) { localizer->saveState(out); });
    }
    for (const auto& [robot, receiver] : link_receivers_) {
      NodeCheckpoint::addPart(sections, "link/" + robot,
                              [&receiver = receiver](bytes::Writer& out) { receiver->saveState(out); });
    }
    if (const std::optional<double> ms = checkpoint_.write(std::move(sections), started)) {
      station_->addTimings("base_station_checkpoint", {*ms});
    }
  }

  void saveTeam(bytes::Writer& out) const {
    out.header(kTeamMagic, kTeamFormat);
    out.u64(discovered_.size());
    for (const Member& member : discovered_) {
      out.str(member.robot);
      out.u8(member.leader);
      out.u8(member.linked);
    }
  }

  // All or nothing: every name is checked before the first robot is added.
  void loadTeam(bytes::Reader& in) {
    in.expectHeader(kTeamMagic, kTeamFormat, "base station team");
    std::vector<Member> members;
    for (std::size_t i = bytes::readCount(in, 10, "robots"); i > 0; --i) {
      Member member;
      member.robot = in.str(256);
      if (!team::isRobotName(member.robot, nullptr)) {
        in.fail("robot '" + member.robot + "' is not a namespace");
      }
      member.leader = in.u8() != 0;
      member.linked = in.u8() != 0;
      members.push_back(std::move(member));
    }
    for (const Member& member : members) addRobot(member.robot, member.leader, member.linked, true);
  }

  static constexpr char kTeamMagic[4] = {'M', 'L', 'B', 'T'};
  static constexpr std::uint32_t kTeamFormat = 1;

  void saveNodeState(bytes::Writer& out) const {
    out.header(kNodeStateMagic, kNodeStateFormat);
    out.f64(wallTimeS());
    out.f64(cpuTimeS());
    writeTime(out, last_sim_stamp_);
    writeOptionalTime(out, last_merge_stamp_);
    writeOptionalTime(out, last_ack_stamp_);
    out.u64(robot_state_.size());
    for (const auto& [robot, state] : robot_state_) {
      out.str(robot);
      writeTime(out, state.last_grid_stamp);
      writeTime(out, state.last_pose_stamp);
      out.u8(state.has_pose);
      out.u64(state.initial_pose.size());
      out.raw(state.initial_pose.data(), state.initial_pose.size());
    }
    ramp_goals_->save(out);
    out.u64(relayed_goals_.size());
    for (const auto& [leader, stamp_ns] : relayed_goals_) {
      out.str(leader);
      out.u64(stamp_ns);
    }
    out.u64(pending_goals_.size());
    for (const auto& [leader, goal] : pending_goals_) {
      out.str(leader);
      const std::vector<std::uint8_t> bytes = ros_bytes::serialize(goal);
      out.u32(static_cast<std::uint32_t>(bytes.size()));
      out.raw(bytes.data(), bytes.size());
    }
  }

  // All or nothing: read into locals, then assign.
  void loadNodeState(bytes::Reader& in) {
    in.expectHeader(kNodeStateMagic, kNodeStateFormat, "base station node state");
    const auto count = [&in](std::size_t item_bytes) { return bytes::readCount(in, item_bytes, "entries"); };
    const double wall_time_s = in.f64();
    const double cpu_time_s = bytes::readFinite(in, "the CPU time");
    const ros::Time last_sim_stamp = readTime(in);
    const std::optional<ros::Time> last_merge_stamp = readOptionalTime(in);
    const std::optional<ros::Time> last_ack_stamp = readOptionalTime(in);
    std::map<std::string, RobotState> robot_state;
    for (std::size_t i = count(29); i > 0; --i) {
      const std::string robot = in.str(256);
      if (robot_state_.count(robot) == 0) in.fail("robot " + robot + " is not in robots");
      RobotState& state = robot_state[robot];
      state.last_grid_stamp = readTime(in);
      state.last_pose_stamp = readTime(in);
      state.has_pose = in.u8() != 0;
      const std::uint64_t size = in.u64();
      const std::uint8_t* bytes = in.raw(size);
      state.initial_pose.assign(bytes, bytes + size);
    }
    RampGoalAssigner ramp_goals = *ramp_goals_;
    ramp_goals.load(in);
    std::set<std::pair<std::string, std::uint64_t>> relayed;
    for (std::size_t i = count(12); i > 0; --i) {
      std::string leader = in.str(256);
      relayed.insert({std::move(leader), in.u64()});
    }
    std::vector<std::pair<std::string, geometry_msgs::PoseStamped>> pending;
    for (std::size_t i = count(8); i > 0; --i) {
      std::string leader = in.str(256);
      const std::uint32_t size = in.u32();
      const std::uint8_t* bytes = in.raw(size);
      geometry_msgs::PoseStamped goal;
      try {
        goal = ros_bytes::deserialize<geometry_msgs::PoseStamped>(bytes, size, "a pending ramp goal");
      } catch (const InputError& e) {
        in.fail(e.what());
      }
      pending.emplace_back(std::move(leader), goal);
    }
    wall_time_before_s_ = wall_time_s;
    cpu_time_before_s_ = cpu_time_s;
    cpu_at_start_s_ = processCpuS();
    start_ = std::chrono::steady_clock::now();
    last_sim_stamp_ = last_sim_stamp;
    last_merge_stamp_ = last_merge_stamp;
    last_ack_stamp_ = last_ack_stamp;
    for (auto& [robot, state] : robot_state) {
      RobotState& kept = robot_state_.at(robot);  // its subscriber stays
      kept.last_grid_stamp = state.last_grid_stamp;
      kept.last_pose_stamp = state.last_pose_stamp;
      kept.has_pose = state.has_pose;
      kept.initial_pose = std::move(state.initial_pose);
    }
    ramp_goals_ = std::move(ramp_goals);
    relayed_goals_ = std::move(relayed);
    pending_goals_ = std::move(pending);
  }

  static constexpr char kNodeStateMagic[4] = {'M', 'L', 'B', 'N'};
  static constexpr std::uint32_t kNodeStateFormat = 2;  // 2: the CPU time, RampGoalAssigner's ramps

  bool exportRun(const char* reason) {
    RunInfo info;
    info.world = config_.world;
    info.leaders = config_.leaders;
    if (config_.seed >= 0) info.seed = static_cast<std::uint32_t>(config_.seed);
    if (!last_sim_stamp_.isZero()) info.sim_time_s = last_sim_stamp_.toSec();
    info.wall_time_s = wallTimeS();
    info.cpu_time_s = cpuTimeS();
    try {
      station_->exportRun(config_.output_dir, info);
      exported_ = true;
      ROS_INFO("base_station: run exported to %s (%s)", config_.output_dir.c_str(), reason);
      if (sim_done_) {
        std_msgs::String done;
        done.data = config_.output_dir;
        run_exported_pub_.publish(done);
      }
      return true;
    } catch (const std::exception& e) {
      ROS_ERROR("base_station: export to %s failed: %s", config_.output_dir.c_str(), e.what());
      return false;
    }
  }

  ros::NodeHandle nh_;
  // Before every subscriber that writes to its journal.
  ros_checkpoint::NodeCheckpoint checkpoint_{"base_station.ckpt"};
  ros::NodeHandle private_nh_;
  BaseStationNodeConfig config_;
  std::optional<BaseStation> station_;
  std::chrono::steady_clock::time_point start_;
  std::map<std::string, RobotState> robot_state_;
  ros::Time last_sim_stamp_;
  bool sim_done_ = false;
  ros::WallTime sim_done_wall_;
  bool exported_ = false;
  std::vector<ros::Subscriber> subs_;
  ros::Subscriber status_sub_;
  ros::Subscriber ramps_sub_;
  ros::Subscriber team_sub_;
  struct Member {
    std::string robot;
    bool leader = false;
    bool linked = false;
  };
  std::vector<Member> discovered_;  // in the order they joined
  LevelLayout layout_;              // where robots change level, as of now
  LevelLayout mapped_layout_;       // a leader's ramps (ramps_robot's) or the world file's
  std::optional<TraversedRamps> traversed_;  // the ramps robots drove (traversed_ramps/enabled)
  std::vector<std::pair<std::string, geometry_msgs::PoseStamped>> pending_goals_;  // (leader, goal)
  std::map<std::string, ros::Publisher> goal_pubs_;  // per follower
  std::optional<RampGoalAssigner> ramp_goals_;      // which follower goes to which ramp
  multilevel_mapping::SurfaceRamps::ConstPtr pending_ramps_;  // not yet in the layout
  std::size_t layout_ramps_ = 0;
  ros::Publisher merged_pub_;
  ros::Publisher merge_status_pub_;
  std::map<std::string, bool> last_merge_status_;
  std::map<LevelId, ros::Publisher> map_pubs_;
  ros::ServiceServer export_srv_;
  ros::WallTimer merge_timer_;
  ros::WallTimer ready_timer_;
  ros::Publisher ack_pub_;
  ros::Publisher run_exported_pub_;
  std::optional<ros::Time> last_ack_stamp_;
  std::optional<ros::Time> last_checkpoint_stamp_;
  std::optional<ros::Time> last_tf_stamp_;  // of the last publishTransforms()
  double wall_time_before_s_ = 0.0;  // of the runs of this node before a restart
  double cpu_time_before_s_ = 0.0;   // likewise
  double cpu_at_start_s_ = processCpuS();
  std::set<std::pair<std::string, std::uint64_t>> relayed_goals_;  // (leader, stamp in ns)
  std::optional<ros::Time> last_merge_stamp_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_{tf_buffer_};
  std::map<std::string, std::unique_ptr<RobotLocalizationRos>> localizers_;
  std::map<std::string, std::unique_ptr<link_ros::LinkReceiver>> link_receivers_;
};

}  // namespace mlm::base_station

int main(int argc, char** argv) {
  ros::init(argc, argv, "base_station");
  // Line by line to roslaunch: a node killed mid-run keeps its last log lines.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    mlm::base_station::BaseStationNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    ros::spin();
    node.exportAtShutdown();
  } catch (const mlm::InputError& e) {
    ROS_FATAL("base_station: %s", e.what());
    return 1;
  }
  return 0;
}
