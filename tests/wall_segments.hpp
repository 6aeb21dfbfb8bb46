// Wall segments for the localizer's tests and benchmark: rasterised into a grid, and scanned by
// a ray-cast 2D LiDAR. Free of gtest, so that bench/ can use it too.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace mlm::base_station::test {

struct Segment {
  Vector2 a, b;
};

inline double distanceToSegment(const Vector2& p, const Segment& s) {
  const Vector2 e = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (s.a + t * e - p).norm();
}

inline std::vector<Segment> box(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}}, {{x1, y0}, {x1, y1}}, {{x1, y1}, {x0, y1}}, {{x0, y1}, {x0, y0}}};
}

inline std::vector<Segment> join(std::vector<Segment> a, const std::vector<Segment>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The walls rasterised at `resolution` over [x0, x1] x [y0, y1] (plus a 0.5 m unknown margin):
// cells near a wall occupied, the rest of the box free.
inline OccupancyGrid rasterise(const std::vector<Segment>& walls, double x0, double y0, double x1,
                        double y1, double resolution = 0.05) {
  const double margin = 0.5;
  OccupancyGrid grid(resolution, static_cast<int>(std::ceil((x1 - x0 + 2 * margin) / resolution)),
                     static_cast<int>(std::ceil((y1 - y0 + 2 * margin) / resolution)),
                     makePose2(x0 - margin, y0 - margin, 0.0));
  for (int r = 0; r < grid.height(); ++r) {
    for (int c = 0; c < grid.width(); ++c) {
      const Vector2 p = grid.cellCenter(CellIndex(c, r));
      double nearest = std::numeric_limits<double>::infinity();
      for (const Segment& s : walls) nearest = std::min(nearest, distanceToSegment(p, s));
      if (nearest <= 0.6 * resolution) {
        grid.setLogOdds(CellIndex(c, r), 3.5f);
      } else if (p.x() > x0 && p.x() < x1 && p.y() > y0 && p.y() < y1) {
        grid.setLogOdds(CellIndex(c, r), -2.0f);
      }
    }
  }
  return grid;
}

// A 360 degree scan of `walls` from T_map_base (sensor at base (0.1, 0)), range noise sigma.
inline Observation scan(const std::vector<Segment>& walls, const Pose2& T_map_base, std::mt19937_64& rng,
                 int beams = 180, double noise_m = 0.01, double max_range_m = 12.0) {
  std::normal_distribution<double> noise(0.0, noise_m);
  Observation obs;
  obs.sensor_in_base = Vector2(0.1, 0.0);
  const Vector2 origin = T_map_base * obs.sensor_in_base;
  for (int i = 0; i < beams; ++i) {
    const double angle = -M_PI + 2.0 * M_PI * i / beams;
    const Vector2 d = T_map_base.linear() * Vector2(std::cos(angle), std::sin(angle));
    double best = std::numeric_limits<double>::infinity();
    for (const Segment& s : walls) {
      const Vector2 e = s.b - s.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Vector2 w = s.a - origin;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 0.0 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
    }
    if (best > max_range_m) continue;  // no return: left out
    obs.endpoints_in_base.push_back(T_map_base.inverse() * (origin + (best + noise(rng)) * d));
  }
  return obs;
}

}  // namespace mlm::base_station::test
