#include "multilevel_mapping/sim/lidar3d.hpp"

#include "multilevel_mapping/sim/noise.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace mlm::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Columns per castMany call: enough rays to fill packets; small buffers, so that a scan does not
// make malloc hand pages back and fault them in again (that cost 1.5 ms a scan).
constexpr int kColumnsPerBatch = 16;

// (cos, sin) of each ring's elevation, ring 0 first.
std::vector<Vector2> ringElevations(const Lidar3dConfig& config) {
  std::vector<Vector2> cos_sin;
  const double step_deg =
      config.rings > 1 ? (config.vertical_max_deg - config.vertical_min_deg) / (config.rings - 1)
                       : 0.0;
  for (int r = 0; r < config.rings; ++r) {
    const double elevation = (config.vertical_min_deg + r * step_deg) * kDegToRad;
    cos_sin.emplace_back(std::cos(elevation), std::sin(elevation));
  }
  return cos_sin;
}

}  // namespace

void loadLidar3dConfig(ConfigReader& reader, Lidar3dConfig& config) {
  reader.get("rings", config.rings);
  reader.get("vertical_min_deg", config.vertical_min_deg);
  reader.get("vertical_max_deg", config.vertical_max_deg);
  reader.get("azimuth_increment_deg", config.azimuth_increment_deg);
  reader.get("range_min_m", config.range_min_m);
  reader.get("range_max_m", config.range_max_m);
  reader.get("range_noise_sigma_m", config.range_noise_sigma_m);
  reader.get("dropout_probability", config.dropout_probability);
  reader.get("mount_height_m", config.mount_height_m);
  reader.rejectUnknownKeys();
  if (config.rings < 1 || config.rings > 65535) reader.fail("rings", "must lie in [1, 65535]");
  if (!(config.vertical_min_deg >= -90.0 && config.vertical_min_deg <= config.vertical_max_deg &&
        config.vertical_max_deg <= 90.0)) {
    reader.fail("vertical_min_deg", "needs -90 <= vertical_min_deg <= vertical_max_deg <= 90");
  }
  if (!(config.azimuth_increment_deg > 0.0 && config.azimuth_increment_deg <= 360.0)) {
    reader.fail("azimuth_increment_deg", "must lie in (0, 360]");
  }
  checkRangeModel(reader, config.range_min_m, config.range_max_m, config.range_noise_sigma_m,
                  config.dropout_probability);
}

int lidar3dColumns(const Lidar3dConfig& config) {
  // The epsilon keeps 360 / 0.2 at 1800 despite rounding.
  return std::max(1, static_cast<int>(std::floor(360.0 / config.azimuth_increment_deg + 1e-9)));
}

Scan3d simulateScan3d(const RayCaster& caster, const Pose3& T_world_base,
                      const Lidar3dConfig& config, const std::vector<Material>& materials,
                      double stamp_s, std::mt19937_64& rng) {
  Scan3d scan;
  scan.stamp_s = stamp_s;
  const int columns = lidar3dColumns(config);
  const auto rings = static_cast<std::size_t>(std::max(config.rings, 0));
  const std::vector<Vector2> elevations = ringElevations(config);
  const Eigen::Matrix3d& R = T_world_base.linear();
  const Vector3 origin = T_world_base * Vector3(0.0, 0.0, config.mount_height_m);
  const std::size_t batch = static_cast<std::size_t>(kColumnsPerBatch) * rings;
  const std::vector<Vector3> origins(batch, origin);
  std::vector<Vector3> in_lidar(batch), in_world(batch);
  std::vector<std::optional<RayHit>> hits(batch);
  const std::size_t beams = static_cast<std::size_t>(columns) * rings;
  scan.points_in_lidar.reserve(beams);
  scan.intensity.reserve(beams);
  scan.ring.reserve(beams);
  scan.surface.reserve(beams);
  for (int first = 0; first < columns; first += kColumnsPerBatch) {
    // Directions of this batch of columns, in the LiDAR and world frames.
    const int last = std::min(columns, first + kColumnsPerBatch);
    std::size_t n = 0;
    for (int k = first; k < last; ++k) {
      const double azimuth = k * config.azimuth_increment_deg * kDegToRad;
      const double c = std::cos(azimuth), s = std::sin(azimuth);
      for (const Vector2& e : elevations) {
        in_lidar[n] = Vector3(e.x() * c, e.x() * s, e.y());
        in_world[n] = R * in_lidar[n];
        ++n;
      }
    }
    caster.castMany(origins.data(), in_world.data(), n, config.range_max_m, hits.data());
    // Noise and dropouts, two draws per beam in beam order; then the returns.
    for (std::size_t i = 0; i < n; ++i) {
      const double noise = config.range_noise_sigma_m * sampleStandardNormal(rng);
      const bool dropped = sampleUniform(rng) < config.dropout_probability;
      const std::optional<RayHit>& hit = hits[i];
      if (!hit || dropped) continue;
      const double measured = hit->range_m + noise;
      if (hit->range_m < config.range_min_m || measured < config.range_min_m ||
          measured >= config.range_max_m) {
        continue;
      }
      const Triangle& triangle = caster.triangles()[hit->triangle];
      const double reflectivity = materials.at(triangle.material).reflectivity;
      const double cos_incidence = std::abs(hit->normal.dot(in_world[i]));
      scan.points_in_lidar.push_back((measured * in_lidar[i]).cast<float>());
      scan.intensity.push_back(static_cast<float>(255.0 * reflectivity * cos_incidence));
      scan.ring.push_back(static_cast<std::uint16_t>(i % rings));
      scan.surface.push_back(hit->surface);
    }
  }
  return scan;
}

}  // namespace mlm::sim
