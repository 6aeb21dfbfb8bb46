#include "multilevel_mapping/sim/lidar2d.hpp"

#include "multilevel_mapping/sim/noise.hpp"

#include <limits>

namespace mlm::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// An angle given as `<name>_rad` or `<name>_deg`, never both.
void readAngle(ConfigReader& reader, const std::string& name, double& value_rad) {
  const std::string rad_key = name + "_rad";
  const std::string deg_key = name + "_deg";
  if (reader.has(rad_key) && reader.has(deg_key)) {
    reader.fail(deg_key, "give " + rad_key + " or " + deg_key + ", not both");
  }
  reader.get(rad_key, value_rad);
  double value_deg = value_rad / kDegToRad;
  reader.get(deg_key, value_deg);
  if (reader.has(deg_key)) value_rad = value_deg * kDegToRad;
}

}  // namespace

void loadLidar2dConfig(ConfigReader& reader, Lidar2dConfig& config) {
  readAngle(reader, "angle_min", config.angle_min_rad);
  readAngle(reader, "angle_increment", config.angle_increment_rad);
  reader.get("beams", config.beams);
  reader.get("range_min_m", config.range_min_m);
  reader.get("range_max_m", config.range_max_m);
  reader.get("range_noise_sigma_m", config.range_noise_sigma_m);
  reader.get("dropout_probability", config.dropout_probability);
  reader.get("mount_height_m", config.mount_height_m);
  reader.rejectUnknownKeys();
  if (config.beams <= 0) reader.fail("beams", "must be positive");
  if (!(config.angle_increment_rad > 0.0)) reader.fail("angle_increment", "must be positive");
  if (config.beams * config.angle_increment_rad > 2.0 * M_PI + 1e-9) {
    reader.fail("beams", "beams * angle_increment exceeds 360 deg");
  }
  checkRangeModel(reader, config.range_min_m, config.range_max_m, config.range_noise_sigma_m,
                  config.dropout_probability);
}

Scan2d simulateScan(const RayCaster& caster, const Pose3& T_world_base,
                    const Lidar2dConfig& config, double stamp_s, std::mt19937_64& rng) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  Scan2d scan;
  scan.stamp_s = stamp_s;
  scan.angle_min_rad = config.angle_min_rad;
  scan.angle_increment_rad = config.angle_increment_rad;
  scan.range_min_m = config.range_min_m;
  scan.range_max_m = config.range_max_m;
  const auto beams = static_cast<std::size_t>(std::max(config.beams, 0));
  scan.ranges_m.assign(beams, kInf);
  scan.surfaces.assign(beams, SurfaceClass::kWall);
  const Vector3 origin = T_world_base * Vector3(0.0, 0.0, config.mount_height_m);
  const Eigen::Matrix3d& R = T_world_base.linear();
  for (std::size_t i = 0; i < beams; ++i) {
    const double angle = config.angle_min_rad + static_cast<double>(i) * config.angle_increment_rad;
    const double noise = config.range_noise_sigma_m * sampleStandardNormal(rng);
    const bool dropped = sampleUniform(rng) < config.dropout_probability;
    const Vector3 direction = R * Vector3(std::cos(angle), std::sin(angle), 0.0);
    const auto hit = caster.cast(origin, direction, config.range_max_m);
    if (!hit || dropped) continue;
    scan.surfaces[i] = hit->surface;
    if (hit->range_m < config.range_min_m) {
      scan.ranges_m[i] = -kInf;
      continue;
    }
    const double measured = hit->range_m + noise;
    if (measured >= config.range_max_m) continue;
    scan.ranges_m[i] = measured < config.range_min_m ? -kInf : static_cast<float>(measured);
  }
  return scan;
}

}  // namespace mlm::sim
