#include "world_checks.hpp"

#include "multilevel_mapping/sim/geometry2d.hpp"

#include <cmath>
#include <optional>
#include <sstream>

namespace mlm::sim::detail {
namespace {

std::array<Vector2, 4> rampFootprint(const RampSpec& ramp) {
  const Vector2 along = ramp.end - ramp.start;
  return rectangleCorners(0.5 * (ramp.start + ramp.end), Vector2(along.norm(), ramp.width_m),
                          std::atan2(along.y(), along.x()));
}

struct Obstacle {
  std::string name;   ///< e.g. "walls[2]"
  double distance_m;  ///< 0 when crossed
  std::string describe() const { return name + " (" + formatNumber(distance_m) + " m)"; }
};

// The first wall, box or pillar closer than kRobotClearanceM to a point (or to a leg when `to` differs
// from `from`).
std::optional<Obstacle> tooClose(const Vector2& from, const Vector2& to, const World& world) {
  for (std::size_t w = 0; w < world.walls.size(); ++w) {
    const WallSpec& wall = world.walls[w];
    for (std::size_t k = 0; k + 1 < wall.points.size(); ++k) {
      const double distance =
          segmentDistance(from, to, wall.points[k], wall.points[k + 1]) - 0.5 * wall.thickness_m;
      if (distance < kRobotClearanceM) {
        return Obstacle{"walls[" + std::to_string(w) + "]", std::max(distance, 0.0)};
      }
    }
  }
  for (std::size_t b = 0; b < world.boxes.size(); ++b) {
    const BoxSpec& box = world.boxes[b];
    const auto corners = rectangleCorners(box.center, box.size.head<2>(), box.yaw_rad);
    const double distance = segmentDistanceToRectangle(from, to, corners);
    if (distance < kRobotClearanceM) {
      return Obstacle{"boxes[" + std::to_string(b) + "]", distance};
    }
  }
  for (std::size_t p = 0; p < world.pillars.size(); ++p) {
    const PillarSpec& pillar = world.pillars[p];
    // The corner circle holds the prism, so this errs on the safe side.
    const double distance = distanceToSegment(pillar.center, from, to) - pillar.radius_m;
    if (distance < kRobotClearanceM) {
      return Obstacle{"pillars[" + std::to_string(p) + "]", std::max(distance, 0.0)};
    }
  }
  return std::nullopt;
}

}  // namespace

std::string formatNumber(double value) {
  std::ostringstream out;
  out.precision(4);
  out << value;
  return out.str();
}

std::string formatPoint(const Vector2& point) {
  return "(" + formatNumber(point.x()) + ", " + formatNumber(point.y()) + ")";
}

bool insideOrNear(const Vector2& point, const std::vector<Vector2>& polygon, double tolerance_m) {
  return pointInPolygon(point, polygon) || distanceToOutline(point, polygon) <= tolerance_m;
}

void checkOutline(const ConfigReader& reader, const std::string& key,
                  const std::vector<Vector2>& outline) {
  if (outline.size() < 3) {
    reader.fail(key, "needs at least 3 points, got " + std::to_string(outline.size()));
  }
  if (const auto crossing = findSelfIntersection(outline)) {
    const auto [i, j] = *crossing;
    if (i == j) {
      reader.fail(key, "point " + std::to_string((i + 1) % outline.size()) + " repeats point " +
                           std::to_string(i));
    }
    reader.fail(key, "self-intersecting: edges " + std::to_string(i) + " and " +
                         std::to_string(j) + " cross");
  }
  if (std::abs(signedArea(outline)) < 1e-9) reader.fail(key, "has no area");
}

void checkRampGeometry(const ConfigReader& reader, const RampSpec& ramp, const World& world) {
  const LevelSpec& from = *world.findLevel(ramp.from_level);
  const LevelSpec& to = *world.findLevel(ramp.to_level);
  if ((ramp.end - ramp.start).norm() < 1e-9) reader.fail("end", "equals start (zero length)");
  const double slope_deg = ramp.slopeRad(from.height_m, to.height_m) * 180.0 / M_PI;
  if (slope_deg > kMaxRampSlopeDeg) {
    reader.fail("end", "slope " + formatNumber(slope_deg) + " deg exceeds " +
                           formatNumber(kMaxRampSlopeDeg) + " deg");
  }
  if (!insideOrNear(ramp.start, from.outline, kRampEndToleranceM)) {
    reader.fail("start", formatPoint(ramp.start) + " is not on level " + std::to_string(from.id) +
                             " (outside its outline)");
  }
  if (!insideOrNear(ramp.end, to.outline, kRampEndToleranceM)) {
    reader.fail("end", formatPoint(ramp.end) + " is not on level " + std::to_string(to.id) +
                           " (outside its outline)");
  }
}

void checkRobotPlacement(const ConfigReader& reader, const RobotSpec& robot, const World& world) {
  const LevelSpec& level = *world.findLevel(robot.start_level);
  bool over_ground = insideOrNear(robot.start_xy, level.outline, 0.0);
  for (const RampSpec& ramp : world.ramps) {
    if (ramp.from_level != level.id && ramp.to_level != level.id) continue;
    const auto corners = rampFootprint(ramp);
    over_ground = over_ground || distanceToRectangle(robot.start_xy, corners) == 0.0;
  }
  if (!over_ground) {
    reader.fail("start", formatPoint(robot.start_xy) + " is not over a floor or ramp of level " +
                             std::to_string(level.id));
  }
  // The robot's body (up to kBodyHeightM above its floor) must not stand inside another slab.
  constexpr double kBodyHeightM = 0.3;
  for (const LevelSpec& other : world.levels) {
    const bool overlaps = other.height_m - other.thickness_m < level.height_m + kBodyHeightM &&
                          other.height_m > level.height_m;
    if (other.id != level.id && overlaps && insideOrNear(robot.start_xy, other.outline, 0.0)) {
      reader.fail("start", formatPoint(robot.start_xy) + " lies inside the slab of level " +
                               std::to_string(other.id));
    }
  }
  if (const auto obstacle = tooClose(robot.start_xy, robot.start_xy, world)) {
    reader.fail("start", formatPoint(robot.start_xy) + " is within " +
                             formatNumber(kRobotClearanceM) + " m of " + obstacle->describe());
  }
  for (std::size_t k = 0; k < robot.route.size(); ++k) {
    const Vector2& waypoint = robot.route[k];
    if (const auto obstacle = tooClose(waypoint, waypoint, world)) {
      reader.fail("route", "waypoint " + std::to_string(k) + " " + formatPoint(waypoint) +
                               " is within " + formatNumber(kRobotClearanceM) + " m of " +
                               obstacle->describe());
    }
    const Vector2& previous = k == 0 ? robot.start_xy : robot.route[k - 1];
    if (const auto obstacle = tooClose(previous, waypoint, world)) {
      const std::string how = obstacle->distance_m == 0.0
                                  ? " crosses " + obstacle->name
                                  : " passes within " + formatNumber(kRobotClearanceM) +
                                        " m of " + obstacle->describe();
      reader.fail("route",
                  "the leg to waypoint " + std::to_string(k) + " " + formatPoint(waypoint) + how);
    }
  }
}

}  // namespace mlm::sim::detail
