#include "multilevel_mapping/follower/cost_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mlm::follower {
namespace {

constexpr int kNone = -1;  // no obstacle in the row or column

// Exact squared Euclidean distance [cells^2] from each cell to the nearest occupied cell
// (Felzenszwalb & Huttenlocher), into `squared`: first along each column, then the lower
// envelope of parabolas along each row. Linear in the cells whatever the radius, so inflating
// costs the same for any robot. kNone where the grid has no occupied cell at all.
void squaredObstacleDistances(const std::vector<CellState>& states, int width, int height,
                              std::vector<int>& squared) {
  squared.assign(states.size(), kNone);
  for (int col = 0; col < width; ++col) {
    int gap = kNone;
    for (int row = 0; row < height; ++row) {
      const int i = row * width + col;
      gap = states[i] == CellState::kOccupied ? 0 : (gap == kNone ? kNone : gap + 1);
      squared[i] = gap;
    }
    gap = kNone;
    for (int row = height - 1; row >= 0; --row) {
      const int i = row * width + col;
      gap = states[i] == CellState::kOccupied ? 0 : (gap == kNone ? kNone : gap + 1);
      if (gap != kNone && (squared[i] == kNone || gap < squared[i])) squared[i] = gap;
      if (squared[i] != kNone) squared[i] *= squared[i];
    }
  }
  std::vector<int> f(static_cast<std::size_t>(width));
  std::vector<int> apex(static_cast<std::size_t>(width));
  std::vector<double> bound(static_cast<std::size_t>(width) + 1);
  for (int row = 0; row < height; ++row) {
    int* out = &squared[static_cast<std::size_t>(row) * width];
    std::copy(out, out + width, f.begin());
    int k = -1;  // last parabola of the envelope
    for (int q = 0; q < width; ++q) {
      if (f[q] == kNone) continue;
      double s = -std::numeric_limits<double>::infinity();
      while (k >= 0) {
        const int p = apex[k];
        s = ((f[q] + static_cast<double>(q) * q) - (f[p] + static_cast<double>(p) * p)) /
            (2.0 * (q - p));
        if (s > bound[k]) break;
        --k;
      }
      ++k;
      apex[k] = q;
      bound[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
      bound[k + 1] = std::numeric_limits<double>::infinity();
    }
    if (k < 0) continue;
    for (int q = 0, j = 0; q < width; ++q) {
      while (bound[j + 1] < q) ++j;
      out[q] = (q - apex[j]) * (q - apex[j]) + f[apex[j]];
    }
  }
}

}  // namespace

CostMap::CostMap(const CostMapConfig& config) : config_(config) {
  if (config.robot_radius_m < 0.0 || config.clearance_m < 0.0 || config.clearance_weight < 0.0) {
    throw std::invalid_argument("CostMap: radius, clearance and weight must not be negative");
  }
}

CostMap::CostMap(const OccupancyGrid& grid, const CostMapConfig& config) : CostMap(config) {
  update(grid);
}

void CostMap::update(const OccupancyGrid& grid) {
  grid_ = grid;
  const std::size_t cells = grid.cells().size();
  // OccupancyGrid::state compares probabilities; the same test on log-odds needs no exp per
  // cell. Cells within rounding of a threshold go through state() itself, so both agree.
  const float occupied_l = logOddsFromProbability(config_.occupied_thresh);
  const float free_l = logOddsFromProbability(config_.free_thresh);
  constexpr float kMargin = 1e-4f;
  states_.resize(cells);
  for (std::size_t i = 0; i < cells; ++i) {
    const float l = grid.cells()[i];
    if (std::abs(l - occupied_l) < kMargin || std::abs(l - free_l) < kMargin) {
      states_[i] = grid.state(cellOf(static_cast<int>(i)), config_.occupied_thresh,
                              config_.free_thresh);
    } else {
      states_[i] = l == 0.0f      ? CellState::kUnknown
                   : l > occupied_l ? CellState::kOccupied
                   : l < free_l     ? CellState::kFree
                                    : CellState::kUnknown;
    }
  }
  squaredObstacleDistances(states_, width(), height(), squared_cells_);
  distances_m_.resize(cells);
  costs_.resize(cells);
  const double radius = config_.robot_radius_m;
  const double clear_until = radius + config_.clearance_m;
  for (std::size_t i = 0; i < cells; ++i) {
    const double d = squared_cells_[i] == kNone
                         ? std::numeric_limits<double>::infinity()
                         : std::sqrt(static_cast<double>(squared_cells_[i])) * grid.resolution();
    distances_m_[i] = static_cast<float>(d);
    double cost = 1.0;
    if (hardBlocked(static_cast<int>(i)) || d <= radius) {
      cost = kLethal;
    } else if (d < clear_until) {
      // Quadratic fall-off: steep near the radius, flat where it meets free space.
      const double closeness = (clear_until - d) / config_.clearance_m;
      cost += config_.clearance_weight * closeness * closeness;
    }
    costs_[i] = static_cast<float>(cost);
  }
}

bool CostMap::hardBlocked(int index) const {
  const CellState s = states_[index];
  return s == CellState::kOccupied || (s == CellState::kUnknown && !config_.unknown_traversable);
}

bool isFrontierCell(const CostMap& cost_map, const CellIndex& cell) {
  if (cost_map.state(cell) != CellState::kFree) return false;
  static const CellIndex kSides[4] = {CellIndex(1, 0), CellIndex(-1, 0), CellIndex(0, 1),
                                      CellIndex(0, -1)};
  for (const CellIndex& side : kSides) {
    const CellIndex neighbour = cell + side;
    if (cost_map.contains(neighbour) && cost_map.state(neighbour) == CellState::kUnknown) {
      return true;
    }
  }
  return false;
}

}  // namespace mlm::follower
