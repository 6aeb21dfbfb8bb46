// The follower's navigation: without a goal it explores the frontiers of the current level;
// given a goal (the leader's ramp) it drives there, turns to the goal heading and drives on
// along it (up the ramp). Output is a cmd_vel per step. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/follower/frontiers.hpp"
#include "multilevel_mapping/follower/path_follower.hpp"

#include <optional>
#include <vector>

namespace mlm::follower {

struct NavigationConfig {
  CostMapConfig cost_map;            ///< section `cost_map`
  PlannerConfig planner;             ///< section `planner`
  FrontierConfig frontiers;          ///< section `frontiers`
  PathFollowerConfig follower;       ///< section `path_follower`
  double replan_period_s = 1.0;      ///< the path to the target is planned again this often [s]
  double progress_timeout_s = 15.0;  ///< a target is given up after this long without progress [s]
  double progress_distance_m = 0.2;  ///< progress: the robot moved this far since the last [m]
};

/// Reads the keys of NavigationConfig (and of its sections); throws InputError on an unknown
/// key or a bad value.
void loadNavigationConfig(ConfigReader& reader, NavigationConfig& config);

enum class NavigationState {
  kWaitingForMap,    ///< no traversable cell around the robot yet; standing still
  kExploring,        ///< driving to a frontier
  kExplorationDone,  ///< no reachable frontier left; standing still, looking again each period
  kGoingToGoal,      ///< driving to the goal of setGoal
  kGoalUnreachable,  ///< no path to the goal (see plan_status); standing still, planning again
  kDrivingThrough,   ///< past the goal, straight on along its heading, the map ignored
  kGoalReached,      ///< the goal is done and cleared; reported once, exploring follows
};
const char* toString(NavigationState state);

struct NavigationOutput {
  VelocityCommand command;                                 ///< cmd_vel
  NavigationState state = NavigationState::kWaitingForMap;
  std::optional<Vector2> target_in_map;                    ///< the frontier or goal driven to
  PlanStatus plan_status = PlanStatus::kOk;                ///< of the last plan to a goal
};

/// Frontier exploration, A* to goals and pure pursuit, replanned every `replan_period_s`, at
/// once when the path ahead becomes blocked or a frontier has been explored. Frontiers whose
/// goal the robot reached without clearing them, or made no progress to, are blacklisted.
class Navigator {
 public:
  explicit Navigator(NavigationConfig config = {});

  /// Drive to the position of `T_map_goal`, turn to its heading, then `drive_through_m` straight
  /// on along it without looking at the map (0: stop at the goal). Replaces an earlier goal.
  void setGoal(const Pose2& T_map_goal, double drive_through_m = 0.0);
  /// Drops the goal; exploration resumes.
  void clearGoal();
  bool hasGoal() const { return goal_.has_value(); }

  /// One control step. `grid` is the map of the level the robot is on (its origin is
  /// T_map_grid), `T_map_base` the robot's pose in the same map frame; stamps increase [s].
  NavigationOutput update(const OccupancyGrid& grid, const Pose2& T_map_base, double stamp_s);

  const Path& path() const { return follower_.path(); }
  /// The frontiers found by the last exploration plan.
  const std::vector<Frontier>& frontiers() const { return frontiers_; }
  const std::vector<Vector2>& blacklist() const { return blacklist_in_map_; }
  const NavigationConfig& config() const { return config_; }

  /// The goal, the state, the target and the path being followed, the blacklist and the
  /// replanning and progress clocks, for a checkpoint: a navigator with the same config that
  /// loads it gives the same commands on the same grids and poses (frontiers() is empty until
  /// it plans again). loadState throws InputError (changing nothing) on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  struct Goal {
    Pose2 T_map_goal;
    double drive_through_m;
  };
  void planToGoal(const CostMap& cost_map, const Pose2& T_map_base);
  void planExploration(const CostMap& cost_map, const Pose2& T_map_base);
  NavigationOutput follow(const CostMap& cost_map, const Pose2& T_map_base, double stamp_s);
  NavigationOutput reachedTarget(const CostMap& cost_map, const Pose2& T_map_base);
  NavigationOutput driveThrough(const Pose2& T_map_base);
  NavigationOutput finishGoal();
  bool stalled(const Pose2& T_map_base, double stamp_s);
  void dropTarget(bool blacklist);
  NavigationOutput output(const VelocityCommand& command = {}) const;

  NavigationConfig config_;
  CostMap cost_map_;  // of the last grid; a member so that its buffers live on
  PathFollower follower_;
  std::optional<Goal> goal_;
  NavigationState state_ = NavigationState::kWaitingForMap;
  PlanStatus plan_status_ = PlanStatus::kOk;
  std::optional<Vector2> target_in_map_;
  std::vector<Frontier> frontiers_;
  std::vector<Vector2> blacklist_in_map_;
  bool replan_now_ = true;
  std::optional<double> last_plan_s_;
  std::optional<double> progress_stamp_s_;  // unset: progress watch restarts at the next step
  Vector2 progress_anchor_in_map_ = Vector2::Zero();
};

}  // namespace mlm::follower
