// Pure pursuit along a path in the map frame, for a differential-drive robot commanded through
// cmd_vel: a linear and an angular speed. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/follower/grid_planner.hpp"

#include <optional>
#include <vector>

namespace mlm::follower {

struct PathFollowerConfig {
  double lookahead_m = 0.4;             ///< path length from the robot to the pursued point [m]
  double max_linear_mps = 0.4;          ///< [m/s]
  double min_linear_mps = 0.05;         ///< floor of the slow-down, so that the robot arrives [m/s]
  double max_angular_radps = 1.0;       ///< [rad/s]
  double max_lateral_accel_mps2 = 0.5;  ///< in turns v <= sqrt(this / curvature) [m/s^2]
  double slow_down_distance_m = 0.5;    ///< speed ramps down over this last part of the path [m]
  double rotate_in_place_rad = 0.8;     ///< heading error above which it turns on the spot [rad]
  double heading_gain = 1.5;            ///< angular speed per heading error on the spot [1/s]
  double goal_tolerance_m = 0.1;        ///< reached within this distance of the last point [m]
  double yaw_tolerance_rad = 0.1;       ///< and within this of the goal yaw, when one is set [rad]
  double blocked_check_m = 1.5;         ///< path length ahead checked against the cost map [m]
};

enum class FollowStatus {
  kNoPath,     ///< no path set, or cleared
  kFollowing,  ///< driving along the path
  kReached,    ///< within the goal tolerance (and the yaw tolerance when a goal yaw was given)
  kBlocked,    ///< the path ahead crosses a cell the robot may not enter: plan again
};
const char* toString(FollowStatus status);

/// A cmd_vel in the base frame.
struct VelocityCommand {
  double linear_mps = 0.0;     ///< forward speed [m/s]
  double angular_radps = 0.0;  ///< yaw rate, counter-clockwise positive [rad/s]
};

struct FollowResult {
  VelocityCommand command;  ///< zero unless following
  FollowStatus status = FollowStatus::kNoPath;
};

/// Pure pursuit: steer on the circle through the point `lookahead_m` ahead along the path, slow
/// down near the goal and in tight turns, turn on the spot when that point lies far to a side.
/// Progress along the path only moves forward, so a path that comes back near itself is not cut.
class PathFollower {
 public:
  explicit PathFollower(PathFollowerConfig config = {});

  /// Follows `path` (at least two points) from its start; with `goal_yaw_rad`, turns on the spot
  /// to that heading at the end. Throws std::invalid_argument on a shorter path.
  void setPath(Path path, std::optional<double> goal_yaw_rad = std::nullopt);
  void clear();
  bool hasPath() const { return !path_.points_in_map.empty(); }
  const Path& path() const { return path_; }
  const PathFollowerConfig& config() const { return config_; }

  /// One control step at the robot's pose, without looking at a map.
  FollowResult update(const Pose2& T_map_base);
  /// As above, and kBlocked when the path within `blocked_check_m` ahead crosses a cell that is
  /// not traversable, or leaves the grid. While the robot itself stands in an obstacle's
  /// inflation, lethal cells no closer to the obstacle than its own do not block (escaping).
  FollowResult update(const Pose2& T_map_base, const CostMap& cost_map);

  /// The path and the progress along it, for a checkpoint: loaded, the follower goes on where it
  /// was. loadState throws InputError (changing nothing) on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  void advanceProgress(const Vector2& position_in_map);
  Vector2 pointAt(double arc_m) const;
  bool blockedAhead(const CostMap& cost_map, const Vector2& position_in_map) const;
  VelocityCommand pursue(const Pose2& T_map_base) const;
  VelocityCommand turnTowards(double heading_error_rad) const;

  PathFollowerConfig config_;
  Path path_;
  std::optional<double> goal_yaw_rad_;
  std::vector<double> arc_m_;  // arc length at each point
  double progress_m_ = 0.0;    // arc length of the robot's projection on the path
  bool position_reached_ = false;
};

}  // namespace mlm::follower
