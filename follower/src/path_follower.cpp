#include "multilevel_mapping/follower/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::follower {

const char* toString(FollowStatus status) {
  switch (status) {
    case FollowStatus::kNoPath: return "no path";
    case FollowStatus::kFollowing: return "following";
    case FollowStatus::kReached: return "reached";
    case FollowStatus::kBlocked: return "blocked";
  }
  return "unknown";
}

PathFollower::PathFollower(PathFollowerConfig config) : config_(config) {}

void PathFollower::setPath(Path path, std::optional<double> goal_yaw_rad) {
  if (path.points_in_map.size() < 2) {
    throw std::invalid_argument("PathFollower::setPath: a path needs at least two points");
  }
  path_ = std::move(path);
  goal_yaw_rad_ = goal_yaw_rad;
  arc_m_.assign(1, 0.0);
  for (std::size_t i = 1; i < path_.points_in_map.size(); ++i) {
    arc_m_.push_back(arc_m_.back() + (path_.points_in_map[i] - path_.points_in_map[i - 1]).norm());
  }
  progress_m_ = 0.0;
  position_reached_ = false;
}

void PathFollower::clear() {
  path_ = Path{};
  goal_yaw_rad_.reset();
  arc_m_.clear();
  progress_m_ = 0.0;
  position_reached_ = false;
}

FollowResult PathFollower::update(const Pose2& T_map_base) {
  if (!hasPath()) return {};
  const Vector2 position = T_map_base.translation();
  advanceProgress(position);
  // At the goal once near its point with little path left: turn to the goal yaw, then stop.
  const bool near_goal = (path_.points_in_map.back() - position).norm() <= config_.goal_tolerance_m;
  if (near_goal && arc_m_.back() - progress_m_ <= config_.lookahead_m) position_reached_ = true;
  if (!position_reached_) return {pursue(T_map_base), FollowStatus::kFollowing};
  if (!goal_yaw_rad_) return {{}, FollowStatus::kReached};
  const double yaw_error = wrapAngle(*goal_yaw_rad_ - yawOf(T_map_base));
  if (std::abs(yaw_error) <= config_.yaw_tolerance_rad) return {{}, FollowStatus::kReached};
  return {turnTowards(yaw_error), FollowStatus::kFollowing};
}

FollowResult PathFollower::update(const Pose2& T_map_base, const CostMap& cost_map) {
  const FollowResult result = update(T_map_base);
  if (result.status == FollowStatus::kFollowing && !position_reached_ &&
      blockedAhead(cost_map, T_map_base.translation())) {
    return {{}, FollowStatus::kBlocked};
  }
  return result;
}

void PathFollower::advanceProgress(const Vector2& position_in_map) {
  // The nearest point on the path within a window ahead of the last projection; never back.
  const auto& points = path_.points_in_map;
  const double window_end = progress_m_ + config_.lookahead_m + config_.goal_tolerance_m;
  std::size_t i = static_cast<std::size_t>(
      std::upper_bound(arc_m_.begin(), arc_m_.end(), progress_m_) - arc_m_.begin());
  i = i == 0 ? 0 : i - 1;
  double best_distance = std::numeric_limits<double>::infinity();
  double best_arc = progress_m_;
  for (; i + 1 < points.size() && arc_m_[i] <= window_end; ++i) {
    const Vector2 segment = points[i + 1] - points[i];
    const double length_sq = segment.squaredNorm();
    const double along = length_sq > 0.0 ? (position_in_map - points[i]).dot(segment) / length_sq
                                          : 0.0;
    const double t = std::clamp(along, 0.0, 1.0);
    const double distance = (position_in_map - (points[i] + t * segment)).squaredNorm();
    if (distance >= best_distance) continue;
    best_distance = distance;
    best_arc = arc_m_[i] + t * std::sqrt(length_sq);
  }
  progress_m_ = std::max(progress_m_, best_arc);
}

Vector2 PathFollower::pointAt(double arc_m) const {
  const auto& points = path_.points_in_map;
  const double arc = std::clamp(arc_m, 0.0, arc_m_.back());
  std::size_t i = static_cast<std::size_t>(
      std::upper_bound(arc_m_.begin(), arc_m_.end(), arc) - arc_m_.begin());
  i = std::min(i == 0 ? 0 : i - 1, points.size() - 2);
  const double length = arc_m_[i + 1] - arc_m_[i];
  const double t = length > 0.0 ? (arc - arc_m_[i]) / length : 0.0;
  return points[i] + std::clamp(t, 0.0, 1.0) * (points[i + 1] - points[i]);
}

bool PathFollower::blockedAhead(const CostMap& cost_map, const Vector2& position_in_map) const {
  const std::optional<CellIndex> robot_cell = cost_map.grid().cellAt(position_in_map);
  const float robot_distance =
      robot_cell ? cost_map.obstacleDistance(*robot_cell) : std::numeric_limits<float>::infinity();
  const double step = 0.5 * cost_map.grid().resolution();
  const double end = std::min(arc_m_.back(), progress_m_ + config_.blocked_check_m);
  for (double arc = progress_m_;; arc = std::min(arc + step, end)) {
    const std::optional<CellIndex> cell = cost_map.grid().cellAt(pointAt(arc));
    if (!cell) return true;
    const bool own_cell = robot_cell && (*cell == *robot_cell).all();
    if (!own_cell && !cost_map.traversable(*cell) &&
        (cost_map.hardBlocked(*cell) || cost_map.obstacleDistance(*cell) < robot_distance)) {
      return true;
    }
    if (arc >= end) return false;
  }
}

VelocityCommand PathFollower::pursue(const Pose2& T_map_base) const {
  const Vector2 target_in_base = T_map_base.inverse() * pointAt(progress_m_ + config_.lookahead_m);
  const double heading_error = std::atan2(target_in_base.y(), target_in_base.x());
  if (std::abs(heading_error) > config_.rotate_in_place_rad) return turnTowards(heading_error);
  // The arc through the robot, tangent to its heading, and through the pursued point.
  const double distance_sq = target_in_base.squaredNorm();
  const double curvature = distance_sq > 1e-12 ? 2.0 * target_in_base.y() / distance_sq : 0.0;
  const double to_goal = std::max(arc_m_.back() - progress_m_,
                                  (path_.points_in_map.back() - T_map_base.translation()).norm());
  double v = config_.max_linear_mps;
  if (config_.slow_down_distance_m > 0.0) {
    v = std::min(v, config_.max_linear_mps * to_goal / config_.slow_down_distance_m);
  }
  v = std::max(v, config_.min_linear_mps);
  if (std::abs(curvature) > 1e-9) {
    v = std::min(v, std::sqrt(config_.max_lateral_accel_mps2 / std::abs(curvature)));
    v = std::min(v, config_.max_angular_radps / std::abs(curvature));
  }
  return {v, std::clamp(v * curvature, -config_.max_angular_radps, config_.max_angular_radps)};
}

VelocityCommand PathFollower::turnTowards(double heading_error_rad) const {
  const double omega = config_.heading_gain * heading_error_rad;
  return {0.0, std::clamp(omega, -config_.max_angular_radps, config_.max_angular_radps)};
}

}  // namespace mlm::follower
