#include "multilevel_mapping/leader/level_grids.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace mlm::leader {

void loadLevelGridsConfig(ConfigReader& reader, LevelGridsConfig& config) {
  reader.getSection("grid", config.grid, follower::loadGridMappingConfig);
  reader.get("max_tilt_rad", config.max_tilt_rad);
  reader.get("settle_scans", config.settle_scans);
  reader.get("level_tolerance_m", config.level_tolerance_m);
  reader.rejectUnknownKeys();
  if (!(config.max_tilt_rad > 0.0)) reader.fail("max_tilt_rad", "must be positive");
  if (config.settle_scans < 1) reader.fail("settle_scans", "must be at least 1");
  if (!(config.level_tolerance_m > 0.0)) reader.fail("level_tolerance_m", "must be positive");
}

LevelGrids::LevelGrids(LevelGridsConfig config) : config_(std::move(config)) {}

LevelGridUpdate LevelGrids::insert(const follower::Scan& pseudo_scan, const Pose2& T_map_lidar,
                                   double base_height_m, double roll_rad, double pitch_rad) {
  LevelGridUpdate update;
  if (grids_.empty()) {
    grids_.emplace(0, OccupancyGrid(config_.grid.resolution_m, 0, 0, Pose2::Identity(), 0,
                                    base_height_m));
    flat_scans_ = config_.settle_scans;
  }
  update.level = level_;
  if (std::max(std::abs(roll_rad), std::abs(pitch_rad)) > config_.max_tilt_rad) {
    flat_scans_ = 0;
    return update;
  }
  if (flat_scans_ < config_.settle_scans) {
    if (++flat_scans_ < config_.settle_scans) return update;
    // Just settled after a ramp: a known level, or a new one at this height.
    LevelId best = -1;
    double best_dz = std::numeric_limits<double>::infinity();
    for (const auto& [id, grid] : grids_) {
      const double dz = std::abs(grid.levelHeight() - base_height_m);
      if (dz < best_dz) {
        best_dz = dz;
        best = id;
      }
    }
    if (best >= 0 && best_dz <= config_.level_tolerance_m) {
      level_ = best;
    } else {
      level_ = grids_.rbegin()->first + 1;
      grids_.emplace(level_, OccupancyGrid(config_.grid.resolution_m, 0, 0, Pose2::Identity(),
                                           level_, base_height_m));
      update.new_level = true;
    }
    update.level = level_;
  }
  follower::insertScan(grids_.at(level_), pseudo_scan, T_map_lidar, config_.grid);
  update.mapped = true;
  return update;
}

}  // namespace mlm::leader
