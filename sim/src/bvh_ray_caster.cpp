#include "multilevel_mapping/sim/ray_caster.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace mlm::sim {
namespace {

constexpr std::uint32_t kLeafSize = 4;
// Tolerances: barycentric slack closes cracks between neighbours; boxes are padded so that the
// BVH never drops a hit that the slack admits (which keeps it equal to brute force).
constexpr double kBarycentricSlack = 1e-9;
constexpr double kBoxPadding = 1e-7;
constexpr double kMinRange = 1e-9;
constexpr double kMiss = std::numeric_limits<double>::infinity();

struct Triple {
  double v[3];
};

struct Ray {
  Triple origin;
  Triple direction;
  Triple inverse;
};

struct StackEntry {
  std::uint32_t node;
  double t_enter;
};

Triple toTriple(const Vector3& v) { return {{v.x(), v.y(), v.z()}}; }

void store(const Vector3& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

// Moller-Trumbore; +infinity on a miss.
double intersect(const double* a, const double* e1, const double* e2, const Ray& ray) {
  const double* d = ray.direction.v;
  const double p[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2],
                       d[0] * e2[1] - d[1] * e2[0]};
  const double det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
  if (det > -1e-14 && det < 1e-14) return kMiss;
  const double inv_det = 1.0 / det;
  const double s[3] = {ray.origin.v[0] - a[0], ray.origin.v[1] - a[1], ray.origin.v[2] - a[2]};
  const double u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inv_det;
  if (u < -kBarycentricSlack || u > 1.0 + kBarycentricSlack) return kMiss;
  const double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2],
                       s[0] * e1[1] - s[1] * e1[0]};
  const double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inv_det;
  if (v < -kBarycentricSlack || u + v > 1.0 + kBarycentricSlack) return kMiss;
  const double t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv_det;
  return t > kMinRange ? t : kMiss;
}

// Slab test: entry distance of the ray into the box within [0, t_max], or +infinity. Where the
// direction is 0 the inverse is a huge finite number (see makeRay), so parallel rays need no
// branch and never make 0 * inf = NaN; boxes are padded beyond their triangles, so a ray lying
// exactly in a box's face plane loses no hit.
double enterBox(const double* min, const double* max, const Ray& ray, double t_max) {
  double t_near = 0.0;
  double t_far = t_max;
  for (int axis = 0; axis < 3; ++axis) {
    const double t0 = (min[axis] - ray.origin.v[axis]) * ray.inverse.v[axis];
    const double t1 = (max[axis] - ray.origin.v[axis]) * ray.inverse.v[axis];
    const double lo = t0 < t1 ? t0 : t1;
    const double hi = t0 < t1 ? t1 : t0;
    t_near = lo > t_near ? lo : t_near;
    t_far = hi < t_far ? hi : t_far;
  }
  return t_near <= t_far ? t_near : kMiss;
}

Ray makeRay(const Vector3& origin, const Vector3& direction) {
  Ray ray{toTriple(origin), toTriple(direction), {}};
  for (int axis = 0; axis < 3; ++axis) {
    const double d = ray.direction.v[axis];
    ray.inverse.v[axis] = d != 0.0 ? 1.0 / d : 1e300;
  }
  return ray;
}

}  // namespace

BvhRayCaster::BvhRayCaster(std::vector<Triangle> triangles)
    : RayCaster(std::move(triangles)) {
  if (this->triangles().size() >= std::numeric_limits<std::uint32_t>::max() / 2) {
    throw std::invalid_argument("BvhRayCaster: too many triangles");
  }
  std::vector<Vector3> centroids;
  for (const Triangle& t : this->triangles()) {
    Prepared& p = prepared_.emplace_back();
    store(t.a, p.a);
    store(t.b - t.a, p.e1);
    store(t.c - t.a, p.e2);
    centroids.push_back((t.a + t.b + t.c) / 3.0);
  }
  order_.resize(this->triangles().size());
  std::iota(order_.begin(), order_.end(), 0u);
  nodes_.reserve(2 * this->triangles().size() / kLeafSize + 2);
  build(0, static_cast<std::uint32_t>(this->triangles().size()), centroids);
}

std::uint32_t BvhRayCaster::build(std::uint32_t first, std::uint32_t count,
                                  const std::vector<Vector3>& centroids) {
  const auto node_index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Vector3 min = Vector3::Constant(std::numeric_limits<double>::infinity());
  Vector3 max = -min;
  Vector3 c_min = min;
  Vector3 c_max = max;
  for (std::uint32_t k = first; k < first + count; ++k) {
    const Triangle& t = triangles()[order_[k]];
    min = min.cwiseMin(t.a).cwiseMin(t.b).cwiseMin(t.c);
    max = max.cwiseMax(t.a).cwiseMax(t.b).cwiseMax(t.c);
    c_min = c_min.cwiseMin(centroids[order_[k]]);
    c_max = c_max.cwiseMax(centroids[order_[k]]);
  }
  store(min - Vector3::Constant(kBoxPadding), nodes_[node_index].min);
  store(max + Vector3::Constant(kBoxPadding), nodes_[node_index].max);
  if (count <= kLeafSize) {
    nodes_[node_index].first = first;
    nodes_[node_index].count = count;
    return node_index;
  }
  int axis = 0;
  (c_max - c_min).maxCoeff(&axis);
  const auto begin = order_.begin() + first;
  const auto middle = begin + count / 2;
  // Ties broken by index so that the tree does not depend on the std::nth_element details.
  std::nth_element(begin, middle, begin + count, [&](std::uint32_t l, std::uint32_t r) {
    const double cl = centroids[l][axis];
    const double cr = centroids[r][axis];
    return cl < cr || (cl == cr && l < r);
  });
  build(first, count / 2, centroids);  // the left child is node_index + 1
  const std::uint32_t right = build(first + count / 2, count - count / 2, centroids);
  nodes_[node_index].first = right;
  return node_index;
}

template <class Accept>
std::optional<RayHit> BvhRayCaster::traverse(const Vector3& origin, const Vector3& direction,
                                             double max_range_m, const Accept& accept) const {
  if (nodes_.empty() || prepared_.empty()) return std::nullopt;
  const Ray ray = makeRay(origin, direction);
  double best_t = max_range_m;
  std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
  StackEntry stack[64];  // the tree is balanced: depth ~ log2(n / 4) + 1
  std::size_t size = 0;
  const double root_t = enterBox(nodes_[0].min, nodes_[0].max, ray, best_t);
  if (root_t != kMiss) stack[size++] = {0u, root_t};
  while (size > 0) {
    const StackEntry entry = stack[--size];
    if (entry.t_enter > best_t) continue;
    const Node& node = nodes_[entry.node];
    if (node.count > 0) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
        const std::uint32_t tri = order_[k];
        if (!accept(tri)) continue;
        const Prepared& p = prepared_[tri];
        const double t = intersect(p.a, p.e1, p.e2, ray);
        if (t == kMiss) continue;
        if (t < best_t || (t == best_t && tri < best)) {
          best_t = t;
          best = tri;
        }
      }
      continue;
    }
    // Push the farther child first so that the nearer one is searched (and shrinks best_t)
    // before it.
    const std::uint32_t left = entry.node + 1;
    const std::uint32_t right = node.first;
    const double t_left = enterBox(nodes_[left].min, nodes_[left].max, ray, best_t);
    const double t_right = enterBox(nodes_[right].min, nodes_[right].max, ray, best_t);
    const bool left_first = t_left <= t_right;
    const StackEntry near = left_first ? StackEntry{left, t_left} : StackEntry{right, t_right};
    const StackEntry far = left_first ? StackEntry{right, t_right} : StackEntry{left, t_left};
    if (far.t_enter != kMiss) stack[size++] = far;
    if (near.t_enter != kMiss) stack[size++] = near;
  }
  if (best == std::numeric_limits<std::uint32_t>::max()) return std::nullopt;
  return makeHit(origin, direction, best_t, best);
}

std::optional<RayHit> BvhRayCaster::cast(const Vector3& origin, const Vector3& unit_direction,
                                         double max_range_m) const {
  return traverse(origin, unit_direction, max_range_m, [](std::uint32_t) { return true; });
}

std::optional<RayHit> BvhRayCaster::castBruteForce(const Vector3& origin,
                                                   const Vector3& unit_direction,
                                                   double max_range_m) const {
  const Ray ray = makeRay(origin, unit_direction);
  double best_t = max_range_m;
  std::optional<std::uint32_t> best;
  for (std::uint32_t tri = 0; tri < prepared_.size(); ++tri) {
    const Prepared& p = prepared_[tri];
    const double t = intersect(p.a, p.e1, p.e2, ray);
    if (t == kMiss) continue;
    // In index order a tie never replaces the earlier triangle, as in `traverse`.
    if (t < best_t || (t == best_t && !best)) {
      best_t = t;
      best = tri;
    }
  }
  if (!best) return std::nullopt;
  return makeHit(origin, unit_direction, best_t, *best);
}

std::optional<RayHit> BvhRayCaster::castAccepting(const Vector3& origin,
                                                  const Vector3& unit_direction,
                                                  double max_range_m,
                                                  const std::vector<std::uint8_t>& accepted) const {
  return traverse(origin, unit_direction, max_range_m,
                  [&accepted](std::uint32_t tri) { return accepted[tri] != 0; });
}

}  // namespace mlm::sim
