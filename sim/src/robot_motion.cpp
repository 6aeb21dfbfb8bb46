#include "multilevel_mapping/sim/robot_motion.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "world_checks.hpp"

#include <stdexcept>
#include <string>

namespace mlm::sim {
namespace {

// Waypoints closer than this to the robot count as reached.
constexpr double kReachedM = 1e-9;
// How far above a surface the inside-a-solid probe starts, and how far up it looks [m].
constexpr double kProbeLiftM = 0.01;
constexpr double kProbeRangeM = 1000.0;

using detail::formatNumber;
using detail::formatPoint;

}  // namespace

RoutePlan planRoute(const RobotSpec& robot) {
  RoutePlan plan;
  if (robot.command_driven) return plan;
  Vector2 at = robot.start_xy;
  double heading = robot.start_yaw_rad;
  for (const Vector2& waypoint : robot.route) {
    const Vector2 leg = waypoint - at;
    if (leg.norm() > kReachedM) {
      const double error = wrapAngle(std::atan2(leg.y(), leg.x()) - heading);
      if (std::abs(error) > RouteDriver::kHeadingToleranceRad) {
        plan.duration_s += std::abs(error) / robot.turn_rate_radps;
      }
      plan.duration_s += leg.norm() / robot.speed_mps;
      plan.length_m += leg.norm();
      heading += error;
      at = waypoint;
    }
    plan.arrival_s.push_back(plan.duration_s);
  }
  return plan;
}

std::optional<KidnapProblem> kidnapProblem(const RobotSpec& robot) {
  if (!robot.kidnap || robot.command_driven) return std::nullopt;
  const Kidnap& kidnap = *robot.kidnap;
  if (!(kidnap.at_s > 0.0 && std::isfinite(kidnap.at_s))) {
    return KidnapProblem{"at_s", "must be positive and finite, got " + formatNumber(kidnap.at_s)};
  }
  if (kidnap.to_waypoint >= robot.route.size()) {
    return KidnapProblem{"to_waypoint", "must be a waypoint index in [0, " +
                                            std::to_string(robot.route.size() - 1) + "], got " +
                                            std::to_string(kidnap.to_waypoint)};
  }
  const RoutePlan plan = planRoute(robot);
  if (kidnap.at_s >= plan.duration_s) {
    return KidnapProblem{"at_s", formatNumber(kidnap.at_s) +
                                     " s is not before the planned route's end at " +
                                     formatNumber(plan.duration_s) +
                                     " s (the kidnap would never happen)"};
  }
  const double arrival_s = plan.arrival_s[kidnap.to_waypoint];
  if (arrival_s > kidnap.at_s) {
    const Vector2& waypoint = robot.route[kidnap.to_waypoint];
    return KidnapProblem{"to_waypoint", "waypoint " + std::to_string(kidnap.to_waypoint) + " " +
                                            formatPoint(waypoint) + " is reached only at " +
                                            formatNumber(arrival_s) +
                                            " s on the planned route, after at_s " +
                                            formatNumber(kidnap.at_s) + " s"};
  }
  return std::nullopt;
}

RouteDriver::RouteDriver(const RobotSpec& robot, const World& world, const RayCaster& caster)
    : robot_(robot), caster_(&caster), xy_(robot.start_xy), yaw_rad_(robot.start_yaw_rad) {
  const LevelSpec* start_level = world.findLevel(robot.start_level);
  if (start_level == nullptr) {
    throw InputError(world.source + ": robot " + robot.name + ": start_level " +
                     std::to_string(robot.start_level) + " does not exist");
  }
  const auto hit = caster.surfaceHit(xy_, start_level->height_m, kStepUpM);
  if (!hit) {
    throw InputError(world.source + ": robot " + robot.name + ": no floor or ramp under its start");
  }
  z_m_ = hit->point.z();
  level_ = hit->level;
  if (robot.kidnap) {
    const std::string where = world.source + ": robot " + robot.name + ": kidnap: ";
    if (robot.command_driven) {
      throw InputError(where + "only for a waypoint route, not route: cmd_vel");
    }
    if (const auto problem = kidnapProblem(robot)) {
      throw InputError(where + problem->key + ": " + problem->problem);
    }
  }
  const RoutePlan plan = planRoute(robot);
  total_s_ = plan.duration_s;
  length_m_ = plan.length_m;
  if (robot.kidnap) {
    redrive_s_ = plan.duration_s - plan.arrival_s[robot.kidnap->to_waypoint];
    total_s_ = robot.kidnap->at_s + redrive_s_;
  }
  placeOnTerrain();
}

bool RouteDriver::step(double dt_s) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("RouteDriver::step: dt_s must be positive");
  pieces_.clear();
  elapsed_s_ += dt_s;
  kidnapped_in_last_step_ = false;
  last_jump_ = Pose3::Identity();
  const double z_before = z_m_;
  const double driven_m = commandDriven() ? driveCommand(dt_s) : driveRoute(dt_s);
  placeOnTerrain();
  // Wheel odometry counts the distance along the surface.
  const double dz = z_m_ - z_before;
  const double surface_scale = driven_m > 0.0 ? std::hypot(driven_m, dz) / driven_m : 1.0;
  last_increment_ = Pose2::Identity();
  for (const Piece& piece : pieces_) {
    last_increment_ = piece.turn
                          ? last_increment_ * makePose2(0.0, 0.0, piece.amount)
                          : last_increment_ * makePose2(piece.amount * surface_scale, 0.0, 0.0);
  }
  // The world checks put the kidnap's waypoint before at_s; should rounding leave it a hair
  // short, the kidnap waits for the step that reaches it.
  if (kidnapPending() && kidnap_arrival_ &&
      elapsed_s_ >= robot_.kidnap->at_s - kKidnapTimeToleranceS) {
    kidnap();
  }
  return done();
}

void RouteDriver::reachWaypoint() {
  if (robot_.kidnap && next_waypoint_ == robot_.kidnap->to_waypoint && !kidnap_arrival_) {
    // z_m_ is still the step's start height, as placeOnTerrain would search from.
    const auto hit = caster_->surfaceHit(robot_.route[next_waypoint_], z_m_, kStepUpM);
    kidnap_arrival_ = Arrival{yaw_rad_, hit ? hit->point.z() : z_m_, hit ? hit->level : level_};
  }
  ++next_waypoint_;
}

void RouteDriver::kidnap() {
  const Pose3 T_world_before = T_world_base_;
  xy_ = robot_.route[robot_.kidnap->to_waypoint];
  yaw_rad_ = kidnap_arrival_->yaw_rad;
  z_m_ = kidnap_arrival_->z_m;
  level_ = kidnap_arrival_->level;
  next_waypoint_ = robot_.kidnap->to_waypoint + 1;
  updatePose();
  last_jump_ = T_world_base_ * T_world_before.inverse();
  kidnapped_at_s_ = elapsed_s_;
  kidnapped_in_last_step_ = true;
  // From here the route is what was driven plus the rest from the waypoint on.
  total_s_ = done_s_ + redrive_s_;
}

void RouteDriver::setCommand(double linear_mps, double angular_radps) {
  if (!commandDriven()) {
    throw std::logic_error("RouteDriver::setCommand: robot " + robot_.name +
                           " drives a waypoint route, not route: cmd_vel");
  }
  if (!std::isfinite(linear_mps) || !std::isfinite(angular_radps)) {
    throw std::invalid_argument("RouteDriver::setCommand: non-finite command for robot " +
                                robot_.name);
  }
  command_linear_mps_ = std::clamp(linear_mps, -robot_.max_speed_mps, robot_.max_speed_mps);
  command_angular_radps_ =
      std::clamp(angular_radps, -robot_.max_turn_rate_radps, robot_.max_turn_rate_radps);
}

double RouteDriver::driveRoute(double dt_s) {
  double budget_s = dt_s;
  double driven_m = 0.0;
  while (budget_s > 1e-12 && !routeFinished()) {
    const Vector2 leg = robot_.route[next_waypoint_] - xy_;
    const double distance = leg.norm();
    if (distance <= kReachedM) {
      reachWaypoint();
      continue;
    }
    const double error = wrapAngle(std::atan2(leg.y(), leg.x()) - yaw_rad_);
    if (std::abs(error) > kHeadingToleranceRad) {
      const double turn = std::copysign(
          std::min(std::abs(error), robot_.turn_rate_radps * budget_s), error);
      yaw_rad_ = wrapAngle(yaw_rad_ + turn);
      pieces_.push_back({true, turn});
      budget_s -= std::abs(turn) / robot_.turn_rate_radps;
      done_s_ += std::abs(turn) / robot_.turn_rate_radps;
      if (std::abs(turn) == std::abs(error)) yaw_rad_ = std::atan2(leg.y(), leg.x());
      continue;
    }
    // Small residual: steer onto the leg at once, then drive.
    if (error != 0.0) pieces_.push_back({true, error});
    yaw_rad_ = std::atan2(leg.y(), leg.x());
    const double drive = std::min(distance, robot_.speed_mps * budget_s);
    pieces_.push_back({false, drive});
    driven_m += drive;
    budget_s -= drive / robot_.speed_mps;
    done_s_ += drive / robot_.speed_mps;
    if (drive >= distance) {
      xy_ = robot_.route[next_waypoint_];
      reachWaypoint();
    } else {
      xy_ += drive / distance * leg;
    }
  }
  return driven_m;
}

double RouteDriver::driveCommand(double dt_s) {
  const double v = command_linear_mps_;
  const double w = command_angular_radps_;
  const int count = std::max(1, static_cast<int>(std::ceil(std::abs(v) * dt_s / kCommandPieceM)));
  const double turn = w * dt_s / count;
  // Half the turn, the chord, the other half: exactly the motion along an arc.
  const double chord =
      std::abs(turn) < 1e-9 ? v * dt_s / count : 2.0 * v / w * std::sin(0.5 * turn);
  blocked_ = false;
  double driven_m = 0.0;
  for (int k = 0; k < count; ++k) {
    const double heading = yaw_rad_ + 0.5 * turn;
    const Vector2 next = xy_ + chord * Vector2(std::cos(heading), std::sin(heading));
    if (chord != 0.0) {
      const auto height = standingHeight(next);
      if (!height) {
        blocked_ = true;
        break;
      }
      z_m_ = *height;
    }
    xy_ = next;
    yaw_rad_ = wrapAngle(yaw_rad_ + turn);
    pieces_.push_back({true, 0.5 * turn});
    pieces_.push_back({false, chord});
    pieces_.push_back({true, 0.5 * turn});
    driven_m += std::abs(chord);
  }
  return driven_m;
}

std::optional<double> RouteDriver::standingHeight(const Vector2& xy) const {
  const auto surface = caster_->surfaceHeight(xy, z_m_, kStepUpM);
  if (!surface || *surface < z_m_ - kStepUpM) return std::nullopt;  // a hole or a drop
  // Past a step up higher than kStepUpM the centre is inside the solid under that step: the
  // first face above it then faces away, up.
  const Vector3 probe(xy.x(), xy.y(), *surface + kProbeLiftM);
  const auto above = caster_->cast(probe, Vector3::UnitZ(), kProbeRangeM);
  if (above && above->normal.z() > 0.0) return std::nullopt;
  return surface;
}

void RouteDriver::placeOnTerrain() {
  const auto centre = caster_->surfaceHit(xy_, z_m_, kStepUpM);
  if (centre) {  // over a hole the robot keeps its height
    z_m_ = centre->point.z();
    level_ = centre->level;
  }
  updatePose();
}

void RouteDriver::updatePose() {
  const Vector2 forward(std::cos(yaw_rad_), std::sin(yaw_rad_));
  const Vector2 left(-forward.y(), forward.x());
  const auto height = [this](const Vector2& xy) {
    return caster_->surfaceHeight(xy, z_m_, kStepUpM).value_or(z_m_);
  };
  const double ahead = height(xy_ + kContactOffsetM * forward);
  const double behind = height(xy_ - kContactOffsetM * forward);
  const double on_left = height(xy_ + kContactOffsetM * left);
  const double on_right = height(xy_ - kContactOffsetM * left);
  // Nose up is a negative pitch in Rz(yaw) Ry(pitch) Rx(roll).
  const double pitch = -std::atan2(ahead - behind, 2.0 * kContactOffsetM);
  const double roll = std::atan2(on_left - on_right, 2.0 * kContactOffsetM);
  T_world_base_ = makePose3(Vector3(xy_.x(), xy_.y(), z_m_), roll, pitch, yaw_rad_);
}

double RouteDriver::routeDoneFraction() const {
  if (commandDriven()) return 0.0;
  if (done() || total_s_ <= 0.0) return 1.0;
  return std::clamp(done_s_ / total_s_, 0.0, 1.0);
}

}  // namespace mlm::sim
