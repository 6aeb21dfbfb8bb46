// Matches the levels that robots report to the base station's global level ids by floor height.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <vector>

namespace mlm::base_station {

/// Global levels in order of discovery: the first height seen (the first robot's start level) is
/// level 0. A floor within `tolerance_m` of a known level's height is that level.
class LevelRegistry {
 public:
  explicit LevelRegistry(double tolerance_m = 0.3) : tolerance_m_(tolerance_m) {}

  /// The global level of a floor at `height_in_map_m`, registering a new level when none is
  /// close enough. Heights of known levels are not moved by later observations.
  LevelId levelAt(double height_in_map_m);
  double heightOf(LevelId level) const { return heights_m_.at(static_cast<std::size_t>(level)); }
  std::size_t size() const { return heights_m_.size(); }

 private:
  double tolerance_m_;
  std::vector<double> heights_m_;
};

}  // namespace mlm::base_station
