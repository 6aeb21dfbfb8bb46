// Scores a SurfaceMap against a simulated world's exact geometry: the height error of every
// patch and the cells where two levels over the same x-y were mixed (report keys
// map.surface_height_rmse_m and map.cross_level_overwrites). For tests, tools and `make eval`;
// this is the only part of the map that depends on the simulator (library mlm_leader_map_eval).
#pragma once

#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace mlm::leader {

/// The true walkable surfaces of a world mesh: at an x-y, every upward-facing kFloor or kRamp
/// face straight below the top of the world that is not inside a solid (so the floor hidden
/// under a solid platform, a ramp wedge, a wall or a box does not count; the floor under a
/// mezzanine does). A point is inside a solid when, looking straight up, the nearest
/// upward-facing face is not farther than the nearest downward-facing one (coincident faces,
/// such as a box standing on a platform, count as inside).
class TrueSurfaces {
 public:
  explicit TrueSurfaces(const sim::RayCaster& caster);
  /// Heights [m] at `xy` [m], lowest first; empty where nothing walkable is (a hole, a wall).
  std::vector<double> at(const Vector2& xy) const;

 private:
  bool insideSolid(const Vector3& point) const;

  const sim::RayCaster& caster_;
  std::vector<std::uint8_t> facing_up_;    ///< per triangle: normal z > 0
  std::vector<std::uint8_t> facing_down_;  ///< per triangle: normal z < 0
  double top_m_ = 0.0;                     ///< above every triangle [m]
};

inline constexpr double kNearEdgeErrorM = 0.02;   ///< see SurfaceMapErrors [m]
inline constexpr double kNearEdgeRadiusM = 0.06;  ///< see SurfaceMapErrors [m]

/// How a SurfaceMap compares with the world. Patches with fewer than the map's
/// min_patch_points points are not scored. The error of a patch is its height minus the true
/// surface nearest to it at its points' mean x, y: a cell on a platform's edge holds points of
/// both sides, and each patch is scored where its points are (the cell-centre variant is given
/// beside it). Where that error exceeds kNearEdgeErrorM (or there is no surface at the mean
/// x, y), the smallest error at 24 points within kNearEdgeRadiusM of it and at a 5 x 5 grid
/// over its cell is taken instead: range noise (2 cm sigma along the beam, nearly horizontal at
/// the foot of a wall, a slab's edge or a ramp's side) puts the mean of a few points on the far
/// side of such an edge, even inside a 0.1 m wall, and points on both sides of a thin wall or
/// around a box's corner average to an x, y inside the solid. On a slope this forgives at most
/// 0.1 m times tan(slope) (18 mm at 10 deg), and only on errors above kNearEdgeErrorM; how many
/// patches it scored is counted.
struct SurfaceMapErrors {
  std::size_t patches = 0;                ///< patches scored
  /// Patches left out by ScoredPatches::kOnLevelOrRamp (0 with kAll).
  std::size_t patches_off_levels = 0;
  std::size_t patches_scored_nearby = 0;  ///< scored by the second rule above
  /// No true surface at any of the points of either rule: not in the RMS.
  std::size_t patches_without_truth = 0;
  /// RMS of (patch height - its truth) over the scored patches with a truth [m]
  /// (map.surface_height_rmse_m); NaN when there is none.
  double height_rmse_m = std::numeric_limits<double>::quiet_NaN();
  /// As height_rmse_m, with the truth taken at the cell centre instead [m]: larger, by the
  /// cells that straddle a platform edge.
  double height_rmse_at_cell_center_m = std::numeric_limits<double>::quiet_NaN();
  double max_abs_error_m = 0.0;  ///< largest |patch height - truth| [m]
  std::size_t cells = 0;         ///< cells with a scored patch
  /// Cells whose centre has two or more true surfaces more than 2 * overwrite_tolerance_m apart
  /// (a mezzanine over a floor).
  std::size_t multi_surface_cells = 0;
  /// Cells (map.cross_level_overwrites) with a scored patch that (a) has an error (as above)
  /// of more than overwrite_tolerance_m (overwritten by or averaged with another level), or
  /// (b) whose [min_z, max_z] comes within overwrite_tolerance_m of two true surfaces at its
  /// mean x, y that are more than 2 * overwrite_tolerance_m apart (mixes them).
  std::size_t cross_level_overwrites = 0;

  /// The fields as the members of a JSON object, without the braces, for report.json's `map`:
  /// "surface_height_rmse_m": .., "cross_level_overwrites": .., and the others by their names
  /// (the RMS values are left out when NaN: a key not measured is absent).
  std::string json() const;
};

/// Which patches are scored.
enum class ScoredPatches : std::uint8_t {
  kAll,       ///< every patch of min_patch_points points
  /// Only those deriveLevels() placed on a level or a ramp: the walkable surfaces the map
  /// claims. The others (specks of ground-labelled points on wall tops, regions too small or
  /// too sloped to be a level and linking no two levels) are the map's noise, kept in it but
  /// not claimed as floor.
  kOnLevelOrRamp,
};

/// Scores `map` against the mesh of `caster` (the world the ground points came from).
/// `T_world_map` places the map in the world; it must be gravity-aligned (roll and pitch
/// below a degree), since heights are compared along the world's z.
SurfaceMapErrors evaluateSurfaceMap(const SurfaceMap& map, const sim::RayCaster& caster,
                                    const Pose3& T_world_map = Pose3::Identity(),
                                    double overwrite_tolerance_m = 0.1,
                                    ScoredPatches scored = ScoredPatches::kAll);
/// As above, against a mesh of `world` built here (sim::buildWorldMesh, Embree).
SurfaceMapErrors evaluateSurfaceMap(const SurfaceMap& map, const sim::World& world,
                                    const Pose3& T_world_map = Pose3::Identity(),
                                    double overwrite_tolerance_m = 0.1,
                                    ScoredPatches scored = ScoredPatches::kAll);

/// One level of the map matched to the world's level nearest in height.
struct LevelMatch {
  LevelId map_level = kNoLevel;
  double map_height_m = 0.0;           ///< in the map frame [m]
  std::optional<LevelId> world_level;  ///< nullopt when no world level is within tolerance
  double error_m = 0.0;                ///< map - world height [m]; 0 when unmatched
};

/// For every level of the map's last deriveLevels(), the world level within `tolerance_m` of
/// its height (moved into the world by `T_world_map`'s z), nearest first.
std::vector<LevelMatch> matchLevels(const SurfaceMap& map, const sim::World& world,
                                    const Pose3& T_world_map = Pose3::Identity(),
                                    double tolerance_m = 0.05);

}  // namespace mlm::leader
