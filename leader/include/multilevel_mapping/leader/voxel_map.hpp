// The leader's sparse 3D occupancy map: cubic voxels in an open-addressing hash table keyed by
// packed 64-bit voxel indices, updated in log-odds from registered clouds. ROS-free and
// OctoMap-free: `writeOctomap` (map_export.hpp) turns it into an OctoMap `.bt` for export.
//
// What an insert does, and what it does not (so that comparisons with OctoMap stay honest):
// - every point marks its voxel as hit: + hit_log_odds, at most once per voxel per insert
//   (as OctoMap's insertPointCloud does with its key sets);
// - every clearing_ray_stride-th point casts a clearing ray (3D DDA, Amanatides-Woo) from the
//   sensor origin to the voxel before its own; each voxel on the way that is ALREADY in the map
//   and was not hit by this insert gets + miss_log_odds, at most once per insert. So moving
//   objects and spurious returns fade away;
// - it does NOT store free space: a voxel is created only by a hit, so "never hit" (free or
//   unknown) and "hit, then cleared" are what the map knows; it cannot tell free from unknown
//   as OctoMap can. Free space for planning comes from the per-level occupancy grids instead.
// - 7 of 8 rays (the default stride 8) clear nothing: a voxel seen by those rays only is
//   cleared later, by another scan, or not at all.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace mlm::leader {

/// Settings of the voxel map (section `voxel_map` of config/leader.yaml). The log-odds defaults
/// are OctoMap's (prob_hit 0.7, prob_miss 0.4, clamping 0.1192 / 0.971, occupied above 0.5).
struct VoxelMapConfig {
  double resolution_m = 0.1;          ///< voxel edge, in [0.01, 10] [m]
  float hit_log_odds = 0.8473f;       ///< added per hit, > 0 (log(0.7 / 0.3))
  float miss_log_odds = -0.4055f;     ///< added per clearing pass, <= 0 (log(0.4 / 0.6))
  float min_log_odds = -2.0f;         ///< lower clamp, < 0
  float max_log_odds = 3.5f;          ///< upper clamp, > hit_log_odds
  float occupied_log_odds = 0.0f;     ///< a voxel is occupied above this, in (min, max)
  int clearing_ray_stride = 8;        ///< every n-th point casts a clearing ray; 0: hits only
};

/// Reads keys resolution_m, hit_log_odds, miss_log_odds, min_log_odds, max_log_odds,
/// occupied_log_odds, clearing_ray_stride (all optional). Throws InputError on an unknown key
/// or a value outside the ranges documented in VoxelMapConfig.
void loadVoxelMapConfig(ConfigReader& reader, VoxelMapConfig& config);

/// Integer voxel coordinates: voxel (i, j, k) spans [i, i + 1) * resolution along x, and so on
/// (the same grid as an OctoMap tree of the same resolution).
using VoxelIndex = Eigen::Vector3i;

/// Each voxel index must lie in [-kVoxelIndexLimit, kVoxelIndexLimit) (21 bits per axis:
/// +-104 km at 0.1 m).
inline constexpr int kVoxelIndexLimit = 1 << 20;

/// One stored voxel.
struct Voxel {
  VoxelIndex index;      ///< voxel coordinates
  float log_odds = 0.f;  ///< occupancy in log-odds, in [min_log_odds, max_log_odds]
};

/// What one `insert` did.
struct VoxelInsertStats {
  std::size_t points_used = 0;      ///< finite points inside the index limits
  std::size_t points_rejected = 0;  ///< NaN, infinite or beyond the index limits: ignored
  std::size_t voxels_created = 0;   ///< voxels hit for the first time
  std::size_t clearing_rays = 0;    ///< rays cast for clearing
  std::size_t voxels_cleared = 0;   ///< stored voxels that got a miss
};

/// The map. Not thread-safe; copyable and movable.
class VoxelMap {
 public:
  /// Throws std::invalid_argument when the config breaks the ranges of VoxelMapConfig.
  explicit VoxelMap(const VoxelMapConfig& config = {});

  /// Integrates one registered cloud, taken from `sensor_origin_in_map` (the LiDAR's origin,
  /// map frame [m]). Points that are not finite or fall outside the index limits are counted
  /// and skipped; the map is unchanged by them. A non-finite origin rejects every point.
  VoxelInsertStats insert(const Points& points_in_map, const Eigen::Vector3f& sensor_origin_in_map);

  /// Voxel holding `point_in_map`; nullopt when not finite or outside the index limits.
  std::optional<VoxelIndex> voxelOf(const Eigen::Vector3f& point_in_map) const;
  /// Centre of a voxel in the map frame [m].
  Eigen::Vector3f center(const VoxelIndex& index) const;
  /// Log-odds of a stored voxel; nullopt when the voxel was never hit.
  std::optional<float> logOdds(const VoxelIndex& index) const;
  /// Whether the voxel was hit and its log-odds is above occupied_log_odds.
  bool isOccupied(const VoxelIndex& index) const;

  std::size_t size() const { return size_; }  ///< stored voxels (occupied or cleared)
  std::size_t occupiedCount() const;
  /// Every stored voxel, in no particular order.
  std::vector<Voxel> voxels() const;
  /// Centres of the occupied voxels, map frame [m], in no particular order.
  Points occupiedCenters() const;
  /// Bytes held: the hash table (its whole capacity) and the object.
  std::size_t memoryBytes() const;
  /// Inserts done so far.
  std::uint32_t insertCount() const { return stamp_; }
  const VoxelMapConfig& config() const { return config_; }

  /// The hash table slot by slot and the insert count, for a checkpoint (map_state.cpp): loaded
  /// into a map of the same config, it holds the same slots and goes on exactly as the saved
  /// one. loadState throws InputError, changing nothing, on bad bytes (a capacity that is no
  /// power of two, a size that is not the slots held, a log-odds that is not finite, a slot its
  /// key's probe does not reach).
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  static constexpr std::uint64_t kEmptyKey = ~std::uint64_t{0};  ///< packed keys use 63 bits only
  /// One hash table entry: 16 bytes. key == kEmptyKey marks a free slot.
  struct Slot {
    std::uint64_t key;
    float log_odds;
    std::uint32_t stamp;  ///< the insert that last changed it (one update per insert)
  };

  Slot* findSlot(std::uint64_t key);
  const Slot* findSlot(std::uint64_t key) const;
  /// The slot of `key`, created with log-odds 0 when absent; sets `created`.
  Slot& findOrCreate(std::uint64_t key, bool& created);
  void grow();
  void clearAlongRay(const Eigen::Vector3f& origin_in_voxels, const Eigen::Vector3f& end_in_voxels,
                     VoxelInsertStats& stats);

  VoxelMapConfig config_;
  float inverse_resolution_ = 10.f;  ///< voxels per metre
  std::vector<Slot> slots_;          ///< capacity a power of two, at most half full
  std::size_t size_ = 0;
  std::uint32_t stamp_ = 0;
};

}  // namespace mlm::leader
