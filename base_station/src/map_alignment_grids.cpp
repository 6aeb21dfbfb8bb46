#include "map_alignment_grids.hpp"

#include <algorithm>
#include <utility>

namespace mlm::base_station::detail {

// The map_server rule of OccupancyGrid::state() with its default thresholds, on log-odds directly.
StateGrid classify(const OccupancyGrid& grid) {
  const float occupied_above = logOddsFromProbability(0.65);
  const float free_below = logOddsFromProbability(0.196);
  StateGrid states{grid.width(), grid.height(), grid.resolution(), {}};
  states.state.reserve(grid.cells().size());
  for (const float l : grid.cells()) {
    states.state.push_back(l == 0.0f ? kUnknown : l > occupied_above ? kOccupied
                                                : l < free_below     ? kFree
                                                                     : kUnknown);
  }
  return states;
}

// Blocks of factor x factor cells: occupied if any cell is, else free if any cell is.
StateGrid coarsen(const StateGrid& fine, int factor) {
  StateGrid coarse{(fine.width + factor - 1) / factor, (fine.height + factor - 1) / factor,
                   fine.cell_m * factor, {}};
  coarse.state.assign(static_cast<std::size_t>(coarse.width) * static_cast<std::size_t>(coarse.height), kUnknown);
  for (int row = 0; row < fine.height; ++row) {
    for (int col = 0; col < fine.width; ++col) {
      std::uint8_t& target = coarse.state[static_cast<std::size_t>(row / factor) * static_cast<std::size_t>(coarse.width) +
                                          static_cast<std::size_t>(col / factor)];
      target = std::max(target, fine.at(col, row));
    }
  }
  return coarse;
}

// Occupied cells or their 8 neighbours.
StateGrid dilateOccupied(const StateGrid& grid) {
  StateGrid dilated = grid;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      bool near = false;
      for (int dr = -1; dr <= 1 && !near; ++dr) {
        for (int dc = -1; dc <= 1 && !near; ++dc) near = grid.at(col + dc, row + dr) == kOccupied;
      }
      if (near) dilated.state[static_cast<std::size_t>(row) * static_cast<std::size_t>(grid.width) + static_cast<std::size_t>(col)] = kOccupied;
    }
  }
  return dilated;
}

std::vector<Vector2> occupiedCenters(const StateGrid& grid) {
  std::vector<Vector2> points;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      if (grid.at(col, row) == kOccupied) points.push_back(grid.center(col, row));
    }
  }
  return points;
}

// Carpin's agreement of b's cells placed by T_ga_gb on a.
AcceptanceIndex countAgreement(const StateGrid& a, const StateGrid& b, const Pose2& T_ga_gb) {
  AcceptanceIndex index;
  const Vector2 step_col = T_ga_gb.linear() * Vector2(b.cell_m, 0.0);
  const Vector2 step_row = T_ga_gb.linear() * Vector2(0.0, b.cell_m);
  const Vector2 first = T_ga_gb * b.center(0, 0);
  for (int row = 0; row < b.height; ++row) {
    Vector2 p = first + row * step_row;
    for (int col = 0; col < b.width; ++col, p += step_col) {
      const std::uint8_t sb = b.state[static_cast<std::size_t>(row) * static_cast<std::size_t>(b.width) + static_cast<std::size_t>(col)];
      if (sb == kUnknown) continue;
      const std::uint8_t sa = a.lookup(p);
      if (sa == kUnknown) continue;
      ++(sa == sb ? index.agree : index.disagree);
      index.walls += sa == kOccupied || sb == kOccupied;
    }
  }
  const std::size_t overlap = index.overlap();
  index.w = index.agree == 0 ? 0.0 : static_cast<double>(index.agree) / static_cast<double>(overlap);
  return index;
}

// The cells of b that rank hypotheses. Free space agrees almost everywhere in buildings, so the
// ranking counts only what walls say: b's walls on a's walls (within one cell) agree, b's walls
// on a's free space and b's free space on a's walls disagree. Free cells next to b's walls are
// left out, so that a one-cell offset is not punished as a wrong hypothesis.

std::vector<RankingCell> rankingCells(const StateGrid& b, int stride) {
  const StateGrid near_walls = dilateOccupied(b);
  std::vector<RankingCell> cells;
  for (int row = 0; row < b.height; ++row) {
    for (int col = 0; col < b.width; ++col) {
      const std::uint8_t s = b.at(col, row);
      // Every wall cell, but only every stride-th free cell in each direction.
      const bool sampled = row % stride == 0 && col % stride == 0;
      if (s == kOccupied || (s == kFree && sampled && near_walls.at(col, row) != kOccupied)) {
        cells.push_back({b.center(col, row), s});
      }
    }
  }
  return cells;
}

WallScore wallScore(const RankingGrid& a, const std::vector<RankingCell>& cells, const Pose2& T_ga_gb) {
  WallScore result;
  for (const RankingCell& cell : cells) {
    const Vector2 p = T_ga_gb * cell.center;
    const std::uint8_t sa = a.states.lookup(p);
    if (sa == kUnknown) continue;
    if (cell.state == kOccupied) {
      result.walls_seen += 1.0;
      if (a.walls_dilated.lookup(p) == kOccupied) {
        result.agree += 1.0;
      } else {
        result.disagree += 1.0;
      }
    } else if (sa == kOccupied) {
      result.disagree += 1.0;
    }
  }
  return result;
}

// Hill climbing on the full-resolution agreement (agree - disagree) by steps of one cell and
// of a twentieth of a degree, which ICP leaves behind on walls that end where a's view ends.
Pose2 polish(const StateGrid& a, const StateGrid& b, Pose2 T) {
  const auto score = [&](const Pose2& candidate) {
    const AcceptanceIndex index = countAgreement(a, b, candidate);
    return static_cast<double>(index.agree) - static_cast<double>(index.disagree);
  };
  double best = score(T);
  const double moves[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int step = 0; step < 20; ++step) {
    bool improved = false;
    for (const auto& move : moves) {
      const Pose2 candidate = makePose2(move[0] * a.cell_m, move[1] * a.cell_m, move[2] * M_PI / 3600.0) * T;
      const double value = score(candidate);
      if (value > best) {
        best = value;
        T = candidate;
        improved = true;
      }
    }
    if (!improved) break;
  }
  return T;
}

RankingGrid makeRankingGrid(StateGrid grid) {
  StateGrid dilated = dilateOccupied(grid);
  return {std::move(grid), std::move(dilated)};
}

}  // namespace mlm::base_station::detail
