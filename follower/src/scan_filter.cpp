#include "multilevel_mapping/follower/scan_filter.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <utility>

namespace mlm::follower {
namespace {

// Exact predicates keep the triangulation valid for nearly collinear points (a wall seen
// head-on); the constructions (lengths) need no exactness.
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_2<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;
using VertexHandle = Delaunay::Vertex_handle;

constexpr std::ptrdiff_t kNone = -1;

// The valid returns of a scan as points in the LiDAR frame.
struct ScanPoints {
  std::vector<Vector2> point;    // per beam; meaningless where !valid
  std::vector<double> range;     // per beam [m]
  std::vector<double> spacing;   // expected neighbour spacing per beam [m]
  std::vector<std::uint8_t> valid;
  bool full_turn = false;        // the last beam neighbours the first

  std::size_t size() const { return valid.size(); }
  // The beam `offset` steps from `beam`, or kNone past an end of a partial scan.
  std::ptrdiff_t neighbour(std::size_t beam, std::ptrdiff_t offset) const {
    const auto n = static_cast<std::ptrdiff_t>(size());
    const std::ptrdiff_t j = static_cast<std::ptrdiff_t>(beam) + offset;
    if (full_turn) return ((j % n) + n) % n;
    return j >= 0 && j < n ? j : kNone;
  }
  bool validAt(std::ptrdiff_t beam) const {
    return beam != kNone && valid[static_cast<std::size_t>(beam)] != 0;
  }
  // Beams between a and b, the short way round on a full turn.
  std::size_t beamsApart(std::size_t a, std::size_t b) const {
    const std::size_t d = a > b ? a - b : b - a;
    return full_turn ? std::min(d, size() - d) : d;
  }
  Kernel::Point_2 site(std::size_t beam) const {
    return {point[beam].x(), point[beam].y()};
  }
};

ScanPoints toPoints(const Scan& scan, const ScanFilterConfig& config) {
  ScanPoints points;
  const std::size_t n = scan.ranges_m.size();
  points.point.resize(n, Vector2::Zero());
  points.range.resize(n, 0.0);
  points.spacing.resize(n, 0.0);
  points.valid.resize(n, 0);
  const double step = std::abs(scan.angle_increment_rad);
  // Half a step of slack: drivers round the increment.
  points.full_turn = n >= 3 && static_cast<double>(n) * step >= 2.0 * M_PI - 0.5 * step;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r < scan.range_min_m || r > scan.range_max_m) continue;
    const double angle = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    points.point[i] = Vector2(r * std::cos(angle), r * std::sin(angle));
    points.range[i] = r;
    // Adjacent beams on a surface facing the sensor land r * step apart; surfaces seen at an
    // angle spread them further, which the factors on this spacing allow for.
    points.spacing[i] = std::max(r * step, config.min_spacing_m);
    points.valid[i] = 1;
  }
  return points;
}

// One vertex per distinct point, info = beam index. `vertex_of[beam]` is null for a beam that
// is invalid or coincides with another beam's point (CGAL keeps one vertex per location).
// Inserted in beam order, each located from the previous vertex: adjacent beams mostly land
// close together, which makes the walk short without CGAL's spatial sort.
void triangulate(const ScanPoints& points, Delaunay& triangulation,
                 std::vector<VertexHandle>& vertex_of) {
  vertex_of.assign(points.size(), VertexHandle());
  Delaunay::Face_handle hint;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points.valid[i]) continue;
    const std::size_t before = triangulation.number_of_vertices();
    const VertexHandle v = triangulation.insert(points.site(i), hint);
    if (triangulation.number_of_vertices() == before) continue;  // coincident: keep the first
    v->info() = static_cast<std::uint32_t>(i);
    vertex_of[i] = v;
    hint = v->face();
  }
}

// Union-find over beam indices: the groups of linked points.
class Groups {
 public:
  explicit Groups(std::size_t n) : parent_(n), size_(n, 1) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t find(std::size_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  void join(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }
  std::size_t sizeOf(std::size_t a) { return size_[find(a)]; }

 private:
  std::vector<std::size_t> parent_;
  std::vector<std::size_t> size_;
};

// Joins the ends of every Delaunay edge shorter than the link length between beams at most
// max_link_beams apart. The Delaunay graph holds every point's nearest neighbour, so without
// the beam limit these would be the groups of single-linkage clustering at that length. The
// limit stops returns scattered in range along adjacent beams, which lie close together near
// the sensor, from chaining into a group by links that skip back and forth along the beams.
Groups linkGroups(const Delaunay& triangulation, const std::vector<VertexHandle>& vertex_of,
                  const ScanPoints& points, const ScanFilterConfig& config) {
  Groups groups(points.size());
  const auto max_beams = static_cast<std::size_t>(config.max_link_beams);
  for (auto e = triangulation.finite_edges_begin(); e != triangulation.finite_edges_end(); ++e) {
    const std::size_t a = e->first->vertex(Delaunay::cw(e->second))->info();
    const std::size_t b = e->first->vertex(Delaunay::ccw(e->second))->info();
    if (points.beamsApart(a, b) > max_beams) continue;
    const double link =
        config.link_spacing_factor * std::max(points.spacing[a], points.spacing[b]) +
        config.link_noise_m;
    if ((points.point[a] - points.point[b]).squaredNorm() <= link * link) groups.join(a, b);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points.valid[i] && vertex_of[i] == VertexHandle()) {
      groups.join(i, triangulation.nearest_vertex(points.site(i))->info());  // coincident twin
    }
  }
  return groups;
}

// The range at which the beam through `point` meets the line through `a` and `b`; NaN when it
// runs parallel to the line or meets it behind the sensor.
double rangeOnLine(const Vector2& point, const Vector2& a, const Vector2& b) {
  const Vector2 direction = point.normalized();
  const Vector2 along = b - a;
  const double denominator = direction.x() * along.y() - direction.y() * along.x();
  const double range = (a.x() * along.y() - a.y() * along.x()) / denominator;
  return std::isfinite(range) && range > 0.0 ? range : std::numeric_limits<double>::quiet_NaN();
}

// Whether the line through points a and b meets the beam of point i within line_tolerance_m of
// its range. Ranges rather than distances from the line are compared because at a grazing
// angle the range noise lies almost along the surface, and a distance would hide it.
bool onLine(const ScanPoints& points, std::size_t i, std::size_t a, std::size_t b,
            const ScanFilterConfig& config) {
  return std::abs(rangeOnLine(points.point[i], points.point[a], points.point[b]) -
                  points.range[i]) <= config.line_tolerance_m;
}

// Per beam: whether it belongs to a run of line_run_beams adjacent valid beams whose points
// lie on one line (the line through the outer two meets the inner beams within
// line_tolerance_m). A surface seen at a grazing angle has returns far apart, so its points may
// link to nothing, but they lie on such runs.
std::vector<std::uint8_t> onLineRuns(const ScanPoints& points, const ScanFilterConfig& config) {
  const auto length = static_cast<std::size_t>(std::max(config.line_run_beams, 3));
  const std::size_t n = points.size();
  std::vector<std::uint8_t> on_line(n, 0);
  if (n < length) return on_line;
  const std::size_t starts = points.full_turn ? n : n - length + 1;
  std::vector<std::size_t> run(length);
  for (std::size_t first = 0; first < starts; ++first) {
    bool straight = true;
    for (std::size_t k = 0; k < length && straight; ++k) {
      const std::ptrdiff_t j = points.neighbour(first, static_cast<std::ptrdiff_t>(k));
      straight = points.validAt(j);
      run[k] = straight ? static_cast<std::size_t>(j) : 0;
    }
    for (std::size_t k = 1; k + 1 < length && straight; ++k) {
      straight = onLine(points, run[k], run.front(), run.back(), config);
    }
    if (!straight) continue;
    for (const std::size_t i : run) on_line[i] = 1;
  }
  return on_line;
}

// Whether point i, whose two beam neighbours are both in its group, lies on their line or on
// the line of the next two on one side (then it is a corner between two straight faces).
bool smoothAt(const ScanPoints& points, Groups& groups, std::size_t i,
              const ScanFilterConfig& config) {
  const std::size_t root = groups.find(i);
  const auto at = [&](std::ptrdiff_t offset) {
    const std::ptrdiff_t j = points.neighbour(i, offset);
    return points.validAt(j) && groups.find(static_cast<std::size_t>(j)) == root
               ? j
               : kNone;
  };
  const auto before = static_cast<std::size_t>(at(-1));
  const auto after = static_cast<std::size_t>(at(+1));
  if (onLine(points, i, before, after, config)) return true;
  const std::ptrdiff_t before2 = at(-2);
  if (before2 != kNone && onLine(points, i, before, static_cast<std::size_t>(before2), config)) {
    return true;
  }
  const std::ptrdiff_t after2 = at(+2);
  return after2 != kNone && onLine(points, i, after, static_cast<std::size_t>(after2), config);
}

// Per group root: whether the group is a surface. Groups of min_cluster_points or more are.
// Smaller ones are when they have at least as many points as an object of min_object_size_m
// gives at their range, and at least 3 (far away even a wall gives only a few points between
// gaps), and are smooth (smoothAt holds for each point with both beam neighbours in the group):
// spurious returns scatter in range, surfaces are smooth to within the range noise.
std::vector<std::uint8_t> surfaceGroups(const ScanPoints& points, Groups& groups,
                                        const ScanFilterConfig& config) {
  const std::size_t n = points.size();
  const auto large = static_cast<std::size_t>(config.min_cluster_points);
  std::vector<std::uint8_t> interior(n, 0);  // per root: a point has both neighbours in it
  std::vector<std::uint8_t> rough(n, 0);     // per root: such a point is off their line
  std::vector<double> spacing(n, std::numeric_limits<double>::infinity());  // per root: least
  for (std::size_t i = 0; i < n; ++i) {
    if (!points.valid[i]) continue;
    const std::size_t root = groups.find(i);
    spacing[root] = std::min(spacing[root], points.spacing[i]);
    const std::ptrdiff_t before = points.neighbour(i, -1);
    const std::ptrdiff_t after = points.neighbour(i, +1);
    if (groups.sizeOf(root) >= large || !points.validAt(before) || !points.validAt(after)) {
      continue;
    }
    const auto b = static_cast<std::size_t>(before);
    const auto a = static_cast<std::size_t>(after);
    if (groups.find(b) != root || groups.find(a) != root) continue;
    interior[root] = 1;
    if (!smoothAt(points, groups, i, config)) rough[root] = 1;
  }
  std::vector<std::uint8_t> surface(n, 0);
  for (std::size_t root = 0; root < n; ++root) {
    if (!points.valid[root] || groups.find(root) != root) continue;
    const auto size = static_cast<double>(groups.sizeOf(root));
    const double needed = std::max(3.0, std::ceil(config.min_object_size_m / spacing[root]));
    surface[root] = size >= static_cast<double>(large) ||
                    (size >= needed && interior[root] && !rough[root]);
  }
  return surface;
}

// A return whose range lies between those of its beam neighbours, far from both: the beam
// straddled a depth edge and the sensor averaged the two surfaces.
bool isMixedPixel(const ScanPoints& points, std::size_t beam, const ScanFilterConfig& config) {
  const std::ptrdiff_t before = points.neighbour(beam, -1);
  const std::ptrdiff_t after = points.neighbour(beam, +1);
  if (!points.validAt(before) || !points.validAt(after)) return false;
  const double r = points.range[beam];
  const double r_before = points.range[static_cast<std::size_t>(before)];
  const double r_after = points.range[static_cast<std::size_t>(after)];
  const double jump = config.mixed_pixel_jump_factor * points.spacing[beam] + config.link_noise_m;
  return std::min(std::abs(r - r_before), std::abs(r - r_after)) > jump &&
         (r - r_before) * (r - r_after) < 0.0;
}

// Removes, in beam order, each kept point that lies closer than thin_spacing_m to an earlier
// kept point among its Delaunay neighbours, or to the kept point that removed such a neighbour;
// in the Voronoi diagram these are the points whose cells are narrower than the target spacing.
// Following the removed neighbours keeps the thinning going along a dense run of returns.
void thin(const Delaunay& triangulation, const std::vector<VertexHandle>& vertex_of,
          const ScanPoints& points, double spacing_m, ScanFilterResult& result) {
  std::vector<std::ptrdiff_t> thinned_by(points.size(), kNone);
  std::vector<std::uint8_t> decided(points.size(), 0);
  const double limit = spacing_m * spacing_m;
  const auto tooClose = [&](std::size_t beam, std::ptrdiff_t other) {
    return other != kNone && result.keep[static_cast<std::size_t>(other)] &&
           decided[static_cast<std::size_t>(other)] &&
           (points.point[beam] - points.point[static_cast<std::size_t>(other)]).squaredNorm() <
               limit;
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!result.keep[i]) continue;
    std::ptrdiff_t by = kNone;
    if (vertex_of[i] == VertexHandle()) {
      // A coincident twin: thinned when its vertex's beam was kept before it.
      const auto twin =
          static_cast<std::ptrdiff_t>(triangulation.nearest_vertex(points.site(i))->info());
      if (tooClose(i, twin)) by = twin;
    } else if (triangulation.dimension() >= 1) {
      auto u = triangulation.incident_vertices(vertex_of[i]);
      const auto end = u;
      do {
        if (triangulation.is_infinite(u)) continue;
        const auto other = static_cast<std::ptrdiff_t>(u->info());
        if (tooClose(i, other)) {
          by = other;
        } else if (tooClose(i, thinned_by[u->info()])) {
          by = thinned_by[u->info()];
        }
      } while (by == kNone && ++u != end);
    }
    decided[i] = 1;
    if (by == kNone) continue;
    result.keep[i] = 0;
    thinned_by[i] = by;
    ++result.thinned;
  }
}

}  // namespace

void loadScanFilterConfig(ConfigReader& reader, ScanFilterConfig& config) {
  reader.get("min_spacing_m", config.min_spacing_m);
  reader.get("link_spacing_factor", config.link_spacing_factor);
  reader.get("link_noise_m", config.link_noise_m);
  reader.get("max_link_beams", config.max_link_beams);
  reader.get("min_cluster_points", config.min_cluster_points);
  reader.get("min_object_size_m", config.min_object_size_m);
  reader.get("line_tolerance_m", config.line_tolerance_m);
  reader.get("line_run_beams", config.line_run_beams);
  reader.get("mixed_pixel_jump_factor", config.mixed_pixel_jump_factor);
  reader.get("thin_spacing_m", config.thin_spacing_m);
  reader.rejectUnknownKeys();
  if (!(config.min_spacing_m > 0.0)) reader.fail("min_spacing_m", "must be positive");
  if (!(config.link_spacing_factor > 0.0)) reader.fail("link_spacing_factor", "must be positive");
  if (!(config.link_noise_m >= 0.0)) reader.fail("link_noise_m", "must not be negative");
  if (config.max_link_beams < 1) reader.fail("max_link_beams", "must be at least 1");
  if (config.min_cluster_points < 1) reader.fail("min_cluster_points", "must be at least 1");
  if (!(config.min_object_size_m >= 0.0)) {
    reader.fail("min_object_size_m", "must not be negative");
  }
  if (!(config.line_tolerance_m >= 0.0)) reader.fail("line_tolerance_m", "must not be negative");
  if (config.line_run_beams < 3 || config.line_run_beams > 16) {
    reader.fail("line_run_beams", "must be in [3, 16]");
  }
  if (!(config.mixed_pixel_jump_factor > 0.0)) {
    reader.fail("mixed_pixel_jump_factor", "must be positive");
  }
  if (!(config.thin_spacing_m >= 0.0)) reader.fail("thin_spacing_m", "must not be negative");
}

ScanFilterResult filterScan(const Scan& scan, const ScanFilterConfig& config) {
  ScanFilterResult result;
  // 1. Valid returns as points, each with the spacing its neighbours should have.
  const ScanPoints points = toPoints(scan, config);
  result.keep = points.valid;
  // 2. Delaunay triangulation of the points; its short edges link them into groups.
  Delaunay triangulation;
  std::vector<VertexHandle> vertex_of;
  triangulate(points, triangulation, vertex_of);
  Groups groups = linkGroups(triangulation, vertex_of, points, config);
  const std::vector<std::uint8_t> surface = surfaceGroups(points, groups, config);
  // 3. Keep points on straight runs of beams; remove mixed pixels and non-surface groups.
  const std::vector<std::uint8_t> on_line = onLineRuns(points, config);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points.valid[i]) {
      ++result.invalid;
      continue;
    }
    if (on_line[i]) continue;
    if (isMixedPixel(points, i, config)) {
      ++result.mixed_pixel;
    } else if (surface[groups.find(i)]) {
      continue;
    } else if (groups.sizeOf(i) == 1) {
      ++result.isolated;
    } else {
      ++result.cluster;
    }
    result.keep[i] = 0;
  }
  // 4. Optionally even out the density where returns crowd (close to the sensor).
  if (config.thin_spacing_m > 0.0) {
    thin(triangulation, vertex_of, points, config.thin_spacing_m, result);
  }
  result.kept = static_cast<std::size_t>(std::count(result.keep.begin(), result.keep.end(), 1));
  return result;
}

}  // namespace mlm::follower
