#include "multilevel_mapping/base_station/grid_merger.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace mlm::base_station {

OccupancyGrid mergeGrids(const std::vector<PlacedGrid>& grids, double resolution_m,
                         const LogOddsModel& model, std::size_t max_cells) {
  // Bounding box of every source grid's corners in the map frame.
  Vector2 min_corner = Vector2::Constant(std::numeric_limits<double>::infinity());
  Vector2 max_corner = -min_corner;
  for (const PlacedGrid& placed : grids) {
    const OccupancyGrid& g = *placed.grid;
    if (g.width() == 0 || g.height() == 0) continue;
    const Pose2 T_map_grid = placed.T_map_frame * g.origin();
    const double w = g.width() * g.resolution();
    const double h = g.height() * g.resolution();
    for (const Vector2& corner : {Vector2(0, 0), Vector2(w, 0), Vector2(0, h), Vector2(w, h)}) {
      const Vector2 in_map = T_map_grid * corner;
      min_corner = min_corner.cwiseMin(in_map);
      max_corner = max_corner.cwiseMax(in_map);
    }
  }
  if (!std::isfinite(min_corner.x())) return OccupancyGrid(resolution_m, 0, 0, Pose2::Identity());

  // Snap the merged origin to the resolution so that repeated merges line up cell for cell.
  const Vector2 origin = (min_corner / resolution_m).array().floor().matrix() * resolution_m;
  const Eigen::Array2d extent_cells = ((max_corner - origin) / resolution_m).array().ceil().max(1.0);
  const double cells = extent_cells.x() * extent_cells.y();
  if (max_cells > 0 && cells > static_cast<double>(max_cells)) {
    throw InputError("the merged grid would be " + std::to_string(extent_cells.x() * resolution_m) +
                     " m x " + std::to_string(extent_cells.y() * resolution_m) + " m (" +
                     std::to_string(static_cast<long long>(cells)) + " cells), above the limit of " +
                     std::to_string(max_cells) + " cells: a grid lies far from the others");
  }
  const Eigen::Array2i size = extent_cells.cast<int>();
  OccupancyGrid merged(resolution_m, size.x(), size.y(), makePose2(origin.x(), origin.y(), 0.0));

  for (const PlacedGrid& placed : grids) {
    const OccupancyGrid& source = *placed.grid;
    if (source.width() == 0 || source.height() == 0) continue;
    // Source-grid coordinates of merged cell centres are affine in (col, row): step along them.
    const Pose2 T_grid_map = (placed.T_map_frame * source.origin()).inverse();
    const double inv_res = 1.0 / source.resolution();
    const Vector2 first = T_grid_map * merged.cellCenter(CellIndex(0, 0));
    const Vector2 step_col = T_grid_map.linear() * Vector2(resolution_m, 0.0);
    const Vector2 step_row = T_grid_map.linear() * Vector2(0.0, resolution_m);
    for (int row = 0; row < merged.height(); ++row) {
      Vector2 point = first + row * step_row;
      for (int col = 0; col < merged.width(); ++col, point += step_col) {
        const CellIndex cell(static_cast<int>(std::floor(point.x() * inv_res)),
                             static_cast<int>(std::floor(point.y() * inv_res)));
        if (!source.contains(cell)) continue;
        const float value = source.logOdds(cell);
        if (value == 0.0f) continue;
        const CellIndex target(col, row);
        merged.setLogOdds(target, std::clamp(merged.logOdds(target) + value, model.clamp_min,
                                             model.clamp_max));
      }
    }
  }
  return merged;
}

}  // namespace mlm::base_station
