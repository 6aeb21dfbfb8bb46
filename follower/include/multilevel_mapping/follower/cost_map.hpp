// Traversability of one level for planning: occupied cells inflated by the robot radius are
// lethal, unknown cells are blocked unless allowed, and a soft cost near obstacles keeps paths
// clear of walls. ROS-free.
#pragma once

#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <limits>
#include <vector>

namespace mlm::follower {

/// Distances are between cell centres: a cell is lethal when its centre lies within
/// `robot_radius_m` of an occupied cell's centre.
struct CostMapConfig {
  double robot_radius_m = 0.25;      ///< inflation radius: lethal within this of an obstacle [m]
  double clearance_m = 0.3;          ///< beyond the radius the soft cost falls to 0 over this [m]
  double clearance_weight = 2.0;     ///< soft cost at the radius: steps cost (1 + this) x length
  bool unknown_traversable = false;  ///< plan through unknown cells (they are not inflated)
  double occupied_thresh = 0.65;     ///< OccupancyGrid::state thresholds (map_server's)
  double free_thresh = 0.196;        ///< free below this probability, occupied above the other
};

/// The cost of driving over each cell of a grid, in the grid's frame (its origin, yaw included,
/// is T_map_grid). Keeps a copy of the grid, so it stays valid when the grid changes.
class CostMap {
 public:
  /// An empty map (no cells). Throws std::invalid_argument on a negative radius, clearance or
  /// weight.
  explicit CostMap(const CostMapConfig& config);
  /// The map of `grid`; throws as above.
  CostMap(const OccupancyGrid& grid, const CostMapConfig& config);
  /// Recomputes every cell from `grid`, reusing the buffers (what a per-step caller wants).
  void update(const OccupancyGrid& grid);

  const OccupancyGrid& grid() const { return grid_; }
  const CostMapConfig& config() const { return config_; }
  int width() const { return grid_.width(); }
  int height() const { return grid_.height(); }
  bool contains(const CellIndex& cell) const { return grid_.contains(cell); }
  /// Row-major index of a cell inside the grid.
  int index(const CellIndex& cell) const { return cell.y() * grid_.width() + cell.x(); }
  CellIndex cellOf(int index) const { return CellIndex(index % width(), index / width()); }

  /// State of the cell by the configured thresholds (computed once per cell).
  CellState state(const CellIndex& cell) const { return states_[index(cell)]; }
  /// Step cost multiplier >= 1; +inf where the robot may not drive (lethal or blocked).
  float cost(int index) const { return costs_[index]; }
  float cost(const CellIndex& cell) const { return costs_[index(cell)]; }
  bool traversable(const CellIndex& cell) const { return costs_[index(cell)] < kLethal; }
  /// Occupied, or unknown while unknown cells are not traversable: never entered, not even
  /// when escaping from a lethal start.
  bool hardBlocked(int index) const;
  bool hardBlocked(const CellIndex& cell) const { return hardBlocked(index(cell)); }
  /// Distance from the cell's centre to the nearest occupied cell's centre [m]; +inf when the
  /// grid has no occupied cell.
  float obstacleDistance(int index) const { return distances_m_[index]; }
  float obstacleDistance(const CellIndex& cell) const { return distances_m_[index(cell)]; }
  /// The highest finite multiplier (at the robot radius); the cost of escape steps.
  float maxSoftCost() const { return 1.0f + static_cast<float>(config_.clearance_weight); }

  static constexpr float kLethal = std::numeric_limits<float>::infinity();

 private:
  OccupancyGrid grid_;
  CostMapConfig config_;
  std::vector<CellState> states_;
  std::vector<float> distances_m_;
  std::vector<float> costs_;
  std::vector<int> squared_cells_;  // scratch: squared distances [cells^2]
};

/// Whether a cell is a frontier: free, with an unknown cell among its 4 neighbours (cells
/// outside the grid do not count as unknown).
bool isFrontierCell(const CostMap& cost_map, const CellIndex& cell);

}  // namespace mlm::follower
