// Where the levels of a building are and how ramps join them, for the level-aware localizer.
// ROS-free. All points are in the frame `map` (the world frame of the sim), metres.
#pragma once

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mlm::base_station {

/// One floor slab: a level id, its floor height and the outline of the slab.
struct LevelOutline {
  LevelId id = 0;                ///< level id, unique within a layout
  double height_m = 0.0;         ///< floor height in `map` [m]
  /// Simple polygon in `map` [m], CW or CCW, >= 3 points; empty: the level has no known bounds
  /// (a layout from a robot's 2.5D map, whose floors are only as large as seen so far).
  std::vector<Vector2> outline;
};

/// A straight ramp: a rectangle from the centre of its foot edge to the centre of its top edge.
struct Ramp {
  LevelId from_level = 0;          ///< level at the foot edge (`start`)
  LevelId to_level = 1;            ///< level at the top edge (`end`)
  Vector2 start = Vector2::Zero();  ///< centre of the foot edge in `map` [m]
  Vector2 end = Vector2::Zero();    ///< centre of the top edge in `map` [m]
  double width_m = 1.0;            ///< across the ramp [m]

  double length_m() const { return (end - start).norm(); }
};

/// A point in a ramp's own frame: `along_m` from the foot edge towards the top edge (0 at the
/// foot, length_m() at the top), `across_m` from the axis (positive to the left of start->end).
struct RampCoordinates {
  double along_m = 0.0;   ///< [m]
  double across_m = 0.0;  ///< [m]
};

/// The levels and ramps of one building.
struct LevelLayout {
  std::vector<LevelOutline> levels;
  std::vector<Ramp> ramps;

  /// The level with this id; nullptr when there is none.
  const LevelOutline* find(LevelId id) const;
};

/// Reads the `levels` (id, height_m, outline) and `ramps` (from_level, to_level, start, end,
/// width_m) sections of a world file (sim/worlds/README.md); every other key of the file, and
/// the other keys of levels and ramps (material, thickness_m, name), are ignored. `ramps` may
/// be absent. Throws InputError "<file>: levels[i]: <key>: <problem>" when the file cannot be
/// read, a key is missing or malformed, ids repeat, an outline has < 3 points, a ramp names a
/// level that does not exist or joins a level to itself, has width_m <= 0 or start == end.
LevelLayout loadLevelLayout(const std::string& yaml_path);

/// A ramp as a robot's 2.5D map reports it (leader ~surface_ramps), in that robot's map frame.
struct MappedRamp {
  Vector3 start = Vector3::Zero();  ///< centre of the foot edge; z: the lower floor's height [m]
  Vector3 end = Vector3::Zero();    ///< centre of the top edge; z: the upper floor's height [m]
  double width_m = 0.0;             ///< [m]
};

/// The layout that a robot's mapped ramps give, in `map`: each ramp moved by `T_map_robotmap`,
/// its foot on level `level_at(z of start in map)` and its top on `level_at(z of end in map)`
/// (the caller's level ids: the base station's, those of the merged grids). The layout's levels
/// are the ones the ramps join, with the first height seen and no outline. A ramp that is not
/// finite, has width_m <= 0 or start == end in x-y, or whose ends fall on one level is left out
/// and described in `problems` (when given) as "ramp <i>: <problem>".
LevelLayout layoutFromMappedRamps(const std::vector<MappedRamp>& ramps,
                                  const Pose3& T_map_robotmap,
                                  const std::function<LevelId(double)>& level_at,
                                  std::vector<std::string>* problems = nullptr);

/// Whether `point` may lie on `level`: inside its outline, or anywhere for a level with no
/// outline or not in the layout.
bool withinOutline(const LevelLayout& layout, LevelId level, const Vector2& point);

/// The level whose floor height is nearest `z_m` [m]; nullopt for a layout without levels.
std::optional<LevelId> nearestLevel(const LevelLayout& layout, double z_m);

/// Whether `point` lies inside the simple polygon (even-odd rule; points on an edge may go
/// either way).
bool pointInPolygon(const std::vector<Vector2>& polygon, const Vector2& point);

/// `point` in the ramp's frame.
RampCoordinates rampCoordinates(const Ramp& ramp, const Vector2& point);

/// Whether `point` lies inside the ramp's rectangle (edges included).
bool insideRamp(const Ramp& ramp, const Vector2& point);

/// How a motion from inside a ramp's rectangle to outside it leaves the rectangle.
enum class RampExit : std::int8_t {
  kFoot,  ///< through the foot edge: back on `from_level`
  kTop,   ///< through the top edge: on `to_level`
  kSide,  ///< through a side: off the ramp, physically impossible
};

/// The edge that the segment from `inside` (in the rectangle) to `outside` (not in it) crosses
/// first.
RampExit rampExit(const Ramp& ramp, const Vector2& inside, const Vector2& outside);

/// Like rampExit, for entering: the edge that the segment from `outside` to `inside` crosses
/// last, i.e. the edge it enters through.
RampExit rampEntry(const Ramp& ramp, const Vector2& outside, const Vector2& inside);

}  // namespace mlm::base_station
