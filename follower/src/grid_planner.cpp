#include "multilevel_mapping/follower/grid_planner.hpp"

#include "path_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <queue>

namespace mlm::follower {
namespace {

constexpr float kInf = CostMap::kLethal;
using detail::kNoParent;
using detail::tracePath;
constexpr int kNoGoal = -1;
// Scaling h by a hair breaks the ties between the many equal-f cells of open space in favour of
// those nearer the goal; it overestimates by 0.01 % at most.
constexpr float kTieBreak = 1.0001f;

struct Step {
  int dx;
  int dy;
  float length_cells;
};
constexpr float kDiagonal = static_cast<float>(M_SQRT2);
constexpr Step kSteps[8] = {{1, 0, 1.0f},       {-1, 0, 1.0f},       {0, 1, 1.0f},
                            {0, -1, 1.0f},      {1, 1, kDiagonal},   {1, -1, kDiagonal},
                            {-1, 1, kDiagonal}, {-1, -1, kDiagonal}};

struct OpenNode {
  float f;
  int index;
  bool operator>(const OpenNode& other) const { return f > other.f; }
};

// Multiplier of a step from cell `from` into cell `to`; kInf when not allowed. Lethal cells are
// entered only while escaping: from a lethal cell into one farther from the obstacles.
float stepMultiplier(const CostMap& map, int from, int to, bool escape) {
  const float cost = map.cost(to);
  if (cost < kInf) return cost;
  if (!escape || map.cost(from) < kInf || map.hardBlocked(to)) return kInf;
  return map.obstacleDistance(to) > map.obstacleDistance(from) ? map.maxSoftCost() : kInf;
}

float octileM(const CellIndex& a, const CellIndex& b, double resolution_m) {
  const int dx = std::abs(a.x() - b.x());
  const int dy = std::abs(a.y() - b.y());
  const float cells = static_cast<float>(std::max(dx, dy)) +
                      (kDiagonal - 1.0f) * static_cast<float>(std::min(dx, dy));
  return cells * static_cast<float>(resolution_m);
}

// A* towards `goal`, or Dijkstra over every cell with kNoGoal. Returns the traversable cells
// closed, the start excluded.
int search(const CostMap& map, int start, int goal, bool escape, std::vector<float>& g,
           std::vector<int>& parent) {
  const std::size_t cells = static_cast<std::size_t>(map.width()) * map.height();
  const double resolution = map.grid().resolution();
  const CellIndex goal_cell = goal == kNoGoal ? CellIndex(0, 0) : map.cellOf(goal);
  const auto heuristic = [&](const CellIndex& cell) {
    return goal == kNoGoal ? 0.0f : kTieBreak * octileM(cell, goal_cell, resolution);
  };
  g.assign(cells, kInf);
  parent.assign(cells, kNoParent);
  std::vector<std::uint8_t> closed(cells, 0);
  std::priority_queue<OpenNode, std::vector<OpenNode>, std::greater<>> open;
  g[start] = 0.0f;
  open.push({heuristic(map.cellOf(start)), start});
  int reached = 0;
  while (!open.empty()) {
    const int current = open.top().index;
    open.pop();
    if (closed[current]) continue;
    closed[current] = 1;
    if (current != start && map.cost(current) < kInf) ++reached;
    if (current == goal) break;
    const CellIndex cell = map.cellOf(current);
    for (const Step& step : kSteps) {
      const CellIndex next = cell + CellIndex(step.dx, step.dy);
      if (!map.contains(next)) continue;
      const int j = map.index(next);
      if (closed[j]) continue;
      const float multiplier = stepMultiplier(map, current, j, escape);
      if (multiplier >= kInf) continue;
      if (step.dx != 0 && step.dy != 0 &&
          (map.hardBlocked(CellIndex(next.x(), cell.y())) ||
           map.hardBlocked(CellIndex(cell.x(), next.y())))) {
        continue;
      }
      const float g_next =
          g[current] + step.length_cells * static_cast<float>(resolution) * multiplier;
      if (g_next >= g[j]) continue;
      g[j] = g_next;
      parent[j] = current;
      open.push({g_next + heuristic(next), j});
    }
  }
  return reached;
}

}  // namespace

double Path::lengthM() const {
  double length = 0.0;
  for (std::size_t i = 1; i < points_in_map.size(); ++i) {
    length += (points_in_map[i] - points_in_map[i - 1]).norm();
  }
  return length;
}

const char* toString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kStartOutsideGrid: return "start outside the grid";
    case PlanStatus::kGoalOutsideGrid: return "goal outside the grid";
    case PlanStatus::kStartLethal: return "start lethal (robot in an obstacle's inflation)";
    case PlanStatus::kGoalLethal: return "goal lethal or blocked";
    case PlanStatus::kUnreachable: return "goal unreachable";
  }
  return "unknown";
}

PlanResult planPath(const CostMap& cost_map, const Vector2& start_in_map,
                    const Vector2& goal_in_map, const PlannerConfig& config) {
  const std::optional<CellIndex> start = cost_map.grid().cellAt(start_in_map);
  if (!start) return {PlanStatus::kStartOutsideGrid, std::nullopt};
  const std::optional<CellIndex> goal = cost_map.grid().cellAt(goal_in_map);
  if (!goal) return {PlanStatus::kGoalOutsideGrid, std::nullopt};
  const bool start_lethal = !cost_map.traversable(*start);
  if (start_lethal && !config.escape_start) return {PlanStatus::kStartLethal, std::nullopt};
  if ((*goal != *start).any() && !cost_map.traversable(*goal)) {
    return {PlanStatus::kGoalLethal, std::nullopt};
  }
  std::vector<float> g;
  std::vector<int> parent;
  const int goal_index = cost_map.index(*goal);
  const int reached =
      search(cost_map, cost_map.index(*start), goal_index, config.escape_start, g, parent);
  if (g[goal_index] >= kInf) {
    return {start_lethal && reached == 0 ? PlanStatus::kStartLethal : PlanStatus::kUnreachable,
            std::nullopt};
  }
  return {PlanStatus::kOk,
          tracePath(cost_map, g, parent, goal_index, start_in_map, goal_in_map, config.shortcut)};
}

CostField computeCostField(const CostMap& cost_map, const Vector2& start_in_map,
                           const PlannerConfig& config) {
  CostField field;
  field.start_in_map = start_in_map;
  const std::optional<CellIndex> start = cost_map.grid().cellAt(start_in_map);
  if (!start) {
    field.status = PlanStatus::kStartOutsideGrid;
    return field;
  }
  const bool start_lethal = !cost_map.traversable(*start);
  if (start_lethal && !config.escape_start) {
    field.status = PlanStatus::kStartLethal;
    return field;
  }
  field.reached_cells = search(cost_map, cost_map.index(*start), kNoGoal, config.escape_start,
                               field.cost_m, field.parent);
  field.status =
      start_lethal && field.reached_cells == 0 ? PlanStatus::kStartLethal : PlanStatus::kOk;
  return field;
}

std::optional<Path> pathFromField(const CostMap& cost_map, const CostField& field,
                                  const CellIndex& goal, const PlannerConfig& config) {
  if (field.status != PlanStatus::kOk || !cost_map.contains(goal)) return std::nullopt;
  const int goal_index = cost_map.index(goal);
  if (field.cost_m[goal_index] >= kInf) return std::nullopt;
  return tracePath(cost_map, field.cost_m, field.parent, goal_index, field.start_in_map,
                   cost_map.grid().cellCenter(goal), config.shortcut);
}

}  // namespace mlm::follower
