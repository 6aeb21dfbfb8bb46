#include "multilevel_mapping/common/metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mlm {
namespace {

StampedPose at(double stamp_s, const Vector3& position) {
  StampedPose stamped;
  stamped.stamp_s = stamp_s;
  stamped.pose.translation() = position;
  return stamped;
}

// Ground truth at 10 Hz along x.
Trajectory groundTruth(int count) {
  Trajectory truth;
  for (int i = 0; i < count; ++i) truth.push_back(at(0.1 * i, Vector3(0.5 * i, 1.0, 0.0)));
  return truth;
}

TEST(MetricsTest, KnownOffsetsGiveKnownRmsePerAxis) {
  const Trajectory truth = groundTruth(10);
  Trajectory estimate;
  // Offsets alternate in sign on x; y is constant; z is 0 on half of the poses.
  for (int i = 0; i < 10; ++i) {
    const Vector3 offset(i % 2 == 0 ? 0.3 : -0.3, 0.4, i < 5 ? 0.2 : 0.0);
    estimate.push_back(at(truth[i].stamp_s + 0.005, truth[i].pose.translation() + offset));
  }
  const std::optional<AteResult> ate = computeAte(estimate, truth);
  ASSERT_TRUE(ate.has_value());
  EXPECT_EQ(ate->samples, 10u);
  EXPECT_NEAR(ate->x_m, 0.3, 1e-12);
  EXPECT_NEAR(ate->y_m, 0.4, 1e-12);
  EXPECT_NEAR(ate->z_m, std::sqrt(0.5 * 0.04), 1e-12);
  EXPECT_NEAR(ate->xyz_m, std::sqrt(0.09 + 0.16 + 0.02), 1e-12);
}

TEST(MetricsTest, AssociationPicksNearestAndSkipsBeyondMaxDt) {
  const Trajectory truth = groundTruth(5);  // 0.0 .. 0.4 s
  const Trajectory estimate = {at(-0.5, Vector3::Zero()), at(0.01, Vector3::Zero()),
                               at(0.09, Vector3::Zero()), at(0.15, Vector3::Zero()),
                               at(0.385, Vector3::Zero()), at(0.45, Vector3::Zero())};
  const auto pairs = associateByTime(estimate, truth, 0.02);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], std::make_pair(std::size_t{1}, std::size_t{0}));
  EXPECT_EQ(pairs[1], std::make_pair(std::size_t{2}, std::size_t{1}));
  EXPECT_EQ(pairs[2], std::make_pair(std::size_t{4}, std::size_t{4}));

  const auto wide = associateByTime(estimate, truth, 1.0);
  ASSERT_EQ(wide.size(), 6u);
  EXPECT_EQ(wide[0].second, 0u);  // before the first pose
  EXPECT_EQ(wide[3].second, 1u);  // 0.15 lies halfway between 0.1 and 0.2
  EXPECT_EQ(wide[5].second, 4u);  // after the last pose

  // An exact tie goes to the earlier pose.
  const Trajectory coarse = {at(0.0, Vector3::Zero()), at(0.25, Vector3::Zero())};
  const auto tie = associateByTime({at(0.125, Vector3::Zero())}, coarse, 1.0);
  ASSERT_EQ(tie.size(), 1u);
  EXPECT_EQ(tie[0].second, 0u);
}

TEST(MetricsTest, NoAssociationGivesNullopt) {
  EXPECT_FALSE(computeAte({}, groundTruth(3)).has_value());
  EXPECT_FALSE(computeAte(groundTruth(3), {}).has_value());
  const Trajectory late = {at(10.0, Vector3::Zero())};
  EXPECT_FALSE(computeAte(late, groundTruth(3)).has_value());
}

TEST(MetricsTest, UnsortedInputThrows) {
  const Trajectory unsorted = {at(1.0, Vector3::Zero()), at(0.5, Vector3::Zero())};
  EXPECT_THROW(associateByTime(unsorted, groundTruth(3), 0.1), std::invalid_argument);
  EXPECT_THROW(associateByTime(groundTruth(3), unsorted, 0.1), std::invalid_argument);
  EXPECT_THROW(associateByTime(groundTruth(3), groundTruth(3), -1.0), std::invalid_argument);
}

TEST(MetricsTest, SummarizeMedianAndNearestRankP99) {
  EXPECT_FALSE(summarize({}).has_value());

  const std::optional<SummaryStats> odd = summarize({5.0, 1.0, 3.0});
  ASSERT_TRUE(odd.has_value());
  EXPECT_EQ(odd->median, 3.0);
  EXPECT_EQ(odd->p99, 5.0);
  EXPECT_EQ(odd->count, 3u);

  EXPECT_EQ(summarize({4.0, 1.0, 2.0, 3.0})->median, 2.5);

  // 1..200 shuffled: ceil(0.99 * 200) = 198th value; median of 100 and 101.
  std::vector<double> samples;
  for (int i = 200; i >= 1; --i) samples.push_back((i * 37) % 200 + 1);
  const std::optional<SummaryStats> many = summarize(samples);
  ASSERT_TRUE(many.has_value());
  EXPECT_EQ(many->median, 100.5);
  EXPECT_EQ(many->p99, 198.0);

  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(summarize(hundred)->p99, 99.0);
  EXPECT_EQ(summarize({7.0})->p99, 7.0);

  EXPECT_THROW(summarize({1.0, std::nan("")}), std::invalid_argument);
}

TEST(MetricsTest, TrajectoryJumpsFindOnlyStepsLongerThanTheLimit) {
  Trajectory truth = groundTruth(10);  // 0.5 m steps
  for (std::size_t i = 6; i < truth.size(); ++i) truth[i].pose.translation().y() += 4.0;
  const std::vector<double> jumps = trajectoryJumps(truth, 1.0);
  ASSERT_EQ(jumps.size(), 1u);
  EXPECT_DOUBLE_EQ(jumps[0], truth[6].stamp_s);
  EXPECT_TRUE(trajectoryJumps(groundTruth(10), 1.0).empty());
  EXPECT_THROW(trajectoryJumps(truth, 0.0), std::invalid_argument);
}

// An estimate of groundTruth(count) that is `off_m` off in y before `found_at_s` and exact after,
// except for the poses listed in `misses`.
Trajectory estimateFoundAt(const Trajectory& truth, double found_at_s, double off_m,
                           const std::vector<std::size_t>& misses = {}) {
  Trajectory estimate = truth;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const bool miss = std::find(misses.begin(), misses.end(), i) != misses.end();
    if (estimate[i].stamp_s < found_at_s - 1e-9 || miss) estimate[i].pose.translation().y() += off_m;
  }
  return estimate;
}

TEST(MetricsTest, TimeToFindIsTheStartOfTheFirstHeldFix) {
  const Trajectory truth = groundTruth(100);  // 0 .. 9.9 s
  FoundTolerance tolerance;
  tolerance.hold_s = 2.0;
  // Found at 3.0 s for good.
  auto t = timeToFind(estimateFoundAt(truth, 3.0, 1.0), truth, 1.0, 1e9, tolerance);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 2.0, 1e-9);
  // A 0.24 m offset is within the 0.25 m tolerance from the start.
  t = timeToFind(estimateFoundAt(truth, 9.0, 0.24), truth, 1.0, 1e9, tolerance);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 0.0, 1e-9);
  // A miss at 4.0 s breaks the hold that started at 3.0 s: the fix counts from 4.1 s.
  t = timeToFind(estimateFoundAt(truth, 3.0, 1.0, {40}), truth, 1.0, 1e9, tolerance);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 3.1, 1e-9);
  // The heading counts too: 0.3 rad off is not found.
  Trajectory turned = truth;
  for (StampedPose& pose : turned) pose.pose.linear() = makePose3(Vector3::Zero(), 0, 0, 0.3).linear();
  EXPECT_FALSE(timeToFind(turned, truth, 0.0, 1e9, tolerance).has_value());
}

TEST(MetricsTest, TimeToFindStaysInsideItsWindow) {
  const Trajectory truth = groundTruth(100);
  const FoundTolerance tolerance;  // hold 2 s
  const Trajectory estimate = estimateFoundAt(truth, 3.0, 1.0);
  // The hold from 3.0 s would end at 5.0 s, after the window's end at 4.5 s.
  EXPECT_FALSE(timeToFind(estimate, truth, 1.0, 4.5, tolerance).has_value());
  // Never found at all.
  EXPECT_FALSE(timeToFind(estimateFoundAt(truth, 99.0, 1.0), truth, 0.0, 1e9, tolerance).has_value());
  // Found 1 s before the run ends: the run's end cuts the hold short, which counts.
  const auto late = timeToFind(estimateFoundAt(truth, 8.9, 1.0), truth, 0.0, 1e9, tolerance);
  ASSERT_TRUE(late.has_value());
  EXPECT_NEAR(*late, 8.9, 1e-9);
}

}  // namespace
}  // namespace mlm
