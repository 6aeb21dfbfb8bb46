// Alignment of two robots' occupancy grids whose relative pose is unknown (no common start),
// by Carpin's Hough-spectrum map merging: rotation candidates from the circular
// cross-correlation of the grids' Hough spectra; for each, the wall score of every translation
// at once, from an FFT cross-correlation of the coarse grids (b's walls on a's walls agree, b's
// walls on a's free space and b's free space on a's walls disagree); the best few hypotheses
// refined by ICP of the occupied cells at full resolution and judged by the acceptance index and
// the wall agreement. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <cstddef>
#include <string>

namespace mlm::base_station {

/// Settings of `alignMaps`. Cells are classified by `OccupancyGrid::state()` with its default
/// (map_server) thresholds.
struct MapAlignmentConfig {
  double coarse_resolution_m = 0.2;  ///< cell size of the grids the hypotheses are ranked on [m];
                                     ///< the full resolution is used when that is coarser
  int angle_bins = 360;              ///< Hough directions over [0, pi) (0.5 degree at 360)
  int rotation_peaks = 4;            ///< local maxima of the spectra correlation kept; each
                                     ///< gives two rotations, theta and theta + pi
  int shift_peaks = 4;               ///< best translations kept per rotation, at least
                                     ///< two coarse cells apart
  double free_penalty = 1.0;         ///< weight of a wall seen as free space by the other grid,
                                     ///< against 1 for a wall on a wall, when ranking
  int refine_hypotheses = 8;         ///< best coarse hypotheses refined at full resolution
  int icp_iterations = 30;           ///< ICP iterations per refined hypothesis
  int icp_max_points = 3000;         ///< occupied cells of grid b used by ICP (subsampled)
  double icp_max_distance_m = 0.8;   ///< first ICP correspondence gate [m]; it shrinks to two
                                     ///< cells over the iterations
  double min_acceptance = 0.9;       ///< merged only when the acceptance index w >= this
  double min_wall_agreement = 0.8;   ///< and when this share of b's occupied cells over a's
                                     ///< known cells lies within one cell of a's occupied cells,
                                     ///< and of a's over b's known cells within one of b's
                                     ///< (w alone is dominated by free space: unrelated
                                     ///< buildings reach w > 0.9)
  std::size_t min_overlap_cells = 2000;  ///< merged only when this many cells (at full
                                         ///< resolution) are known in both grids
  double max_wall_share = 0.3;  ///< and when at most this share of them is occupied in either
                                ///< grid: true overlaps are 4-11 % walls, wall-on-wall overlays
                                ///< of unrelated maps (w, wall agreement near 1) over 97 %;
                                ///< 1 turns the check off
};

/// Reads the keys of `MapAlignmentConfig` (same names); throws InputError on unknown keys or bad
/// values (non-positive counts or resolution, negative free_penalty, min_acceptance or
/// max_wall_share outside (0, 1], min_wall_agreement outside [0, 1]).
void loadMapAlignmentConfig(ConfigReader& reader, MapAlignmentConfig& config);

/// Agreement of grid b placed on grid a, counted over the cells of b (full resolution) whose
/// centre falls on a cell of a and that are known (free or occupied) in both.
struct AcceptanceIndex {
  double w = 0.0;             ///< agree / (agree + disagree); 0 when nothing agrees
  std::size_t agree = 0;      ///< both free or both occupied
  std::size_t disagree = 0;   ///< free in one, occupied in the other
  std::size_t walls = 0;      ///< of those cells, occupied in either grid
  std::size_t overlap() const { return agree + disagree; }  ///< cells known in both
  double wallShare() const {  ///< walls / overlap(); 0 without overlap
    return overlap() == 0 ? 0.0 : static_cast<double>(walls) / static_cast<double>(overlap());
  }
};

/// Carpin's acceptance index of `T_a_b` (frame of b's grid in frame of a's grid, the frames the
/// grids' origins are given in). Grids of different resolutions are compared cell centre by cell
/// centre (nearest cell), which is exact only for equal resolutions.
AcceptanceIndex acceptanceIndex(const OccupancyGrid& a, const OccupancyGrid& b,
                                const Pose2& T_a_b);

/// What `alignMaps` found.
struct MapAlignment {
  bool merged = false;            ///< w >= min_acceptance, wall_agreement >= min_wall_agreement,
                                  ///< overlap >= min_overlap_cells, wall_share <= max_wall_share
  Pose2 T_a_b = Pose2::Identity();  ///< best transform found, frame of b in frame of a (the
                                    ///< frames the origins are given in); meaningful only when
                                    ///< merged, else the best rejected one or identity
  double acceptance_index = 0.0;  ///< w of T_a_b at full resolution
  double wall_agreement = 0.0;    ///< share of b's occupied cells seen by a that hit a's walls,
                                  ///< or of a's seen by b that hit b's, whichever is smaller
  int hypotheses = 0;             ///< (rotation, shift) candidates kept from scoring every shift
                                  ///< of every rotation candidate on the coarse grids
  std::size_t overlap_cells = 0;  ///< cells known in both grids under T_a_b
  double wall_share = 0.0;        ///< share of those cells occupied in either grid
  std::string reason;             ///< why not merged; empty when merged
};

/// Finds the rigid transform that overlays grid b on grid a; any rotation in [0, 2 pi) and any
/// shift. Never throws on data: empty grids, grids without occupied cells and grids of different
/// resolutions (no resampling is done: resample b to a's resolution first) give merged = false
/// with the reason. Throws std::invalid_argument on an invalid config (as the loader checks).
/// Cost: the occupied cells times angle_bins, plus two FFTs of an image that holds a's coarse
/// grid and b's turned one per rotation, plus ICP; under a second for two 1000 x 1000 grids
/// on one core.
MapAlignment alignMaps(const OccupancyGrid& a, const OccupancyGrid& b,
                       const MapAlignmentConfig& config = MapAlignmentConfig{});

}  // namespace mlm::base_station
