// The leader's multi-level 2.5D surface map: per x-y cell a list of surface patches (height
// mean, variance, thickness, point count), so that two floors over the same x-y (a mezzanine
// over a hall) stay two patches; and, derived from the patches, the levels (connected walkable
// surfaces, each with its nominal height) and the ramps that join them. ROS-free.
//
// Frames: everything is in the map frame, z up [m]. Input: the ground points of each scan (the
// floor and ramp returns that floor removal takes out), already registered.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

namespace mlm::leader {

/// Settings of the surface map (section `surface_map` of config/leader.yaml).
struct SurfaceMapConfig {
  double resolution_m = 0.1;  ///< cell edge, in [0.01, 10] [m]
  /// A point joins the patch of its cell whose mean height is nearest and within this; else it
  /// starts a new patch. Two patches whose means come within it merge. It must exceed the spread
  /// of one surface in one cell (a 12 deg ramp rises 0.02 m over 0.1 m, LiDAR noise adds about
  /// as much) and stay below the lowest step between surfaces we must keep apart [m], > 0.
  double height_gate_m = 0.1;
  /// Points farther than this from base_link are dropped; 0: none [m], >= 0.
  double max_range_m = 0.0;
  /// Patches with fewer points take no part in levels, exports and evaluation, >= 1.
  int min_patch_points = 3;

  /// Patches of neighbouring cells are connected when their heights differ by at most this per
  /// cell of distance. 0.1 m per 0.1 m cell (45 deg): well above the rise of any ramp a wheeled
  /// robot climbs (20 deg: 0.036 m per cell) plus the noise of two cell means, and below any
  /// kerb or platform edge the robot cannot drive over [m], > 0.
  double step_m = 0.1;
  /// Local slope above this marks a patch as ramp (a sloped region that does not link two
  /// levels, such as a ramp whose far end is unseen, is neither level nor ramp). 3 deg:
  /// building ramps are 4.8 deg (1:12) or steeper; the fitted slope of level patches on the
  /// simulated floors (ground-truth poses) is 0.4 deg at p99, 2.3 deg at p99.9 [deg].
  double ramp_min_slope_deg = 3.0;
  /// The slope is fitted as a plane over the connected patches within this many cells in x and
  /// y (a 7 x 7 window at 3): one cell's neighbours alone are too noisy for 3 deg [cells], >= 1.
  int slope_window_cells = 3;
  /// A patch joins a level only within this of the height of the patch that started it, so that
  /// a chain of nearly flat patches along a ramp's edge cannot join two floors [m], > 0.
  double level_height_tolerance_m = 0.15;
  /// Connected flat regions whose median heights agree within this form one level: one floor
  /// that walls, boxes or unseen cells split into pieces [m], > 0.
  double level_merge_m = 0.1;
  int min_level_cells = 50;  ///< smaller flat regions form no level [cells], >= 1
  /// A level keeps only the cells of the 3 x 3 blocks that lie wholly in its flat region (a
  /// morphological opening): a strip one or two cells wide is no floor a robot fits on, but the
  /// top of a wall or a railing, or ground-labelled points on a wall's face at a floor's height.
  bool open_levels = true;
  int min_ramp_cells = 20;   ///< smaller sloped regions form no ramp [cells], >= 1
  /// Ramp-to-level contacts needed to link a ramp to a level (patches of the ramp's border
  /// connected to that level's patches) [contacts], >= 1.
  int min_ramp_contacts = 3;
};

/// Reads every key of SurfaceMapConfig (all optional). Throws InputError on an unknown key or a
/// value outside the ranges documented there.
void loadSurfaceMapConfig(ConfigReader& reader, SurfaceMapConfig& config);

/// No level: a patch on a ramp, in a region too small to be a level, or not yet derived.
inline constexpr LevelId kNoLevel = -1;

/// One surface in one cell: the statistics of the ground points that fell into it.
struct SurfacePatch {
  float height_m = 0.f;        ///< mean z [m]
  float variance_m2 = 0.f;     ///< variance of z [m^2]
  float min_z_m = 0.f;         ///< lowest point [m]
  float max_z_m = 0.f;         ///< highest point [m]
  std::uint32_t points = 0;    ///< points in it
  Eigen::Vector2f mean_xy{0.f, 0.f};  ///< mean x, y of its points [m]
  std::uint32_t first_scan = 0;       ///< insert call that started it, from 0
  // Set by deriveLevels():
  LevelId level = kNoLevel;    ///< its level; kNoLevel on a ramp or off every level
  std::int32_t ramp = -1;      ///< index into ramps(), or -1
  /// Local slope; NaN with too few neighbours to fit it [rad].
  float slope_rad = std::numeric_limits<float>::quiet_NaN();

  float thickness_m() const { return max_z_m - min_z_m; }  ///< max - min [m]
};

/// A level: one floor, made of connected flat patches at one nominal height.
struct SurfaceLevel {
  LevelId id = 0;            ///< 0: the level under the first pose; then in order of discovery
  double height_m = 0.0;     ///< nominal floor height: median of its patch heights [m]
  std::size_t cells = 0;     ///< patches on it
  std::uint32_t first_scan = 0;  ///< insert call that saw it first
};

/// A ramp: a connected region of sloped patches, linked to the two levels its border touches.
///
/// Its rectangle, for a localizer that lets robots change level only on ramps: a plane fitted to
/// the patches between the two levels' heights (not to the blurred ends, whose fitted slope
/// reaches onto the floors) gives the uphill axis; the foot and top edges lie where that plane
/// meets the lower and the upper level's height; the width is the extent across the axis of the
/// cells in the middle half of the rise.
struct SurfaceRamp {
  std::array<LevelId, 2> levels{kNoLevel, kNoLevel};  ///< lower level first
  std::size_t cells = 0;          ///< patches on it
  double slope_rad = 0.0;         ///< median slope of its patches [rad]
  Eigen::Vector2d center_xy{0, 0};  ///< mean x, y of its patches [m]
  Eigen::Vector2d start_xy{0, 0};   ///< centre of the foot edge, on levels[0] [m]
  Eigen::Vector2d end_xy{0, 0};     ///< centre of the top edge, on levels[1] [m]
  /// Across the axis [m]; 0 when no rectangle could be fitted (too few patches between the two
  /// heights, or a plane flatter than 1 deg): such a ramp links its levels in the map but gives
  /// a localizer no way between them.
  double width_m = 0.0;

  bool hasRectangle() const { return width_m > 0.0; }
  double length_m() const { return (end_xy - start_xy).norm(); }  ///< foot to top [m]
};

/// What one `insert` did.
struct SurfaceInsertStats {
  std::size_t points_used = 0;
  std::size_t points_rejected = 0;  ///< not finite, or beyond max_range_m: ignored
  std::size_t patches_created = 0;
  std::size_t patches_merged = 0;   ///< pairs of patches whose means met within the gate
};

/// The map. Not thread-safe; copyable and movable.
class SurfaceMap {
 public:
  /// Throws std::invalid_argument when the config breaks the ranges of SurfaceMapConfig.
  explicit SurfaceMap(const SurfaceMapConfig& config = {});

  /// Adds one scan's ground points (map frame [m]) taken at `T_map_base`. Non-finite points
  /// (and those beyond max_range_m) are counted and skipped, leaving the map as it was. The
  /// first call's pose defines level 0. Levels and ramps are not updated here: call
  /// deriveLevels(). Throws std::invalid_argument when the pose is not finite.
  SurfaceInsertStats insert(const Points& ground_points_in_map, const Pose3& T_map_base);

  /// Derives levels and ramps from the patches (O(patches * window^2)), replacing those of the
  /// previous call: every patch's `level`, `ramp` and `slope_rad`, `levels()` and `ramps()`.
  /// Ids follow from the data: a later call on a grown map may renumber levels other than 0.
  /// `excluded`, when given, takes patches out of levels and ramps (they stay in the map, with
  /// no level and no ramp): the caller's knowledge that a patch is no walkable surface.
  void deriveLevels(const std::function<bool(const SurfacePatch&)>& excluded = nullptr);

  /// Cell of a point; nullopt when not finite or beyond +-2^31 cells.
  std::optional<CellIndex> cellOf(const Eigen::Vector2f& xy_in_map) const;
  /// Centre of a cell, map frame [m].
  Eigen::Vector2d cellCenter(const CellIndex& cell) const;
  /// The patches of a cell, lowest first (all of them, min_patch_points or not); empty when the
  /// cell was never seen.
  const std::vector<SurfacePatch>& patches(const CellIndex& cell) const;
  /// The patch of a cell nearest to `z_m` within `tolerance_m`; nullptr when none.
  const SurfacePatch* patchNear(const CellIndex& cell, double z_m, double tolerance_m) const;
  /// Calls f(cell, patches) for every cell, in no particular order.
  template <class F>
  void forEachCell(F&& f) const {
    for (const auto& [key, cell_patches] : cells_) f(unpackCell(key), cell_patches);
  }

  /// From the last deriveLevels(): levels sorted by id, ramps in order of discovery.
  const std::vector<SurfaceLevel>& levels() const { return levels_; }
  const std::vector<SurfaceRamp>& ramps() const { return ramps_; }
  /// The level with this id; nullptr when there is none.
  const SurfaceLevel* findLevel(LevelId id) const;

  std::size_t cellCount() const { return cells_.size(); }
  std::size_t patchCount() const;
  std::uint32_t insertCount() const { return inserts_; }
  /// The first insert's pose; nullopt before it.
  const std::optional<Pose3>& firstPose() const { return first_pose_; }
  /// Estimated bytes held: hash buckets and nodes, the patches' capacity, levels and ramps.
  std::size_t memoryBytes() const;
  const SurfaceMapConfig& config() const { return config_; }

  /// The cells with every patch field, the levels, ramps, first pose and insert count, for a
  /// checkpoint (map_state.cpp). Loaded into a map of the same config, it goes on exactly as
  /// the saved one: its cells iterate in the saved order (which deriveLevels' ids depend on;
  /// with libstdc++ only, see map_state.cpp). loadState throws InputError, changing nothing, on
  /// bad bytes or when this standard library cannot rebuild the saved bucket count.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

  static std::uint64_t packCell(const CellIndex& cell);
  static CellIndex unpackCell(std::uint64_t key);

 private:
  void addPoint(std::vector<SurfacePatch>& cell_patches, const Eigen::Vector3f& point,
                SurfaceInsertStats& stats);

  SurfaceMapConfig config_;
  std::unordered_map<std::uint64_t, std::vector<SurfacePatch>> cells_;
  std::vector<SurfaceLevel> levels_;
  std::vector<SurfaceRamp> ramps_;
  std::optional<Pose3> first_pose_;
  std::uint32_t inserts_ = 0;
};

}  // namespace mlm::leader
