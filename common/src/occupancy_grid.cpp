#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mlm {

OccupancyGrid::OccupancyGrid(double resolution_m, int width, int height,
                             const Pose2& T_frame_grid, LevelId level, double level_height_m)
    : resolution_m_(resolution_m),
      width_(width),
      height_(height),
      T_frame_grid_(T_frame_grid),
      level_(level),
      level_height_m_(level_height_m) {
  if (!(resolution_m > 0.0)) {
    throw std::invalid_argument("OccupancyGrid: resolution must be positive, got " +
                                std::to_string(resolution_m));
  }
  if (width < 0 || height < 0) {
    throw std::invalid_argument("OccupancyGrid: negative size " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
  cells_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
}

CellIndex OccupancyGrid::cellAtUnchecked(const Vector2& point_in_frame) const {
  const Vector2 point_in_grid = T_frame_grid_.inverse() * point_in_frame;
  return CellIndex(static_cast<int>(std::floor(point_in_grid.x() / resolution_m_)),
                   static_cast<int>(std::floor(point_in_grid.y() / resolution_m_)));
}

std::optional<CellIndex> OccupancyGrid::cellAt(const Vector2& point_in_frame) const {
  const CellIndex cell = cellAtUnchecked(point_in_frame);
  if (!contains(cell)) return std::nullopt;
  return cell;
}

Vector2 OccupancyGrid::cellCenter(const CellIndex& cell) const {
  return T_frame_grid_ * ((cell.cast<double>() + 0.5) * resolution_m_).matrix();
}

CellState OccupancyGrid::state(const CellIndex& cell, double occupied_thresh,
                               double free_thresh) const {
  const float value = logOdds(cell);
  if (value == 0.0f) return CellState::kUnknown;
  const double p = probabilityFromLogOdds(value);
  if (p > occupied_thresh) return CellState::kOccupied;
  if (p < free_thresh) return CellState::kFree;
  return CellState::kUnknown;
}

void OccupancyGrid::insertBeam(const Vector2& sensor_in_frame, const Vector2& end_in_frame,
                               bool end_is_hit, const LogOddsModel& model) {
  // Amanatides-Woo traversal in grid coordinates: visits every cell the segment crosses, which
  // Bresenham does not (it skips corner cells), so free space has no holes along diagonals.
  const Pose2 T_grid_frame = T_frame_grid_.inverse();
  const Vector2 start = (T_grid_frame * sensor_in_frame) / resolution_m_;
  const Vector2 end = (T_grid_frame * end_in_frame) / resolution_m_;
  CellIndex cell(static_cast<int>(std::floor(start.x())), static_cast<int>(std::floor(start.y())));
  const CellIndex end_cell(static_cast<int>(std::floor(end.x())),
                           static_cast<int>(std::floor(end.y())));
  const Vector2 delta = end - start;
  const int step_x = delta.x() > 0 ? 1 : -1;
  const int step_y = delta.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double t_delta_x = delta.x() != 0.0 ? std::abs(1.0 / delta.x()) : inf;
  const double t_delta_y = delta.y() != 0.0 ? std::abs(1.0 / delta.y()) : inf;
  double t_max_x = delta.x() != 0.0
                       ? ((step_x > 0 ? cell.x() + 1.0 - start.x() : start.x() - cell.x()) *
                          t_delta_x)
                       : inf;
  double t_max_y = delta.y() != 0.0
                       ? ((step_y > 0 ? cell.y() + 1.0 - start.y() : start.y() - cell.y()) *
                          t_delta_y)
                       : inf;
  const auto add = [&](const CellIndex& c, float value) {
    if (!contains(c)) return;
    float& l = cells_[index(c)];
    l = std::clamp(l + value, model.clamp_min, model.clamp_max);
  };
  // The number of steps is bounded by the Manhattan distance, also against rounding.
  const int max_steps = std::abs(end_cell.x() - cell.x()) + std::abs(end_cell.y() - cell.y());
  for (int i = 0; i < max_steps && (cell != end_cell).any(); ++i) {
    add(cell, model.miss);
    if (t_max_x < t_max_y) {
      t_max_x += t_delta_x;
      cell.x() += step_x;
    } else {
      t_max_y += t_delta_y;
      cell.y() += step_y;
    }
  }
  add(end_cell, end_is_hit ? model.hit : model.miss);
}

void OccupancyGrid::growToInclude(const Vector2& min_in_grid, const Vector2& max_in_grid,
                                  int margin_cells, int chunk_cells) {
  const auto floor_cell = [&](double v) { return static_cast<int>(std::floor(v / resolution_m_)); };
  const int need_min_x = floor_cell(min_in_grid.x()) - margin_cells;
  const int need_min_y = floor_cell(min_in_grid.y()) - margin_cells;
  const int need_max_x = floor_cell(max_in_grid.x()) + margin_cells;
  const int need_max_y = floor_cell(max_in_grid.y()) + margin_cells;
  const auto round_up = [&](int cells) {
    return cells <= 0 ? 0 : ((cells + chunk_cells - 1) / chunk_cells) * chunk_cells;
  };
  const int add_left = round_up(-need_min_x);
  const int add_bottom = round_up(-need_min_y);
  const int add_right = round_up(need_max_x - (width_ - 1));
  const int add_top = round_up(need_max_y - (height_ - 1));
  if (add_left == 0 && add_bottom == 0 && add_right == 0 && add_top == 0) return;

  const int new_width = width_ + add_left + add_right;
  const int new_height = height_ + add_bottom + add_top;
  std::vector<float> grown(static_cast<std::size_t>(new_width) * static_cast<std::size_t>(new_height),
                           0.0f);
  for (int row = 0; row < height_; ++row) {
    std::copy_n(cells_.begin() + static_cast<std::ptrdiff_t>(row) * width_, width_,
                grown.begin() + static_cast<std::ptrdiff_t>(row + add_bottom) * new_width + add_left);
  }
  cells_.swap(grown);
  // The old cell (0, 0) is now (add_left, add_bottom): move the origin back along the grid axes.
  T_frame_grid_ = T_frame_grid_ * Eigen::Translation2d(-add_left * resolution_m_,
                                                       -add_bottom * resolution_m_);
  width_ = new_width;
  height_ = new_height;
}

}  // namespace mlm
