// PNG figures of a run: a map with trajectories drawn on it, and the position error over time.
// ROS-free; OpenCV stays inside figures.cpp.
#pragma once

#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/trajectory.hpp"

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace mlm::base_station {

using Rgb = std::array<std::uint8_t, 3>;

/// One trajectory to draw on a map figure.
struct MapTrace {
  std::string label;                 ///< legend text
  const Trajectory* poses = nullptr;  ///< in the grid's frame (not owned)
  Rgb color{0, 0, 0};
  bool dashed = false;               ///< drawn as dots, for ground truth under an estimate
};

/// Writes `grid` as a PNG (white free, black occupied, grey unknown; north up, 1 pixel per cell
/// scaled so that the longer side has at least `min_side_px` pixels), with every trace's poses
/// whose height lies within `level_band_m` of the grid's level height, a legend and a 1 m scale
/// bar. A trace that leaves the level is broken there rather than joined across. Throws
/// InputError naming `path` when the grid is empty or the file cannot be written.
void writeMapFigure(const OccupancyGrid& grid, const std::vector<MapTrace>& traces,
                    double level_band_m, const std::string& path, int min_side_px = 800);

/// One curve of an error-over-time figure.
struct ErrorSeries {
  std::string label;                                  ///< legend text
  std::vector<std::pair<double, double>> t_error;     ///< (time [s], error [m]), time ascending
  Rgb color{0, 0, 0};
};

/// Writes a line plot of every series (x: time [s], y: error [m], axes with ticks and a
/// legend) as a PNG of `width_px` x `height_px`. Series without samples are left out; when none
/// has any, nothing is written and false is returned. Throws InputError naming `path` when the
/// file cannot be written.
bool writeErrorFigure(const std::vector<ErrorSeries>& series, const std::string& path,
                      int width_px = 1000, int height_px = 500);

/// Position error (Euclidean, x y z) of each estimate pose against the ground-truth pose nearest in
/// time (within `max_dt_s`), as (estimate stamp, error [m]).
std::vector<std::pair<double, double>> positionErrorOverTime(const Trajectory& estimate,
                                                             const Trajectory& ground_truth,
                                                             double max_dt_s);

}  // namespace mlm::base_station
