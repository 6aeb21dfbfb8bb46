// Occupancy grids classified into free / occupied / unknown cells, coarsened, and the scores that
// rank alignment hypotheses on them. Internal to mlm_map_alignment.
#pragma once

#include "map_alignment_spectra.hpp"
#include "multilevel_mapping/base_station/map_alignment.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace mlm::base_station::detail {

enum : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

// A grid's cells classified, in its own grid frame (cell (c, r) covers [c, c+1) x [r, r+1) cells).
struct StateGrid {
  int width = 0;
  int height = 0;
  double cell_m = 1.0;
  std::vector<std::uint8_t> state;
  std::uint8_t at(int col, int row) const {
    if (col < 0 || row < 0 || col >= width || row >= height) return kUnknown;
    return state[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(col)];
  }
  std::uint8_t lookup(const Vector2& p) const {
    return at(static_cast<int>(std::floor(p.x() / cell_m)), static_cast<int>(std::floor(p.y() / cell_m)));
  }
  Vector2 center(int col, int row) const { return Vector2(col + 0.5, row + 0.5) * cell_m; }
};

/// The map_server rule of OccupancyGrid::state() with its default thresholds.
StateGrid classify(const OccupancyGrid& grid);
/// Blocks of factor x factor cells: occupied if any cell is, else free if any cell is.
StateGrid coarsen(const StateGrid& fine, int factor);
/// Occupied where a cell or one of its 8 neighbours is.
StateGrid dilateOccupied(const StateGrid& grid);
std::vector<Vector2> occupiedCenters(const StateGrid& grid);
/// Carpin's agreement of b's cells placed by T_ga_gb on a (frames of the cells).
AcceptanceIndex countAgreement(const StateGrid& a, const StateGrid& b, const Pose2& T_ga_gb);

/// The ranking counts only what walls say, as free space agrees almost everywhere in buildings:
/// b's walls on a's walls (within one cell) agree, b's walls on a's free space and b's free
/// space on a's walls disagree. Free cells next to b's walls are left out, so that a one-cell
/// offset is not punished as a wrong hypothesis.
struct RankingCell {
  Vector2 center;
  std::uint8_t state;
};

/// Every wall cell of b, and every stride-th free cell in each direction.
std::vector<RankingCell> rankingCells(const StateGrid& b, int stride = 1);
// A grid and its walls grown by one cell, for ranking.
struct RankingGrid {
  StateGrid states;
  StateGrid walls_dilated;
};
RankingGrid makeRankingGrid(StateGrid grid);
struct WallScore {
  double agree = 0.0;     // b's walls on a's walls
  double disagree = 0.0;  // b's walls on a's free space, b's free space on a's walls
  double walls_seen = 0.0;  // b's walls on a's known cells
  double score(double penalty = 1.0) const { return agree - penalty * disagree; }
  double share() const { return walls_seen > 0.0 ? agree / walls_seen : 0.0; }  // of b's walls seen
};
WallScore wallScore(const RankingGrid& a, const std::vector<RankingCell>& cells, const Pose2& T_ga_gb);

/// Hill climbing of T_ga_gb on the full-resolution agreement (agree - disagree) by steps of one
/// cell and of a twentieth of a degree.
Pose2 polish(const StateGrid& a, const StateGrid& b, Pose2 T_ga_gb);

}  // namespace mlm::base_station::detail
