// Ray casting against the world mesh, and the height of the walkable surface under a point.
// One interface, two backends: Embree 3 (the default) and our own BVH. ROS-free; Embree stays
// out of this header.
#pragma once

#include "multilevel_mapping/sim/mesh.hpp"

#include <cstdint>
#include <memory>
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
  std::uint32_t triangle = 0;  ///< index into RayCaster::triangles() (for material, ramp)
};

/// Casts rays against a fixed set of triangles. Immutable after construction: the const
/// methods may be called from several threads at once. Where two triangles are hit at the same
/// range (a shared edge, coincident faces) which one is reported depends on the backend; the
/// range agrees to 1e-6 m.
class RayCaster {
 public:
  virtual ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Nearest hit with range in (0, max_range_m] along `unit_direction` (must have norm 1),
  /// or nullopt when nothing is hit within range.
  virtual std::optional<RayHit> cast(const Vector3& origin, const Vector3& unit_direction,
                                     double max_range_m) const = 0;
  /// As `cast`, but only triangles i with accepted[i] != 0 can be hit (the others are seen
  /// through). `accepted` must have one entry per triangle.
  virtual std::optional<RayHit> castAccepting(const Vector3& origin,
                                              const Vector3& unit_direction, double max_range_m,
                                              const std::vector<std::uint8_t>& accepted) const = 0;
  /// `count` casts at once: hits[i] = cast(origins[i], unit_directions[i], max_range_m). The
  /// default loops over `cast`; a backend may trace them together (faster, same results).
  virtual void castMany(const Vector3* origins, const Vector3* unit_directions,
                        std::size_t count, double max_range_m,
                        std::optional<RayHit>* hits) const;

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
  /// Outward unit normal of triangle `index` (+z for a degenerate one).
  const Vector3& normal(std::uint32_t index) const { return normals_[index]; }

 protected:
  explicit RayCaster(std::vector<Triangle> triangles);
  /// The hit on triangle `index` at `range_m` along the ray.
  RayHit makeHit(const Vector3& origin, const Vector3& unit_direction, double range_m,
                 std::uint32_t index) const;

 private:
  std::vector<Triangle> triangles_;
  std::vector<Vector3> normals_;
  std::vector<std::uint8_t> walkable_;  ///< per triangle: upward kFloor or kRamp
};

/// Our own BVH: splits at the median centroid along the longest axis of the centroid bounds,
/// with leaves of at most 4 triangles; Moller-Trumbore in double. `cast` and `castBruteForce`
/// return the nearest hit with the same tie rule (lowest triangle index at equal range), so
/// they agree exactly.
class BvhRayCaster final : public RayCaster {
 public:
  /// Throws std::invalid_argument on 2^31 triangles or more.
  explicit BvhRayCaster(std::vector<Triangle> triangles);

  std::optional<RayHit> cast(const Vector3& origin, const Vector3& unit_direction,
                             double max_range_m) const override;
  std::optional<RayHit> castAccepting(const Vector3& origin, const Vector3& unit_direction,
                                      double max_range_m,
                                      const std::vector<std::uint8_t>& accepted) const override;
  /// Same result as `cast`, by testing every triangle (for tests and benchmarks).
  std::optional<RayHit> castBruteForce(const Vector3& origin, const Vector3& unit_direction,
                                       double max_range_m) const;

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

  std::vector<Prepared> prepared_;
  std::vector<std::uint32_t> order_;  ///< triangle indices in leaf order
  std::vector<Node> nodes_;           ///< nodes_[0] is the root
};

/// Embree 3: one device (built on the calling thread) and one static scene of the triangles
/// per caster, with robust traversal so that rays through shared edges never leak. Embree
/// finds the triangle in single precision; the range is then recomputed in double against that
/// triangle's plane, so ranges match BvhRayCaster to ~1e-9 m. `castMany` traces packets of 16
/// (rtcIntersect16).
class EmbreeRayCaster final : public RayCaster {
 public:
  /// Throws std::runtime_error when Embree fails to create the device or build the scene.
  explicit EmbreeRayCaster(std::vector<Triangle> triangles);
  ~EmbreeRayCaster() override;

  std::optional<RayHit> cast(const Vector3& origin, const Vector3& unit_direction,
                             double max_range_m) const override;
  std::optional<RayHit> castAccepting(const Vector3& origin, const Vector3& unit_direction,
                                      double max_range_m,
                                      const std::vector<std::uint8_t>& accepted) const override;
  void castMany(const Vector3* origins, const Vector3* unit_directions, std::size_t count,
                double max_range_m, std::optional<RayHit>* hits) const override;

 private:
  struct Impl;
  /// The hit on Embree's triangle `index`, with the range refined in double; nullopt when the
  /// refined range leaves (0, max_range_m].
  std::optional<RayHit> refine(const Vector3& origin, const Vector3& unit_direction,
                               double max_range_m, float range_m, std::uint32_t index) const;

  std::unique_ptr<Impl> impl_;
};

enum class RayCasterBackend { kEmbree, kBvh };

/// A caster of the given backend over `triangles`; throws as that backend's constructor does.
std::unique_ptr<RayCaster> makeRayCaster(std::vector<Triangle> triangles,
                                         RayCasterBackend backend = RayCasterBackend::kEmbree);

}  // namespace mlm::sim
