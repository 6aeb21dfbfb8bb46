// Merges the grids of several robots for one level into the base station's map frame by log-odds
// fusion. ROS-free.
#pragma once

#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <vector>

namespace mlm::base_station {

/// A robot's grid and where its frame lies in the merged map frame.
struct PlacedGrid {
  const OccupancyGrid* grid = nullptr;    ///< not owned
  Pose2 T_map_frame = Pose2::Identity();  ///< planar pose of the grid's frame in `map`
};

/// Resamples every grid (nearest cell, honouring each origin's yaw and the placement) into one
/// axis-aligned grid of `resolution_m` that covers them all, summing log-odds where they
/// overlap and clamping to `model`'s range. Cells no grid observed stay unknown (0). Returns an
/// empty grid when `grids` is empty or holds only empty grids. Throws InputError, before
/// allocating anything, when the merged grid would hold more than `max_cells` cells (0: no
/// limit): a grid placed kilometres away must not take the machine's memory.
OccupancyGrid mergeGrids(const std::vector<PlacedGrid>& grids, double resolution_m,
                         const LogOddsModel& model = LogOddsModel{}, std::size_t max_cells = 0);

}  // namespace mlm::base_station
