#include "multilevel_mapping/base_station/level_registry.hpp"

#include <cmath>

namespace mlm::base_station {

LevelId LevelRegistry::levelAt(double height_in_map_m) {
  LevelId best = -1;
  double best_dz = tolerance_m_;
  for (std::size_t i = 0; i < heights_m_.size(); ++i) {
    const double dz = std::abs(heights_m_[i] - height_in_map_m);
    if (dz <= best_dz) {
      best_dz = dz;
      best = static_cast<LevelId>(i);
    }
  }
  if (best >= 0) return best;
  heights_m_.push_back(height_in_map_m);
  return static_cast<LevelId>(heights_m_.size() - 1);
}

}  // namespace mlm::base_station
