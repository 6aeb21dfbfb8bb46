#include "multilevel_mapping/sim/geometry2d.hpp"

#include <limits>
#include <stdexcept>

namespace mlm::sim {
namespace {

// Orientation of c relative to the line a -> b: +1 left, -1 right, 0 collinear.
int orientation(const Vector2& a, const Vector2& b, const Vector2& c) {
  const double value = cross2(b - a, c - a);
  if (value > 0.0) return 1;
  if (value < 0.0) return -1;
  return 0;
}

bool onSegment(const Vector2& a, const Vector2& b, const Vector2& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) &&
         std::min(a.y(), b.y()) <= p.y() && p.y() <= std::max(a.y(), b.y());
}

// Whether p lies inside or on the CCW triangle (a, b, c).
bool inTriangle(const Vector2& p, const Vector2& a, const Vector2& b, const Vector2& c) {
  return cross2(b - a, p - a) >= 0.0 && cross2(c - b, p - b) >= 0.0 && cross2(a - c, p - c) >= 0.0;
}

}  // namespace

double signedArea(const std::vector<Vector2>& polygon) {
  double twice_area = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    twice_area += cross2(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * twice_area;
}

double distanceToSegment(const Vector2& p, const Vector2& a, const Vector2& b) {
  const Vector2 ab = b - a;
  const double length_sq = ab.squaredNorm();
  if (length_sq == 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / length_sq, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

bool segmentsIntersect(const Vector2& a, const Vector2& b, const Vector2& c, const Vector2& d) {
  const int o1 = orientation(a, b, c);
  const int o2 = orientation(a, b, d);
  const int o3 = orientation(c, d, a);
  const int o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && onSegment(a, b, c)) || (o2 == 0 && onSegment(a, b, d)) ||
         (o3 == 0 && onSegment(c, d, a)) || (o4 == 0 && onSegment(c, d, b));
}

double segmentDistance(const Vector2& a, const Vector2& b, const Vector2& c, const Vector2& d) {
  if (segmentsIntersect(a, b, c, d)) return 0.0;
  return std::min({distanceToSegment(a, c, d), distanceToSegment(b, c, d),
                   distanceToSegment(c, a, b), distanceToSegment(d, a, b)});
}

bool pointInPolygon(const Vector2& p, const std::vector<Vector2>& polygon) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vector2& u = polygon[i];
    const Vector2& v = polygon[j];
    if ((u.y() > p.y()) != (v.y() > p.y()) &&
        p.x() < (v.x() - u.x()) * (p.y() - u.y()) / (v.y() - u.y()) + u.x()) {
      inside = !inside;
    }
  }
  return inside;
}

double distanceToOutline(const Vector2& p, const std::vector<Vector2>& polygon) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    best = std::min(best, distanceToSegment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  }
  return best;
}

std::optional<std::pair<std::size_t, std::size_t>> findSelfIntersection(
    const std::vector<Vector2>& polygon) {
  const std::size_t n = polygon.size();
  auto edge = [&](std::size_t i) { return std::make_pair(polygon[i], polygon[(i + 1) % n]); };
  for (std::size_t i = 0; i < n; ++i) {
    if (edge(i).first == edge(i).second) return std::make_pair(i, i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const auto [a, b] = edge(i);
      const auto [c, d] = edge(j);
      const bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
      if (!adjacent) {
        if (segmentsIntersect(a, b, c, d)) return std::make_pair(i, j);
        continue;
      }
      // Adjacent edges share one vertex; they overlap only when they fold back collinearly.
      const Vector2 shared = (j == i + 1) ? b : a;
      const Vector2 u = ((j == i + 1) ? a : b) - shared;
      const Vector2 v = ((j == i + 1) ? d : c) - shared;
      if (cross2(u, v) == 0.0 && u.dot(v) > 0.0) return std::make_pair(i, j);
    }
  }
  return std::nullopt;
}

std::vector<std::array<std::size_t, 3>> triangulatePolygon(const std::vector<Vector2>& polygon) {
  std::vector<std::size_t> ring(polygon.size());
  for (std::size_t i = 0; i < ring.size(); ++i) ring[i] = i;
  if (signedArea(polygon) < 0.0) std::reverse(ring.begin(), ring.end());
  std::vector<std::array<std::size_t, 3>> triangles;
  while (ring.size() >= 3) {
    bool clipped = false;
    for (std::size_t k = 0; k < ring.size() && !clipped; ++k) {
      const std::size_t ip = ring[(k + ring.size() - 1) % ring.size()];
      const std::size_t ic = ring[k];
      const std::size_t in = ring[(k + 1) % ring.size()];
      const Vector2& a = polygon[ip];
      const Vector2& b = polygon[ic];
      const Vector2& c = polygon[in];
      const double turn = cross2(b - a, c - b);
      if (turn == 0.0) {  // a collinear vertex adds no area: drop it
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
        clipped = true;
        break;
      }
      if (turn < 0.0) continue;  // reflex vertex
      bool empty = true;
      for (const std::size_t other : ring) {
        if (other == ip || other == ic || other == in) continue;
        if (polygon[other] == a || polygon[other] == b || polygon[other] == c) continue;
        if (inTriangle(polygon[other], a, b, c)) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      triangles.push_back({ip, ic, in});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
      clipped = true;
    }
    if (!clipped) throw std::invalid_argument("triangulatePolygon: the polygon is not simple");
  }
  return triangles;
}

std::array<Vector2, 4> rectangleCorners(const Vector2& center, const Vector2& size,
                                        double yaw_rad) {
  const Eigen::Rotation2Dd rotation(yaw_rad);
  const Vector2 h = 0.5 * size;
  return {center + rotation * Vector2(-h.x(), -h.y()), center + rotation * Vector2(h.x(), -h.y()),
          center + rotation * Vector2(h.x(), h.y()), center + rotation * Vector2(-h.x(), h.y())};
}

double distanceToRectangle(const Vector2& p, const std::array<Vector2, 4>& corners) {
  if (inTriangle(p, corners[0], corners[1], corners[2]) ||
      inTriangle(p, corners[0], corners[2], corners[3])) {
    return 0.0;
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 4; ++i) {
    best = std::min(best, distanceToSegment(p, corners[i], corners[(i + 1) % 4]));
  }
  return best;
}

double segmentDistanceToRectangle(const Vector2& a, const Vector2& b,
                                  const std::array<Vector2, 4>& corners) {
  double best = std::min(distanceToRectangle(a, corners), distanceToRectangle(b, corners));
  for (std::size_t i = 0; i < 4; ++i) {
    best = std::min(best, segmentDistance(a, b, corners[i], corners[(i + 1) % 4]));
  }
  return best;
}

}  // namespace mlm::sim
