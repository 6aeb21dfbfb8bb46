// OM_A: one log-odds occupancy grid per level, built from the leader's pseudo-scans (its edge
// features) with free space ray cast from the LiDAR. The level comes from the leader's own
// height: a flat stretch at a height no known level has is a new level. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/follower/grid_mapping.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <map>
#include <optional>

namespace mlm::leader {

struct LevelGridsConfig {
  /// The inverse sensor model and cell size; the same as the follower's OM_B, so that the base
  /// station merges both robots' grids alike.
  follower::GridMappingConfig grid;
  /// Scans taken with more roll or pitch than this are not mapped: on a ramp the band of the
  /// edge features cuts the ramp's own walls at a slant [rad].
  double max_tilt_rad = 2.0 * 3.14159265358979323846 / 180.0;
  /// Flat scans in a row before the level is decided after a tilted stretch (a ramp).
  int settle_scans = 5;
  /// A settled height within this of a known level's height is that level [m].
  double level_tolerance_m = 0.4;
};

/// Reads the keys of LevelGridsConfig (section `grid` as loadGridMappingConfig); throws
/// InputError on an unknown key or a bad value.
void loadLevelGridsConfig(ConfigReader& reader, LevelGridsConfig& config);

/// What insert() did with one scan.
struct LevelGridUpdate {
  LevelId level = 0;            ///< the level the robot is on (the last settled one on a ramp)
  bool mapped = false;          ///< the scan went into the level's grid
  bool new_level = false;       ///< this scan opened a level
};

class LevelGrids {
 public:
  explicit LevelGrids(LevelGridsConfig config);

  /// Ray casts `pseudo_scan` (bearings in the gravity frame at the LiDAR) from the LiDAR's
  /// horizontal pose `T_map_lidar` into the grid of the level at `base_height_m` (the robot's
  /// base_link height in the map frame), unless the robot is tilted by more than max_tilt_rad
  /// or still settling after a tilted stretch. The first call opens level 0 at its height.
  LevelGridUpdate insert(const follower::Scan& pseudo_scan, const Pose2& T_map_lidar,
                         double base_height_m, double roll_rad, double pitch_rad);

  const std::map<LevelId, OccupancyGrid>& grids() const { return grids_; }
  LevelId level() const { return level_; }

  /// The grids, the current level and the settling count, not the config, for a checkpoint
  /// (features_state.cpp): loaded into grids of the same config, they go on where they were.
  /// loadState throws InputError, changing nothing, on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  LevelGridsConfig config_;
  std::map<LevelId, OccupancyGrid> grids_;
  LevelId level_ = 0;
  int flat_scans_ = 0;
};

}  // namespace mlm::leader
