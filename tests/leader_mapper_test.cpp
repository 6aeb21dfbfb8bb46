// The leader's whole pipeline on a simulated run, with bad input mixed in: every bad turn is
// reported in the result, changes no map, and the run goes on as accurate as before.
#include "multilevel_mapping/leader/leader_export.hpp"
#include "multilevel_mapping/leader/leader_mapper.hpp"

#include "leader_sim.hpp"
#include "leader_input.hpp"
#include "state_test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

namespace mlm::leader {
namespace {


// The first 40 s of a leader on the follower's route of two_level_ramp (rooms, no ramp yet).
const std::vector<sim::RobotFrame>& frames() {
  static const std::vector<sim::RobotFrame> all = [] {
    sim::Simulator simulator(test::leaderWorld("two_level_ramp", test::LeaderRoute::kFollower), {});
    std::vector<sim::RobotFrame> out;
    while (out.size() < 400) out.push_back(simulator.step().front());
    return out;
  }();
  return all;
}

double positionError(const LeaderScanResult& result, const sim::RobotFrame& frame) {
  const Pose3& T0 = frames().front().T_world_base;
  return ((T0 * result.T_map_base).translation() - frame.T_world_base.translation()).norm();
}

// Runs the frames; `spoil(k, input)` may replace turn k. Returns the largest position error.
template <class Spoil>
double runWith(LeaderMapper& mapper, Spoil&& spoil, std::vector<LeaderScanResult>* results = nullptr) {
  double worst = 0.0;
  for (std::size_t k = 0; k < frames().size(); ++k) {
    SyncedCloud input = test::syncedCloudOf(frames()[k]);
    spoil(k, input);
    const LeaderScanResult result = mapper.processCloud(input);
    worst = std::max(worst, positionError(result, frames()[k]));
    if (results) results->push_back(result);
  }
  return worst;
}

TEST(LeaderMapper, TracksTheLeaderAndFillsEveryMap) {
  LeaderMapper mapper({});
  const double worst = runWith(mapper, [](std::size_t, SyncedCloud&) {});
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(mapper.voxelMap().occupiedCount(), 10000u);
  EXPECT_GT(mapper.surfaceMap().patchCount(), 10000u);
  ASSERT_EQ(mapper.grids().size(), 1u);
  EXPECT_GT(mapper.floorScore().removedShare(), 0.99);
  EXPECT_GT(mapper.floorScore().keptShare(), 0.99);
}

TEST(LeaderMapper, NanOnlyAndEmptyTurnsMapNothingAndTheRunGoesOn) {
  LeaderMapper mapper({});
  std::size_t voxels_before = 0, voxels_after = 0;
  std::vector<LeaderScanResult> results;
  const double worst = runWith(mapper, [&](std::size_t k, SyncedCloud& input) {
    if (k == 200) voxels_before = mapper.voxelMap().size();
    if (k == 200 || k == 201) {
      for (Eigen::Vector3f& p : input.cloud.points_in_lidar) p.setConstant(std::nanf(""));
    }
    if (k == 202) {
      input.cloud.points_in_lidar.clear();
      input.cloud.surface.clear();
    }
    if (k == 203) voxels_after = mapper.voxelMap().size();
  }, &results);
  EXPECT_EQ(voxels_after, voxels_before);
  EXPECT_EQ(results[200].preprocess.output, 0u);
  EXPECT_EQ(results[200].preprocess.non_finite, frames()[200].scan3d->points_in_lidar.size());
  EXPECT_FALSE(results[200].odometry.registered());
  EXPECT_FALSE(results[201].level.mapped);
  EXPECT_EQ(results[202].preprocess.input, 0u);
  EXPECT_LT(worst, 0.05);
}

TEST(LeaderMapper, ASingleRingAndATenfoldCloudDoNotDerailIt) {
  LeaderMapper mapper({});
  std::vector<LeaderScanResult> results;
  const double worst = runWith(mapper, [&](std::size_t k, SyncedCloud& input) {
    const sim::Scan3d& scan = *frames()[k].scan3d;
    if (k >= 150 && k < 155) {  // one ring only: the lowest, mostly floor
      Cloud ring;
      ring.stamp_s = input.cloud.stamp_s;
      for (std::size_t i = 0; i < scan.ring.size(); ++i) {
        if (scan.ring[i] == 0) ring.points_in_lidar.push_back(scan.points_in_lidar[i]);
      }
      input.cloud = ring;
    }
    if (k == 250) {  // the turn ten times over (a driver that never clears its buffer)
      Cloud big = input.cloud;
      for (int copy = 0; copy < 9; ++copy) {
        big.points_in_lidar.insert(big.points_in_lidar.end(), input.cloud.points_in_lidar.begin(),
                                   input.cloud.points_in_lidar.end());
        big.surface.insert(big.surface.end(), input.cloud.surface.begin(), input.cloud.surface.end());
      }
      input.cloud = big;
    }
    if (k == 260) {  // beyond max_points: cut
      Cloud huge = input.cloud;
      while (huge.points_in_lidar.size() <= 300000u) {
        huge.points_in_lidar.insert(huge.points_in_lidar.end(), input.cloud.points_in_lidar.begin(),
                                    input.cloud.points_in_lidar.end());
      }
      huge.surface.clear();
      input.cloud = huge;
    }
  }, &results);
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(results[260].preprocess.over_limit, 0u);
  EXPECT_GT(results[250].preprocess.output, 1000u);
}

TEST(LeaderMapper, ThroughAnImuGapTheAttitudeComesFromTheLidarOdometry) {
  LeaderMapper mapper({});
  const double worst = runWith(mapper, [](std::size_t k, SyncedCloud& input) {
    if (k >= 100 && k < 200) input.attitude.reset();
  });
  EXPECT_LT(worst, 0.05);
}

TEST(LeaderMapper, AStandingRobotKeepsItsPoseAndMapsNothing) {
  LeaderMapper mapper({});
  const SyncedCloud first = test::syncedCloudOf(frames()[0]);
  mapper.processCloud(first);
  const std::size_t voxels = mapper.voxelMap().size();
  SyncedCloud again = first;
  again.cloud.stamp_s += 0.1;
  const LeaderScanResult result = mapper.processCloud(again);
  EXPECT_TRUE(result.stood_still);
  EXPECT_EQ(mapper.voxelMap().size(), voxels);
  EXPECT_DOUBLE_EQ(result.features.pseudo_scan.stamp_s, again.cloud.stamp_s);
  // After max_time_s it is processed again.
  again.cloud.stamp_s += 10.0;
  EXPECT_FALSE(mapper.processCloud(again).stood_still);
}

using test::stateOf;

// A checkpoint mid-run (the turn before it a standing one, so the motion filter's last result
// is in it): a mapper that loads it maps the next turns bit for bit as the one that went on.
TEST(LeaderMapperState, ALoadedMapperMapsTheNextTurnsBitForBit) {
  LeaderMapper live({});
  for (std::size_t k = 0; k < 150; ++k) live.processCloud(test::syncedCloudOf(frames()[k]));
  SyncedCloud standing = test::syncedCloudOf(frames()[149]);
  standing.cloud.stamp_s += 0.05;
  ASSERT_TRUE(live.processCloud(standing).stood_still);
  const std::vector<std::uint8_t> saved = stateOf(live);
  LeaderMapper restored({});
  bytes::Reader in(saved, "leader state");
  restored.loadState(in);
  EXPECT_EQ(in.left(), 0u);
  EXPECT_EQ(stateOf(restored), saved);
  SyncedCloud standing_again = standing;
  standing_again.cloud.stamp_s += 0.05;
  const LeaderScanResult a = live.processCloud(standing_again);
  const LeaderScanResult b = restored.processCloud(standing_again);
  EXPECT_TRUE(b.stood_still);
  EXPECT_EQ(a.features.pseudo_scan.ranges_m, b.features.pseudo_scan.ranges_m);
  for (std::size_t k = 150; k < 250; ++k) {
    const SyncedCloud input = test::syncedCloudOf(frames()[k]);
    const LeaderScanResult x = live.processCloud(input);
    const LeaderScanResult y = restored.processCloud(input);
    ASSERT_TRUE(x.T_map_base.matrix() == y.T_map_base.matrix()) << "turn " << k;
    ASSERT_EQ(x.odometry.keyframe, y.odometry.keyframe) << "turn " << k;
    ASSERT_EQ(x.level.level, y.level.level) << "turn " << k;
    ASSERT_EQ(x.features.pseudo_scan.ranges_m, y.features.pseudo_scan.ranges_m) << "turn " << k;
  }
  live.deriveLevels();
  restored.deriveLevels();
  // The whole state: odometry, voxel map, surface map with its levels, grids.
  EXPECT_EQ(stateOf(live), stateOf(restored));
}

TEST(LeaderMapperState, ABadStateIsAnInputErrorAndChangesNothing) {
  LeaderMapper mapper({});
  for (std::size_t k = 0; k < 20; ++k) mapper.processCloud(test::syncedCloudOf(frames()[k]));
  const std::vector<std::uint8_t> saved = stateOf(mapper);
  LeaderMapper other({});
  other.processCloud(test::syncedCloudOf(frames()[0]));
  const std::vector<std::uint8_t> before = stateOf(other);
  for (std::size_t cut = 0; cut < saved.size(); cut += saved.size() / 40 + 1) {
    bytes::Reader part(saved.data(), cut, "leader state");
    EXPECT_THROW(other.loadState(part), InputError) << cut;
  }
  std::vector<std::uint8_t> wrong = saved;
  wrong[4] ^= 0xff;  // the format
  bytes::Reader bad(wrong, "leader state");
  EXPECT_THROW(other.loadState(bad), InputError);
  EXPECT_EQ(stateOf(other), before);
}

TEST(LeaderMapper, ExportsTheTwoAndAHalfDMap) {
  LeaderMapper mapper({});
  for (std::size_t k = 0; k < 50; ++k) mapper.processCloud(test::syncedCloudOf(frames()[k]));
  mapper.deriveLevels();
  const std::string dir = ::testing::TempDir() + "/leader_export";
  const MapExportSummary summary = exportMap25d(mapper, dir);
  EXPECT_GE(summary.files.size(), 4u);
  for (const std::string& file : summary.files) {
    EXPECT_GT(std::filesystem::file_size(file), 100u) << file;
  }
  EXPECT_THROW(exportMap25d(mapper, "/proc/no_such_dir/x"), InputError);
}

TEST(LeaderMapper, ConfigLoaderRejectsUnknownSections) {
  LeaderMapperConfig config;
  ConfigReader ok = ConfigReader::fromString("motion_filter: {max_time_s: 2.0}\n", "test");
  loadLeaderMapperConfig(ok, config);
  EXPECT_DOUBLE_EQ(config.motion_filter.max_time_s, 2.0);
  ConfigReader unknown = ConfigReader::fromString("floor: {}\n", "test");
  EXPECT_THROW(loadLeaderMapperConfig(unknown, config), InputError);
}

}  // namespace
}  // namespace mlm::leader
