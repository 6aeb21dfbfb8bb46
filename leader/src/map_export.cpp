// The point-cloud exports (PLY, PCD) and the OctoMap .bt; the only translation unit of the
// library that includes OctoMap.
#include "multilevel_mapping/leader/map_export.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <octomap/OcTree.h>

#include <cstring>
#include <fstream>

namespace mlm::leader {
namespace {

constexpr Rgb kOtherColor{128, 128, 128};
constexpr Rgb kVoxelColor{200, 200, 200};

struct MapPoint {
  Eigen::Vector3f xyz;
  Rgb rgb;
  std::int32_t level;
  MapPointKind kind;
};

std::vector<MapPoint> mapPoints(const SurfaceMap& surface, const VoxelMap* voxels) {
  std::vector<MapPoint> points;
  surface.forEachCell([&](const CellIndex&, const std::vector<SurfacePatch>& patches) {
    for (const SurfacePatch& patch : patches) {
      if (patch.points < static_cast<std::uint32_t>(surface.config().min_patch_points)) continue;
      const Eigen::Vector3f xyz(patch.mean_xy.x(), patch.mean_xy.y(), patch.height_m);
      if (patch.level != kNoLevel) {
        points.push_back({xyz, levelColor(patch.level), patch.level, MapPointKind::kLevelPatch});
      } else if (patch.ramp >= 0) {
        points.push_back({xyz, kRampColor, kNoLevel, MapPointKind::kRampPatch});
      } else {
        points.push_back({xyz, kOtherColor, kNoLevel, MapPointKind::kOtherPatch});
      }
    }
  });
  if (voxels != nullptr) {
    for (const Eigen::Vector3f& center : voxels->occupiedCenters()) {
      points.push_back({center, kVoxelColor, kNoLevel, MapPointKind::kVoxel});
    }
  }
  return points;
}

std::ofstream openForWriting(const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path + ": cannot open for writing");
  return out;
}

void finish(std::ofstream& out, const std::string& path) {
  out.flush();
  if (!out) throw InputError(path + ": write failed");
}

// The formats are little-endian; so is every machine we build for, and memcpy keeps the
// bytes as they are in memory.
template <class T>
void writeRaw(std::ofstream& out, const T& value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.write(bytes, sizeof(T));
}

}  // namespace

Rgb levelColor(LevelId id) {
  static constexpr std::array<Rgb, 8> kPalette{{{31, 119, 180},
                                                {44, 160, 44},
                                                {214, 39, 40},
                                                {148, 103, 189},
                                                {23, 190, 207},
                                                {188, 189, 34},
                                                {227, 119, 194},
                                                {140, 86, 75}}};
  if (id < 0) return kOtherColor;
  return kPalette[static_cast<std::size_t>(id) % kPalette.size()];
}

void writeOctomap(const VoxelMap& voxels, const std::string& path) {
  octomap::OcTree tree(voxels.config().resolution_m);
  for (const Voxel& voxel : voxels.voxels()) {
    if (voxel.log_odds <= voxels.config().occupied_log_odds) continue;
    const Eigen::Vector3f c = voxels.center(voxel.index);
    tree.setNodeValue(octomap::point3d(c.x(), c.y(), c.z()), voxel.log_odds, true);
  }
  tree.updateInnerOccupancy();
  if (!tree.writeBinary(path)) throw InputError(path + ": cannot write the OctoMap");
}

void writeMapPly(const SurfaceMap& surface, const VoxelMap* voxels, const std::string& path) {
  const std::vector<MapPoint> points = mapPoints(surface, voxels);
  std::ofstream out = openForWriting(path);
  out << "ply\nformat binary_little_endian 1.0\n"
      << "comment multilevel_mapping 2.5D map, map frame [m]; kind: 0 level patch, 1 ramp "
         "patch, 2 other patch, 3 occupied voxel\n"
      << "element vertex " << points.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "property int level\nproperty uchar kind\nend_header\n";
  for (const MapPoint& point : points) {
    for (int axis = 0; axis < 3; ++axis) writeRaw(out, point.xyz[axis]);
    for (const std::uint8_t channel : point.rgb) writeRaw(out, channel);
    writeRaw(out, point.level);
    writeRaw(out, static_cast<std::uint8_t>(point.kind));
  }
  finish(out, path);
}

void writeMapPcd(const SurfaceMap& surface, const VoxelMap* voxels, const std::string& path) {
  const std::vector<MapPoint> points = mapPoints(surface, voxels);
  std::ofstream out = openForWriting(path);
  out << "# .PCD v0.7 - multilevel_mapping 2.5D map, map frame [m]\n"
      << "VERSION 0.7\nFIELDS x y z rgb label\nSIZE 4 4 4 4 4\nTYPE F F F F I\n"
      << "COUNT 1 1 1 1 1\nWIDTH " << points.size() << "\nHEIGHT 1\n"
      << "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA binary\n";
  for (const MapPoint& point : points) {
    for (int axis = 0; axis < 3; ++axis) writeRaw(out, point.xyz[axis]);
    const std::uint32_t packed = (std::uint32_t{point.rgb[0]} << 16) |
                                 (std::uint32_t{point.rgb[1]} << 8) | point.rgb[2];
    writeRaw(out, packed);
    writeRaw(out, point.level);
  }
  finish(out, path);
}

}  // namespace mlm::leader
