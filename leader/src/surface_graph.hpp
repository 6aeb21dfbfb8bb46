// The connectivity graph of the surface patches that SurfaceMap::deriveLevels works on
// (surface_levels.cpp, surface_ramps.cpp). Private to the library.
#pragma once

#include "multilevel_mapping/leader/surface_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace mlm::leader::detail {

struct Node {
  CellIndex cell;
  SurfacePatch* patch = nullptr;
  float height_m = 0.f;
  bool sloped = false;
  int region = -1;  ///< flat region (findLevels), then sloped region (findRamps)
  LevelId level = kNoLevel;
};

// The patches with enough points as graph nodes, found by cell. Two nodes of neighbouring cells
// are connected when their heights differ by at most step_m per cell of distance.
class NodeGraph {
 public:
  NodeGraph(std::unordered_map<std::uint64_t, std::vector<SurfacePatch>>& cells,
            int min_points, double step_m,
            const std::function<bool(const SurfacePatch&)>& excluded = nullptr)
      : step_m_(static_cast<float>(step_m)) {
    for (auto& [key, patches] : cells) {
      const auto first = static_cast<std::uint32_t>(nodes.size());
      for (SurfacePatch& patch : patches) {
        patch.level = kNoLevel;
        patch.ramp = -1;
        patch.slope_rad = std::numeric_limits<float>::quiet_NaN();
        if (patch.points < static_cast<std::uint32_t>(min_points)) continue;
        if (excluded && excluded(patch)) continue;
        nodes.push_back(Node{SurfaceMap::unpackCell(key), &patch, patch.height_m});
      }
      const auto count = static_cast<std::uint32_t>(nodes.size()) - first;
      if (count > 0) by_cell_.emplace(key, std::make_pair(first, count));
    }
  }

  // f(neighbour, dx, dy) for the node of each cell within `radius` (own cell excluded) that is
  // nearest in height to node `n` and connected to it.
  template <class F>
  void forConnected(std::size_t n, int radius, F&& f) const {
    const Node& node = nodes[n];
    for (int dy = -radius; dy <= radius; ++dy) {
      for (int dx = -radius; dx <= radius; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const auto it = by_cell_.find(SurfaceMap::packCell(node.cell + CellIndex(dx, dy)));
        if (it == by_cell_.end()) continue;
        std::size_t best = it->second.first;
        for (std::uint32_t k = 1; k < it->second.second; ++k) {
          const std::size_t m = it->second.first + k;
          if (std::abs(nodes[m].height_m - node.height_m) <
              std::abs(nodes[best].height_m - node.height_m)) {
            best = m;
          }
        }
        const float allowed = step_m_ * static_cast<float>(std::max(std::abs(dx), std::abs(dy)));
        if (std::abs(nodes[best].height_m - node.height_m) <= allowed) f(best, dx, dy);
      }
    }
  }

  std::vector<Node> nodes;

 private:
  float step_m_;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> by_cell_;
};

inline double median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Flood fill from `seed` over the connected nodes that pass `joins`; returns the members.
template <class Joins>
std::vector<std::size_t> growRegion(NodeGraph& graph, std::size_t seed, int region,
                                    Joins&& joins) {
  std::vector<std::size_t> members{seed};
  graph.nodes[seed].region = region;
  for (std::size_t next = 0; next < members.size(); ++next) {
    graph.forConnected(members[next], 1, [&](std::size_t m, int, int) {
      if (graph.nodes[m].region != -1 || !joins(graph.nodes[m])) return;
      graph.nodes[m].region = region;
      members.push_back(m);
    });
  }
  return members;
}

// The ramps of the graph whose nodes carry `sloped` and `level` (surface_ramps.cpp); sets each
// ramp patch's `ramp`.
std::vector<SurfaceRamp> findRamps(NodeGraph& graph, const SurfaceMapConfig& config,
                                   const std::vector<SurfaceLevel>& levels);

}  // namespace mlm::leader::detail
