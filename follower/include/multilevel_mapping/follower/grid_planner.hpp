// Cheapest paths on a cost map, 8-connected: A* from a start to a goal, and Dijkstra from a
// start to every cell (the cost field that frontier selection reads). Paths are in the map
// frame (the frame of the grid's origin) and shortened by line-of-sight shortcuts. ROS-free.
#pragma once

#include "multilevel_mapping/follower/cost_map.hpp"

#include <optional>
#include <vector>

namespace mlm::follower {

struct PlannerConfig {
  /// A lethal start (the robot next to a wall) may climb out of the inflation: steps into
  /// lethal, not blocked, cells that each lie farther from the obstacles than the last.
  bool escape_start = true;
  /// Straight segments replace runs of cells where the line of sight is traversable and no
  /// closer to obstacles than the run it replaces (by half a cell at most).
  bool shortcut = true;
};

/// A path in the map frame.
struct Path {
  std::vector<Vector2> points_in_map;  ///< start first, goal last; at least two when planned
  double lengthM() const;              ///< sum of the segment lengths [m]
};

/// Whether planning found a path, and why not.
enum class PlanStatus {
  kOk,
  kStartOutsideGrid,
  kGoalOutsideGrid,
  kStartLethal,  ///< the start is lethal, and escaping is off or leads to no traversable cell
  kGoalLethal,   ///< the goal cell is lethal or blocked
  kUnreachable,  ///< no path through traversable cells
};
const char* toString(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kUnreachable;
  std::optional<Path> path;  ///< set exactly when status is kOk
};

/// A* with the octile heuristic; a step costs its length times the multiplier of the cell it
/// enters, and a diagonal step may not cut the corner of a blocked cell. The path runs from
/// `start_in_map` to `goal_in_map` exactly (both points in the map frame).
PlanResult planPath(const CostMap& cost_map, const Vector2& start_in_map,
                    const Vector2& goal_in_map, const PlannerConfig& config);

/// Cheapest paths from one start to every cell (Dijkstra on the same steps as planPath).
struct CostField {
  PlanStatus status = PlanStatus::kUnreachable;  ///< kOk, kStartOutsideGrid or kStartLethal
  Vector2 start_in_map = Vector2::Zero();
  std::vector<float> cost_m;  ///< per cell: length x multipliers of the best path [m]; +inf: none
  std::vector<int> parent;    ///< per cell: index of the previous cell; -1: start or unreached
  int reached_cells = 0;      ///< traversable cells reached, the start excluded
};
CostField computeCostField(const CostMap& cost_map, const Vector2& start_in_map,
                           const PlannerConfig& config);

/// The path of `field` from its start to the centre of `goal`; nullopt when `goal` is
/// unreached. `cost_map` must be the one the field was computed on.
std::optional<Path> pathFromField(const CostMap& cost_map, const CostField& field,
                                  const CellIndex& goal, const PlannerConfig& config);

}  // namespace mlm::follower
