// Files of the leader's 2.5D map (output/<run>/map_25d.*): the occupied voxels as an OctoMap
// `.bt`, the surface patches (coloured by level) and the occupied voxels as PLY and PCD point
// clouds, and one elevation PNG per level. All coordinates in the map frame [m]. OctoMap and
// OpenCV stay inside map_export.cpp.
//
// Every writer throws InputError "<path>: <problem>" when the file cannot be written (a missing
// directory, no permission, a full disk); a partial file may remain.
#pragma once

#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mlm::leader {

/// 8-bit red, green, blue.
using Rgb = std::array<std::uint8_t, 3>;

/// Colour of level `id` in every export: a fixed palette of 8 distinct colours by id (repeating
/// beyond); kNoLevel is grey.
Rgb levelColor(LevelId id);
/// Colour of ramp patches in every export (orange).
inline constexpr Rgb kRampColor{255, 140, 0};

/// What a point of the PLY and PCD exports is (the `kind` property of the PLY).
enum class MapPointKind : std::uint8_t {
  kLevelPatch = 0,  ///< surface patch on a level: level colour
  kRampPatch = 1,   ///< surface patch on a ramp: kRampColor
  kOtherPatch = 2,  ///< surface patch on neither (a small region, or levels not derived): grey
  kVoxel = 3,       ///< centre of an occupied voxel: light grey
};

/// Writes the occupied voxels as an OctoMap binary tree (`.bt`) of the map's resolution: each
/// occupied voxel one occupied leaf (OctoMap's maximum-likelihood binary format keeps
/// occupied/free only, not the log-odds), everything else unknown. An empty map gives an empty
/// tree.
void writeOctomap(const VoxelMap& voxels, const std::string& path);

/// Binary little-endian PLY with one vertex element: float x, y, z; uchar red, green, blue;
/// int level (the patch's level, -1 for ramps, other patches and voxels); uchar kind
/// (MapPointKind). The surface patches with min_patch_points or more come first, at (mean x,
/// mean y, mean height); then, when `voxels` is given, the occupied voxel centres.
void writeMapPly(const SurfaceMap& surface, const VoxelMap* voxels, const std::string& path);

/// The same points as writeMapPly in a binary PCD (v0.7, unorganised) with fields x y z (F4),
/// rgb (F4 holding PCL's packed 0x00RRGGBB) and label (I4: the level, -1 as in the PLY).
void writeMapPcd(const SurfaceMap& surface, const VoxelMap* voxels, const std::string& path);

/// Elevation image of one level: the patches of that level and of the ramps linked to it,
/// coloured by height (viridis, low dark blue to high yellow), over the x-y bounds of the whole
/// map so that the images of all levels overlay; north (+y) up; cells without such a patch
/// grey. A colour bar on the right is labelled in metres; the title names the level and its
/// height. The bounds are those of the cells with a patch of min_patch_points or more; each
/// cell is drawn as a square of an integer number of pixels, chosen so that the longer side of
/// the map reaches `min_side_px`. Throws InputError when the map has no such patch.
void writeElevationPng(const SurfaceMap& surface, LevelId level, const std::string& path,
                       int min_side_px = 600);

/// writeElevationPng for every level of the last deriveLevels(), to `<path_prefix><id>.png`
/// (e.g. prefix "out/elevation_level_" gives out/elevation_level_0.png, ...); returns the paths.
std::vector<std::string> writeElevationPngs(const SurfaceMap& surface,
                                            const std::string& path_prefix,
                                            int min_side_px = 600);

}  // namespace mlm::leader
