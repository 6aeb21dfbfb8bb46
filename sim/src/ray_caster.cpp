#include "multilevel_mapping/sim/ray_caster.hpp"

#include <limits>

namespace mlm::sim {

RayCaster::RayCaster(std::vector<Triangle> triangles) : triangles_(std::move(triangles)) {
  normals_.reserve(triangles_.size());
  walkable_.reserve(triangles_.size());
  for (const Triangle& t : triangles_) {
    const Vector3 normal = (t.b - t.a).cross(t.c - t.a);
    normals_.push_back(normal.norm() > 0.0 ? Vector3(normal.normalized()) : Vector3::UnitZ());
    const bool walkable_surface =
        t.surface == SurfaceClass::kFloor || t.surface == SurfaceClass::kRamp;
    walkable_.push_back(walkable_surface && normals_.back().z() > 0.0 ? 1 : 0);
  }
}

RayCaster::~RayCaster() = default;

RayHit RayCaster::makeHit(const Vector3& origin, const Vector3& unit_direction, double range_m,
                          std::uint32_t index) const {
  RayHit hit;
  hit.range_m = range_m;
  hit.point = origin + range_m * unit_direction;
  hit.normal = normals_[index];
  hit.surface = triangles_[index].surface;
  hit.level = triangles_[index].level;
  hit.triangle = index;
  return hit;
}

void RayCaster::castMany(const Vector3* origins, const Vector3* unit_directions,
                         std::size_t count, double max_range_m,
                         std::optional<RayHit>* hits) const {
  for (std::size_t i = 0; i < count; ++i) {
    hits[i] = cast(origins[i], unit_directions[i], max_range_m);
  }
}

std::optional<RayHit> RayCaster::surfaceHit(const Vector2& xy, double z_reference_m,
                                            double step_up_m) const {
  const Vector3 origin(xy.x(), xy.y(), z_reference_m + step_up_m);
  return castAccepting(origin, -Vector3::UnitZ(), std::numeric_limits<double>::infinity(),
                       walkable_);
}

std::optional<double> RayCaster::surfaceHeight(const Vector2& xy, double z_reference_m,
                                               double step_up_m) const {
  const auto hit = surfaceHit(xy, z_reference_m, step_up_m);
  if (!hit) return std::nullopt;
  return hit->point.z();
}

std::unique_ptr<RayCaster> makeRayCaster(std::vector<Triangle> triangles,
                                         RayCasterBackend backend) {
  if (backend == RayCasterBackend::kBvh) {
    return std::make_unique<BvhRayCaster>(std::move(triangles));
  }
  return std::make_unique<EmbreeRayCaster>(std::move(triangles));
}

}  // namespace mlm::sim
