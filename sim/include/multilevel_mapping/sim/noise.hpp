// Sensor noise: wheel odometry (Thrun's sample_motion_model_odometry), an IMU, and the random
// draws they use. Draws come only from std::mt19937_64 bits, so a seed gives the same numbers
// with every standard library. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <random>

namespace mlm::sim {

/// Uniform in [0, 1) from 53 random bits.
double sampleUniform(std::mt19937_64& rng);
/// Standard normal (Box-Muller, one draw per call).
double sampleStandardNormal(std::mt19937_64& rng);

/// A noisy odometry increment T_prev_curr from the true one: the increment is split into
/// rot1, trans, rot2 and each part is perturbed with a zero-mean gaussian of variance
/// alpha1 rot^2 + alpha2 trans^2 (rotations) or alpha3 trans^2 + alpha4 (rot1^2 + rot2^2)
/// (translation). Backward motion is split with a negative trans. A zero increment, or zero
/// alphas, give the true increment back exactly. Always draws 3 normals.
Pose2 sampleOdometryIncrement(const Pose2& true_increment, const OdometryNoise& noise,
                              std::mt19937_64& rng);

/// Checks the range model keys shared by the LiDAR configs (range_min_m, range_max_m,
/// range_noise_sigma_m, dropout_probability): 0 <= min < max, sigma >= 0, dropout in [0, 1].
/// Throws InputError through `reader` naming the first bad key.
void checkRangeModel(const ConfigReader& reader, double range_min_m, double range_max_m,
                     double range_noise_sigma_m, double dropout_probability);

/// IMU noise, each a standard deviation.
struct ImuNoise {
  double orientation_sigma_rad = 0.003;  ///< roll and pitch [rad]
  double yaw_sigma_rad = 0.01;           ///< yaw [rad]
  double gyro_sigma_radps = 0.002;       ///< each angular velocity axis [rad/s]
  double accel_sigma_mps2 = 0.02;        ///< each acceleration axis [m/s^2]
};

/// Reads keys orientation_sigma_rad, yaw_sigma_rad, gyro_sigma_radps, accel_sigma_mps2 (all
/// optional, >= 0); throws InputError on a negative value or an unknown key.
void loadImuNoise(ConfigReader& reader, ImuNoise& noise);

/// One IMU reading, in the base frame (base_link).
struct ImuSample {
  Quaternion orientation = Quaternion::Identity();  ///< world <- base, noisy
  Vector3 angular_velocity_radps = Vector3::Zero();   ///< in base
  Vector3 linear_acceleration_mps2 = Vector3::Zero(); ///< specific force in base (at rest: +g up)
};

/// Standard gravity [m/s^2].
constexpr double kGravityMps2 = 9.81;

/// An IMU reading at T_world_base after moving from T_world_base_prev in dt_s:
/// - orientation: the true roll, pitch and yaw each plus gaussian noise;
/// - angular velocity: log(R_prev^T R) / dt in base, plus noise;
/// - linear acceleration: R^T (0, 0, g) plus noise (the robots drive at constant speed, so the
///   motion's own acceleration is left out).
/// Throws std::invalid_argument when dt_s <= 0. Always draws 9 normals.
ImuSample sampleImu(const Pose3& T_world_base_prev, const Pose3& T_world_base, double dt_s,
                    const ImuNoise& noise, std::mt19937_64& rng);

}  // namespace mlm::sim
