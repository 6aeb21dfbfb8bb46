#include "multilevel_mapping/follower/navigator.hpp"

namespace mlm::follower {
namespace {

// Whether a frontier cell lies at or next to the point.
bool frontierNear(const CostMap& cost_map, const Vector2& point_in_map) {
  const std::optional<CellIndex> cell = cost_map.grid().cellAt(point_in_map);
  if (!cell) return false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const CellIndex next = *cell + CellIndex(dx, dy);
      if (cost_map.contains(next) && isFrontierCell(cost_map, next)) return true;
    }
  }
  return false;
}

}  // namespace

const char* toString(NavigationState state) {
  switch (state) {
    case NavigationState::kWaitingForMap: return "waiting for map";
    case NavigationState::kExploring: return "exploring";
    case NavigationState::kExplorationDone: return "exploration done";
    case NavigationState::kGoingToGoal: return "going to goal";
    case NavigationState::kGoalUnreachable: return "goal unreachable";
    case NavigationState::kDrivingThrough: return "driving through";
    case NavigationState::kGoalReached: return "goal reached";
  }
  return "unknown";
}

Navigator::Navigator(NavigationConfig config)
    : config_(std::move(config)), cost_map_(config_.cost_map), follower_(config_.follower) {}

void Navigator::setGoal(const Pose2& T_map_goal, double drive_through_m) {
  goal_ = Goal{T_map_goal, drive_through_m};
  target_in_map_ = T_map_goal.translation();
  follower_.clear();
  state_ = NavigationState::kGoingToGoal;
  replan_now_ = true;
  progress_stamp_s_.reset();
}

void Navigator::clearGoal() {
  goal_.reset();
  dropTarget(false);
  state_ = NavigationState::kExploring;  // planned again at the next step
}

NavigationOutput Navigator::update(const OccupancyGrid& grid, const Pose2& T_map_base,
                                   double stamp_s) {
  // Past the goal the map may already be the next level's: drive on blind.
  if (state_ == NavigationState::kDrivingThrough) return driveThrough(T_map_base);
  // 1. Traversability of the current grid.
  cost_map_.update(grid);
  const CostMap& cost_map = cost_map_;
  // 2. A frontier that the map has explored since it was chosen is done.
  if (!goal_ && target_in_map_ && !frontierNear(cost_map, *target_in_map_)) dropTarget(false);
  // 3. Plan when asked to and every period.
  if (replan_now_ || !last_plan_s_ || stamp_s - *last_plan_s_ >= config_.replan_period_s) {
    last_plan_s_ = stamp_s;
    if (goal_) planToGoal(cost_map, T_map_base);
    else planExploration(cost_map, T_map_base);
    replan_now_ = state_ == NavigationState::kWaitingForMap;  // look again at the next grid
  }
  // 4. Pursue the path.
  return follow(cost_map, T_map_base, stamp_s);
}

void Navigator::planToGoal(const CostMap& cost_map, const Pose2& T_map_base) {
  PlanResult plan = planPath(cost_map, T_map_base.translation(), goal_->T_map_goal.translation(),
                             config_.planner);
  plan_status_ = plan.status;
  if (!plan.path) {
    follower_.clear();
    state_ = NavigationState::kGoalUnreachable;
    progress_stamp_s_.reset();
    return;
  }
  follower_.setPath(std::move(*plan.path), yawOf(goal_->T_map_goal));
  state_ = NavigationState::kGoingToGoal;
}

void Navigator::planExploration(const CostMap& cost_map, const Pose2& T_map_base) {
  plan_status_ = PlanStatus::kOk;
  const CostField field = computeCostField(cost_map, T_map_base.translation(), config_.planner);
  frontiers_ = findFrontiers(cost_map, field, config_.frontiers);
  if (field.status != PlanStatus::kOk || field.reached_cells == 0) {
    dropTarget(false);
    state_ = NavigationState::kWaitingForMap;
    return;
  }
  // Keep driving to the current frontier while it is reachable, else take the best one.
  std::optional<Path> path;
  if (target_in_map_) {
    const std::optional<CellIndex> cell = cost_map.grid().cellAt(*target_in_map_);
    if (cell && cost_map.traversable(*cell)) {
      path = pathFromField(cost_map, field, *cell, config_.planner);
    }
  }
  if (!path) {
    dropTarget(false);
    const std::optional<Frontier> next =
        chooseFrontier(frontiers_, blacklist_in_map_, config_.frontiers);
    if (!next) {
      state_ = NavigationState::kExplorationDone;
      return;
    }
    target_in_map_ = next->goal_in_map;
    path = pathFromField(cost_map, field, next->goal_cell, config_.planner);
  }
  follower_.setPath(std::move(*path));
  state_ = NavigationState::kExploring;
}

NavigationOutput Navigator::follow(const CostMap& cost_map, const Pose2& T_map_base,
                                   double stamp_s) {
  if (!follower_.hasPath()) return output();
  const FollowResult result = follower_.update(T_map_base, cost_map);
  if (result.status == FollowStatus::kReached) return reachedTarget(cost_map, T_map_base);
  if (result.status == FollowStatus::kBlocked) {
    replan_now_ = true;
    return output();
  }
  if (stalled(T_map_base, stamp_s)) {
    // A frontier the robot cannot get to is not tried again; a goal is planned again.
    if (goal_) {
      progress_stamp_s_.reset();
      replan_now_ = true;
    } else {
      dropTarget(true);
    }
    return output();
  }
  return output(result.command);
}

NavigationOutput Navigator::reachedTarget(const CostMap& cost_map, const Pose2& T_map_base) {
  if (!goal_) {
    // Still a frontier with the robot on it: the sensor cannot clear it, do not come back.
    dropTarget(target_in_map_ && frontierNear(cost_map, *target_in_map_));
    return output();
  }
  if (goal_->drive_through_m <= 0.0) return finishGoal();
  const Vector2 start = T_map_base.translation();
  const Vector2 heading = goal_->T_map_goal.linear().col(0);
  follower_.setPath(Path{{start, start + goal_->drive_through_m * heading}});
  state_ = NavigationState::kDrivingThrough;
  return driveThrough(T_map_base);
}

NavigationOutput Navigator::driveThrough(const Pose2& T_map_base) {
  const FollowResult result = follower_.update(T_map_base);
  if (result.status != FollowStatus::kFollowing) return finishGoal();
  return output(result.command);
}

NavigationOutput Navigator::finishGoal() {
  const Vector2 goal_in_map = goal_->T_map_goal.translation();
  goal_.reset();
  dropTarget(false);
  state_ = NavigationState::kGoalReached;
  NavigationOutput done = output();
  done.target_in_map = goal_in_map;
  return done;
}

bool Navigator::stalled(const Pose2& T_map_base, double stamp_s) {
  const Vector2 position = T_map_base.translation();
  if (!progress_stamp_s_ ||
      (position - progress_anchor_in_map_).norm() >= config_.progress_distance_m) {
    progress_stamp_s_ = stamp_s;
    progress_anchor_in_map_ = position;
    return false;
  }
  return stamp_s - *progress_stamp_s_ > config_.progress_timeout_s;
}

void Navigator::dropTarget(bool blacklist) {
  if (blacklist && target_in_map_) blacklist_in_map_.push_back(*target_in_map_);
  target_in_map_.reset();
  follower_.clear();
  progress_stamp_s_.reset();
  replan_now_ = true;
}

NavigationOutput Navigator::output(const VelocityCommand& command) const {
  return {command, state_, target_in_map_, plan_status_};
}

}  // namespace mlm::follower
