#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "ramp_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mlm::leader {
namespace {

constexpr double kDeg = M_PI / 180.0;

using Scene = test::RampScene;

TEST(RampFusion, MeasuresTheRampSeenFromBehindItsFoot) {
  for (const double distance : {2.5, 4.0, 5.0}) {
    const Scene scene(makePose3(Vector3(6.0 - distance, 6.2, 0.0), 0, 0, 0.05));
    ASSERT_EQ(scene.frame.ramp_boxes.size(), 1u);
    const RampFusionResult fused = fuseRampDetection(scene.rampBox(), scene.camera,
                                                     scene.T_map_optical, scene.points, KnownFloors{0.0, {}}, {});
    ASSERT_TRUE(fused.accepted) << distance << " m: " << fused.rejection;
    const FusedRamp& ramp = fused.ramp;
    EXPECT_NEAR(ramp.slope_rad / kDeg, std::atan(0.8 / 5.0) / kDeg, 1.0) << distance << " m";
    EXPECT_LT((ramp.foot.head<2>() - Vector2(6.0, 6.0)).norm(), 0.15) << distance << " m";
    EXPECT_NEAR(ramp.foot.z(), 0.0, 0.02);
    EXPECT_TRUE(ramp.foot_on_floor);
    EXPECT_NEAR(ramp.yaw_rad, 0.0, 2.0 * kDeg);
    EXPECT_GT(ramp.width_m, 1.0);
    EXPECT_LT(ramp.width_m, 1.7);
    EXPECT_GT(ramp.top.z(), 0.3);
    EXPECT_LE(ramp.top.z(), 0.85);
    EXPECT_NEAR(ramp.entrance().translation().x(), ramp.foot.x(), 1e-12);
  }
}

// Knowing the platform's height too, the top edge lands on it; looking down from the platform,
// the top is the entrance.
TEST(RampFusion, PutsBothEndsOnKnownFloors) {
  const Scene below(makePose3(Vector3(3.5, 6.2, 0.0), 0, 0, 0.05));
  const RampFusionResult up =
      fuseRampDetection(below.rampBox(), below.camera, below.T_map_optical, below.points, KnownFloors{0.0, {0.8}}, {});
  ASSERT_TRUE(up.accepted) << up.rejection;
  EXPECT_TRUE(up.ramp.top_on_floor);
  EXPECT_LT((up.ramp.top - Vector3(11.0, 6.0, 0.8)).norm(), 0.25);
  const Scene above(makePose3(Vector3(13.0, 6.0, 0.8), 0, 0, M_PI));
  ASSERT_EQ(above.frame.ramp_boxes.size(), 1u);
  const RampFusionResult down =
      fuseRampDetection(above.rampBox(), above.camera, above.T_map_optical, above.points, KnownFloors{0.8, {0.0}}, {});
  ASSERT_TRUE(down.accepted) << down.rejection;
  // The floor below is 0.48 m under the lowest points seen: too far to be sure it is the ramp's.
  EXPECT_FALSE(down.ramp.foot_on_floor);
  EXPECT_NEAR(down.ramp.foot.y(), 6.0, 0.1);
  EXPECT_GT(down.ramp.foot.x(), 6.0);
  EXPECT_NEAR(down.ramp.yaw_rad, 0.0, 2.0 * kDeg);  // uphill, whichever way it is seen
  EXPECT_TRUE(down.ramp.entrance_at_top);
  EXPECT_LT((down.ramp.entrance().translation() - Vector2(11.0, 6.0)).norm(), 0.2);
  EXPECT_FALSE(up.ramp.entrance_at_top);
  EXPECT_NEAR(down.ramp.slope_rad / kDeg, std::atan(0.8 / 5.0) / kDeg, 1.0);
}

// A level's height says nothing of where the level lies. Looking down the ramp from the
// platform, a level at 0.4 m (somewhere else) is within reach of the lowest points seen (0.48
// m), but the scan shows no floor at 0.4 m beyond them: the foot stays where the points end.
// Standing on the ramp (no floor under the robot), the floor at 0 m in front of the foot is in
// the scan, and the foot goes onto it.
TEST(RampFusion, PutsAnEndOnAnotherLevelsHeightOnlyWhereTheScanShowsThatFloor) {
  const Scene above(makePose3(Vector3(13.0, 6.0, 0.8), 0, 0, M_PI));
  const RampFusionResult down = fuseRampDetection(above.rampBox(), above.camera, above.T_map_optical,
                                                  above.points, KnownFloors{0.8, {0.0, 0.4}}, {});
  ASSERT_TRUE(down.accepted) << down.rejection;
  EXPECT_FALSE(down.ramp.foot_on_floor);
  EXPECT_GT(down.ramp.foot.z(), 0.42);
  EXPECT_TRUE(down.ramp.top_on_floor);  // the floor under the robot needs no more

  const Scene on_ramp(makePose3(Vector3(3.5, 6.2, 0.0), 0, 0, 0.05));
  const RampFusionResult up = fuseRampDetection(on_ramp.rampBox(), on_ramp.camera,
                                                on_ramp.T_map_optical, on_ramp.points,
                                                KnownFloors{std::nullopt, {0.0, 0.8}}, {});
  ASSERT_TRUE(up.accepted) << up.rejection;
  EXPECT_TRUE(up.ramp.foot_on_floor);
  EXPECT_NEAR(up.ramp.foot.z(), 0.0, 0.02);
  EXPECT_LT((up.ramp.foot.head<2>() - Vector2(6.0, 6.0)).norm(), 0.15);
}

TEST(RampFusion, RejectsBoxesWithoutAnInclinedWalkablePlane) {
  const Scene scene(makePose3(Vector3(2.0, 6.0, 0.0), 0, 0, 0.0));
  const RampFusionConfig config;
  // The floor right in front of the robot, the slab (floor-like), and the far wall.
  const RampDetection floor{100, 200, 220, 240, 0.9};
  const RampFusionResult on_floor =
      fuseRampDetection(floor, scene.camera, scene.T_map_optical, scene.points, KnownFloors{0.0, {}}, config);
  EXPECT_FALSE(on_floor.accepted);
  EXPECT_NE(on_floor.rejection.find("no inclined plane"), std::string::npos) << on_floor.rejection;
  const Scene slab_view(makePose3(Vector3(3.0, 3.0, 0.0), 0, 0, 0.0));
  const RampDetection slab{120, 110, 320, 200, 0.9};
  EXPECT_FALSE(fuseRampDetection(slab, slab_view.camera, slab_view.T_map_optical, slab_view.points,
                                 KnownFloors{0.0, {}}, config)
                   .accepted);
  const RampDetection wall{0, 0, 320, 90, 0.9};
  EXPECT_FALSE(
      fuseRampDetection(wall, scene.camera, scene.T_map_optical, scene.points, KnownFloors{0.0, {}}, config).accepted);
  const RampDetection sliver{150, 150, 152, 151, 0.9};
  const RampFusionResult few =
      fuseRampDetection(sliver, scene.camera, scene.T_map_optical, scene.points, KnownFloors{0.0, {}}, config);
  EXPECT_FALSE(few.accepted);
  EXPECT_NE(few.rejection.find("fewer than"), std::string::npos) << few.rejection;
}

FusedRamp sighting(double x, double y, double yaw, bool on_floor = true) {
  FusedRamp ramp;
  ramp.foot = Vector3(x, y, 0.0);
  ramp.top = Vector3(x + 4.0 * std::cos(yaw), y + 4.0 * std::sin(yaw), 0.7);
  ramp.slope_rad = 10.0 * kDeg;
  ramp.width_m = 1.5;
  ramp.yaw_rad = yaw;
  ramp.foot_on_floor = on_floor;
  return ramp;
}

TEST(RampTracker, ConfirmsARampAtItsThirdEntranceOnAFloorAndKeepsRampsApart) {
  RampTracker tracker(1.5, 3);
  EXPECT_EQ(tracker.add(sighting(6.0, 9.5, M_PI / 2)).id, 0);
  // A second ramp 10 m away, one crossing the first at right angles, and a sighting of the
  // first whose foot was not on a floor (seen from its side, the foot beyond the points).
  EXPECT_EQ(tracker.add(sighting(16.0, 9.5, 0.0)).id, 1);
  EXPECT_EQ(tracker.add(sighting(4.5, 11.0, 0.0)).id, 2);
  const RampTracker::Update outlier = tracker.add(sighting(6.3, 10.6, M_PI / 2, false));
  EXPECT_EQ(outlier.id, 0);
  EXPECT_FALSE(outlier.confirmed_now);
  EXPECT_FALSE(tracker.add(sighting(6.1, 9.4, M_PI / 2 + 0.02)).confirmed_now);
  const RampTracker::Update third = tracker.add(sighting(5.9, 9.5, M_PI / 2 - 0.02));
  EXPECT_EQ(third.id, 0);
  EXPECT_TRUE(third.confirmed_now);
  EXPECT_FALSE(tracker.add(sighting(6.0, 9.5, M_PI / 2)).confirmed_now);  // once only
  ASSERT_EQ(tracker.ramps().size(), 3u);
  const RampTracker::Ramp& ramp = tracker.ramps()[0];
  EXPECT_TRUE(ramp.confirmed);
  EXPECT_FALSE(tracker.ramps()[1].confirmed);
  // The foot from the sightings on the floor only: the median of 6.0, 6.1, 5.9 (6.0 again).
  EXPECT_NEAR(third.entrance.translation().x(), 6.0, 1e-12);
  EXPECT_NEAR(third.entrance.translation().y(), 9.5, 1e-12);
  EXPECT_NEAR(yawOf(third.entrance), M_PI / 2, 0.01);
  EXPECT_EQ(ramp.sightings.size(), 5u);
}

// Seen from its top, the far half; seen from its foot later, the near half: one ramp.
TEST(RampTracker, JoinsTheTwoEndsOfARamp) {
  RampTracker tracker(1.5, 3);
  FusedRamp from_above = sighting(34.0, 11.8, M_PI / 2, false);
  from_above.top = Vector3(34.0, 14.0, 1.2);
  FusedRamp from_below = sighting(34.0, 7.2, M_PI / 2);
  from_below.top = Vector3(34.0, 8.9, 0.3);
  EXPECT_EQ(tracker.add(from_above).id, 0);
  EXPECT_EQ(tracker.add(from_below).id, 0);
  // Beside it, or in line but heading the other way, or 4 m on: other ramps.
  EXPECT_EQ(tracker.add(sighting(36.0, 9.0, M_PI / 2)).id, 1);
  EXPECT_EQ(tracker.add(sighting(34.0, 3.0, -M_PI / 2)).id, 2);
  FusedRamp far_on = sighting(34.0, 18.0, M_PI / 2);
  far_on.top = Vector3(34.0, 20.0, 0.5);
  EXPECT_EQ(tracker.add(far_on).id, 3);
}

// Seen from its top first, then once badly (1.2 m aside: a ramp of its own), then from its
// foot: the foot's sighting joins the first, whose estimate then reaches the second, and the
// two are one ramp.
TEST(RampTracker, MergesTwoRampsThatTurnOutToBeOne) {
  RampTracker tracker(1.5, 3);
  FusedRamp from_above = sighting(34.0, 11.8, M_PI / 2, false);
  from_above.top = Vector3(34.0, 14.0, 1.2);
  FusedRamp aside = sighting(32.8, 7.4, M_PI / 2);
  aside.top = Vector3(32.8, 8.9, 0.26);
  FusedRamp from_below = sighting(34.0, 7.2, M_PI / 2);
  from_below.top = Vector3(34.0, 8.9, 0.3);
  EXPECT_EQ(tracker.add(from_above).id, 0);
  EXPECT_EQ(tracker.add(aside).id, 1);
  EXPECT_EQ(tracker.distinctRamps(), 2u);
  const RampTracker::Update joined = tracker.add(from_below);
  EXPECT_EQ(joined.id, 0);
  EXPECT_EQ(tracker.distinctRamps(), 1u);
  ASSERT_EQ(tracker.ramps().size(), 2u);
  EXPECT_EQ(tracker.ramps()[1].merged_into, 0);
  EXPECT_EQ(tracker.ramps()[0].sightings.size(), 3u);
  EXPECT_EQ(tracker.ramps()[0].entrances_on_floor, 2);
  // The merged ramp takes no more sightings; the third entrance on a floor confirms ramp 0.
  const RampTracker::Update third = tracker.add(aside);
  EXPECT_EQ(third.id, 0);
  EXPECT_TRUE(third.confirmed_now);
}

// A box over part of a ramp gives a narrow patch whose centre lies off the ramp's: the ends
// come from the sightings of about the usual width.
TEST(RampTracker, TakesTheEndsFromSightingsOfTheUsualWidth) {
  RampTracker tracker(1.5, 3);
  FusedRamp part = sighting(6.6, 9.5, M_PI / 2);
  part.width_m = 0.9;
  tracker.add(part);
  tracker.add(sighting(6.0, 9.5, M_PI / 2));
  const RampTracker::Update third = tracker.add(sighting(6.1, 9.6, M_PI / 2));
  ASSERT_TRUE(third.confirmed_now);
  // The median of 6.0 and 6.1 (the lower of the two), not of 6.6, 6.0 and 6.1.
  EXPECT_NEAR(third.entrance.translation().x(), 6.0, 1e-12);
  EXPECT_NEAR(third.entrance.translation().y(), 9.5, 1e-12);
}

// Seen from its top, a ramp is entered at the top, heading down it.
TEST(RampTracker, EntersARampSeenFromAboveAtItsTop) {
  RampTracker tracker(1.5, 1);
  FusedRamp from_above = sighting(6.0, 9.5, M_PI / 2, false);
  from_above.top_on_floor = true;
  from_above.entrance_at_top = true;
  const RampTracker::Update update = tracker.add(from_above);
  ASSERT_TRUE(update.confirmed_now);
  EXPECT_NEAR(update.entrance.translation().y(), 13.5, 1e-12);
  EXPECT_NEAR(std::remainder(yawOf(update.entrance) + M_PI / 2, 2 * M_PI), 0.0, 1e-9);
}

}  // namespace
}  // namespace mlm::leader
