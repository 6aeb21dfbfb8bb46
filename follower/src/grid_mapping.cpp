#include "multilevel_mapping/follower/grid_mapping.hpp"

#include <cmath>
#include <utility>

namespace mlm::follower {

void loadLogOddsModel(ConfigReader& reader, LogOddsModel& model) {
  reader.get("hit", model.hit);
  reader.get("miss", model.miss);
  reader.get("clamp_min", model.clamp_min);
  reader.get("clamp_max", model.clamp_max);
  reader.rejectUnknownKeys();
  if (!(model.hit > 0.0f && model.miss < 0.0f)) {
    reader.fail("hit", "hit must be positive and miss negative");
  }
  if (!(model.clamp_min < 0.0f && model.clamp_max > 0.0f)) {
    reader.fail("clamp_min", "clamp_min must be negative and clamp_max positive");
  }
}

void loadGridMappingConfig(ConfigReader& reader, GridMappingConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("max_hit_range_m", config.max_hit_range_m);
  reader.get("no_return_clear_range_m", config.no_return_clear_range_m);
  reader.getSection("log_odds", config.log_odds, loadLogOddsModel);
  reader.rejectUnknownKeys();
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (!(config.max_hit_range_m > 0.0)) reader.fail("max_hit_range_m", "must be positive");
  if (!(config.no_return_clear_range_m >= 0.0)) {
    reader.fail("no_return_clear_range_m", "must not be negative");
  }
}

void insertScan(OccupancyGrid& grid, const Scan& scan, const Pose2& T_map_lidar,
                const GridMappingConfig& config, const std::vector<std::uint8_t>& keep) {
  const Vector2 sensor = T_map_lidar.translation();
  const double hit_range = std::min(config.max_hit_range_m, scan.range_max_m);
  // Beams as (end point, is a hit), then grow the grid once to hold all of them.
  std::vector<std::pair<Vector2, bool>> beams;
  beams.reserve(scan.ranges_m.size());
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double range = scan.ranges_m[i];
    if (std::isnan(range) || range < scan.range_min_m) continue;  // invalid or too close
    if (!keep.empty() && std::isfinite(range) && (i >= keep.size() || !keep[i])) continue;
    const double angle = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Vector2 direction = T_map_lidar.linear() * Vector2(std::cos(angle), std::sin(angle));
    if (std::isinf(range)) {
      if (config.no_return_clear_range_m > 0.0) {
        beams.emplace_back(sensor + config.no_return_clear_range_m * direction, false);
      }
    } else if (range > hit_range) {
      beams.emplace_back(sensor + hit_range * direction, false);
    } else {
      beams.emplace_back(sensor + range * direction, true);
    }
  }
  if (beams.empty()) return;
  Vector2 min_in_map = sensor;
  Vector2 max_in_map = sensor;
  for (const auto& beam : beams) {
    min_in_map = min_in_map.cwiseMin(beam.first);
    max_in_map = max_in_map.cwiseMax(beam.first);
  }
  const Vector2 offset = grid.origin().translation();
  grid.growToInclude(min_in_map - offset, max_in_map - offset, 2);
  for (const auto& [end, is_hit] : beams) grid.insertBeam(sensor, end, is_hit, config.log_odds);
}

}  // namespace mlm::follower
