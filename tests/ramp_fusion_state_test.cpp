// The ramp tracker's checkpoint state: loaded, it goes on exactly as the saved one, and a state
// cut short throws InputError and changes nothing.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"

#include "state_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace mlm::leader {
namespace {

using test::expectCutsFail;
using test::load;
using test::stateOf;

// Sighting k of three ramps (feet at (6, 9.5), (16, 9.5), (4.5, 11)), with noise; every fourth
// one's entrance off the floor.
FusedRamp sighting(int k) {
  std::mt19937 rng(static_cast<unsigned>(k));
  std::normal_distribution<double> noise(0.0, 0.1);
  const double feet[3][3] = {{6.0, 9.5, M_PI / 2}, {16.0, 9.5, 0.0}, {4.5, 11.0, 0.0}};
  const double* foot = feet[k % 3];
  const double yaw = foot[2] + 0.1 * noise(rng);
  FusedRamp ramp;
  ramp.foot = Vector3(foot[0] + noise(rng), foot[1] + noise(rng), 0.0);
  ramp.top = ramp.foot + Vector3(4.0 * std::cos(yaw), 4.0 * std::sin(yaw), 0.7);
  ramp.normal = Vector3(-0.17 * std::cos(yaw), -0.17 * std::sin(yaw), 0.985).normalized();
  ramp.slope_rad = 0.17 + 0.01 * noise(rng);
  ramp.width_m = 1.5 + noise(rng);
  ramp.yaw_rad = yaw;
  ramp.inliers = 100 + k;
  ramp.box_points = 300 + k;
  ramp.foot_on_floor = k % 4 != 3;
  ramp.top_on_floor = k % 5 == 0;
  return ramp;
}

TEST(RampTrackerState, ALoadedTrackerGoesOnAlike) {
  RampTracker tracker(1.5, 3);
  for (int k = 0; k < 7; ++k) tracker.add(sighting(k));
  ASSERT_EQ(tracker.ramps().size(), 3u);
  const std::vector<std::uint8_t> state = stateOf(tracker);

  RampTracker loaded(1.5, 3);
  loaded.add(sighting(40));  // overwritten whole by the load
  load(loaded, state);
  EXPECT_EQ(stateOf(loaded), state);
  int confirmed = 0;
  for (int k = 7; k < 16; ++k) {
    const RampTracker::Update a = tracker.add(sighting(k));
    const RampTracker::Update b = loaded.add(sighting(k));
    EXPECT_EQ(a.id, b.id) << k;
    EXPECT_EQ(a.confirmed_now, b.confirmed_now) << k;
    EXPECT_TRUE(a.entrance.isApprox(b.entrance, 0.0)) << k;
    confirmed += a.confirmed_now ? 1 : 0;
  }
  EXPECT_EQ(confirmed, 3);  // the confirmation counts came through the load
  ASSERT_EQ(loaded.ramps().size(), tracker.ramps().size());
  for (std::size_t r = 0; r < tracker.ramps().size(); ++r) {
    const RampTracker::Ramp& a = tracker.ramps()[r];
    const RampTracker::Ramp& b = loaded.ramps()[r];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.estimate.foot, b.estimate.foot);
    EXPECT_EQ(a.estimate.top, b.estimate.top);
    EXPECT_EQ(a.sightings.size(), b.sightings.size());
    EXPECT_EQ(a.entrances_on_floor, b.entrances_on_floor);
    EXPECT_EQ(a.confirmed, b.confirmed);
    EXPECT_EQ(a.merged_into, b.merged_into);
  }
  EXPECT_EQ(stateOf(loaded), stateOf(tracker));
}

TEST(RampTrackerState, ACutOrCorruptStateThrowsAndChangesNothing) {
  RampTracker tracker;
  for (int k = 0; k < 9; ++k) tracker.add(sighting(k));
  const std::vector<std::uint8_t> state = stateOf(tracker);
  RampTracker target;
  target.add(sighting(1));
  const std::vector<std::uint8_t> before = stateOf(target);
  ASSERT_NO_FATAL_FAILURE(expectCutsFail(target, state));

  // The first ramp's id (after the count) made 5: ids are positions.
  std::vector<std::uint8_t> bad = state;
  bad[8] = 5;
  bytes::Reader in(bad, "corrupt state");
  EXPECT_THROW(target.loadState(in), InputError);
  EXPECT_EQ(stateOf(target), before);

  // The first ramp merged into itself (its merged_into, the ramp's last 4 bytes, before the
  // second ramp's id 1): a ramp merges only into an older one.
  bad = state;
  const std::size_t second = [&] {
    for (std::size_t i = 8 + 4; i + 4 <= bad.size(); ++i) {
      if (bad[i] == 0xff && bad[i + 1] == 0xff && bad[i + 2] == 0xff && bad[i + 3] == 0xff &&
          i + 8 <= bad.size() && bad[i + 4] == 1 && bad[i + 5] == 0 && bad[i + 6] == 0 &&
          bad[i + 7] == 0) {
        return i;
      }
    }
    return std::size_t{0};
  }();
  ASSERT_NE(second, 0u);
  bad[second] = bad[second + 1] = bad[second + 2] = bad[second + 3] = 0;
  bytes::Reader merged(bad, "corrupt state");
  EXPECT_THROW(target.loadState(merged), InputError);
  EXPECT_EQ(stateOf(target), before);
}

}  // namespace
}  // namespace mlm::leader
