// The camera's configuration, intrinsics and mount.
#include "multilevel_mapping/sim/camera.hpp"

#include <array>
#include <cmath>

namespace mlm::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

void loadCameraConfig(ConfigReader& reader, CameraConfig& config) {
  constexpr int kMaxSide = 8192;
  reader.get("width", config.width);
  reader.get("height", config.height);
  reader.get("horizontal_fov_deg", config.horizontal_fov_deg);
  reader.get("mount_height_m", config.mount_height_m);
  reader.get("mount_pitch_deg", config.mount_pitch_deg);
  reader.get("max_range_m", config.max_range_m);
  reader.get("noise_sigma", config.noise_sigma);
  std::array<double, 3> light{config.light_direction.x(), config.light_direction.y(),
                              config.light_direction.z()};
  reader.getArray("light_direction", light);
  config.light_direction = Vector3(light[0], light[1], light[2]);
  reader.get("ambient", config.ambient);
  reader.get("exposure", config.exposure);
  reader.get("rate_hz", config.rate_hz);
  reader.rejectUnknownKeys();
  if (config.width <= 0 || config.width > kMaxSide) reader.fail("width", "must lie in [1, 8192]");
  if (config.height <= 0 || config.height > kMaxSide) {
    reader.fail("height", "must lie in [1, 8192]");
  }
  if (!(config.horizontal_fov_deg > 0.0 && config.horizontal_fov_deg < 180.0)) {
    reader.fail("horizontal_fov_deg", "must lie in (0, 180)");
  }
  if (!std::isfinite(config.mount_height_m)) reader.fail("mount_height_m", "must be finite");
  if (!(std::abs(config.mount_pitch_deg) <= 90.0)) {
    reader.fail("mount_pitch_deg", "must lie in [-90, 90]");
  }
  if (!(config.max_range_m > 0.0)) reader.fail("max_range_m", "must be positive");
  if (!(config.noise_sigma >= 0.0)) reader.fail("noise_sigma", "must not be negative");
  if (!(config.light_direction.allFinite() && config.light_direction.norm() > 1e-9)) {
    reader.fail("light_direction", "must be a finite, non-zero vector");
  }
  if (!(config.ambient >= 0.0)) reader.fail("ambient", "must not be negative");
  if (!(config.exposure > 0.0)) reader.fail("exposure", "must be positive");
  if (!(config.rate_hz > 0.0)) reader.fail("rate_hz", "must be positive");
}

CameraIntrinsics intrinsics(const CameraConfig& config) {
  const double f = config.width / (2.0 * std::tan(0.5 * config.horizontal_fov_deg * kDegToRad));
  return {config.width, config.height, f, f, 0.5 * (config.width - 1), 0.5 * (config.height - 1)};
}

Pose3 cameraOpticalInBase(const CameraConfig& config) {
  Eigen::Matrix3d R_body_optical;  // columns: optical x, y, z in a camera body frame (x forward)
  R_body_optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Pose3 T_base_optical = Pose3::Identity();
  T_base_optical.translation() = Vector3(0.0, 0.0, config.mount_height_m);
  // Positive pitch about y turns x (forward) downwards.
  T_base_optical.linear() =
      Eigen::AngleAxisd(config.mount_pitch_deg * kDegToRad, Vector3::UnitY()).toRotationMatrix() *
      R_body_optical;
  return T_base_optical;
}

}  // namespace mlm::sim
