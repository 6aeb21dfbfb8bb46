#include "multilevel_mapping/base_station/scan_relocalizer.hpp"

#include <algorithm>
#include <cmath>

namespace mlm::base_station {

void loadScanRelocalizerConfig(ConfigReader& reader, ScanRelocalizerConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("likelihood_sigma_m", config.likelihood_sigma_m);
  reader.get("min_score", config.min_score);
  reader.get("max_step_range_m", config.max_step_range_m);
  reader.get("max_points", config.max_points);
  reader.get("tile_m", config.tile_m);
  reader.get("yaw_sectors", config.yaw_sectors);
  reader.rejectUnknownKeys();
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (!(config.likelihood_sigma_m > 0.0)) reader.fail("likelihood_sigma_m", "must be positive");
  if (!(config.min_score >= 0.0 && config.min_score <= 1.0)) reader.fail("min_score", "must be in [0, 1]");
  if (!(config.max_step_range_m > 0.0)) reader.fail("max_step_range_m", "must be positive");
  if (!(config.tile_m > 0.0)) reader.fail("tile_m", "must be positive");
  if (config.yaw_sectors < 1) reader.fail("yaw_sectors", "must be at least 1");
  if (config.max_points < 10) reader.fail("max_points", "must be at least 10");
}

void ScanRelocalizer::setLevelMap(LevelId level, const OccupancyGrid& grid) {
  Level& entry = levels_[level];
  entry.grid = grid;
  entry.matcher.reset();
}

std::vector<PoseHypothesis> ScanRelocalizer::hypotheses(const Observation& observation) {
  std::vector<PoseHypothesis> found;
  const std::size_t n = observation.endpoints_in_base.size();
  if (n < 10) return found;
  std::vector<Vector2> points;
  const std::size_t used = std::min(n, static_cast<std::size_t>(config_.max_points));
  for (std::size_t k = 0; k < used; ++k) points.push_back(observation.endpoints_in_base[k * n / used]);

  follower::CorrelativeMatcherConfig matcher_config;
  matcher_config.resolution_m = config_.resolution_m;
  matcher_config.likelihood_sigma_m = config_.likelihood_sigma_m;
  matcher_config.min_score = config_.min_score;
  matcher_config.max_step_range_m = config_.max_step_range_m;
  matcher_config.pyramid_levels = 7;
  for (auto& [level, entry] : levels_) {
    const OccupancyGrid& grid = entry.grid;
    if (grid.width() == 0 || grid.height() == 0) continue;
    if (!entry.matcher) {
      std::vector<Vector2> walls_in_map;
      for (int row = 0; row < grid.height(); ++row) {
        for (int col = 0; col < grid.width(); ++col) {
          if (grid.state(CellIndex(col, row)) == CellState::kOccupied) {
            walls_in_map.push_back(grid.cellCenter(CellIndex(col, row)));  // in `map`
          }
        }
      }
      entry.matcher = std::make_unique<follower::CorrelativeMatcher>(walls_in_map, matcher_config);
    }
    // The grid in tiles and the headings in sectors, each searched for its best pose: one
    // search of the whole grid would give one pose, and the true one loses it to a look-alike
    // room as often as not; the best of each tile and sector keeps both for the filter to
    // tell apart. Branch and bound costs about the same over the tiles as over the whole.
    const Vector2 extent = grid.resolution() * Vector2(grid.width(), grid.height());
    const int tiles_x = std::max(1, static_cast<int>(std::ceil(extent.x() / config_.tile_m)));
    const int tiles_y = std::max(1, static_cast<int>(std::ceil(extent.y() / config_.tile_m)));
    const Vector2 tile(extent.x() / tiles_x, extent.y() / tiles_y);
    const double sector_rad = 2.0 * M_PI / config_.yaw_sectors;
    const double grid_yaw = yawOf(grid.origin());
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        const Vector2 centre = grid.origin() * Vector2((tx + 0.5) * tile.x(), (ty + 0.5) * tile.y());
        for (int k = 0; k < config_.yaw_sectors; ++k) {
          const double yaw = grid_yaw - M_PI + (k + 0.5) * sector_rad;
          // The window is along the grid's axes only when the grid is axis-aligned in `map`;
          // a turned grid's tiles are covered by the circumscribing window.
          const double half_x = 0.5 * (std::abs(std::cos(grid_yaw)) * tile.x() + std::abs(std::sin(grid_yaw)) * tile.y());
          const double half_y = 0.5 * (std::abs(std::sin(grid_yaw)) * tile.x() + std::abs(std::cos(grid_yaw)) * tile.y());
          const follower::CorrelativeSearchWindow window{half_x, half_y, 0.5 * sector_rad};
          const auto match = entry.matcher->match(points, makePose2(centre.x(), centre.y(), yaw), window);
          if (match) found.push_back({match->T_target_base, level, match->score});
        }
      }
    }
  }
  std::sort(found.begin(), found.end(),
            [](const PoseHypothesis& a, const PoseHypothesis& b) { return a.score > b.score; });
  return found;
}

}  // namespace mlm::base_station
