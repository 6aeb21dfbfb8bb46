#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/noise.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace mlm::sim {
namespace {

struct Moments {
  double mean = 0.0;
  double variance = 0.0;
};

Moments momentsOf(const std::vector<double>& values) {
  Moments m;
  for (const double v : values) m.mean += v;
  m.mean /= static_cast<double>(values.size());
  for (const double v : values) m.variance += (v - m.mean) * (v - m.mean);
  m.variance /= static_cast<double>(values.size() - 1);
  return m;
}

TEST(NoiseTest, ZeroAlphasGiveExactIncrements) {
  std::mt19937_64 rng(1);
  const OdometryNoise none{0.0, 0.0, 0.0, 0.0};
  for (const Pose2& increment : {makePose2(0.3, 0.1, 0.2), makePose2(-0.2, 0.0, 0.0),
                                 makePose2(0.0, 0.0, 1.0)}) {
    EXPECT_TRUE(sampleOdometryIncrement(increment, none, rng).matrix() == increment.matrix());
  }
}

TEST(NoiseTest, ZeroIncrementStaysZero) {
  std::mt19937_64 rng(1);
  const Pose2 sampled = sampleOdometryIncrement(Pose2::Identity(), OdometryNoise{}, rng);
  EXPECT_EQ(sampled.translation().norm(), 0.0);
  EXPECT_EQ(yawOf(sampled), 0.0);
}

TEST(NoiseTest, SampledIncrementsHaveThrunsVariances) {
  const OdometryNoise noise{0.05, 0.02, 0.04, 0.01};
  const double rot1 = std::atan2(0.3, 0.4), trans = 0.5, rot2 = 1.0 - rot1;
  const Pose2 increment = makePose2(0.4, 0.3, 1.0);
  std::mt19937_64 rng(5);
  std::vector<double> rot1s, transs, rot2s;
  for (int i = 0; i < 20000; ++i) {
    const Pose2 sampled = sampleOdometryIncrement(increment, noise, rng);
    const Vector2 t = sampled.translation();
    rot1s.push_back(std::atan2(t.y(), t.x()));
    transs.push_back(t.norm());
    rot2s.push_back(wrapAngle(yawOf(sampled) - rot1s.back()));
  }
  const double var_rot1 = noise.alpha1 * rot1 * rot1 + noise.alpha2 * trans * trans;
  const double var_trans =
      noise.alpha3 * trans * trans + noise.alpha4 * (rot1 * rot1 + rot2 * rot2);
  const double var_rot2 = noise.alpha1 * rot2 * rot2 + noise.alpha2 * trans * trans;
  const Moments m_rot1 = momentsOf(rot1s), m_trans = momentsOf(transs), m_rot2 = momentsOf(rot2s);
  EXPECT_NEAR(m_rot1.variance, var_rot1, 0.1 * var_rot1);
  EXPECT_NEAR(m_trans.variance, var_trans, 0.1 * var_trans);
  EXPECT_NEAR(m_rot2.variance, var_rot2, 0.1 * var_rot2);
  EXPECT_NEAR(m_rot1.mean, rot1, 3e-3);
  EXPECT_NEAR(m_trans.mean, trans, 3e-3);
  EXPECT_NEAR(m_rot2.mean, rot2, 3e-3);
}

TEST(NoiseTest, BackwardMotionIsNotAHalfTurn) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 100; ++i) {
    const Pose2 sampled = sampleOdometryIncrement(makePose2(-0.3, 0.0, 0.0), OdometryNoise{}, rng);
    EXPECT_LT(std::abs(yawOf(sampled)), 0.05);
    EXPECT_NEAR(sampled.translation().x(), -0.3, 0.05);
  }
}

TEST(NoiseTest, ImuMeasuresGravityAndTurnRate) {
  const ImuNoise noise;
  std::mt19937_64 rng(3);
  const double pitch = 10.0 * M_PI / 180.0;  // nose down
  const Pose3 prev = makePose3(Vector3(1, 2, 0), 0.0, pitch, 0.0);
  const Pose3 curr = makePose3(Vector3(1.04, 2, 0), 0.0, pitch, 0.06);
  std::vector<double> ax, az, gz, roll;
  for (int i = 0; i < 20000; ++i) {
    const ImuSample s = sampleImu(prev, curr, 0.1, noise, rng);
    ax.push_back(s.linear_acceleration_mps2.x());
    az.push_back(s.linear_acceleration_mps2.z());
    gz.push_back(s.angular_velocity_radps.z());
    Pose3 measured = Pose3::Identity();
    measured.linear() = s.orientation.toRotationMatrix();
    roll.push_back(rollPitchYawOf(measured).x());
  }
  EXPECT_NEAR(momentsOf(ax).mean, -kGravityMps2 * std::sin(pitch), 1e-3);
  EXPECT_NEAR(momentsOf(az).mean, kGravityMps2 * std::cos(pitch), 1e-3);
  const double sigma_accel = std::sqrt(momentsOf(az).variance);
  EXPECT_NEAR(sigma_accel, noise.accel_sigma_mps2, 0.1 * noise.accel_sigma_mps2);
  // Yawing 0.06 rad in 0.1 s about world z, seen in the pitched body frame.
  const Vector3 expected_rate = curr.linear().transpose() * Vector3(0, 0, 0.6);
  EXPECT_NEAR(momentsOf(gz).mean, expected_rate.z(), 1e-3);
  EXPECT_NEAR(std::sqrt(momentsOf(roll).variance), noise.orientation_sigma_rad,
              0.1 * noise.orientation_sigma_rad);
  EXPECT_THROW(sampleImu(prev, curr, 0.0, noise, rng), std::invalid_argument);
}

TEST(NoiseTest, LoadsImuNoise) {
  ConfigReader reader = ConfigReader::fromString("yaw_sigma_rad: 0.05\n", "imu.yaml");
  ImuNoise noise;
  loadImuNoise(reader, noise);
  EXPECT_DOUBLE_EQ(noise.yaw_sigma_rad, 0.05);
  EXPECT_DOUBLE_EQ(noise.gyro_sigma_radps, 0.002);
  ConfigReader bad = ConfigReader::fromString("gyro_sigma: 0.05\n", "imu.yaml");
  EXPECT_THROW(loadImuNoise(bad, noise), InputError);
}

}  // namespace
}  // namespace mlm::sim
