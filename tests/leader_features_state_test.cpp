// The level grids' and the cloud synchronizer's checkpoint states: loaded, they go on exactly as
// the saved ones, and a state cut short throws InputError and changes nothing.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/cloud_sync.hpp"
#include "multilevel_mapping/leader/level_grids.hpp"

#include "state_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace mlm::leader {
namespace {

using test::expectCutsFail;
using test::load;
using test::stateOf;

// --- LevelGrids -------------------------------------------------------------------------------

// One turn of a drive over two floors: flat at 0 m, up a ramp (pitched), flat at 1.2 m.
struct Turn {
  follower::Scan scan;
  Pose2 T_map_lidar;
  double height_m;
  double pitch_rad;
};

Turn turnAt(int k) {
  std::mt19937 rng(static_cast<unsigned>(k));
  std::uniform_real_distribution<float> range(0.5f, 6.f);
  Turn turn;
  turn.scan.stamp_s = 0.1 * k;
  turn.scan.angle_min_rad = -M_PI;
  turn.scan.angle_increment_rad = 2.0 * M_PI / 120;
  turn.scan.range_min_m = 0.1;
  turn.scan.range_max_m = 8.0;
  for (int i = 0; i < 120; ++i) turn.scan.ranges_m.push_back(i % 17 == 0 ? INFINITY : range(rng));
  turn.T_map_lidar = makePose2(0.3 * k, 0.1 * std::sin(0.5 * k), 0.05 * k);
  const bool on_ramp = k >= 8 && k < 14;
  turn.height_m = k < 8 ? 0.0 : (on_ramp ? 0.2 * (k - 7) : 1.2);
  turn.pitch_rad = on_ramp ? 0.15 : 0.001 * (k % 3);
  return turn;
}

LevelGridUpdate insert(LevelGrids& grids, int k) {
  const Turn turn = turnAt(k);
  return grids.insert(turn.scan, turn.T_map_lidar, turn.height_m, 0.0, turn.pitch_rad);
}

void expectSameGrids(const LevelGrids& a, const LevelGrids& b) {
  ASSERT_EQ(a.grids().size(), b.grids().size());
  for (const auto& [level, grid] : a.grids()) {
    const OccupancyGrid& other = b.grids().at(level);
    EXPECT_EQ(grid.width(), other.width());
    EXPECT_EQ(grid.height(), other.height());
    EXPECT_TRUE(grid.origin().isApprox(other.origin(), 0.0));
    EXPECT_EQ(grid.levelHeight(), other.levelHeight());
    EXPECT_EQ(grid.cells(), other.cells());
  }
  EXPECT_EQ(a.level(), b.level());
}

TEST(LevelGridsState, LoadedGridsGoOnAlikeThroughASettlingStretch) {
  const LevelGridsConfig config;
  LevelGrids grids(config);
  for (int k = 0; k < 15; ++k) insert(grids, k);  // saved while settling after the ramp
  const std::vector<std::uint8_t> state = stateOf(grids);

  LevelGrids loaded(config);
  insert(loaded, 30);  // overwritten whole by the load
  load(loaded, state);
  expectSameGrids(grids, loaded);
  EXPECT_EQ(stateOf(loaded), state);
  bool opened_level = false;
  for (int k = 15; k < 24; ++k) {
    const LevelGridUpdate a = insert(grids, k);
    const LevelGridUpdate b = insert(loaded, k);
    EXPECT_EQ(a.level, b.level) << k;
    EXPECT_EQ(a.mapped, b.mapped) << k;
    EXPECT_EQ(a.new_level, b.new_level) << k;
    opened_level = opened_level || a.new_level;
  }
  EXPECT_TRUE(opened_level);  // the settling count came through the load
  EXPECT_EQ(grids.level(), 1);
  expectSameGrids(grids, loaded);
  EXPECT_EQ(stateOf(loaded), stateOf(grids));

  // A fresh object round-trips too.
  LevelGrids empty(config), empty_loaded(config);
  load(empty_loaded, stateOf(empty));
  EXPECT_TRUE(empty_loaded.grids().empty());
}

TEST(LevelGridsState, ACutOrCorruptStateThrowsAndChangesNothing) {
  const LevelGridsConfig config;
  LevelGrids grids(config);
  for (int k = 0; k < 20; ++k) insert(grids, k);
  ASSERT_EQ(grids.grids().size(), 2u);
  const std::vector<std::uint8_t> state = stateOf(grids);
  LevelGrids target(config);
  for (int k = 0; k < 3; ++k) insert(target, k);
  expectCutsFail(target, state);

  const std::vector<std::uint8_t> before = stateOf(target);
  std::vector<std::uint8_t> bad = state;
  bad[bad.size() - 8] = 7;  // the current level: 7, which has no grid
  bytes::Reader in(bad, "corrupt state");
  EXPECT_THROW(target.loadState(in), InputError);
  EXPECT_EQ(stateOf(target), before);
}

// --- CloudSynchronizer ------------------------------------------------------------------------

Cloud cloudAt(double t, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  Cloud cloud;
  cloud.stamp_s = t;
  for (int i = 0; i < 50; ++i) {
    cloud.points_in_lidar.emplace_back(u(rng), u(rng), u(rng));
    cloud.surface.push_back(static_cast<std::uint8_t>(i % 4));
  }
  cloud.points_in_lidar.emplace_back(NAN, NAN, NAN);  // a real cloud's missing return
  cloud.surface.push_back(0);
  return cloud;
}

follower::Attitude attitudeAt(double t) {
  follower::Attitude attitude;
  attitude.roll_rad = 0.01 * std::sin(t);
  attitude.pitch_rad = 0.02 * std::cos(t);
  if (t > 1.0) attitude.gyro_yaw_rad = 0.3 * t;
  return attitude;
}

// Step k of a stream: odometry every 0.1 s, the IMU every 0.02 s but through gaps in
// [1.6, 2.4) and [3.2, 3.6) s (no IMU expected from 3 s on), a cloud every 0.1 s; what
// popReady gave.
std::vector<SyncedCloud> feed(CloudSynchronizer& sync, int k) {
  const double t = 0.02 * k;
  if (k % 5 == 0) sync.addCloud(cloudAt(t + 0.013, static_cast<unsigned>(k)));
  if (!(t >= 1.6 && t < 2.4) && !(t >= 3.2 && t < 3.6)) sync.addAttitude(t, attitudeAt(t));
  if (k % 5 == 2) sync.addOdometry(t, makePose2(0.5 * t, 0.1 * t * t, 0.2 * t));
  if (k == 150) sync.setImuExpected(false);
  return sync.popReady();
}

void expectSameClouds(const std::vector<SyncedCloud>& a, const std::vector<SyncedCloud>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].cloud.stamp_s, b[i].cloud.stamp_s);
    ASSERT_EQ(a[i].cloud.points_in_lidar.size(), b[i].cloud.points_in_lidar.size());
    EXPECT_EQ(0, std::memcmp(a[i].cloud.points_in_lidar.data(), b[i].cloud.points_in_lidar.data(),
                             a[i].cloud.points_in_lidar.size() * sizeof(Eigen::Vector3f)));
    EXPECT_EQ(a[i].cloud.surface, b[i].cloud.surface);
    EXPECT_TRUE(a[i].T_odom_base.isApprox(b[i].T_odom_base, 0.0));
    ASSERT_EQ(a[i].attitude.has_value(), b[i].attitude.has_value());
    if (a[i].attitude) {
      EXPECT_EQ(a[i].attitude->roll_rad, b[i].attitude->roll_rad);
      EXPECT_EQ(a[i].attitude->pitch_rad, b[i].attitude->pitch_rad);
      EXPECT_EQ(a[i].attitude->gyro_yaw_rad, b[i].attitude->gyro_yaw_rad);
    }
  }
}

TEST(CloudSynchronizerState, ALoadedSynchronizerGoesOnAlike) {
  // Saved in the IMU gap, with clouds waiting for it; and after imu_expected was switched off.
  for (const int saved_at : {90, 155}) {
    CloudSynchronizer sync(0.3, 1.0);
    for (int k = 0; k <= saved_at; ++k) feed(sync, k);
    const std::vector<std::uint8_t> state = stateOf(sync);

    CloudSynchronizer loaded(0.3, 1.0);
    loaded.addCloud(cloudAt(100.0, 1));  // overwritten whole by the load
    load(loaded, state);
    EXPECT_EQ(stateOf(loaded), state);
    std::size_t handed_out = 0;
    for (int k = saved_at + 1; k < 200; ++k) {
      const std::vector<SyncedCloud> a = feed(sync, k);
      expectSameClouds(a, feed(loaded, k));
      handed_out += a.size();
    }
    EXPECT_GT(handed_out, 0u);
    EXPECT_EQ(loaded.droppedClouds(), sync.droppedClouds());
    EXPECT_EQ(loaded.cloudsWithoutAttitude(), sync.cloudsWithoutAttitude());
    EXPECT_EQ(stateOf(loaded), stateOf(sync));
  }
}

TEST(CloudSynchronizerState, ACutOrCorruptStateThrowsAndChangesNothing) {
  CloudSynchronizer sync;
  for (int k = 0; k <= 95; ++k) feed(sync, k);
  const std::vector<std::uint8_t> state = stateOf(sync);
  CloudSynchronizer target;
  for (int k = 0; k <= 20; ++k) feed(target, k);
  expectCutsFail(target, state);

  // The second odometry sample's stamp made older than the first's.
  const std::vector<std::uint8_t> before = stateOf(target);
  std::vector<std::uint8_t> bad = state;
  std::fill(bad.begin() + 8 + 56, bad.begin() + 8 + 56 + 8, std::uint8_t{0});
  bytes::Reader in(bad, "corrupt state");
  EXPECT_THROW(target.loadState(in), InputError);
  EXPECT_EQ(stateOf(target), before);
}

}  // namespace
}  // namespace mlm::leader
