// A 2D world of wall segments and a scanner in it, for the follower's unit tests.
#pragma once

#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace mlm::test {

struct Segment {
  Vector2 a, b;
};

/// Range along the unit `direction` from `origin` to the nearest segment; +inf if none lies
/// within `range_max_m`.
inline float rangeTo(const std::vector<Segment>& walls, const Vector2& origin,
                     const Vector2& direction,
                     double range_max_m = std::numeric_limits<double>::infinity()) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment& wall : walls) {
    const Vector2 e = wall.b - wall.a;
    const double denominator = direction.x() * e.y() - direction.y() * e.x();
    if (std::abs(denominator) < 1e-12) continue;
    const Vector2 w = wall.a - origin;
    const double t = (w.x() * e.y() - w.y() * e.x()) / denominator;
    const double s = (w.x() * direction.y() - w.y() * direction.x()) / denominator;
    if (t > 0.0 && s >= 0.0 && s <= 1.0) best = std::min(best, t);
  }
  return best < range_max_m ? static_cast<float>(best) : std::numeric_limits<float>::infinity();
}

/// Where a scanner's beams point and how far it sees.
struct ScanLayout {
  int beams = 720;
  double angle_min_rad = -M_PI;
  double angle_increment_rad = 2.0 * M_PI / 720.0;
  double range_min_m = 0.1;
  double range_max_m = 30.0;
};

/// The 180-beam, 1 degree scanner of the CARMEN logs (a SICK LMS), from -90 degrees.
inline ScanLayout sickLayout(double range_max_m = 30.0) {
  return {180, -M_PI / 2.0, M_PI / 180.0, 0.1, range_max_m};
}

/// A scan of `walls` from `T_world_base` with gaussian range noise.
inline follower::Scan scanOf(const std::vector<Segment>& walls, const Pose2& T_world_base,
                             const ScanLayout& layout, double noise_sigma_m, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_sigma_m);
  follower::Scan scan;
  scan.angle_min_rad = layout.angle_min_rad;
  scan.angle_increment_rad = layout.angle_increment_rad;
  scan.range_min_m = layout.range_min_m;
  scan.range_max_m = layout.range_max_m;
  for (int i = 0; i < layout.beams; ++i) {
    const double angle = scan.angle_min_rad + i * scan.angle_increment_rad;
    const Vector2 direction = T_world_base.linear() * Vector2(std::cos(angle), std::sin(angle));
    const float range = rangeTo(walls, T_world_base.translation(), direction, layout.range_max_m);
    scan.ranges_m.push_back(std::isfinite(range) ? static_cast<float>(range + noise(rng)) : range);
  }
  return scan;
}

}  // namespace mlm::test
