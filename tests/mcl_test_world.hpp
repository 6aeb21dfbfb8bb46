// Synthetic fixtures for the localizer tests: the walls and scanner of wall_segments.hpp, routes
// and drifting odometry.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "wall_segments.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <random>

namespace mlm::base_station::test {

// Poses every 0.1 m along straight legs, turning in place by <= 0.2 rad between legs.
inline std::vector<Pose2> route(const std::vector<Vector2>& waypoints, double start_yaw) {
  std::vector<Pose2> poses{makePose2(waypoints[0].x(), waypoints[0].y(), start_yaw)};
  double yaw = start_yaw;
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    const Vector2 from = waypoints[i - 1], leg = waypoints[i] - from;
    const double target = std::atan2(leg.y(), leg.x());
    while (std::abs(wrapAngle(target - yaw)) > 1e-9) {
      yaw += std::clamp(wrapAngle(target - yaw), -0.2, 0.2);
      poses.push_back(makePose2(from.x(), from.y(), yaw));
    }
    const int steps = static_cast<int>(std::ceil(leg.norm() / 0.1));
    for (int k = 1; k <= steps; ++k) {
      const Vector2 p = from + leg * (static_cast<double>(k) / steps);
      poses.push_back(makePose2(p.x(), p.y(), yaw));
    }
  }
  return poses;
}

// Odometry that drifts: each true increment with a little noise, integrated in `odom`.
class NoisyOdometry {
 public:
  explicit NoisyOdometry(std::uint64_t seed) : rng_(seed) {}
  Pose2 next(const Pose2& T_map_previous, const Pose2& T_map_current) {
    std::normal_distribution<double> noise(0.0, 1.0);
    const Pose2 increment = T_map_previous.inverse() * T_map_current;
    const double d = increment.translation().norm();
    const double a = std::abs(yawOf(increment));
    // One draw per statement, in gcc's order: a call's arguments are evaluated in an order of
    // the compiler's choosing, and the odometry must not depend on it.
    const double yaw_noise = noise(rng_);
    const double y_noise = noise(rng_);
    const double x_noise = noise(rng_);
    const Pose2 noisy = makePose2(increment.translation().x() * (1.0 + 0.02 * x_noise),
                                  increment.translation().y() + 0.01 * d * y_noise,
                                  yawOf(increment) + (0.02 * a + 0.01 * d) * yaw_noise);
    T_odom_base_ = T_odom_base_ * noisy;
    return T_odom_base_;
  }
  const Pose2& pose() const { return T_odom_base_; }

 private:
  std::mt19937_64 rng_;
  Pose2 T_odom_base_ = makePose2(5.0, -3.0, 0.7);  // odom is not map
};

inline double positionError(const LocalizationEstimate& e, const Pose2& truth) {
  return (e.T_map_base.translation() - truth.translation()).norm();
}
inline double yawError(const LocalizationEstimate& e, const Pose2& truth) {
  return std::abs(wrapAngle(yawOf(e.T_map_base) - yawOf(truth)));
}

// A 10 x 6 m room made asymmetric by a 2 m chamfer at one corner, wall stubs and a box.
inline std::vector<Segment> roomWalls() {
  std::vector<Segment> walls = {{{0, 0}, {10, 0}}, {{10, 0}, {10, 6}}, {{10, 6}, {2, 6}},
                                {{2, 6}, {0, 4}}, {{0, 4}, {0, 0}}, {{8.8, 6}, {8.8, 5.3}}};
  walls.push_back({{5, 0}, {5, 0.9}});
  return join(walls, box(6.1, 2.6, 6.9, 3.4));
}
inline const std::vector<Vector2> kLoop = {{2, 1.5}, {8, 1.5}, {8, 4.5}, {2, 4.5}, {2, 1.5}};

inline MonteCarloLocalizerConfig testConfig() {
  MonteCarloLocalizerConfig config;
  config.update_min_d_m = 0.05;
  config.update_min_a_rad = 0.1;
  config.min_particles = 500;
  config.max_particles = 2000;
  config.seed = 7;
  return config;
}

// Drives `filter` along `truth` (pose 0 is where the odometry starts), scanning `walls_of(i)`.
template <class Walls>
void drive(MonteCarloLocalizer& filter, const std::vector<Pose2>& truth, NoisyOdometry& odometry,
           std::mt19937_64& rng, Walls walls_of,
           const std::function<void(std::size_t, const LocalizationEstimate&)>& check = {}) {
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Pose2 T_odom_base = i == 0 ? odometry.pose() : odometry.next(truth[i - 1], truth[i]);
    const UpdateResult result = filter.update(T_odom_base, scan(walls_of(i), truth[i], rng));
    ASSERT_TRUE(result.status == UpdateStatus::kUpdated ||
                result.status == UpdateStatus::kBelowMotionThreshold)
        << describe(result.status);
    if (check && result.status == UpdateStatus::kUpdated) check(i, *filter.estimate());
  }
}

}  // namespace mlm::base_station::test
