// TraversedRamps: a ramp is where a robot's height left one floor and reached another along a
// straight climb; what is not a ramp (a turn back, a curve, a lift, no floors) finds nothing.
#include "multilevel_mapping/base_station/traversed_ramps.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mlm::base_station {
namespace {

// eight_robots' ground_to_b: level 0 at 0 m, level 2 (B) at 1.2 m, foot (34, 7.19), top (34, 14).
const std::vector<LevelFloor> kFloors = {{0, 0.0}, {2, 1.2}};
const Vector2 kFoot(34.0, 7.194462);
const Vector2 kTop(34.0, 14.0);

// The height of ground_to_b's surface at y (x = 34), with a millimetre of estimation noise.
double heightAt(double y, int i) {
  const double along = std::clamp((y - kFoot.y()) / (kTop.y() - kFoot.y()), 0.0, 1.0);
  return 1.2 * along + 0.002 * std::sin(1.7 * i);
}

// A robot driving along x = 34 from y0 to y1 in 0.05 m steps (10 Hz at 0.5 m/s).
std::vector<Vector3> drive(double y0, double y1) {
  std::vector<Vector3> out;
  const int steps = static_cast<int>(std::round(std::abs(y1 - y0) / 0.05));
  for (int i = 0; i <= steps; ++i) {
    const double y = y0 + (y1 - y0) * i / steps;
    out.emplace_back(34.0 + 0.003 * std::cos(2.3 * i), y, heightAt(y, i));
  }
  return out;
}

std::vector<std::size_t> feed(TraversedRamps& ramps, const std::string& robot,
                              const std::vector<Vector3>& path,
                              const std::vector<LevelFloor>& floors = kFloors) {
  std::vector<std::size_t> found;
  for (const Vector3& p : path) {
    if (const auto i = ramps.addPosition(robot, p, floors)) found.push_back(*i);
  }
  return found;
}

TEST(TraversedRamps, DrivingUpARampFindsItsFootAndTop) {
  TraversedRamps ramps;
  ASSERT_EQ(feed(ramps, "follower_4", drive(2.0, 18.0)).size(), 1u);
  const Ramp& ramp = ramps.ramps()[0];
  EXPECT_EQ(ramp.from_level, 0);
  EXPECT_EQ(ramp.to_level, 2);
  EXPECT_NEAR((ramp.start - kFoot).norm(), 0.0, 0.05);
  EXPECT_NEAR((ramp.end - kTop).norm(), 0.0, 0.05);
  EXPECT_DOUBLE_EQ(ramp.width_m, 1.0);
}

TEST(TraversedRamps, AFloorWhoseHeightTheRampPassesIsNotLandedOn) {
  // Platform A's floor (0.8 m) is elsewhere; ground_to_b passes its height 4.5 m up the ramp.
  TraversedRamps ramps;
  ASSERT_EQ(feed(ramps, "follower_4", drive(2.0, 18.0), {{0, 0.0}, {1, 0.8}, {2, 1.2}}).size(), 1u);
  EXPECT_EQ(ramps.ramps()[0].from_level, 0);
  EXPECT_EQ(ramps.ramps()[0].to_level, 2);
  EXPECT_NEAR((ramps.ramps()[0].end - kTop).norm(), 0.0, 0.05);
}

TEST(TraversedRamps, DrivingDownFindsTheFootAtTheLowerFloorAndTheSameRampOnlyOnce) {
  TraversedRamps down;
  ASSERT_EQ(feed(down, "follower_1", drive(18.0, 2.0)).size(), 1u);
  EXPECT_EQ(down.ramps()[0].from_level, 0);
  EXPECT_NEAR((down.ramps()[0].start - kFoot).norm(), 0.0, 0.05);
  EXPECT_NEAR((down.ramps()[0].end - kTop).norm(), 0.0, 0.05);
  // Up again, and another robot up: the same ramp.
  EXPECT_TRUE(feed(down, "follower_1", drive(2.0, 18.0)).empty());
  EXPECT_TRUE(feed(down, "follower_2", drive(2.0, 18.0)).empty());
  EXPECT_EQ(down.ramps().size(), 1u);
}

TEST(TraversedRamps, AnArrivalOnAFloorNotYetKnownIsTakenOnceItIsKnown) {
  // The base station knows a level once a robot's grid of it arrives: after the climb.
  TraversedRamps ramps;
  const std::vector<Vector3> path = drive(2.0, 18.0);
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const bool b_known = path[i].y() > 16.0;
    if (const auto f = ramps.addPosition("f", path[i], b_known ? kFloors : std::vector<LevelFloor>{kFloors[0]})) {
      found.push_back(*f);
    }
  }
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR((ramps.ramps()[0].start - kFoot).norm(), 0.0, 0.05);
  EXPECT_NEAR((ramps.ramps()[0].end - kTop).norm(), 0.0, 0.05);
}

TEST(TraversedRamps, WhatIsNotARampFindsNothing) {
  TraversedRamps ramps;
  // Halfway up and back down: it never left level 0 for another.
  std::vector<Vector3> back = drive(2.0, 10.0);
  const std::vector<Vector3> down = drive(10.0, 2.0);
  back.insert(back.end(), down.begin(), down.end());
  EXPECT_TRUE(feed(ramps, "a", back).empty());
  // A climb round a half circle of 5 m radius (4.4 deg): not straight.
  std::vector<Vector3> curve;
  for (int i = 0; i <= 400; ++i) {
    const double share = std::clamp((i - 50) / 300.0, 0.0, 1.0);
    curve.emplace_back(5.0 * std::cos(M_PI * share), 5.0 * std::sin(M_PI * share), 1.2 * share);
  }
  EXPECT_TRUE(feed(ramps, "b", curve).empty());
  // Too steep for a ramp: 1.2 m up over 1 m (50 deg), a lift or a fall in the height estimate.
  std::vector<Vector3> steep;
  for (int i = 0; i <= 100; ++i) steep.emplace_back(0.05 * i, 0.0, 1.2 * std::clamp((i - 40) / 20.0, 0.0, 1.0));
  EXPECT_TRUE(feed(ramps, "c", steep).empty());
  // No floor known at all.
  EXPECT_TRUE(feed(ramps, "d", drive(2.0, 18.0), {}).empty());
  EXPECT_TRUE(ramps.ramps().empty());
}

TEST(TraversedRamps, ALeadersRampOfThePlaceWinsOverADrivenOne) {
  LevelLayout leader;
  leader.levels = {{0, 0.0, {}}, {2, 1.2, {}}};
  leader.ramps.push_back({0, 2, kFoot + Vector2(0.2, 0.1), kTop + Vector2(0.2, 0.0), 1.6});
  const Ramp driven{0, 2, kFoot, kTop, 1.0};
  const Ramp elsewhere{2, 3, Vector2(28.5, 18.0), Vector2(24.0, 18.0), 1.0};
  const LevelLayout layout = withRampsAdded(leader, {driven, elsewhere}, {{0, 0.0}, {2, 1.2}, {3, 2.0}});
  ASSERT_EQ(layout.ramps.size(), 2u);
  EXPECT_DOUBLE_EQ(layout.ramps[0].width_m, 1.6);
  EXPECT_EQ(layout.ramps[1].to_level, 3);
  ASSERT_NE(layout.find(3), nullptr);
  EXPECT_DOUBLE_EQ(layout.find(3)->height_m, 2.0);
  EXPECT_EQ(layout.levels.size(), 3u);
}

TEST(TraversedRamps, StateRoundTripsAndBadBytesChangeNothing) {
  const std::vector<Vector3> path = drive(2.0, 18.0);
  const std::size_t cut = path.size() / 2;  // mid-climb
  TraversedRamps first;
  feed(first, "f", std::vector<Vector3>(path.begin(), path.begin() + static_cast<std::ptrdiff_t>(cut)));
  bytes::Writer out;
  first.save(out);
  TraversedRamps resumed;
  bytes::Reader in(out.data(), "traversed ramps");
  resumed.load(in);
  const std::vector<Vector3> rest(path.begin() + static_cast<std::ptrdiff_t>(cut), path.end());
  ASSERT_EQ(feed(resumed, "f", rest).size(), 1u);
  ASSERT_EQ(feed(first, "f", rest).size(), 1u);
  EXPECT_EQ(resumed.ramps()[0].start, first.ramps()[0].start);
  EXPECT_EQ(resumed.ramps()[0].end, first.ramps()[0].end);

  bytes::Writer full;
  first.save(full);
  for (std::size_t size = 0; size < full.data().size(); size += 7) {
    std::vector<std::uint8_t> part(full.data().begin(), full.data().begin() + static_cast<std::ptrdiff_t>(size));
    bytes::Reader torn(part, "torn");
    EXPECT_THROW(resumed.load(torn), InputError) << size << " bytes";
  }
  EXPECT_EQ(resumed.ramps().size(), 1u);
}

TEST(TraversedRamps, ALayoutRoundTrips) {
  LevelLayout layout;
  layout.levels = {{0, 0.0, {Vector2(0, 0), Vector2(10, 0), Vector2(10, 5)}}, {2, 1.2, {}}};
  layout.ramps.push_back({0, 2, kFoot, kTop, 1.6});
  bytes::Writer out;
  writeLayout(out, layout);
  bytes::Reader in(out.data(), "layout");
  const LevelLayout back = readLayout(in);
  ASSERT_EQ(back.levels.size(), 2u);
  EXPECT_EQ(back.levels[0].outline, layout.levels[0].outline);
  EXPECT_DOUBLE_EQ(back.levels[1].height_m, 1.2);
  ASSERT_EQ(back.ramps.size(), 1u);
  EXPECT_EQ(back.ramps[0].end, kTop);
  EXPECT_DOUBLE_EQ(back.ramps[0].width_m, 1.6);
  std::vector<std::uint8_t> torn(out.data().begin(), out.data().end() - 1);
  bytes::Reader short_in(torn, "torn");
  EXPECT_THROW(readLayout(short_in), InputError);
}

TEST(HeightCheck, AMismatchHoldsUntilTheHeightsAgreeAndIsGivenUpAfterAWhile) {
  HeightCheck check;
  EXPECT_FALSE(check.mismatch(0.0, 1.21, 1.2));
  EXPECT_TRUE(check.mismatch(1.0, 2.0, 1.2));  // on C, the estimate still on B
  EXPECT_TRUE(check.mismatch(3.0, 2.0, 1.2));
  EXPECT_FALSE(check.mismatch(3.1, 2.0, 2.0));  // a ramp joined them
  EXPECT_TRUE(check.mismatch(10.0, 0.0, 2.0));
  EXPECT_TRUE(check.mismatch(70.0, 0.0, 2.0));
  EXPECT_FALSE(check.mismatch(70.2, 0.0, 2.0));  // 60 s on: a robot without a usable height
  EXPECT_TRUE(check.gaveUp());
  EXPECT_FALSE(check.mismatch(80.0, 5.0, 2.0));
  HeightCheck off({0.0, 60.0});
  EXPECT_FALSE(off.mismatch(0.0, 5.0, 0.0));
}

TEST(TraversedRamps, RejectsABadConfig) {
  TraversedRampConfig config;
  config.width_m = 0.0;
  EXPECT_THROW(TraversedRamps{config}, InputError);
  config = {};
  config.max_slope_deg = 2.0;
  EXPECT_THROW(TraversedRamps{config}, InputError);
}

}  // namespace
}  // namespace mlm::base_station
