// A 2D occupancy grid of one level with log-odds cells. ROS-free.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <optional>
#include <vector>

namespace mlm {

/// Inverse sensor model and clamping of a log-odds grid (the defaults are those of OctoMap).
struct LogOddsModel {
  float hit = 0.85f;        ///< log-odds added to a cell where a beam ends (p = 0.7)
  float miss = -0.41f;      ///< log-odds added to a cell that a beam crosses (p = 0.4)
  float clamp_min = -2.0f;  ///< lower clamp (p = 0.12)
  float clamp_max = 3.5f;   ///< upper clamp (p = 0.97)
};

/// What a cell is, read through the map_server thresholds.
enum class CellState : std::int8_t { kUnknown = -1, kFree = 0, kOccupied = 100 };

/// Log-odds <-> probability.
inline float logOddsFromProbability(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }
inline double probabilityFromLogOdds(float l) { return 1.0 / (1.0 + std::exp(-static_cast<double>(l))); }

/// Occupancy grid of one level. Cell (col, row) covers the square whose lower-left corner lies at
/// (col, row) * resolution in the grid frame; the grid frame sits at `T_frame_grid` in the frame
/// the grid is published in (its "origin", yaw included, as in map_server). Log-odds 0 is unknown.
class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  /// Throws std::invalid_argument on a non-positive resolution or a negative size.
  OccupancyGrid(double resolution_m, int width, int height, const Pose2& T_frame_grid,
                LevelId level = 0, double level_height_m = 0.0);

  double resolution() const { return resolution_m_; }  ///< [m] per cell
  int width() const { return width_; }                 ///< columns
  int height() const { return height_; }               ///< rows
  const Pose2& origin() const { return T_frame_grid_; }
  void setOrigin(const Pose2& T_frame_grid) { T_frame_grid_ = T_frame_grid; }
  LevelId level() const { return level_; }
  void setLevel(LevelId level) { level_ = level; }
  double levelHeight() const { return level_height_m_; }  ///< nominal floor height [m]
  void setLevelHeight(double height_m) { level_height_m_ = height_m; }

  bool contains(const CellIndex& cell) const {
    return cell.x() >= 0 && cell.y() >= 0 && cell.x() < width_ && cell.y() < height_;
  }
  /// The cell under a point given in the grid's frame, even outside the grid.
  CellIndex cellAtUnchecked(const Vector2& point_in_frame) const;
  /// The cell under a point given in the grid's frame; nullopt outside the grid.
  std::optional<CellIndex> cellAt(const Vector2& point_in_frame) const;
  /// Centre of a cell in the grid's frame.
  Vector2 cellCenter(const CellIndex& cell) const;

  float logOdds(const CellIndex& cell) const { return cells_[index(cell)]; }
  void setLogOdds(const CellIndex& cell, float value) { cells_[index(cell)] = value; }
  double probability(const CellIndex& cell) const { return probabilityFromLogOdds(logOdds(cell)); }
  /// Cell state by the map_server rule: occupied above `occupied_thresh`, free below
  /// `free_thresh`, unknown in between and where never observed (log-odds exactly 0).
  CellState state(const CellIndex& cell, double occupied_thresh = 0.65,
                  double free_thresh = 0.196) const;
  /// Row-major cells, row 0 first.
  const std::vector<float>& cells() const { return cells_; }
  std::vector<float>& cells() { return cells_; }

  /// Integrates one beam from `sensor_in_frame` to `end_in_frame` (both in the grid's frame):
  /// the cells it crosses get `model.miss`, the end cell gets `model.hit` when `end_is_hit`.
  /// Parts of the beam outside the grid are ignored.
  void insertBeam(const Vector2& sensor_in_frame, const Vector2& end_in_frame, bool end_is_hit,
                  const LogOddsModel& model);

  /// Grows the grid by whole cells (the origin yaw is kept) so that the axis-aligned box
  /// [min, max] of the grid's own (rotated) frame lies inside, plus `margin_cells` on each side.
  /// Growth is rounded up to `chunk_cells` so that a moving robot does not reallocate per scan.
  void growToInclude(const Vector2& min_in_grid, const Vector2& max_in_grid, int margin_cells,
                     int chunk_cells = 64);

 private:
  std::size_t index(const CellIndex& cell) const {
    return static_cast<std::size_t>(cell.y()) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(cell.x());
  }

  double resolution_m_ = 0.05;
  int width_ = 0;
  int height_ = 0;
  Pose2 T_frame_grid_ = Pose2::Identity();
  LevelId level_ = 0;
  double level_height_m_ = 0.0;
  std::vector<float> cells_;
};

}  // namespace mlm
