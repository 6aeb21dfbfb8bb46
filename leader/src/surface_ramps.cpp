// SurfaceMap::deriveLevels, last step: the ramps.
#include "surface_graph.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

namespace mlm::leader::detail {
namespace {

// The ramp's rectangle (see SurfaceRamp) from its member patches; leaves width_m at 0 when
// none fits.
void fitRectangle(const NodeGraph& graph, const std::vector<std::size_t>& members,
                  double low_m, double high_m, double resolution_m, SurfaceRamp& ramp) {
  const double rise = high_m - low_m;
  if (!(rise > 0.0)) return;
  // Plane z = a x + b y + c over the patches in the inner 70 % of the rise, centred on their
  // mean for conditioning.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::vector<std::size_t> inner;
  for (const std::size_t m : members) {
    const double z = graph.nodes[m].height_m;
    if (z > low_m + 0.15 * rise && z < high_m - 0.15 * rise) {
      inner.push_back(m);
      mean += graph.nodes[m].patch->mean_xy.cast<double>();
    }
  }
  if (inner.size() < 3) return;
  mean /= static_cast<double>(inner.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const std::size_t m : inner) {
    const Eigen::Vector2d xy = graph.nodes[m].patch->mean_xy.cast<double>() - mean;
    const Eigen::Vector3d row(xy.x(), xy.y(), 1.0);
    normal += row * row.transpose();
    rhs += row * static_cast<double>(graph.nodes[m].height_m);
  }
  const Eigen::Vector3d plane = normal.ldlt().solve(rhs);
  const Eigen::Vector2d gradient = plane.head<2>();
  const double rise_per_m = gradient.norm();
  if (!plane.allFinite() || rise_per_m < std::tan(M_PI / 180.0)) return;
  const Eigen::Vector2d up = gradient / rise_per_m;
  const Eigen::Vector2d left(-up.y(), up.x());
  // Along the axis, measured from `mean`: where the plane reaches each level.
  const double foot = (low_m - plane.z()) / rise_per_m;
  const double top = (high_m - plane.z()) / rise_per_m;
  // Across: the cells of the middle half of the rise (the ends spread onto the floors).
  double min_across = std::numeric_limits<double>::infinity();
  double max_across = -min_across;
  for (const std::size_t m : inner) {
    const double z = graph.nodes[m].height_m;
    if (z < low_m + 0.25 * rise || z > high_m - 0.25 * rise) continue;
    const Eigen::Vector2d center =
        ((graph.nodes[m].cell.cast<double>() + 0.5) * resolution_m).matrix();
    const double across = left.dot(center - mean);
    min_across = std::min(min_across, across);
    max_across = std::max(max_across, across);
  }
  if (!(max_across >= min_across)) return;
  const double middle = 0.5 * (min_across + max_across);
  ramp.start_xy = mean + foot * up + middle * left;
  ramp.end_xy = mean + top * up + middle * left;
  ramp.width_m = max_across - min_across + resolution_m;
}

}  // namespace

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
    fitRectangle(graph, members, levels[static_cast<std::size_t>(linked[0])].height_m,
                 levels[static_cast<std::size_t>(linked[1])].height_m, config.resolution_m,
                 ramp.ramp);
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
