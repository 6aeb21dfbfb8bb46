// RampGoalAssigner: each ramp goes to one follower, however many leaders report it.
#include "multilevel_mapping/base_station/ramp_goals.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

#include <set>

namespace mlm::base_station {
namespace {

using Kind = RampGoalAssigner::Decision::Kind;

Pose3 entrance(double x, double y, double z, double yaw) {
  return makePose3(Vector3(x, y, z), 0.0, 0.0, yaw);
}

const auto kAllPlaced = [](const std::string&) { return true; };

TEST(RampGoalAssigner, SendsEachRampToTheFollowerSentTheFewest) {
  RampGoalAssigner assigner({"f1", "f2", "f3"});
  const Pose3 ramps[] = {entrance(6, 9.5, 0, 1.57), entrance(34, 7.2, 0, 1.57),
                         entrance(9.2, 18, 0.8, 0), entrance(28.5, 18, 1.2, 3.14)};
  std::vector<std::string> sent_to;
  for (const Pose3& ramp : ramps) {
    const auto decision = assigner.assign("leader", ramp, kAllPlaced);
    ASSERT_EQ(decision.kind, Kind::kSend);
    sent_to.push_back(decision.follower);
  }
  EXPECT_EQ(sent_to, (std::vector<std::string>{"f1", "f2", "f3", "f1"}));
  EXPECT_EQ(assigner.goalsSent("f1"), 2);
  EXPECT_EQ(assigner.goalsSent("f3"), 1);
  EXPECT_EQ(assigner.goalsSent("leader"), 0);
}

TEST(RampGoalAssigner, DiscoveredFollowersComeAfterTheGivenOnesInNameOrder) {
  RampGoalAssigner assigner({"f9"});
  assigner.addFollower("f3");
  assigner.addFollower("f1");
  assigner.addFollower("f3");
  assigner.addFollower("f9");
  EXPECT_EQ(assigner.followers(), (std::vector<std::string>{"f9", "f1", "f3"}));
  // A follower that joins late has been sent nothing: the next ramp is its.
  ASSERT_EQ(assigner.assign("leader", entrance(6, 9.5, 0, 1.57), kAllPlaced).follower, "f9");
  ASSERT_EQ(assigner.assign("leader", entrance(34, 7.2, 0, 1.57), kAllPlaced).follower, "f1");
  assigner.addFollower("f0");
  EXPECT_EQ(assigner.assign("leader", entrance(9.2, 18, 0.8, 0), kAllPlaced).follower, "f0");
}

TEST(RampGoalAssigner, TheSameRampFromASecondLeaderGoesToNobody) {
  RampGoalAssigner assigner({"f1", "f2"});
  const auto first = assigner.assign("leader_1", entrance(6, 9.5, 0, 1.57), kAllPlaced);
  ASSERT_EQ(first.kind, Kind::kSend);
  // The other leader's map is placed 0.6 m off, and its detector 0.3 m: still the same ramp.
  const auto second = assigner.assign("leader_2", entrance(6.5, 9.1, 0.05, 1.5), kAllPlaced);
  EXPECT_EQ(second.kind, Kind::kSameRamp);
  EXPECT_EQ(second.ramp, first.ramp);
  // Its top, 4.5 m up the ramp and 0.8 m higher, heading down onto it (a leader coming down):
  // the same ramp again.
  const auto top = assigner.assign("leader_2", entrance(6.1, 14, 0.8, -1.57), kAllPlaced);
  EXPECT_EQ(top.kind, Kind::kSameRamp);
  EXPECT_EQ(top.ramp, first.ramp);
  ASSERT_EQ(assigner.ramps().size(), 1u);
  EXPECT_EQ(assigner.ramps()[0].leader, "leader_1");
  EXPECT_EQ(assigner.ramps()[0].follower, "f1");
}

// What four_robots' leader reported: ground_to_b's top (34, 13.74) heading down, then its foot
// (34, 7.44) heading up, as two ramps of its own.
TEST(RampGoalAssigner, TheTwoEndsOfOneRampAreOneRamp) {
  RampGoalAssigner assigner({"f1", "f2"});
  ASSERT_EQ(assigner.assign("l", entrance(34.0, 13.74, 1.2, -M_PI / 2), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l", entrance(33.99, 7.44, 0.0, M_PI / 2), kAllPlaced).kind,
            Kind::kSameRamp);
  // And the other order: foot first, then top.
  RampGoalAssigner other({"f1", "f2"});
  ASSERT_EQ(other.assign("l", entrance(33.99, 7.44, 0.0, M_PI / 2), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(other.assign("l", entrance(34.0, 13.74, 1.2, -M_PI / 2), kAllPlaced).kind,
            Kind::kSameRamp);
}

// A ramp seen obliquely is fused with its heading off: its foot 40 deg off the top's
// opposite, 1.4 m beside the centre line (eight_robots' leader_2 at ground_to_b).
TEST(RampGoalAssigner, AnObliquelySeenEndIsStillTheSameRamp) {
  RampGoalAssigner assigner({"f1", "f2"});
  ASSERT_EQ(assigner.assign("l1", entrance(34.0, 13.73, 1.2, -M_PI / 2), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l2", entrance(35.37, 8.98, 0.0, M_PI / 2 - 0.7), kAllPlaced).kind,
            Kind::kSameRamp);
  // At right angles it is another ramp: one that starts beside this one.
  EXPECT_EQ(assigner.assign("l2", entrance(35.5, 9.0, 0.0, 0.0), kAllPlaced).kind, Kind::kSend);
}

// eight_robots' leader_2 fused ground_to_b from its side: 2.6 m wide, heading west (yaw 2.94),
// 0.6 m east of it. Only the ramp's rectangle in the layout tells it is ground_to_b.
TEST(RampGoalAssigner, AnEntranceAtAKnownRampIsThatRamp) {
  RampGoalAssigner assigner({"f1", "f2"});
  ASSERT_EQ(assigner.assign("l1", entrance(34.01, 13.73, 1.2, -1.58), kAllPlaced).kind, Kind::kSend);
  const Pose3 side_view = entrance(35.37, 8.98, 0.0, 2.94);
  const Pose3 other_ramp = entrance(9.15, 18.23, 0.8, -0.08);  // a_to_c's foot
  {
    RampGoalAssigner blind = assigner;
    EXPECT_EQ(blind.assign("l2", side_view, kAllPlaced).kind, Kind::kSend)
        << "without the layout, the side view is another ramp";
  }
  base_station::Ramp ground_to_b;
  ground_to_b.from_level = 0;
  ground_to_b.to_level = 2;
  ground_to_b.start = Vector2(34.0, 7.19);
  ground_to_b.end = Vector2(34.0, 14.0);
  ground_to_b.width_m = 1.6;
  base_station::Ramp a_to_c = ground_to_b;
  a_to_c.start = Vector2(9.19, 18.0);
  a_to_c.end = Vector2(16.0, 18.0);
  assigner.setKnownRamps({a_to_c, ground_to_b});
  EXPECT_EQ(assigner.assign("l2", side_view, kAllPlaced).kind, Kind::kSameRamp);
  EXPECT_EQ(assigner.assign("l2", other_ramp, kAllPlaced).kind, Kind::kSend);
  // 1.5 m beside ground_to_b (more than half the 2 m radius) is not at it.
  EXPECT_EQ(assigner.assign("l2", entrance(36.3, 10.0, 0.0, 0.0), kAllPlaced).kind, Kind::kSend);
}

// four_ramps' ramps that face each other across platform C are different ramps: a_to_c's foot
// (9.19, 18) on A heading +x and b_to_c's foot (28.54, 18) on B heading -x are 19.3 m apart in
// line but only 0.4 m apart in height (1.2 deg); a_to_c's top and b_to_c's top face away.
TEST(RampGoalAssigner, RampsFacingEachOtherAreTwoRamps) {
  RampGoalAssigner assigner({"f1", "f2", "f3"});
  EXPECT_EQ(assigner.assign("l", entrance(9.19, 18, 0.8, 0.0), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l", entrance(28.54, 18, 1.2, M_PI), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l", entrance(16, 18, 2.0, M_PI), kAllPlaced).kind, Kind::kSameRamp)
      << "a_to_c's top is a_to_c";
  EXPECT_EQ(assigner.assign("l", entrance(24, 18, 2.0, 0.0), kAllPlaced).kind, Kind::kSameRamp)
      << "b_to_c's top is b_to_c";
  // A ramp beside another, 3 m across, heading the other way: another ramp.
  EXPECT_EQ(assigner.assign("l", entrance(20, 10, 0.0, 0.0), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l", entrance(25, 13, 1.0, M_PI), kAllPlaced).kind, Kind::kSend);
}

TEST(RampGoalAssigner, RampsAboveEachOtherAreTwoRamps) {
  RampGoalAssigner assigner({"f1", "f2"});
  EXPECT_EQ(assigner.assign("l", entrance(5, 5, 0.0, 0), kAllPlaced).kind, Kind::kSend);
  EXPECT_EQ(assigner.assign("l", entrance(5, 5, 3.0, 0), kAllPlaced).kind, Kind::kSend);
}

TEST(RampGoalAssigner, WaitsForAPlacedFollowerAndSkipsUnplacedOnes) {
  RampGoalAssigner assigner({"f1", "f2"});
  std::set<std::string> placed;
  const auto is_placed = [&placed](const std::string& f) { return placed.count(f) != 0; };
  EXPECT_EQ(assigner.assign("l", entrance(1, 1, 0, 0), is_placed).kind, Kind::kWait);
  EXPECT_TRUE(assigner.ramps().empty()) << "a goal waiting for a follower was recorded";
  placed.insert("f2");
  const auto decision = assigner.assign("l", entrance(1, 1, 0, 0), is_placed);
  ASSERT_EQ(decision.kind, Kind::kSend);
  EXPECT_EQ(decision.follower, "f2");
  placed.insert("f1");
  EXPECT_EQ(assigner.assign("l", entrance(20, 1, 0, 0), is_placed).follower, "f1");
}

TEST(RampGoalAssigner, RejectsABadRadius) {
  EXPECT_THROW(RampGoalAssigner({"f"}, RampGoalConfig{0.0}), InputError);
  EXPECT_THROW(RampGoalAssigner({"f"}, RampGoalConfig{-1.0}), InputError);
  EXPECT_THROW(RampGoalAssigner({"f"}, RampGoalConfig{2.0, 0.0}), InputError);
  EXPECT_THROW(RampGoalAssigner({"f"}, RampGoalConfig{2.0, 20.0, 90.0}), InputError);
}

TEST(RampGoalAssigner, StateRoundTripsAndBadBytesChangeNothing) {
  RampGoalAssigner assigner({"f1", "f2"});
  assigner.assign("l", entrance(6, 9.5, 0, 1.57), kAllPlaced);
  assigner.assign("l", entrance(34, 7.2, 0, 1.57), kAllPlaced);
  bytes::Writer out;
  assigner.save(out);

  RampGoalAssigner restored({"f1", "f2"});
  bytes::Reader in(out.data().data(), out.data().size(), "test state");
  restored.load(in);
  ASSERT_EQ(restored.ramps().size(), 2u);
  EXPECT_EQ(restored.ramps()[1].follower, "f2");
  EXPECT_TRUE(restored.ramps()[1].T_map_entrance.isApprox(assigner.ramps()[1].T_map_entrance, 0.0));
  // The same ramp is recognised after the restart, and the next one goes to the right follower.
  EXPECT_EQ(restored.assign("l2", entrance(6.2, 9.5, 0, 1.57), kAllPlaced).kind, Kind::kSameRamp);
  EXPECT_EQ(restored.assign("l", entrance(20, 2, 0, 0), kAllPlaced).follower, "f1");

  // Every cut of the bytes is an InputError and leaves the state as it was.
  for (std::size_t cut = 0; cut < out.data().size(); cut += 7) {
    RampGoalAssigner target({"f1", "f2"});
    target.assign("l", entrance(50, 50, 0, 0), kAllPlaced);
    bytes::Reader short_in(out.data().data(), cut, "cut state");
    EXPECT_THROW(target.load(short_in), InputError) << "cut at " << cut;
    ASSERT_EQ(target.ramps().size(), 1u) << "cut at " << cut;
  }
  // A ramp sent to a robot that is no longer a follower.
  RampGoalAssigner other({"f1", "f3"});
  bytes::Reader again(out.data().data(), out.data().size(), "test state");
  EXPECT_THROW(other.load(again), InputError);
  EXPECT_TRUE(other.ramps().empty());
}

}  // namespace
}  // namespace mlm::base_station
