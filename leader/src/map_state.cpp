// The voxel map's and the surface map's states for checkpoints. Each loadState reads everything
// into locals first and assigns only at the end, so that bad bytes throw InputError and change
// nothing.
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <cmath>
#include <cstring>
#include <string>
#include <utility>

namespace mlm::leader {
namespace {

constexpr char kVoxelMagic[4] = {'M', 'L', 'V', 'M'};
constexpr std::uint32_t kVoxelFormat = 1;
constexpr char kSurfaceMagic[4] = {'M', 'L', 'S', 'M'};
constexpr std::uint32_t kSurfaceFormat = 1;

constexpr std::size_t kSlotBytes = 16;
constexpr std::size_t kPatchBytes = 44;
constexpr std::size_t kLevelBytes = 24;
constexpr std::size_t kRampBytes = 80;

using bytes::readFiniteFloat;
using bytes::readFloat;
using bytes::writeFloat;

void writePatch(bytes::Writer& out, const SurfacePatch& patch) {
  writeFloat(out, patch.height_m);
  writeFloat(out, patch.variance_m2);
  writeFloat(out, patch.min_z_m);
  writeFloat(out, patch.max_z_m);
  out.u32(patch.points);
  writeFloat(out, patch.mean_xy.x());
  writeFloat(out, patch.mean_xy.y());
  out.u32(patch.first_scan);
  out.i32(patch.level);
  out.i32(patch.ramp);
  writeFloat(out, patch.slope_rad);
}

SurfacePatch readPatch(bytes::Reader& in) {
  SurfacePatch patch;
  patch.height_m = readFiniteFloat(in, "a patch height");
  patch.variance_m2 = readFiniteFloat(in, "a patch variance");
  patch.min_z_m = readFiniteFloat(in, "a patch's lowest point");
  patch.max_z_m = readFiniteFloat(in, "a patch's highest point");
  patch.points = in.u32();
  if (patch.points == 0) in.fail("a patch holds no points");
  patch.mean_xy.x() = readFiniteFloat(in, "a patch's mean x");
  patch.mean_xy.y() = readFiniteFloat(in, "a patch's mean y");
  patch.first_scan = in.u32();
  patch.level = in.i32();
  patch.ramp = in.i32();
  patch.slope_rad = readFloat(in);  // NaN where it could not be fitted
  if (std::isinf(patch.slope_rad)) in.fail("a patch slope is infinite");
  return patch;
}

void writeVector2d(bytes::Writer& out, const Eigen::Vector2d& v) {
  out.f64(v.x());
  out.f64(v.y());
}

Eigen::Vector2d readVector2d(bytes::Reader& in, const std::string& what) {
  const double x = bytes::readFinite(in, what);
  return Eigen::Vector2d(x, bytes::readFinite(in, what));
}

}  // namespace

void VoxelMap::saveState(bytes::Writer& out) const {
  out.header(kVoxelMagic, kVoxelFormat);
  out.u64(slots_.size());
  out.u64(size_);
  out.u32(stamp_);
  for (const Slot& slot : slots_) {
    out.u64(slot.key);
    writeFloat(out, slot.log_odds);
    out.u32(slot.stamp);
  }
}

void VoxelMap::loadState(bytes::Reader& in) {
  in.expectHeader(kVoxelMagic, kVoxelFormat, "voxel map state");
  const std::size_t capacity = bytes::readCount(in, kSlotBytes, "voxel slots");
  // At least 2: the probe's shift is 64 minus log2 of the capacity.
  if (capacity < 2 || (capacity & (capacity - 1)) != 0) {
    in.fail("a voxel table of " + std::to_string(capacity) + " slots: not a power of two >= 2");
  }
  const std::uint64_t size = in.u64();
  const std::uint32_t stamp = in.u32();
  // At most half full, as the map keeps it: a probe then always meets an empty slot.
  if (2 * size > capacity) {
    in.fail(std::to_string(size) + " voxels in " + std::to_string(capacity) + " slots");
  }
  std::vector<Slot> slots(capacity);
  std::size_t held = 0;
  for (Slot& slot : slots) {
    slot.key = in.u64();
    slot.log_odds = readFiniteFloat(in, "a voxel's log-odds");
    slot.stamp = in.u32();
    if (slot.key == kEmptyKey) continue;
    if ((slot.key >> 63) != 0) in.fail("a voxel key uses bit 63");
    if (slot.stamp > stamp) in.fail("a voxel changed by an insert after the last one");
    ++held;
  }
  if (held != size) {
    in.fail("the voxel map's size is " + std::to_string(size) + ", its slots hold " +
            std::to_string(held));
  }
  // Every key where its probe finds it: no key twice, none out of place.
  VoxelMap loaded(config_);
  loaded.slots_ = std::move(slots);
  for (const Slot& slot : loaded.slots_) {
    if (slot.key != kEmptyKey && loaded.findSlot(slot.key) != &slot) {
      in.fail("a voxel slot is out of its probe's reach, or its key is held twice");
    }
  }
  slots_ = std::move(loaded.slots_);
  size_ = static_cast<std::size_t>(size);
  stamp_ = stamp;
}

void SurfaceMap::saveState(bytes::Writer& out) const {
  out.header(kSurfaceMagic, kSurfaceFormat);
  // The buckets and the cells in iteration order, so that loadState can rebuild that order.
  out.u64(cells_.bucket_count());
  out.u64(cells_.size());
  for (const auto& [key, cell_patches] : cells_) {
    out.u64(key);
    out.u64(cell_patches.size());
    for (const SurfacePatch& patch : cell_patches) writePatch(out, patch);
  }
  out.u64(levels_.size());
  for (const SurfaceLevel& level : levels_) {
    out.i32(level.id);
    out.f64(level.height_m);
    out.u64(level.cells);
    out.u32(level.first_scan);
  }
  out.u64(ramps_.size());
  for (const SurfaceRamp& ramp : ramps_) {
    out.i32(ramp.levels[0]);
    out.i32(ramp.levels[1]);
    out.u64(ramp.cells);
    out.f64(ramp.slope_rad);
    writeVector2d(out, ramp.center_xy);
    writeVector2d(out, ramp.start_xy);
    writeVector2d(out, ramp.end_xy);
    out.f64(ramp.width_m);
  }
  bytes::writeOptionalPose(out, first_pose_);
  out.u32(inserts_);
}

void SurfaceMap::loadState(bytes::Reader& in) {
  using Cells = std::unordered_map<std::uint64_t, std::vector<SurfacePatch>>;
  in.expectHeader(kSurfaceMagic, kSurfaceFormat, "surface map state");
  const std::uint64_t bucket_count = in.u64();
  std::vector<std::pair<std::uint64_t, std::vector<SurfacePatch>>> saved(
      bytes::readCount(in, 16 + kPatchBytes, "surface cells"));
  std::uint32_t last_first_scan = 0;
  for (auto& [key, cell_patches] : saved) {
    key = in.u64();
    cell_patches.resize(bytes::readCount(in, kPatchBytes, "patches"));
    if (cell_patches.empty()) in.fail("a surface cell without patches");
    for (SurfacePatch& patch : cell_patches) {
      patch = readPatch(in);
      last_first_scan = std::max(last_first_scan, patch.first_scan);
    }
    for (std::size_t i = 1; i < cell_patches.size(); ++i) {
      if (cell_patches[i].height_m < cell_patches[i - 1].height_m) {
        in.fail("a cell's patches are not sorted by height");
      }
    }
  }
  std::vector<SurfaceLevel> levels(bytes::readCount(in, kLevelBytes, "levels"));
  for (SurfaceLevel& level : levels) {
    level.id = in.i32();
    level.height_m = bytes::readFinite(in, "a level height");
    level.cells = static_cast<std::size_t>(in.u64());
    level.first_scan = in.u32();
    last_first_scan = std::max(last_first_scan, level.first_scan);
  }
  const auto level_count = static_cast<std::int64_t>(levels.size());
  std::vector<SurfaceRamp> ramps(bytes::readCount(in, kRampBytes, "ramps"));
  for (SurfaceRamp& ramp : ramps) {
    for (LevelId& level : ramp.levels) {
      level = in.i32();
      if (level < kNoLevel || level >= level_count) in.fail("a ramp links a level there is not");
    }
    ramp.cells = static_cast<std::size_t>(in.u64());
    ramp.slope_rad = bytes::readFinite(in, "a ramp slope");
    ramp.center_xy = readVector2d(in, "a ramp centre");
    ramp.start_xy = readVector2d(in, "a ramp foot");
    ramp.end_xy = readVector2d(in, "a ramp top");
    ramp.width_m = bytes::readFinite(in, "a ramp width");
  }
  const std::optional<Pose3> first_pose = bytes::readOptionalPose<Pose3>(in, "the first pose");
  const std::uint32_t inserts = in.u32();
  if (!saved.empty() && last_first_scan >= inserts) {
    in.fail("a patch or level from insert " + std::to_string(last_first_scan) + " of " +
            std::to_string(inserts));
  }
  const auto ramp_count = static_cast<std::int64_t>(ramps.size());
  for (const auto& entry : saved) {
    for (const SurfacePatch& patch : entry.second) {
      if (patch.level < kNoLevel || patch.level >= level_count) in.fail("a patch on no such level");
      if (patch.ramp < -1 || patch.ramp >= ramp_count) in.fail("a patch on no such ramp");
    }
  }

  // deriveLevels() depends on the order in which the cells iterate (its seeds are sorted
  // stably by slope, and many tie), so the loaded map must iterate as the saved one did. With
  // libstdc++'s hash table (one list of nodes, each bucket's nodes together in it) this works:
  // with the saved bucket count, a node inserted into an empty bucket goes to the front of the
  // list, and one inserted into a non-empty bucket to the front of that bucket's group; so
  // inserting in the reverse of the saved order rebuilds the saved list. The saved bucket count
  // holds the cells within the load factor, so no insert rehashes. Another standard library
  // may do otherwise: the order is checked, and a map it cannot rebuild fails to load.
  Cells cells;
  if (!saved.empty()) {
    // A map grows its buckets to about twice its size at most: a bigger count is corrupt.
    if (bucket_count > 4 * saved.size() + 16) {
      in.fail(std::to_string(bucket_count) + " buckets for " + std::to_string(saved.size()) +
              " cells");
    }
    cells.rehash(static_cast<std::size_t>(bucket_count));
    if (cells.bucket_count() != bucket_count) {
      in.fail("this build's hash table cannot have " + std::to_string(bucket_count) + " buckets");
    }
    for (auto it = saved.rbegin(); it != saved.rend(); ++it) {
      if (!cells.emplace(it->first, std::move(it->second)).second) in.fail("a cell held twice");
    }
    auto expected = saved.begin();
    for (const auto& entry : cells) {
      if (cells.bucket_count() != bucket_count || entry.first != (expected++)->first) {
        in.fail("this build's hash table cannot rebuild the saved order of the cells");
      }
    }
  }
  cells_ = std::move(cells);
  levels_ = std::move(levels);
  ramps_ = std::move(ramps);
  first_pose_ = first_pose;
  inserts_ = inserts;
}

}  // namespace mlm::leader
