// Everything the leader's 2.5D map leaves in a run's folder, in one call. ROS-free.
#pragma once

#include "multilevel_mapping/leader/leader_mapper.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace mlm::leader {

struct MapExportSummary {
  std::vector<std::string> files;  ///< written, in order
  std::size_t occupied_voxels = 0;
  std::size_t patches = 0;
  std::size_t levels = 0;
  std::size_t ramps = 0;
  /// "N occupied voxels, M surface patches, L levels, R ramps; files: ...".
  std::string describe() const;
};

/// Writes `<dir>/map_25d.bt` (OctoMap), `map_25d.ply`, `map_25d.pcd` and
/// `elevation_level_<k>.png` per level of the mapper's surface map, creating `dir`. The caller
/// derives the levels first (LeaderMapper::deriveLevels). Throws InputError naming the path
/// that could not be written.
MapExportSummary exportMap25d(const LeaderMapper& mapper, const std::string& dir);

}  // namespace mlm::leader
