// Ray casting against the world mesh with a bounding volume hierarchy, and the height of the
// walkable surface under a point. ROS-free.
#pragma once

#include "multilevel_mapping/sim/mesh.hpp"

#include <optional>
#include <vector>

namespace mlm::sim {

/// The nearest surface a ray hits.
struct RayHit {
  double range_m = 0.0;   ///< distance from the ray origin [m]
  Vector3 point;          ///< hit point in the world frame [m]
  Vector3 normal;         ///< outward unit normal of the hit triangle (by its winding)
  SurfaceClass surface = SurfaceClass::kWall;
  LevelId level = 0;      ///< level of the hit triangle
};

/// Casts rays against a fixed set of triangles. The BVH splits at the median centroid along
/// the longest axis of the centroid bounds, with leaves of at most 4 triangles. Both `cast`
/// and `castBruteForce` return the nearest hit with the same tie rule (lowest triangle index
/// at equal range), so they agree exactly. Immutable after construction: the const methods may
/// be called from several threads at once.
class RayCaster {
 public:
  explicit RayCaster(std::vector<Triangle> triangles);

  /// Nearest hit with range in (0, max_range_m] along `unit_direction` (must have norm 1),
  /// or nullopt when nothing is hit within range.
  std::optional<RayHit> cast(const Vector3& origin, const Vector3& unit_direction,
                             double max_range_m) const;
  /// Same result as `cast`, by testing every triangle (for tests and benchmarks).
  std::optional<RayHit> castBruteForce(const Vector3& origin, const Vector3& unit_direction,
                                       double max_range_m) const;

  /// The walkable surface under `xy`: casts straight down from z_reference + step_up_m and
  /// returns the first upward-facing kFloor or kRamp triangle, ignoring everything else (so a
  /// robot under a mezzanine stays on its floor, and one next to a box stays on the floor).
  /// nullopt over a hole.
  std::optional<RayHit> surfaceHit(const Vector2& xy, double z_reference_m,
                                   double step_up_m = 0.3) const;
  /// z [m] of `surfaceHit`.
  std::optional<double> surfaceHeight(const Vector2& xy, double z_reference_m,
                                      double step_up_m = 0.3) const;

  const std::vector<Triangle>& triangles() const { return triangles_; }

 private:
  // Plain C arrays rather than Eigen or std::array in the hot loops: it keeps unoptimised
  // (Debug) builds usable, where every operator call is a real call (a factor of ~50).
  struct Node {
    double min[3];
    double max[3];
    std::uint32_t first = 0;  ///< leaf: first entry in order_; inner: index of the left child
    std::uint32_t count = 0;  ///< leaf: number of triangles; 0 for an inner node
  };
  /// Edges of one triangle as Moller-Trumbore uses them.
  struct Prepared {
    double a[3];
    double e1[3];
    double e2[3];
  };

  std::uint32_t build(std::uint32_t first, std::uint32_t count,
                      const std::vector<Vector3>& centroids);
  template <class Accept>
  std::optional<RayHit> traverse(const Vector3& origin, const Vector3& direction,
                                 double max_range_m, const Accept& accept) const;
  std::optional<RayHit> makeHit(const Vector3& origin, const Vector3& direction, double range_m,
                                std::uint32_t index) const;

  std::vector<Triangle> triangles_;
  std::vector<Prepared> prepared_;
  std::vector<Vector3> normals_;
  std::vector<std::uint32_t> order_;  ///< triangle indices in leaf order
  std::vector<Node> nodes_;           ///< nodes_[0] is the root
};

}  // namespace mlm::sim
