// A robot that drives over the terrain, along its route (turning in place at waypoints,
// straight between them) or by velocity commands, its height and tilt taken from the surface
// under its wheels. ROS-free.
#pragma once

#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cmath>
#include <optional>
#include <string>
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
/// Kidnap (RobotSpec::kidnap, route only): at the end of the first step whose time (the sum of
/// the steps' dt_s, within kKidnapTimeToleranceS) is at or after at_s, after that step's
/// driving, the robot is put on waypoint to_waypoint with the z, yaw and level it had on
/// reaching it, and drives on towards the waypoint after it. The step's lastIncrement() holds
/// only the driving; lastJump() holds the lift.
class RouteDriver {
 public:
  static constexpr double kHeadingToleranceRad = M_PI / 180.0;  ///< 1 deg
  static constexpr double kContactOffsetM = 0.2;
  static constexpr double kStepUpM = 0.3;
  static constexpr double kCommandPieceM = 0.02;
  /// Slack on a kidnap's at_s [s], so that steps of 0.1 s summed to 130 s meet at_s = 130.
  static constexpr double kKidnapTimeToleranceS = 1e-9;

  /// Places the robot at its start on the terrain: the walkable surface found from its start
  /// level's floor height plus kStepUpM (so a start on a ramp must lie lower than that). Throws
  /// InputError when the level is missing, there is no floor or ramp under the start, or the
  /// kidnap cannot happen as given (see kidnapProblem; the world checks normally catch all of
  /// these first).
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
  /// The lift of the last step in the world frame: T_world_landing * T_world_driven^-1, where
  /// `driven` is the pose the step's driving ended at; identity unless the last step ended
  /// with the kidnap. lastJump() * (the step's start pose) is that start carried along with
  /// the robot, so groundTruth() differs from it by the driving only (the Simulator's gyro
  /// compares the two).
  const Pose3& lastJump() const { return last_jump_; }
  /// Whether the kidnap has happened.
  bool kidnapped() const { return kidnapped_at_s_.has_value(); }
  /// Whether the last step ended with the kidnap.
  bool kidnappedInLastStep() const { return kidnapped_in_last_step_; }
  /// Time [s] (the sum of the steps' dt_s) of the step that ended with the kidnap; nullopt
  /// before it, and without a kidnap.
  std::optional<double> kidnappedAtS() const { return kidnapped_at_s_; }
  /// Share of the route done [0, 1], in time: turns count as angle / turn_rate, driving as
  /// distance / speed. Non-decreasing, exactly 1 once done; 0 in command mode.
  double routeDoneFraction() const;
  /// Planned route duration [s] at the spec's speed and turn rate; 0 in command mode. With a
  /// kidnap: at_s plus the re-driven rest of the route (from reaching the kidnap's waypoint to
  /// the end), and from the kidnap on the route time driven by then plus that rest.
  double routeDurationS() const { return total_s_; }
  /// Planned x-y path length of the route [m], as the spec gives it (without the part a
  /// kidnap has driven again); 0 in command mode.
  double routeLengthM() const { return length_m_; }
  /// Whether the route is finished, with its kidnap (if any) done; never in command mode.
  bool done() const { return !commandDriven() && routeFinished() && !kidnapPending(); }
  /// Level of the floor under the robot; on a ramp the lower of the ramp's two levels.
  LevelId level() const { return level_; }
  const RobotSpec& spec() const { return robot_; }

 private:
  /// A piece of the motion within one step: a turn [rad] or a drive [m], in order.
  struct Piece {
    bool turn = false;
    double amount = 0.0;
  };

  /// The robot's state on reaching a waypoint: where a kidnap puts it back.
  struct Arrival {
    double yaw_rad = 0.0;
    double z_m = 0.0;
    LevelId level = 0;
  };

  bool routeFinished() const { return next_waypoint_ >= robot_.route.size(); }
  bool kidnapPending() const { return robot_.kidnap.has_value() && !kidnapped_at_s_; }
  /// Counts the next waypoint as reached (recording the kidnap's waypoint's Arrival).
  void reachWaypoint();
  /// Lifts the robot to the kidnap's waypoint, recording lastJump().
  void kidnap();
  /// Fills pieces_ with the route's motion for dt_s; returns the distance driven [m].
  double driveRoute(double dt_s);
  /// Fills pieces_ with the command's motion for dt_s; returns the distance driven [m].
  double driveCommand(double dt_s);
  /// The height [m] of the surface the robot would stand on at `xy`: nullopt when there is no
  /// walkable surface within kStepUpM of its height, or `xy` lies inside a solid.
  std::optional<double> standingHeight(const Vector2& xy) const;
  /// Puts z and level on the walkable surface under the centre, then updatePose().
  void placeOnTerrain();
  /// T_world_base_ from x, y, z, yaw and the tilt of the surface under the wheels.
  void updatePose();

  RobotSpec robot_;
  const RayCaster* caster_;
  Vector2 xy_{0, 0};
  double yaw_rad_ = 0.0;
  double z_m_ = 0.0;
  LevelId level_ = 0;
  std::size_t next_waypoint_ = 0;
  double done_s_ = 0.0;   ///< route time done so far [s]
  double total_s_ = 0.0;  ///< route time in all [s]
  double elapsed_s_ = 0.0;  ///< sum of the steps' dt_s [s]
  double redrive_s_ = 0.0;  ///< kidnap: planned route time from its waypoint to the end [s]
  std::optional<Arrival> kidnap_arrival_;  ///< the kidnap's waypoint, once reached
  std::optional<double> kidnapped_at_s_;
  bool kidnapped_in_last_step_ = false;
  Pose3 last_jump_ = Pose3::Identity();
  double length_m_ = 0.0;
  double command_linear_mps_ = 0.0;
  double command_angular_radps_ = 0.0;
  bool blocked_ = false;
  Pose3 T_world_base_ = Pose3::Identity();
  Pose2 last_increment_ = Pose2::Identity();
  std::vector<Piece> pieces_;  ///< the last step's motion
};

/// The planned timing of a waypoint route, as RouteDriver drives it from the start at the
/// spec's speed and turn rate: turns of more than kHeadingToleranceRad take angle /
/// turn_rate_radps, legs distance / speed_mps.
struct RoutePlan {
  std::vector<double> arrival_s;  ///< per waypoint: when it is reached, before turning on [s]
  double duration_s = 0.0;        ///< when the last waypoint is reached [s]
  double length_m = 0.0;          ///< x-y path length [m]
};

/// The plan of `robot`'s route (without its kidnap); empty for a command-driven robot.
RoutePlan planRoute(const RobotSpec& robot);

/// A problem with a key of RobotSpec::kidnap, for messages.
struct KidnapProblem {
  std::string key;      ///< "at_s" or "to_waypoint"
  std::string problem;  ///< e.g. "must be positive and finite, got -1"
};

/// Why `robot`'s kidnap (of a waypoint route) could not happen as given: at_s not positive and
/// finite, or not before the planned route's end; to_waypoint not an index into the route,
/// or its waypoint reached only after at_s on the planned route. nullopt when it can, or
/// there is no kidnap.
std::optional<KidnapProblem> kidnapProblem(const RobotSpec& robot);

}  // namespace mlm::sim
