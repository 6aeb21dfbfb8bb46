#include "multilevel_mapping/leader/edge_features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::leader {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct PolarPoint {
  float range = std::numeric_limits<float>::infinity();
  Eigen::Vector2f xy = Eigen::Vector2f::Zero();
};

// Total least squares line through points[first, last]: centroid and unit direction.
void fitLine(const std::vector<Eigen::Vector2f>& points, int first, int last,
             Eigen::Vector2f& centroid, Eigen::Vector2f& direction) {
  centroid.setZero();
  for (int i = first; i <= last; ++i) centroid += points[static_cast<std::size_t>(i)];
  centroid /= static_cast<float>(last - first + 1);
  Eigen::Matrix2f scatter = Eigen::Matrix2f::Zero();
  for (int i = first; i <= last; ++i) {
    const Eigen::Vector2f d = points[static_cast<std::size_t>(i)] - centroid;
    scatter += d * d.transpose();
  }
  // The eigenvector of the largest eigenvalue of a symmetric 2x2 matrix, in closed form.
  const float angle = 0.5f * std::atan2(2.0f * scatter(0, 1), scatter(0, 0) - scatter(1, 1));
  direction = Eigen::Vector2f(std::cos(angle), std::sin(angle));
}

float distanceToChord(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                      const Eigen::Vector2f& b) {
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  if (length < 1e-6f) return (p - a).norm();
  return std::abs(ab.x() * (p.y() - a.y()) - ab.y() * (p.x() - a.x())) / length;
}

// Iterative end-point fit (split and merge without the merge: neighbouring pieces of one
// segment that are collinear stay apart, which costs a feature but never joins two walls).
void splitIntoLines(const std::vector<Eigen::Vector2f>& points, int first, int last, int segment,
                    const EdgeFeatureConfig& config, std::vector<LineFeature>& lines) {
  if (last - first + 1 < config.min_line_points) return;
  int farthest = first;
  float farthest_distance = 0.0f;
  for (int i = first + 1; i < last; ++i) {
    const float d = distanceToChord(points[static_cast<std::size_t>(i)],
                                    points[static_cast<std::size_t>(first)],
                                    points[static_cast<std::size_t>(last)]);
    if (d > farthest_distance) {
      farthest_distance = d;
      farthest = i;
    }
  }
  if (farthest_distance > config.line_tolerance_m) {
    splitIntoLines(points, first, farthest, segment, config, lines);
    splitIntoLines(points, farthest, last, segment, config, lines);
    return;
  }
  Eigen::Vector2f centroid;
  Eigen::Vector2f direction;
  fitLine(points, first, last, centroid, direction);
  const auto project = [&](const Eigen::Vector2f& p) {
    return Eigen::Vector2f(centroid + direction * direction.dot(p - centroid));
  };
  LineFeature line;
  line.start = project(points[static_cast<std::size_t>(first)]);
  line.end = project(points[static_cast<std::size_t>(last)]);
  if ((line.end - line.start).norm() < config.min_line_length_m) return;
  line.orientation_rad = std::atan2(line.end.y() - line.start.y(), line.end.x() - line.start.x());
  line.points = last - first + 1;
  double sum_sq = 0.0;
  const Eigen::Vector2f normal(-direction.y(), direction.x());
  for (int i = first; i <= last; ++i) {
    const double d = normal.dot(points[static_cast<std::size_t>(i)] - centroid);
    sum_sq += d * d;
  }
  line.rms_m = static_cast<float>(std::sqrt(sum_sq / line.points));
  line.segment = segment;
  lines.push_back(line);
}

}  // namespace

void loadEdgeFeatureConfig(ConfigReader& reader, EdgeFeatureConfig& config) {
  reader.get("band_min_m", config.band_min_m);
  reader.get("band_max_m", config.band_max_m);
  reader.get("range_min_m", config.range_min_m);
  reader.get("range_max_m", config.range_max_m);
  reader.get("bin_rad", config.bin_rad);
  reader.get("split_min_m", config.split_min_m);
  reader.get("split_max_incidence_rad", config.split_max_incidence_rad);
  reader.get("split_noise_m", config.split_noise_m);
  reader.get("line_tolerance_m", config.line_tolerance_m);
  reader.get("min_line_points", config.min_line_points);
  reader.get("min_line_length_m", config.min_line_length_m);
  reader.get("scan_increment_rad", config.scan_increment_rad);
  reader.rejectUnknownKeys();
  if (!(config.band_max_m > config.band_min_m)) reader.fail("band_max_m", "must exceed band_min_m");
  if (!(config.range_min_m >= 0.0 && config.range_max_m > config.range_min_m)) {
    reader.fail("range_max_m", "needs 0 <= range_min_m < range_max_m");
  }
  if (!(config.bin_rad > 0.0 && config.bin_rad < kPi)) reader.fail("bin_rad", "must be in (0, pi)");
  if (!(config.scan_increment_rad > 0.0 && config.scan_increment_rad < kPi)) {
    reader.fail("scan_increment_rad", "must be in (0, pi)");
  }
  if (!(config.split_min_m > 0.0)) reader.fail("split_min_m", "must be positive");
  if (!(config.split_max_incidence_rad >= 0.0 && config.split_max_incidence_rad < 0.5 * kPi)) {
    reader.fail("split_max_incidence_rad", "must be in [0, pi/2)");
  }
  if (!(config.split_noise_m >= 0.0)) reader.fail("split_noise_m", "must not be negative");
  if (!(config.line_tolerance_m > 0.0)) reader.fail("line_tolerance_m", "must be positive");
  if (config.min_line_points < 2) reader.fail("min_line_points", "must be at least 2");
  if (!(config.min_line_length_m >= 0.0)) reader.fail("min_line_length_m", "must not be negative");
}

double splitThresholdM(double r1_m, double r2_m, double dtheta_rad,
                       const EdgeFeatureConfig& config) {
  // Beyond two bins the bearings between are empty: a gap in the surface (a doorway), not a
  // wider spacing of its returns.
  const double step = std::min(std::abs(dtheta_rad), 2.0 * config.bin_rad);
  const double spacing = std::min(r1_m, r2_m) * std::sin(step) /
                         std::cos(config.split_max_incidence_rad);
  return std::max(config.split_min_m, spacing + config.split_noise_m);
}

EdgeFeatures extractEdgeFeatures(const Points& points_in_gravity,
                                 const std::vector<std::uint8_t>& ground, double floor_z_m,
                                 double stamp_s, const EdgeFeatureConfig& config) {
  if (!ground.empty() && ground.size() != points_in_gravity.size()) {
    throw std::invalid_argument("extractEdgeFeatures: ground mask has " +
                                std::to_string(ground.size()) + " entries for " +
                                std::to_string(points_in_gravity.size()) + " points");
  }
  // Polar ordering: the nearest band point of every bearing bin.
  const int bins = std::max(1, static_cast<int>(std::ceil(2.0 * kPi / config.bin_rad)));
  std::vector<PolarPoint> polar(static_cast<std::size_t>(bins));
  const int beams = std::max(1, static_cast<int>(std::round(2.0 * kPi / config.scan_increment_rad)));
  EdgeFeatures features;
  follower::Scan& scan = features.pseudo_scan;
  scan.stamp_s = stamp_s;
  scan.angle_increment_rad = 2.0 * kPi / beams;
  scan.angle_min_rad = -kPi + scan.angle_increment_rad;  // (-pi, pi]: the last beam at pi
  scan.range_min_m = config.range_min_m;
  scan.range_max_m = config.range_max_m;
  scan.ranges_m.assign(static_cast<std::size_t>(beams), std::numeric_limits<float>::infinity());
  const float z_min = static_cast<float>(floor_z_m + config.band_min_m);
  const float z_max = static_cast<float>(floor_z_m + config.band_max_m);
  for (std::size_t i = 0; i < points_in_gravity.size(); ++i) {
    const Eigen::Vector3f& p = points_in_gravity[i];
    if (!ground.empty() && ground[i]) continue;
    if (!p.allFinite() || p.z() < z_min || p.z() > z_max) continue;
    const float range = std::hypot(p.x(), p.y());
    if (range < config.range_min_m || range > config.range_max_m) continue;
    const double bearing = std::atan2(p.y(), p.x());
    const int bin = std::clamp(static_cast<int>((bearing + kPi) / config.bin_rad), 0, bins - 1);
    PolarPoint& slot = polar[static_cast<std::size_t>(bin)];
    if (range < slot.range) slot = PolarPoint{range, p.head<2>()};
    const int beam = static_cast<int>(std::lround((bearing - scan.angle_min_rad) /
                                                  scan.angle_increment_rad));
    float& r = scan.ranges_m[static_cast<std::size_t>((beam % beams + beams) % beams)];
    r = std::min(r, range);
  }
  // Segments: consecutive edge points whose distance (Eq. 1) is within the scaled D_thd.
  std::vector<float> ranges;
  std::vector<double> bearings;
  for (int b = 0; b < bins; ++b) {
    const PolarPoint& slot = polar[static_cast<std::size_t>(b)];
    if (!std::isfinite(slot.range)) continue;
    features.edge_points.push_back(slot.xy);
    ranges.push_back(slot.range);
    bearings.push_back(std::atan2(slot.xy.y(), slot.xy.x()));
  }
  const std::size_t n = features.edge_points.size();
  features.segment_of_point.assign(n, 0);
  if (n == 0) return features;
  std::vector<int> first_of_segment{0};
  for (std::size_t i = 1; i < n; ++i) {
    const double dtheta = bearings[i] - bearings[i - 1];
    const double r1 = ranges[i - 1];
    const double r2 = ranges[i];
    const double d = std::sqrt(std::max(0.0, r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * std::cos(dtheta)));
    if (d > splitThresholdM(r1, r2, dtheta, config)) first_of_segment.push_back(static_cast<int>(i));
    features.segment_of_point[i] = static_cast<int>(first_of_segment.size()) - 1;
  }
  features.segments = static_cast<int>(first_of_segment.size());
  for (int s = 0; s < features.segments; ++s) {
    const int first = first_of_segment[static_cast<std::size_t>(s)];
    const int last = s + 1 < features.segments ? first_of_segment[static_cast<std::size_t>(s) + 1] - 1
                                               : static_cast<int>(n) - 1;
    splitIntoLines(features.edge_points, first, last, s, config, features.lines);
  }
  return features;
}

}  // namespace mlm::leader
