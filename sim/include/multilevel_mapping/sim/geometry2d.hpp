// Plane geometry for the world checks, the mesh builder and the evaluation: segments, polygons,
// rotated rectangles and ear-clipping triangulation. ROS-free, all lengths in metres.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <array>
#include <optional>
#include <utility>
#include <vector>

namespace mlm::sim {

/// A segment in the plane from `a` to `b`.
struct Segment2 {
  Vector2 a;  ///< first end [m]
  Vector2 b;  ///< second end [m]
};

/// z of the cross product of two plane vectors.
inline double cross2(const Vector2& u, const Vector2& v) { return u.x() * v.y() - u.y() * v.x(); }

/// Signed area [m^2] of a polygon (vertices in order, not repeated): positive when CCW.
double signedArea(const std::vector<Vector2>& polygon);

/// Distance [m] from `p` to the closed segment [a, b] (a point when a == b).
double distanceToSegment(const Vector2& p, const Vector2& a, const Vector2& b);

/// Whether the closed segments [a, b] and [c, d] share a point (touching counts).
bool segmentsIntersect(const Vector2& a, const Vector2& b, const Vector2& c, const Vector2& d);

/// Distance [m] between the closed segments [a, b] and [c, d]; 0 when they intersect.
double segmentDistance(const Vector2& a, const Vector2& b, const Vector2& c, const Vector2& d);

/// Whether `p` lies strictly inside the polygon (even-odd rule); points on the boundary may go
/// either way, so callers that care combine this with `distanceToOutline`.
bool pointInPolygon(const Vector2& p, const std::vector<Vector2>& polygon);

/// Distance [m] from `p` to the closed boundary of the polygon.
double distanceToOutline(const Vector2& p, const std::vector<Vector2>& polygon);

/// The first pair of edges (edge i runs from vertex i to vertex i + 1) that makes the polygon
/// non-simple: non-adjacent edges that touch, adjacent edges that fold back onto each other, or
/// a zero-length edge (reported as (i, i)). nullopt for a simple polygon.
std::optional<std::pair<std::size_t, std::size_t>> findSelfIntersection(
    const std::vector<Vector2>& polygon);

/// Triangulates a simple polygon (CCW or CW) by ear clipping. Returns vertex index triples, each
/// ordered CCW in the plane. Collinear vertices are dropped without a triangle. Throws
/// std::invalid_argument when no ear is left (the polygon is not simple).
std::vector<std::array<std::size_t, 3>> triangulatePolygon(const std::vector<Vector2>& polygon);

/// Corners, CCW, of the rectangle of `size` [m] centred on `center` and turned by `yaw_rad`.
std::array<Vector2, 4> rectangleCorners(const Vector2& center, const Vector2& size, double yaw_rad);

/// Distance [m] from `p` to the filled rectangle given by its CCW corners (0 inside).
double distanceToRectangle(const Vector2& p, const std::array<Vector2, 4>& corners);

/// Distance [m] from the segment [a, b] to the filled rectangle given by its CCW corners.
double segmentDistanceToRectangle(const Vector2& a, const Vector2& b,
                                  const std::array<Vector2, 4>& corners);

}  // namespace mlm::sim
