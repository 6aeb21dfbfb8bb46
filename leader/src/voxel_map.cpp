#include "multilevel_mapping/leader/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace mlm::leader {
namespace {

constexpr std::size_t kInitialSlots = std::size_t{1} << 12;
constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << 21) - 1;

std::uint64_t packKey(int i, int j, int k) {
  return (static_cast<std::uint64_t>(i + kVoxelIndexLimit) << 42) |
         (static_cast<std::uint64_t>(j + kVoxelIndexLimit) << 21) |
         static_cast<std::uint64_t>(k + kVoxelIndexLimit);
}

VoxelIndex unpackKey(std::uint64_t key) {
  return VoxelIndex(static_cast<int>((key >> 42) & kAxisMask) - kVoxelIndexLimit,
                    static_cast<int>((key >> 21) & kAxisMask) - kVoxelIndexLimit,
                    static_cast<int>(key & kAxisMask) - kVoxelIndexLimit);
}

// Fibonacci hashing: neighbouring voxels differ in the low bits of each axis field, and the
// multiply spreads those over the high bits that the table index takes.
std::size_t slotOf(std::uint64_t key, int shift) {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift);
}

// Also false for NaN, so that one comparison rejects every point the cast could not handle.
bool inLimits(const Eigen::Vector3f& in_voxels) {
  const float limit = static_cast<float>(kVoxelIndexLimit);
  return in_voxels.x() >= -limit && in_voxels.x() < limit && in_voxels.y() >= -limit &&
         in_voxels.y() < limit && in_voxels.z() >= -limit && in_voxels.z() < limit;
}

// std::floor plus a cast is a library call without SSE4.1, which we may not assume.
int floorToInt(float value) {
  const int truncated = static_cast<int>(value);
  return truncated - (static_cast<float>(truncated) > value ? 1 : 0);
}

VoxelIndex floorIndex(const Eigen::Vector3f& in_voxels) {
  return VoxelIndex(floorToInt(in_voxels.x()), floorToInt(in_voxels.y()),
                    floorToInt(in_voxels.z()));
}

// The first setting outside its documented range, as (key, problem); nullopt when all are fine.
std::optional<std::pair<std::string, std::string>> configProblem(const VoxelMapConfig& c) {
  if (!(c.resolution_m >= 0.01 && c.resolution_m <= 10.0)) {
    return std::make_pair("resolution_m", "must lie in [0.01, 10]");
  }
  if (!(c.hit_log_odds > 0.f)) return std::make_pair("hit_log_odds", "must be positive");
  if (!(c.miss_log_odds <= 0.f)) return std::make_pair("miss_log_odds", "must not be positive");
  if (!(c.min_log_odds < 0.f)) return std::make_pair("min_log_odds", "must be negative");
  if (!(c.max_log_odds > c.hit_log_odds)) {
    return std::make_pair("max_log_odds", "must exceed hit_log_odds");
  }
  if (!(c.occupied_log_odds > c.min_log_odds && c.occupied_log_odds < c.max_log_odds)) {
    return std::make_pair("occupied_log_odds", "must lie in (min_log_odds, max_log_odds)");
  }
  if (c.clearing_ray_stride < 0) return std::make_pair("clearing_ray_stride", "must be >= 0");
  return std::nullopt;
}

}  // namespace

void loadVoxelMapConfig(ConfigReader& reader, VoxelMapConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("hit_log_odds", config.hit_log_odds);
  reader.get("miss_log_odds", config.miss_log_odds);
  reader.get("min_log_odds", config.min_log_odds);
  reader.get("max_log_odds", config.max_log_odds);
  reader.get("occupied_log_odds", config.occupied_log_odds);
  reader.get("clearing_ray_stride", config.clearing_ray_stride);
  reader.rejectUnknownKeys();
  if (const auto problem = configProblem(config)) reader.fail(problem->first, problem->second);
}

VoxelMap::VoxelMap(const VoxelMapConfig& config)
    : config_(config),
      inverse_resolution_(static_cast<float>(1.0 / config.resolution_m)),
      slots_(kInitialSlots, Slot{kEmptyKey, 0.f, 0}) {
  if (const auto problem = configProblem(config)) {
    throw std::invalid_argument("VoxelMapConfig: " + problem->first + ": " + problem->second);
  }
}

VoxelInsertStats VoxelMap::insert(const Points& points_in_map,
                                  const Eigen::Vector3f& sensor_origin_in_map) {
  VoxelInsertStats stats;
  ++stamp_;
  const Eigen::Vector3f origin_in_voxels = sensor_origin_in_map * inverse_resolution_;
  if (!inLimits(origin_in_voxels)) {
    stats.points_rejected = points_in_map.size();
    return stats;
  }
  // Hits first, clearing after: a voxel hit by this cloud is never cleared by it (OctoMap
  // gives occupied keys the same preference over free ones).
  std::vector<Eigen::Vector3f> clearing_ends;
  if (config_.clearing_ray_stride > 0) {
    clearing_ends.reserve(points_in_map.size() /
                              static_cast<std::size_t>(config_.clearing_ray_stride) + 1);
  }
  for (const Eigen::Vector3f& point : points_in_map) {
    const Eigen::Vector3f in_voxels = point * inverse_resolution_;
    if (!inLimits(in_voxels)) {
      ++stats.points_rejected;
      continue;
    }
    const VoxelIndex index = floorIndex(in_voxels);
    bool created = false;
    Slot& slot = findOrCreate(packKey(index.x(), index.y(), index.z()), created);
    if (created) ++stats.voxels_created;
    if (slot.stamp != stamp_) {
      slot.log_odds = std::min(config_.max_log_odds, slot.log_odds + config_.hit_log_odds);
      slot.stamp = stamp_;
    }
    if (config_.clearing_ray_stride > 0 &&
        stats.points_used % static_cast<std::size_t>(config_.clearing_ray_stride) == 0) {
      clearing_ends.push_back(in_voxels);
    }
    ++stats.points_used;
  }
  for (const Eigen::Vector3f& end_in_voxels : clearing_ends) {
    clearAlongRay(origin_in_voxels, end_in_voxels, stats);
  }
  stats.clearing_rays = clearing_ends.size();
  return stats;
}

void VoxelMap::clearAlongRay(const Eigen::Vector3f& origin_in_voxels,
                             const Eigen::Vector3f& end_in_voxels, VoxelInsertStats& stats) {
  VoxelIndex current = floorIndex(origin_in_voxels);
  const VoxelIndex end = floorIndex(end_in_voxels);
  // The walk crosses one voxel face per step, so it takes exactly the L1 distance of the two
  // indices to arrive; counting steps keeps float drift from ever overshooting the end voxel.
  int steps = (end - current).cwiseAbs().sum();
  const Eigen::Vector3f direction = end_in_voxels - origin_in_voxels;
  Eigen::Vector3i step;
  Eigen::Vector3f t_max, t_delta;
  for (int axis = 0; axis < 3; ++axis) {
    const float d = direction[axis];
    step[axis] = d > 0.f ? 1 : -1;
    t_delta[axis] = d != 0.f ? std::abs(1.f / d) : INFINITY;
    const float boundary = static_cast<float>(current[axis] + (d > 0.f ? 1 : 0));
    t_max[axis] = d != 0.f ? (boundary - origin_in_voxels[axis]) / d : INFINITY;
  }
  // The origin's voxel is cleared too, the end voxel never (as OctoMap's computeRayKeys).
  for (; steps > 0; --steps) {
    if (Slot* slot = findSlot(packKey(current.x(), current.y(), current.z()));
        slot != nullptr && slot->stamp != stamp_) {
      slot->log_odds = std::max(config_.min_log_odds, slot->log_odds + config_.miss_log_odds);
      slot->stamp = stamp_;
      ++stats.voxels_cleared;
    }
    int axis = 0;
    if (t_max.y() < t_max[axis]) axis = 1;
    if (t_max.z() < t_max[axis]) axis = 2;
    current[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
}

VoxelMap::Slot* VoxelMap::findSlot(std::uint64_t key) {
  return const_cast<Slot*>(std::as_const(*this).findSlot(key));
}

const VoxelMap::Slot* VoxelMap::findSlot(std::uint64_t key) const {
  const std::size_t mask = slots_.size() - 1;
  const int shift = 64 - __builtin_ctzll(slots_.size());
  for (std::size_t i = slotOf(key, shift);; i = (i + 1) & mask) {
    if (slots_[i].key == key) return &slots_[i];
    if (slots_[i].key == kEmptyKey) return nullptr;
  }
}

VoxelMap::Slot& VoxelMap::findOrCreate(std::uint64_t key, bool& created) {
  if (2 * (size_ + 1) > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  const int shift = 64 - __builtin_ctzll(slots_.size());
  for (std::size_t i = slotOf(key, shift);; i = (i + 1) & mask) {
    if (slots_[i].key == key) {
      created = false;
      return slots_[i];
    }
    if (slots_[i].key == kEmptyKey) {
      slots_[i] = Slot{key, 0.f, 0};
      ++size_;
      created = true;
      return slots_[i];
    }
  }
}

void VoxelMap::grow() {
  std::vector<Slot> old(2 * slots_.size(), Slot{kEmptyKey, 0.f, 0});
  old.swap(slots_);
  const std::size_t mask = slots_.size() - 1;
  const int shift = 64 - __builtin_ctzll(slots_.size());
  for (const Slot& slot : old) {
    if (slot.key == kEmptyKey) continue;
    std::size_t i = slotOf(slot.key, shift);
    while (slots_[i].key != kEmptyKey) i = (i + 1) & mask;
    slots_[i] = slot;
  }
}

std::optional<VoxelIndex> VoxelMap::voxelOf(const Eigen::Vector3f& point_in_map) const {
  const Eigen::Vector3f in_voxels = point_in_map * inverse_resolution_;
  if (!inLimits(in_voxels)) return std::nullopt;
  return floorIndex(in_voxels);
}

Eigen::Vector3f VoxelMap::center(const VoxelIndex& index) const {
  return ((index.cast<double>().array() + 0.5) * config_.resolution_m).matrix().cast<float>();
}

std::optional<float> VoxelMap::logOdds(const VoxelIndex& index) const {
  if ((index.array() < -kVoxelIndexLimit).any() || (index.array() >= kVoxelIndexLimit).any()) {
    return std::nullopt;
  }
  const Slot* slot = findSlot(packKey(index.x(), index.y(), index.z()));
  if (slot == nullptr) return std::nullopt;
  return slot->log_odds;
}

bool VoxelMap::isOccupied(const VoxelIndex& index) const {
  const std::optional<float> log_odds = logOdds(index);
  return log_odds && *log_odds > config_.occupied_log_odds;
}

std::size_t VoxelMap::occupiedCount() const {
  return static_cast<std::size_t>(std::count_if(slots_.begin(), slots_.end(), [&](const Slot& s) {
    return s.key != kEmptyKey && s.log_odds > config_.occupied_log_odds;
  }));
}

std::vector<Voxel> VoxelMap::voxels() const {
  std::vector<Voxel> all;
  all.reserve(size_);
  for (const Slot& slot : slots_) {
    if (slot.key != kEmptyKey) all.push_back(Voxel{unpackKey(slot.key), slot.log_odds});
  }
  return all;
}

Points VoxelMap::occupiedCenters() const {
  Points centers;
  for (const Slot& slot : slots_) {
    if (slot.key != kEmptyKey && slot.log_odds > config_.occupied_log_odds) {
      centers.push_back(center(unpackKey(slot.key)));
    }
  }
  return centers;
}

std::size_t VoxelMap::memoryBytes() const {
  return sizeof(*this) + slots_.capacity() * sizeof(Slot);
}

}  // namespace mlm::leader
