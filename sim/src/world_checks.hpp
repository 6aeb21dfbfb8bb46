// Internal: the geometric checks of a world file, kept apart from the key parsing in world.cpp.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <string>

namespace mlm::sim::detail {

/// Distance [m] that a robot's start and route keep from every wall, box and pillar.
constexpr double kRobotClearanceM = 0.25;
/// How far [m] a ramp end may lie outside its level's outline.
constexpr double kRampEndToleranceM = 0.05;
/// Steepest ramp accepted [deg].
constexpr double kMaxRampSlopeDeg = 20.0;

/// A number with up to 4 significant digits, for messages.
std::string formatNumber(double value);
/// "(x, y)" for messages.
std::string formatPoint(const Vector2& point);

/// Whether `point` lies inside the polygon or within `tolerance_m` of its boundary.
bool insideOrNear(const Vector2& point, const std::vector<Vector2>& polygon, double tolerance_m);

/// Fails on `key` of `reader` when the outline has fewer than 3 points, repeats a point,
/// crosses itself or has no area.
void checkOutline(const ConfigReader& reader, const std::string& key,
                  const std::vector<Vector2>& outline);

/// Fails on `reader` (a ramp entry) when the ramp is flat in length, too steep, or its ends lie
/// off their levels. Both levels must exist.
void checkRampGeometry(const ConfigReader& reader, const RampSpec& ramp, const World& world);

/// Fails on `reader` (a robot entry) when the start is not over a floor or ramp of its level,
/// lies inside another level's slab (within 0.3 m above its floor), or the start, a waypoint or
/// a route leg comes closer than kRobotClearanceM to a wall, box or pillar (a command-driven
/// robot has no route to check).
void checkRobotPlacement(const ConfigReader& reader, const RobotSpec& robot, const World& world);

}  // namespace mlm::sim::detail
