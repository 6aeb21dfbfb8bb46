// SurfaceMap::deriveLevels: patches -> slopes -> levels (-> ramps, in surface_ramps.cpp).
#include "surface_graph.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace mlm::leader {
namespace {

using detail::growRegion;
using detail::median;
using detail::Node;
using detail::NodeGraph;

// Least-squares plane h = a x + b y + c through the node and its connected neighbours (at their
// points' mean x, y); NaN when they are too few or lie nearly on a line.
void fitSlopes(NodeGraph& graph, const SurfaceMapConfig& config) {
  const double min_spread_m2 = 0.25 * config.resolution_m * config.resolution_m;
  for (std::size_t n = 0; n < graph.nodes.size(); ++n) {
    const Node& node = graph.nodes[n];
    const Eigen::Vector2d origin = node.patch->mean_xy.cast<double>();
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int count = 0;
    const auto add = [&](const Node& other) {
      const Eigen::Vector2d xy = other.patch->mean_xy.cast<double>() - origin;
      const Eigen::Vector3d row(xy.x(), xy.y(), 1.0);
      normal += row * row.transpose();
      rhs += row * static_cast<double>(other.height_m - node.height_m);
      ++count;
    };
    add(node);
    graph.forConnected(n, config.slope_window_cells,
                       [&](std::size_t m, int, int) { add(graph.nodes[m]); });
    if (count < 6) continue;
    const Eigen::Matrix2d spread =
        normal.topLeftCorner<2, 2>() / count -
        normal.topRightCorner<2, 1>() * normal.topRightCorner<2, 1>().transpose() /
            (static_cast<double>(count) * count);
    if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(spread).eigenvalues()(0) < min_spread_m2) {
      continue;
    }
    const Eigen::Vector3d plane = normal.ldlt().solve(rhs);
    node.patch->slope_rad = static_cast<float>(std::atan(plane.head<2>().norm()));
  }
  const float min_slope = static_cast<float>(config.ramp_min_slope_deg * M_PI / 180.0);
  for (Node& node : graph.nodes) node.sloped = node.patch->slope_rad > min_slope;  // NaN: flat
}

struct Region {
  std::vector<std::size_t> members;
  double median_m = 0.0;
  std::uint32_t first_scan = 0;
};

Region describe(const NodeGraph& graph, std::vector<std::size_t> members) {
  Region region;
  std::vector<double> heights;
  region.first_scan = graph.nodes[members.front()].patch->first_scan;
  for (const std::size_t m : members) {
    heights.push_back(graph.nodes[m].height_m);
    region.first_scan = std::min(region.first_scan, graph.nodes[m].patch->first_scan);
  }
  region.median_m = median(heights);
  region.members = std::move(members);
  return region;
}

// The members of region `label` that lie in a 3 x 3 block of cells wholly in the region (a
// morphological opening): strips one or two cells wide fall off, such as the top of a wall, or
// points on a wall's face at the height of a floor that joined it. They keep their label, so
// that no other region takes them, but belong to no level. `covered` is all-zero scratch of
// one entry per node, left all-zero.
std::vector<std::size_t> openRegion(const NodeGraph& graph, const std::vector<std::size_t>& members,
                                    int label, std::vector<std::uint8_t>& covered) {
  std::vector<std::size_t> neighbours;
  for (const std::size_t n : members) {
    neighbours.clear();
    graph.forConnected(n, 1, [&](std::size_t m, int, int) {
      if (graph.nodes[m].region == label) neighbours.push_back(m);
    });
    if (neighbours.size() != 8) continue;
    covered[n] = 1;
    for (const std::size_t m : neighbours) covered[m] = 1;
  }
  std::vector<std::size_t> kept;
  for (const std::size_t n : members) {
    if (covered[n]) kept.push_back(n);
    covered[n] = 0;  // every neighbour marked is a member: this clears them all
  }
  return kept;
}

// Flat regions grown from the flattest seeds first (true floor, so that a nearly flat patch on
// a ramp's edge never sets a region's reference height); those too small or too narrow to be a
// level dropped.
std::vector<Region> flatRegions(NodeGraph& graph, const SurfaceMapConfig& config) {
  std::vector<std::size_t> seeds;
  for (std::size_t n = 0; n < graph.nodes.size(); ++n) {
    if (!graph.nodes[n].sloped) seeds.push_back(n);
  }
  const auto slopeKey = [&](std::size_t n) {
    const float slope = graph.nodes[n].patch->slope_rad;
    return std::isnan(slope) ? INFINITY : slope;
  };
  std::stable_sort(seeds.begin(), seeds.end(),
                   [&](std::size_t a, std::size_t b) { return slopeKey(a) < slopeKey(b); });
  std::vector<Region> regions;
  std::vector<std::uint8_t> covered(graph.nodes.size(), 0);
  int label = 0;
  for (const std::size_t seed : seeds) {
    if (graph.nodes[seed].region != -1) continue;
    const float reference = graph.nodes[seed].height_m;
    const int region = label++;
    std::vector<std::size_t> members = growRegion(graph, seed, region, [&](const Node& node) {
      return !node.sloped && std::abs(node.height_m - reference) <= config.level_height_tolerance_m;
    });
    if (config.open_levels) members = openRegion(graph, members, region, covered);
    if (members.size() >= static_cast<std::size_t>(config.min_level_cells)) {
      regions.push_back(describe(graph, std::move(members)));
    }
  }
  return regions;
}

// Regions whose medians lie within `merge_m` of the lowest of their group: one floor that walls
// and unseen cells cut into pieces.
std::vector<Region> mergeByHeight(const NodeGraph& graph, std::vector<Region> regions,
                                  double merge_m) {
  std::sort(regions.begin(), regions.end(),
            [](const Region& a, const Region& b) { return a.median_m < b.median_m; });
  std::vector<Region> floors;
  double group_start_m = -INFINITY;
  for (Region& region : regions) {
    if (floors.empty() || region.median_m - group_start_m > merge_m) {
      group_start_m = region.median_m;
      floors.push_back(std::move(region));
      continue;
    }
    Region& group = floors.back();
    group.members.insert(group.members.end(), region.members.begin(), region.members.end());
  }
  for (Region& group : floors) group = describe(graph, std::move(group.members));
  return floors;
}

// The floor under the first pose: the patch nearest to the base in height (then, weakly, in
// x-y) within 5 m, since the LiDAR never sees the floor right under the robot; beyond that, the
// floor nearest in height.
std::size_t floorUnder(const NodeGraph& graph, const std::vector<Region>& floors,
                       const Pose3& T_map_base) {
  const Eigen::Vector3d base = T_map_base.translation();
  std::size_t under = 0;
  double best_score = INFINITY;
  for (std::size_t f = 0; f < floors.size(); ++f) {
    for (const std::size_t m : floors[f].members) {
      const Node& node = graph.nodes[m];
      const double distance_m = (node.patch->mean_xy.cast<double>() - base.head<2>()).norm();
      const double score = std::abs(node.height_m - base.z()) + 0.01 * distance_m;
      if (distance_m <= 5.0 && score < best_score) {
        best_score = score;
        under = f;
      }
    }
  }
  if (std::isfinite(best_score)) return under;
  for (std::size_t f = 0; f < floors.size(); ++f) {
    const double score = std::abs(floors[f].median_m - base.z());
    if (score < best_score) {
      best_score = score;
      under = f;
    }
  }
  return under;
}

// Ids: `ground` gets 0, the others follow in order of discovery (then height).
std::vector<SurfaceLevel> numberLevels(NodeGraph& graph, const std::vector<Region>& floors,
                                       std::size_t ground) {
  std::vector<std::size_t> order(floors.size());
  for (std::size_t f = 0; f < order.size(); ++f) order[f] = f;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if ((a == ground) != (b == ground)) return a == ground;
    if (floors[a].first_scan != floors[b].first_scan) {
      return floors[a].first_scan < floors[b].first_scan;
    }
    return floors[a].median_m < floors[b].median_m;
  });
  std::vector<SurfaceLevel> levels;
  for (std::size_t id = 0; id < order.size(); ++id) {
    const Region& floor = floors[order[id]];
    const auto level = static_cast<LevelId>(id);
    levels.push_back(SurfaceLevel{level, floor.median_m, floor.members.size(), floor.first_scan});
    for (const std::size_t m : floor.members) {
      graph.nodes[m].level = level;
      graph.nodes[m].patch->level = level;
    }
  }
  return levels;
}

}  // namespace

void SurfaceMap::deriveLevels(const std::function<bool(const SurfacePatch&)>& excluded) {
  // Every patch with enough points (and not excluded) becomes a node; neighbours connect within
  // the step.
  NodeGraph graph(cells_, config_.min_patch_points, config_.step_m, excluded);
  // Local slope from a plane over the connected neighbours: steep nodes are ramp candidates.
  fitSlopes(graph, config_);
  // Flat regions, merged by height, are the levels: 0 under the first pose, then by discovery.
  const std::vector<Region> floors =
      mergeByHeight(graph, flatRegions(graph, config_), config_.level_merge_m);
  levels_ = numberLevels(graph, floors, first_pose_ ? floorUnder(graph, floors, *first_pose_) : 0);
  // Sloped regions that link two levels are the ramps.
  ramps_ = detail::findRamps(graph, config_, levels_);
}

}  // namespace mlm::leader
