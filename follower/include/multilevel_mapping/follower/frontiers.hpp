// Frontier-based exploration: free cells next to unknown ones, grouped into 8-connected
// clusters, each with a goal cell the robot can reach; and the choice of the next cluster to
// drive to. ROS-free.
#pragma once

#include "multilevel_mapping/follower/grid_planner.hpp"

#include <optional>
#include <vector>

namespace mlm::follower {

struct FrontierConfig {
  double min_length_m = 0.3;        ///< shorter clusters (cells x resolution) are dropped [m]
  double size_gain = 1.0;           ///< weight of the length in the cost, see chooseFrontier [m/m]
  double blacklist_radius_m = 0.5;  ///< a goal this close to a failed one is not chosen [m]
};

/// One cluster of frontier cells.
struct Frontier {
  int size_cells = 0;                         ///< frontier cells in the cluster
  double length_m = 0.0;                      ///< size_cells x resolution [m]
  Vector2 centroid_in_map = Vector2::Zero();  ///< mean of the cells' centres
  CellIndex goal_cell = CellIndex(0, 0);      ///< reachable, non-lethal cell nearest the centroid
  Vector2 goal_in_map = Vector2::Zero();      ///< centre of goal_cell
  double path_cost_m = 0.0;                   ///< the cost field's value at goal_cell [m]
};

/// The clusters of at least `min_length_m` with a goal cell that `field` reaches through
/// traversable cells, in the row-major order of their first cell. Clusters with no such cell
/// (all of them lethal or unreached) are dropped; none when the field has no costs.
std::vector<Frontier> findFrontiers(const CostMap& cost_map, const CostField& field,
                                    const FrontierConfig& config);

/// The frontier of least cost = path_cost_m - size_gain * length_m (near and long first; ties
/// to the earlier one) among those whose goal lies farther than blacklist_radius_m from every
/// blacklisted goal; nullopt when none is left.
std::optional<Frontier> chooseFrontier(const std::vector<Frontier>& frontiers,
                                       const std::vector<Vector2>& blacklist_in_map,
                                       const FrontierConfig& config);

}  // namespace mlm::follower
