// Scans at known poses into a log-odds occupancy grid: the follower's OM_B, and the map of a
// replayed log. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <cstdint>
#include <vector>

namespace mlm::follower {

/// Reads hit, miss, clamp_min and clamp_max; throws InputError on an unknown key, hit <= 0,
/// miss >= 0, clamp_min >= 0 or clamp_max <= 0.
void loadLogOddsModel(ConfigReader& reader, LogOddsModel& model);

/// How scans at known poses become an occupancy grid (as FollowerMapper maps a level).
struct GridMappingConfig {
  double resolution_m = 0.05;            ///< [m] cell size
  double max_hit_range_m = 20.0;         ///< [m] returns beyond this only clear space up to it
  double no_return_clear_range_m = 0.0;  ///< [m] free along beams without a return (0: none)
  LogOddsModel log_odds;                 ///< inverse sensor model
};

/// Reads the keys of GridMappingConfig (section `log_odds`); throws InputError on an unknown
/// key or a bad value.
void loadGridMappingConfig(ConfigReader& reader, GridMappingConfig& config);

/// Ray casts `scan` taken at `T_map_lidar` into `grid` (whose origin has no rotation), growing
/// the grid to hold every beam. NaN or short ranges are skipped, +inf ones (no return) clear
/// no_return_clear_range_m.
void insertScan(OccupancyGrid& grid, const Scan& scan, const Pose2& T_map_lidar,
                const GridMappingConfig& config, const std::vector<std::uint8_t>& keep = {});

}  // namespace mlm::follower
