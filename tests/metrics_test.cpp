#include "multilevel_mapping/common/metrics.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mlm
