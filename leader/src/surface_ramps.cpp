// SurfaceMap::deriveLevels, last step: the ramps.
#include "surface_graph.hpp"

#include <algorithm>
#include <array>
#include <map>

namespace mlm::leader::detail {

// Sloped regions, each linked to the two levels with the most contacts along its border
// (within 2 cells, so that one unseen or unfittable cell between ramp and floor does not cut
// the link).
std::vector<SurfaceRamp> findRamps(NodeGraph& graph, const SurfaceMapConfig& config,
                                   const std::vector<SurfaceLevel>& levels) {
  for (Node& node : graph.nodes) node.region = -1;
  struct Found {
    SurfaceRamp ramp;
    std::vector<std::size_t> members;
    std::uint32_t first_scan = 0;
  };
  std::vector<Found> found;
  int label = 0;
  for (std::size_t seed = 0; seed < graph.nodes.size(); ++seed) {
    if (!graph.nodes[seed].sloped || graph.nodes[seed].region != -1) continue;
    std::vector<std::size_t> members =
        growRegion(graph, seed, label++, [](const Node& node) { return node.sloped; });
    if (members.size() < static_cast<std::size_t>(config.min_ramp_cells)) continue;
    std::map<LevelId, int> contacts;
    for (const std::size_t m : members) {
      std::vector<LevelId> touched;
      graph.forConnected(m, 2, [&](std::size_t k, int, int) {
        const LevelId level = graph.nodes[k].level;
        if (level != kNoLevel &&
            std::find(touched.begin(), touched.end(), level) == touched.end()) {
          touched.push_back(level);
        }
      });
      for (const LevelId level : touched) ++contacts[level];
    }
    std::vector<std::pair<int, LevelId>> ranked;
    for (const auto& [level, count] : contacts) {
      if (count >= config.min_ramp_contacts) ranked.emplace_back(count, level);
    }
    if (ranked.size() < 2) continue;
    std::sort(ranked.rbegin(), ranked.rend());
    Found ramp;
    std::array<LevelId, 2> linked{ranked[0].second, ranked[1].second};
    if (levels[static_cast<std::size_t>(linked[0])].height_m >
        levels[static_cast<std::size_t>(linked[1])].height_m) {
      std::swap(linked[0], linked[1]);
    }
    ramp.ramp.levels = linked;
    ramp.ramp.cells = members.size();
    std::vector<double> slopes;
    ramp.first_scan = graph.nodes[members.front()].patch->first_scan;
    for (const std::size_t m : members) {
      slopes.push_back(graph.nodes[m].patch->slope_rad);
      ramp.ramp.center_xy += graph.nodes[m].patch->mean_xy.cast<double>();
      ramp.first_scan = std::min(ramp.first_scan, graph.nodes[m].patch->first_scan);
    }
    ramp.ramp.slope_rad = median(slopes);
    ramp.ramp.center_xy /= static_cast<double>(members.size());
    ramp.members = std::move(members);
    found.push_back(std::move(ramp));
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const Found& a, const Found& b) { return a.first_scan < b.first_scan; });
  std::vector<SurfaceRamp> ramps;
  for (const Found& ramp : found) {
    for (const std::size_t m : ramp.members) {
      graph.nodes[m].patch->ramp = static_cast<std::int32_t>(ramps.size());
    }
    ramps.push_back(ramp.ramp);
  }
  return ramps;
}

}  // namespace mlm::leader::detail
