#include "multilevel_mapping/follower/frontiers.hpp"

#include <cstdint>
#include <limits>

namespace mlm::follower {

std::vector<Frontier> findFrontiers(const CostMap& cost_map, const CostField& field,
                                    const FrontierConfig& config) {
  const int cells = cost_map.width() * cost_map.height();
  if (field.cost_m.size() != static_cast<std::size_t>(cells)) return {};  // start outside the grid
  std::vector<std::uint8_t> frontier(static_cast<std::size_t>(cells), 0);
  for (int i = 0; i < cells; ++i) frontier[i] = isFrontierCell(cost_map, cost_map.cellOf(i));

  const double resolution = cost_map.grid().resolution();
  std::vector<Frontier> result;
  std::vector<int> stack;
  std::vector<int> members;
  for (int seed = 0; seed < cells; ++seed) {
    if (!frontier[seed]) continue;
    // Flood fill of the 8-connected cluster; a cell is cleared once it joins one.
    members.clear();
    stack.assign(1, seed);
    frontier[seed] = 0;
    while (!stack.empty()) {
      const int current = stack.back();
      stack.pop_back();
      members.push_back(current);
      const CellIndex cell = cost_map.cellOf(current);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const CellIndex next = cell + CellIndex(dx, dy);
          if (!cost_map.contains(next) || !frontier[cost_map.index(next)]) continue;
          frontier[cost_map.index(next)] = 0;
          stack.push_back(cost_map.index(next));
        }
      }
    }
    const double length = static_cast<double>(members.size()) * resolution;
    if (length < config.min_length_m - 1e-9) continue;

    Frontier cluster;
    cluster.size_cells = static_cast<int>(members.size());
    cluster.length_m = length;
    for (int i : members) cluster.centroid_in_map += cost_map.grid().cellCenter(cost_map.cellOf(i));
    cluster.centroid_in_map /= static_cast<double>(members.size());
    double best = std::numeric_limits<double>::infinity();
    for (int i : members) {
      const CellIndex cell = cost_map.cellOf(i);
      if (!cost_map.traversable(cell) || !(field.cost_m[i] < CostMap::kLethal)) continue;
      const Vector2 center = cost_map.grid().cellCenter(cell);
      const double distance = (center - cluster.centroid_in_map).squaredNorm();
      if (distance >= best) continue;
      best = distance;
      cluster.goal_cell = cell;
      cluster.goal_in_map = center;
      cluster.path_cost_m = field.cost_m[i];
    }
    if (best < std::numeric_limits<double>::infinity()) result.push_back(cluster);
  }
  return result;
}

std::optional<Frontier> chooseFrontier(const std::vector<Frontier>& frontiers,
                                       const std::vector<Vector2>& blacklist_in_map,
                                       const FrontierConfig& config) {
  const double radius_sq = config.blacklist_radius_m * config.blacklist_radius_m;
  std::optional<Frontier> best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Frontier& frontier : frontiers) {
    bool blacklisted = false;
    for (const Vector2& failed : blacklist_in_map) {
      blacklisted = blacklisted || (frontier.goal_in_map - failed).squaredNorm() <= radius_sq;
    }
    const double cost = frontier.path_cost_m - config.size_gain * frontier.length_m;
    if (blacklisted || cost >= best_cost) continue;
    best_cost = cost;
    best = frontier;
  }
  return best;
}

}  // namespace mlm::follower
