// ICP of mlm_map_alignment: b's occupied cells onto a's walls at full resolution, point-to-line
// where a's wall has a direction and point-to-point at corners and clutter. Internal to
// mlm_map_alignment.
#pragma once

#include "map_alignment_grids.hpp"

#include <memory>
#include <vector>

namespace mlm::base_station::detail {

/// a's occupied cells (grid frame) with the normal of the wall through each, and a k-d tree.
class WallIcp {
 public:
  explicit WallIcp(const StateGrid& a);  ///< keeps a reference to `a`
  ~WallIcp();
  WallIcp(const WallIcp&) = delete;
  WallIcp& operator=(const WallIcp&) = delete;

  /// T_ga_gb refined from `T_ga_gb` so that `source` (b's occupied cell centres [m], grid frame
  /// of b) lands on a's walls. Pairs are gated by a distance that shrinks from `max_distance_m`
  /// to two cells over the first half of the `iterations`; b's cells over a's unknown cells are
  /// left out, as they would pull towards the ends of a's walls. Stops early when fewer than 10
  /// pairs remain (returning the pose reached) or when the steps vanish.
  Pose2 refine(const std::vector<Vector2>& source, Pose2 T_ga_gb, int iterations,
               double max_distance_m) const;

 private:
  struct Impl;
  const StateGrid& a_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mlm::base_station::detail
