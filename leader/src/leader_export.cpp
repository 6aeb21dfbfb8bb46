#include "multilevel_mapping/leader/leader_export.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/map_export.hpp"

#include <filesystem>
#include <system_error>

namespace mlm::leader {

std::string MapExportSummary::describe() const {
  std::string text = std::to_string(occupied_voxels) + " occupied voxels, " +
                     std::to_string(patches) + " surface patches, " + std::to_string(levels) +
                     " levels, " + std::to_string(ramps) + " ramps; files:";
  for (const std::string& file : files) text += " " + file;
  return text;
}

MapExportSummary exportMap25d(const LeaderMapper& mapper, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw InputError(dir + ": cannot create the folder: " + error.message());
  const SurfaceMap& surface = mapper.surfaceMap();
  const VoxelMap& voxels = mapper.voxelMap();
  MapExportSummary summary;
  summary.occupied_voxels = voxels.occupiedCount();
  summary.patches = surface.patchCount();
  summary.levels = surface.levels().size();
  summary.ramps = surface.ramps().size();
  const std::string base = (std::filesystem::path(dir) / "map_25d").string();
  writeOctomap(voxels, base + ".bt");
  writeMapPly(surface, &voxels, base + ".ply");
  writeMapPcd(surface, &voxels, base + ".pcd");
  summary.files = {base + ".bt", base + ".ply", base + ".pcd"};
  if (surface.cellCount() > 0) {
    for (const std::string& png : writeElevationPngs(
             surface, (std::filesystem::path(dir) / "elevation_level_").string())) {
      summary.files.push_back(png);
    }
  }
  return summary;
}

}  // namespace mlm::leader
