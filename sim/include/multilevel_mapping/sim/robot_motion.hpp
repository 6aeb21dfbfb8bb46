// A robot that drives over the terrain, along its route (turning in place at waypoints,
// straight between them) or by velocity commands, its height and tilt taken from the surface
// under its wheels. ROS-free.
#pragma once

#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cmath>
#include <optional>
#include <vector>

namespace mlm::sim {

/// Drives one RobotSpec along its route, or by velocity commands when the spec is
/// command_driven. Holds a pointer to the caster, which must outlive it.
///
/// Route: each step moves in x-y at speed_mps towards the next waypoint; when the heading error
/// is more than kHeadingToleranceRad it first turns in place at turn_rate_radps, otherwise it
/// steers the residual away at once and drives.
/// Commands: each step drives the arc of the last command (held until the next one), in
/// pieces of at most kCommandPieceM; it stops at the last piece that has a walkable surface
/// within kStepUpM of its height and is not inside a solid (a step up of more than kStepUpM),
/// so the robot never leaves the floor, though it may drive into a wall's face.
/// Both: z is the walkable surface under the centre (searched from the last z plus kStepUpM);
/// pitch and roll come from the surface heights at wheel contacts kContactOffsetM ahead,
/// behind, left and right of the centre.
class RouteDriver {
 public:
  static constexpr double kHeadingToleranceRad = M_PI / 180.0;  ///< 1 deg
  static constexpr double kContactOffsetM = 0.2;
  static constexpr double kStepUpM = 0.3;
  static constexpr double kCommandPieceM = 0.02;

  /// Places the robot at its start on the terrain: the walkable surface found from its start
  /// level's floor height plus kStepUpM (so a start on a ramp must lie lower than that). Throws
  /// InputError when the level is missing or there is no floor or ramp under the start (the
  /// world checks normally catch both first).
  RouteDriver(const RobotSpec& robot, const World& world, const RayCaster& caster);

  /// Advances by dt_s [s] (> 0); returns done(). Does nothing once done.
  bool step(double dt_s);

  /// Command mode only (throws std::logic_error otherwise): the velocity [m/s, rad/s] to drive
  /// from the next step on, each clamped to +-max_speed_mps and +-max_turn_rate_radps; it
  /// holds until the next call. Throws std::invalid_argument on a non-finite value.
  void setCommand(double linear_mps, double angular_radps);
  bool commandDriven() const { return robot_.command_driven; }
  /// The command being driven, after clamping: (linear [m/s], angular [rad/s]).
  Vector2 command() const { return Vector2(command_linear_mps_, command_angular_radps_); }
  /// Whether the last step stopped short of its command (no floor ahead, or a step up).
  bool blocked() const { return blocked_; }

  /// T_world_base: base_link on the ground at the robot centre, x forward, z up the robot.
  const Pose3& groundTruth() const { return T_world_base_; }
  /// The true motion of the last step as wheel odometry sees it: T_prev_curr in the odometry
  /// plane, the translation being the distance driven along the surface (3D), so on a ramp it
  /// is longer than the x-y distance. Identity before the first step and once done.
  const Pose2& lastIncrement() const { return last_increment_; }
  /// Share of the route done [0, 1], in time: turns count as angle / turn_rate, driving as
  /// distance / speed. Exactly 1 once done; 0 in command mode.
  double routeDoneFraction() const;
  /// Planned route duration [s] at the spec's speed and turn rate; 0 in command mode.
  double routeDurationS() const { return total_s_; }
  /// Planned x-y path length of the route [m]; 0 in command mode.
  double routeLengthM() const { return length_m_; }
  /// Whether the route is finished; never in command mode.
  bool done() const { return !commandDriven() && next_waypoint_ >= robot_.route.size(); }
  /// Level of the floor under the robot; on a ramp the lower of the ramp's two levels.
  LevelId level() const { return level_; }
  const RobotSpec& spec() const { return robot_; }

 private:
  /// A piece of the motion within one step: a turn [rad] or a drive [m], in order.
  struct Piece {
    bool turn = false;
    double amount = 0.0;
  };

  void planRoute();
  /// Fills pieces_ with the route's motion for dt_s; returns the distance driven [m].
  double driveRoute(double dt_s);
  /// Fills pieces_ with the command's motion for dt_s; returns the distance driven [m].
  double driveCommand(double dt_s);
  /// The height [m] of the surface the robot would stand on at `xy`: nullopt when there is no
  /// walkable surface within kStepUpM of its height, or `xy` lies inside a solid.
  std::optional<double> standingHeight(const Vector2& xy) const;
  void placeOnTerrain();

  RobotSpec robot_;
  const RayCaster* caster_;
  Vector2 xy_{0, 0};
  double yaw_rad_ = 0.0;
  double z_m_ = 0.0;
  LevelId level_ = 0;
  std::size_t next_waypoint_ = 0;
  double done_s_ = 0.0;   ///< route time done so far [s]
  double total_s_ = 0.0;  ///< route time in all [s]
  double length_m_ = 0.0;
  double command_linear_mps_ = 0.0;
  double command_angular_radps_ = 0.0;
  bool blocked_ = false;
  Pose3 T_world_base_ = Pose3::Identity();
  Pose2 last_increment_ = Pose2::Identity();
  std::vector<Piece> pieces_;  ///< the last step's motion
};

}  // namespace mlm::sim
