// Reading a path back from a search over a cost map and shortening it, shared by A* and the
// cost field. Private to mlm_navigation.
#pragma once

#include "multilevel_mapping/follower/grid_planner.hpp"

#include <vector>

namespace mlm::follower::detail {

constexpr int kNoParent = -1;  ///< parent of the start and of unreached cells

/// The path through `parent` from cell index `goal` back to the start, as points from
/// `start_in_map` through the cell centres to `goal_in_map`. With `shorten`, runs of cells give
/// way to straight segments that cost no more than the run (`g`: the search's cost per cell).
/// The centres of the first and last cells stay in, so each segment is one whose cells were
/// checked.
Path tracePath(const CostMap& map, const std::vector<float>& g, const std::vector<int>& parent,
               int goal, const Vector2& start_in_map, const Vector2& goal_in_map, bool shorten);

}  // namespace mlm::follower::detail
