#include "multilevel_mapping/leader/local_map.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace mlm::leader {

void loadLocalMapConfig(ConfigReader& reader, LocalMapConfig& config) {
  reader.get("voxel_size_m", config.voxel_size_m);
  reader.get("max_points_per_voxel", config.max_points_per_voxel);
  reader.get("min_point_spacing_m", config.min_point_spacing_m);
  reader.get("normal_radius_m", config.normal_radius_m);
  reader.get("min_normal_neighbours", config.min_normal_neighbours);
  reader.get("planarity_ratio", config.planarity_ratio);
  reader.get("line_ratio", config.line_ratio);
  reader.get("radius_m", config.radius_m);
  reader.rejectUnknownKeys();
  if (!(config.voxel_size_m > 0.0)) reader.fail("voxel_size_m", "must be positive");
  if (config.max_points_per_voxel < 1) reader.fail("max_points_per_voxel", "must be >= 1");
  if (!(config.min_point_spacing_m >= 0.0)) {
    reader.fail("min_point_spacing_m", "must not be negative");
  }
  if (!(config.normal_radius_m > 0.0)) reader.fail("normal_radius_m", "must be positive");
  if (config.min_normal_neighbours < 3) reader.fail("min_normal_neighbours", "must be >= 3");
  if (!(config.planarity_ratio > 0.0 && config.planarity_ratio < 1.0)) {
    reader.fail("planarity_ratio", "must be in (0, 1)");
  }
  if (!(config.line_ratio > 0.0 && config.line_ratio < 1.0)) {
    reader.fail("line_ratio", "must be in (0, 1)");
  }
  if (!(config.radius_m > 0.0)) reader.fail("radius_m", "must be positive");
}

Points transformPoints(const Points& points, const Pose3& T_to_from) {
  const Eigen::Matrix3f R = T_to_from.linear().cast<float>();
  const Eigen::Vector3f t = T_to_from.translation().cast<float>();
  Points result;
  result.reserve(points.size());
  for (const Eigen::Vector3f& point : points) result.push_back(R * point + t);
  return result;
}

LocalMap::LocalMap(const LocalMapConfig& config)
    : config_(config), inverse_voxel_size_(static_cast<float>(1.0 / config.voxel_size_m)) {}

LocalMap::VoxelKey LocalMap::keyOf(const Eigen::Vector3f& point) const {
  const Eigen::Vector3f scaled = point * inverse_voxel_size_;
  return {static_cast<std::int32_t>(std::floor(scaled.x())),
          static_cast<std::int32_t>(std::floor(scaled.y())),
          static_cast<std::int32_t>(std::floor(scaled.z()))};
}

void LocalMap::insert(const Points& points_in_odom, const Eigen::Vector3f& sensor_in_odom) {
  const float min_spacing_sq = static_cast<float>(config_.min_point_spacing_m *
                                                  config_.min_point_spacing_m);
  const auto capacity = static_cast<std::size_t>(config_.max_points_per_voxel);
  std::vector<Voxel*> stale_voxels;
  for (const Eigen::Vector3f& point : points_in_odom) {
    if (!point.allFinite()) continue;
    Voxel& voxel = voxels_[keyOf(point)];
    if (voxel.points.size() >= capacity) continue;
    const bool crowded = std::any_of(voxel.points.begin(), voxel.points.end(),
                                     [&](const MapPoint& stored) {
                                       return (stored.position - point).squaredNorm() <
                                              min_spacing_sq;
                                     });
    if (crowded) continue;
    MapPoint added;
    added.position = point;
    added.towards_sensor = (sensor_in_odom - point).normalized();
    added.stale = true;
    linkNeighbours(added, stale_voxels);
    // After linkNeighbours: it walks this cell's points, which push_back may move.
    voxel.points.push_back(added);
    ++point_count_;
    if (!voxel.stale) {
      voxel.stale = true;
      stale_voxels.push_back(&voxel);
    }
  }
  // unordered_map keeps its elements in place on insertion, so the queued cells are still valid.
  for (Voxel* voxel : stale_voxels) {
    for (MapPoint& point : voxel->points) {
      if (!point.stale) continue;
      fitNormal(point);
      point.stale = false;
    }
    voxel->stale = false;
  }
}

void LocalMap::Moments::add(const Eigen::Vector3f& offset) {
  offset_sum += offset;
  outer_sum += (Eigen::Matrix<float, 6, 1>() << offset.x() * offset.x(), offset.x() * offset.y(),
                offset.x() * offset.z(), offset.y() * offset.y(), offset.y() * offset.z(),
                offset.z() * offset.z())
                   .finished();
  ++count;
}

// Only points seen from the same side pair up: the top and the underside of a 0.2 m slab lie
// within one normal radius, and together they would make neither a plane.
void LocalMap::linkNeighbours(MapPoint& added, std::vector<Voxel*>& stale_voxels) {
  const float radius = static_cast<float>(config_.normal_radius_m);
  const float radius_sq = radius * radius;
  const VoxelKey low = keyOf(added.position - Eigen::Vector3f::Constant(radius));
  const VoxelKey high = keyOf(added.position + Eigen::Vector3f::Constant(radius));
  for (std::int32_t x = low.x; x <= high.x; ++x) {
    for (std::int32_t y = low.y; y <= high.y; ++y) {
      for (std::int32_t z = low.z; z <= high.z; ++z) {
        const auto found = voxels_.find({x, y, z});
        if (found == voxels_.end()) continue;
        Voxel& voxel = found->second;
        bool touched = false;
        for (MapPoint& other : voxel.points) {
          const Eigen::Vector3f offset = other.position - added.position;
          if (offset.squaredNorm() > radius_sq) continue;
          if (other.towards_sensor.dot(added.towards_sensor) <= 0.0f) continue;
          added.neighbourhood.add(offset);
          other.neighbourhood.add(-offset);
          other.stale = true;
          touched = true;
        }
        if (touched && !voxel.stale) {
          voxel.stale = true;
          stale_voxels.push_back(&voxel);
        }
      }
    }
  }
}

std::optional<Eigen::Vector3f> LocalMap::planeNormal(const Moments& moments) const {
  if (moments.count < config_.min_normal_neighbours) return std::nullopt;
  const double count = moments.count;
  const Eigen::Vector3d mean = moments.offset_sum.cast<double>() / count;
  const Eigen::Matrix<double, 6, 1> outer = moments.outer_sum.cast<double>() / count;
  Eigen::Matrix3d covariance;
  covariance << outer(0), outer(1), outer(2), outer(1), outer(3), outer(4), outer(2), outer(4),
      outer(5);
  covariance -= mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(covariance);
  const Eigen::Vector3d& eigenvalues = solver.eigenvalues();  // increasing
  if (!(eigenvalues(0) < config_.planarity_ratio * eigenvalues(1))) return std::nullopt;
  if (!(eigenvalues(1) > config_.line_ratio * eigenvalues(2))) return std::nullopt;
  return Eigen::Vector3f(solver.eigenvectors().col(0).cast<float>().normalized());
}

void LocalMap::fitNormal(MapPoint& point) const {
  const std::optional<Eigen::Vector3f> normal = planeNormal(point.neighbourhood);
  point.has_normal = normal.has_value();
  if (!normal) return;
  point.normal = normal->dot(point.towards_sensor) < 0.0f ? Eigen::Vector3f(-*normal) : *normal;
}

void LocalMap::removeFarFrom(const Vector3& position_in_odom) {
  const double radius_sq = config_.radius_m * config_.radius_m;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    const Vector3 centre = (Vector3(it->first.x, it->first.y, it->first.z) +
                            Vector3::Constant(0.5)) * config_.voxel_size_m;
    if ((centre - position_in_odom).squaredNorm() > radius_sq) {
      point_count_ -= it->second.points.size();
      it = voxels_.erase(it);
    } else {
      ++it;
    }
  }
}

void LocalMap::clear() {
  voxels_.clear();
  point_count_ = 0;
}

std::optional<MapPlane> LocalMap::nearestPlane(const Eigen::Vector3f& query_in_odom,
                                               float max_distance_m,
                                               const Eigen::Vector3f& sensor_in_odom) const {
  const VoxelKey centre = keyOf(query_in_odom);
  const VoxelKey low = keyOf(query_in_odom - Eigen::Vector3f::Constant(max_distance_m));
  const VoxelKey high = keyOf(query_in_odom + Eigen::Vector3f::Constant(max_distance_m));
  const std::int32_t rings = std::max({centre.x - low.x, high.x - centre.x, centre.y - low.y,
                                       high.y - centre.y, centre.z - low.z, high.z - centre.z});
  const auto voxel_size = static_cast<float>(config_.voxel_size_m);
  float best_sq = max_distance_m * max_distance_m;
  const MapPoint* best = nullptr;
  // Ring by ring outwards: a point beyond ring r lies at least r cells from the query, so a
  // match nearer than that ends the search (a wide max_distance_m then costs little).
  for (std::int32_t ring = 0; ring <= rings; ++ring) {
    for (std::int32_t x = std::max(low.x, centre.x - ring); x <= std::min(high.x, centre.x + ring);
         ++x) {
      for (std::int32_t y = std::max(low.y, centre.y - ring);
           y <= std::min(high.y, centre.y + ring); ++y) {
        for (std::int32_t z = std::max(low.z, centre.z - ring);
             z <= std::min(high.z, centre.z + ring); ++z) {
          if (std::max({std::abs(x - centre.x), std::abs(y - centre.y), std::abs(z - centre.z)}) !=
              ring) {
            continue;
          }
          const auto found = voxels_.find({x, y, z});
          if (found == voxels_.end()) continue;
          for (const MapPoint& point : found->second.points) {
            if (!point.has_normal) continue;
            const float distance_sq = (point.position - query_in_odom).squaredNorm();
            if (distance_sq < best_sq &&
                point.normal.dot(sensor_in_odom - point.position) > 0.0f) {
              best_sq = distance_sq;
              best = &point;
            }
          }
        }
      }
    }
    const float reach = static_cast<float>(ring) * voxel_size;
    if (best != nullptr && best_sq <= reach * reach) break;
  }
  if (best == nullptr) return std::nullopt;
  return MapPlane{best->position, best->normal};
}

std::vector<MapPlane> LocalMap::planes() const {
  std::vector<MapPlane> result;
  for (const auto& [key, voxel] : voxels_) {
    for (const MapPoint& point : voxel.points) {
      if (point.has_normal) result.push_back({point.position, point.normal});
    }
  }
  return result;
}

}  // namespace mlm::leader
