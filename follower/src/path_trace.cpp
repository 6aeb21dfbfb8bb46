#include "path_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mlm::follower::detail {
namespace {

constexpr float kInf = CostMap::kLethal;

// Cost of the straight segment between the centres of cells a and b in the model of the search
// (length times the multiplier of the cells entered, averaged over them); kInf when a cell on it
// is not traversable. Walks the cells the segment crosses, where it passes exactly through a
// corner both cells beside it must be traversable too.
float segmentCost(const CostMap& map, const CellIndex& a, const CellIndex& b) {
  const int nx = std::abs(b.x() - a.x());
  const int ny = std::abs(b.y() - a.y());
  const int sx = b.x() > a.x() ? 1 : -1;
  const int sy = b.y() > a.y() ? 1 : -1;
  CellIndex cell = a;
  float sum = 0.0f;
  int entered = 0;
  for (int ix = 0, iy = 0; ix < nx || iy < ny; ++entered) {
    const long decision = static_cast<long>(1 + 2 * ix) * ny - static_cast<long>(1 + 2 * iy) * nx;
    if (decision == 0) {
      if (!map.traversable(CellIndex(cell.x() + sx, cell.y())) ||
          !map.traversable(CellIndex(cell.x(), cell.y() + sy))) {
        return kInf;
      }
      cell += CellIndex(sx, sy);
      ++ix;
      ++iy;
    } else if (decision < 0) {
      cell.x() += sx;
      ++ix;
    } else {
      cell.y() += sy;
      ++iy;
    }
    if (!map.traversable(cell)) return kInf;
    sum += map.cost(cell);
  }
  if (entered == 0) return 0.0f;
  const float length_m = static_cast<float>(std::hypot(nx, ny) * map.grid().resolution());
  return length_m * sum / static_cast<float>(entered);
}

// Cells kept after shortcutting: the escape part (lethal cells at the start) as planned, then
// from each kept cell the farthest later cell that a straight segment reaches at no more than
// the cost of the cells it replaces (`g`: the search's costs), so shortcuts never cut closer to
// the walls than the soft cost allows.
std::vector<int> shortcut(const CostMap& map, const std::vector<int>& cells,
                          const std::vector<float>& g) {
  std::vector<int> kept;
  std::size_t anchor = 0;
  while (anchor + 1 < cells.size() && map.cost(cells[anchor]) >= kInf) {
    kept.push_back(cells[anchor++]);
  }
  kept.push_back(cells[anchor]);
  while (anchor + 1 < cells.size()) {
    std::size_t best = anchor + 1;
    const CellIndex from = map.cellOf(cells[anchor]);
    for (std::size_t j = anchor + 2; j < cells.size(); ++j) {
      const float replaced = g[cells[j]] - g[cells[anchor]];
      if (segmentCost(map, from, map.cellOf(cells[j])) > replaced * 1.0001f + 1e-6f) break;
      best = j;
    }
    kept.push_back(cells[best]);
    anchor = best;
  }
  return kept;
}

}  // namespace

Path tracePath(const CostMap& map, const std::vector<float>& g, const std::vector<int>& parent,
               int goal, const Vector2& start_in_map, const Vector2& goal_in_map, bool shorten) {
  std::vector<int> cells;
  for (int i = goal; i != kNoParent; i = parent[i]) cells.push_back(i);
  std::reverse(cells.begin(), cells.end());
  if (shorten) cells = shortcut(map, cells, g);
  Path path;
  path.points_in_map.push_back(start_in_map);
  if (cells.size() > 1) {
    for (int i : cells) {
      const Vector2 center = map.grid().cellCenter(map.cellOf(i));
      if ((center - path.points_in_map.back()).norm() > 1e-9) path.points_in_map.push_back(center);
    }
  }
  if ((goal_in_map - path.points_in_map.back()).norm() > 1e-9 || path.points_in_map.size() == 1) {
    path.points_in_map.push_back(goal_in_map);
  }
  return path;
}

}  // namespace mlm::follower::detail
