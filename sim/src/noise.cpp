#include "multilevel_mapping/sim/noise.hpp"

#include <cmath>
#include <stdexcept>

namespace mlm::sim {
namespace {

double sampleNormal(double variance, std::mt19937_64& rng) {
  return std::sqrt(std::max(variance, 0.0)) * sampleStandardNormal(rng);
}

void readSigma(ConfigReader& reader, const std::string& key, double& value) {
  reader.get(key, value);
  if (!(value >= 0.0)) reader.fail(key, "must not be negative");
}

}  // namespace

double sampleUniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

double sampleStandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - sampleUniform(rng);  // in (0, 1]: log stays finite
  const double u2 = sampleUniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

Pose2 sampleOdometryIncrement(const Pose2& true_increment, const OdometryNoise& noise,
                              std::mt19937_64& rng) {
  const Vector2 delta = true_increment.translation();
  const double yaw = yawOf(true_increment);
  double trans = delta.norm();
  double rot1 = trans > 0.0 ? std::atan2(delta.y(), delta.x()) : 0.0;
  // Driving backwards is a small rot1 with a negative trans, not a half turn.
  if (std::abs(rot1) > M_PI / 2) {
    rot1 = wrapAngle(rot1 + M_PI);
    trans = -trans;
  }
  const double rot2 = wrapAngle(yaw - rot1);
  const double rot1_hat =
      rot1 - sampleNormal(noise.alpha1 * rot1 * rot1 + noise.alpha2 * trans * trans, rng);
  const double trans_hat =
      trans - sampleNormal(noise.alpha3 * trans * trans +
                               noise.alpha4 * (rot1 * rot1 + rot2 * rot2), rng);
  const double rot2_hat =
      rot2 - sampleNormal(noise.alpha1 * rot2 * rot2 + noise.alpha2 * trans * trans, rng);
  if (noise.alpha1 == 0.0 && noise.alpha2 == 0.0 && noise.alpha3 == 0.0 && noise.alpha4 == 0.0) {
    return true_increment;  // recomposing would round; noiseless means exact
  }
  return makePose2(trans_hat * std::cos(rot1_hat), trans_hat * std::sin(rot1_hat),
                   rot1_hat + rot2_hat);
}

void checkRangeModel(const ConfigReader& reader, double range_min_m, double range_max_m,
                     double range_noise_sigma_m, double dropout_probability) {
  if (!(range_min_m >= 0.0 && range_min_m < range_max_m)) {
    reader.fail("range_min_m", "needs 0 <= range_min_m < range_max_m");
  }
  if (!(range_noise_sigma_m >= 0.0)) reader.fail("range_noise_sigma_m", "must not be negative");
  if (!(dropout_probability >= 0.0 && dropout_probability <= 1.0)) {
    reader.fail("dropout_probability", "must lie in [0, 1]");
  }
}

void loadImuNoise(ConfigReader& reader, ImuNoise& noise) {
  readSigma(reader, "orientation_sigma_rad", noise.orientation_sigma_rad);
  readSigma(reader, "yaw_sigma_rad", noise.yaw_sigma_rad);
  readSigma(reader, "gyro_sigma_radps", noise.gyro_sigma_radps);
  readSigma(reader, "accel_sigma_mps2", noise.accel_sigma_mps2);
  reader.rejectUnknownKeys();
}

ImuSample sampleImu(const Pose3& T_world_base_prev, const Pose3& T_world_base, double dt_s,
                    const ImuNoise& noise, std::mt19937_64& rng) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("sampleImu: dt_s must be positive");
  const Eigen::Matrix3d R = T_world_base.linear();
  ImuSample sample;
  const Vector3 rpy = rollPitchYawOf(T_world_base);
  const double roll = rpy.x() + noise.orientation_sigma_rad * sampleStandardNormal(rng);
  const double pitch = rpy.y() + noise.orientation_sigma_rad * sampleStandardNormal(rng);
  const double yaw = rpy.z() + noise.yaw_sigma_rad * sampleStandardNormal(rng);
  sample.orientation = Quaternion(makePose3(Vector3::Zero(), roll, pitch, yaw).linear());
  const Eigen::AngleAxisd rotation(T_world_base_prev.linear().transpose() * R);
  sample.angular_velocity_radps = rotation.angle() / dt_s * rotation.axis();
  const Vector3 specific_force = R.transpose() * Vector3(0.0, 0.0, kGravityMps2);
  sample.linear_acceleration_mps2 = specific_force;
  for (int axis = 0; axis < 3; ++axis) {
    sample.angular_velocity_radps[axis] += noise.gyro_sigma_radps * sampleStandardNormal(rng);
  }
  for (int axis = 0; axis < 3; ++axis) {
    sample.linear_acceleration_mps2[axis] += noise.accel_sigma_mps2 * sampleStandardNormal(rng);
  }
  return sample;
}

}  // namespace mlm::sim
