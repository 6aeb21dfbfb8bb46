// Pose hypotheses for a robot that is lost: the scan matched over the whole of every level's
// grid by the correlative matcher (branch and bound, as Cartographer relocalizes), for the
// localizer's global localization and for its injection of particles when it is lost
// ("sensor resetting", Lenser and Veloso 2000). ROS-free.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "multilevel_mapping/follower/correlative_matcher.hpp"

#include <map>
#include <memory>
#include <vector>

namespace mlm::base_station {

struct ScanRelocalizerConfig {
  double resolution_m = 0.05;      ///< search lattice step [m]
  double likelihood_sigma_m = 0.05;  ///< matcher's Gaussian around each wall cell [m]
  double min_score = 0.55;         ///< matches scoring less are no hypothesis, in [0, 1]
  double max_step_range_m = 10.0;  ///< sets the angular step (see CorrelativeMatcherConfig) [m]
  int max_points = 360;            ///< scan endpoints used, evenly subsampled
  double tile_m = 8.0;             ///< each level is searched in tiles of about this size [m]
  int yaw_sectors = 4;             ///< and the headings in this many sectors, each its own best
};

/// Reads the keys of ScanRelocalizerConfig; throws InputError on unknown keys or bad values.
void loadScanRelocalizerConfig(ConfigReader& reader, ScanRelocalizerConfig& config);

class ScanRelocalizer {
 public:
  explicit ScanRelocalizer(const ScanRelocalizerConfig& config = {}) : config_(config) {}

  /// Replaces a level's grid (in `map`); its matcher is rebuilt on the next search.
  void setLevelMap(LevelId level, const OccupancyGrid& grid);

  /// The best pose of the observation in each tile and heading sector of each level, best score
  /// first; empty without maps or when nothing reaches min_score. The first search after a map change builds that level's
  /// matcher.
  std::vector<PoseHypothesis> hypotheses(const Observation& observation);

 private:
  struct Level {
    OccupancyGrid grid;
    std::unique_ptr<follower::CorrelativeMatcher> matcher;  // built on demand
  };
  ScanRelocalizerConfig config_;
  std::map<LevelId, Level> levels_;
};

}  // namespace mlm::base_station
