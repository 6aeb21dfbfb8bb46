#include "multilevel_mapping/follower/point_map.hpp"

#include <cmath>
#include <stdexcept>

namespace mlm::follower {

PointMap2d::PointMap2d(double voxel_size_m)
    : voxel_size_m_(voxel_size_m), inverse_voxel_size_(1.0 / voxel_size_m) {
  if (!(voxel_size_m > 0.0)) throw std::invalid_argument("PointMap2d: voxel size must be positive");
}

void PointMap2d::add(const MapPoint& point) {
  const auto col = static_cast<std::int64_t>(std::floor(point.position.x() * inverse_voxel_size_));
  const auto row = static_cast<std::int64_t>(std::floor(point.position.y() * inverse_voxel_size_));
  voxels_[keyOf(col, row)].push_back(static_cast<std::uint32_t>(points_.size()));
  points_.push_back(point);
}

void PointMap2d::fuse(std::uint32_t index, const MapPoint& observation,
                      std::uint32_t max_observations) {
  MapPoint& point = points_[index];
  // A plain mean over the first returns, then the point stays: a moving average would let the
  // map follow the robot's estimate, and a robot standing still would drift with its map.
  if (point.observations >= max_observations) return;
  const double weight = 1.0 / static_cast<double>(point.observations + 1);
  point.position += weight * (observation.position - point.position);
  if (!observation.normal.isZero()) {
    const Vector2 aligned =
        point.normal.dot(observation.normal) < 0.0 ? -observation.normal : observation.normal;
    const Vector2 blended = point.normal.isZero() ? aligned : point.normal + weight * (aligned - point.normal);
    if (blended.norm() > 1e-6) point.normal = blended.normalized();
  }
  ++point.observations;
}

std::optional<Neighbour> PointMap2d::nearest(const Vector2& query_in_map,
                                             double max_distance_m) const {
  const Vector2 low = (query_in_map.array() - max_distance_m) * inverse_voxel_size_;
  const Vector2 high = (query_in_map.array() + max_distance_m) * inverse_voxel_size_;
  const auto col_min = static_cast<std::int64_t>(std::floor(low.x()));
  const auto col_max = static_cast<std::int64_t>(std::floor(high.x()));
  const auto row_min = static_cast<std::int64_t>(std::floor(low.y()));
  const auto row_max = static_cast<std::int64_t>(std::floor(high.y()));
  double best_squared = max_distance_m * max_distance_m;
  std::optional<std::uint32_t> best;
  for (std::int64_t col = col_min; col <= col_max; ++col) {
    for (std::int64_t row = row_min; row <= row_max; ++row) {
      const auto voxel = voxels_.find(keyOf(col, row));
      if (voxel == voxels_.end()) continue;
      for (const std::uint32_t index : voxel->second) {
        const double squared = (points_[index].position - query_in_map).squaredNorm();
        if (squared <= best_squared) {
          best_squared = squared;
          best = index;
        }
      }
    }
  }
  if (!best) return std::nullopt;
  return Neighbour{*best, std::sqrt(best_squared)};
}

}  // namespace mlm::follower
