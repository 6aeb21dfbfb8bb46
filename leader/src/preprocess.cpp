#include "multilevel_mapping/leader/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace mlm::leader {
namespace {

constexpr int kKeyBits = 21;  // three axes packed into one 64-bit key
constexpr double kMaxVoxelsPerAxis = static_cast<double>(1u << kKeyBits);
constexpr std::uint32_t kEmpty = 0xffffffffu;

// Open addressing with linear probing: one hash per point and no allocation per voxel, which
// is what keeps a 28,800-point turn well under a millisecond (std::unordered_map allocates a
// node per voxel; sorting the keys costs n log n).
class VoxelTable {
 public:
  explicit VoxelTable(std::size_t points) {
    std::size_t size = 16;
    while (size < 2 * points) size *= 2;
    mask_ = size - 1;
    keys_.resize(size);
    slots_.assign(size, kEmpty);
  }
  // The voxel's slot (0, 1, ... in the order voxels are first seen).
  std::uint32_t slotOf(std::uint64_t key) {
    // Multiplicative (Fibonacci) hashing mixes all three packed axes into the bits used.
    std::size_t i = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & mask_;
    while (slots_[i] != kEmpty) {
      if (keys_[i] == key) return slots_[i];
      i = (i + 1) & mask_;
    }
    keys_[i] = key;
    slots_[i] = used_;
    return used_++;
  }

 private:
  std::size_t mask_ = 0;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> slots_;
  std::uint32_t used_ = 0;
};

bool insideBox(const Eigen::Vector3f& p, const PreprocessConfig& config) {
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    if (p[axis] < config.roi_min_m[a] || p[axis] > config.roi_max_m[a]) return false;
  }
  return true;
}

Points voxelCentroids(const Points& kept, const PreprocessConfig& config) {
  const auto inv = static_cast<float>(1.0 / config.voxel_m);
  const Eigen::Vector3f origin(static_cast<float>(config.roi_min_m[0]),
                               static_cast<float>(config.roi_min_m[1]),
                               static_cast<float>(config.roi_min_m[2]));
  constexpr std::uint64_t kAxisMax = (1ull << kKeyBits) - 1;
  VoxelTable table(kept.size());
  std::vector<Eigen::Vector3f> sum;
  std::vector<std::uint32_t> count;
  sum.reserve(kept.size());
  count.reserve(kept.size());
  for (const Eigen::Vector3f& p : kept) {
    const Eigen::Vector3f cell = ((p - origin) * inv).array().floor();
    // The ROI bounds every cell index; the clamp only guards float rounding at its faces.
    std::uint64_t key = 0;
    for (int axis = 0; axis < 3; ++axis) {
      const auto index = static_cast<std::uint64_t>(std::max(0.0f, cell[axis]));
      key = (key << kKeyBits) | std::min(index, kAxisMax);
    }
    const std::uint32_t slot = table.slotOf(key);
    if (slot == sum.size()) {
      sum.push_back(p);
      count.push_back(1);
    } else {
      sum[slot] += p;
      ++count[slot];
    }
  }
  Points centroids(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) {
    centroids[i] = sum[i] / static_cast<float>(count[i]);
  }
  return centroids;
}

}  // namespace

void loadPreprocessConfig(ConfigReader& reader, PreprocessConfig& config) {
  reader.get("range_min_m", config.range_min_m);
  reader.get("range_max_m", config.range_max_m);
  reader.getArray("roi_min_m", config.roi_min_m);
  reader.getArray("roi_max_m", config.roi_max_m);
  reader.get("voxel_m", config.voxel_m);
  reader.get("max_points", config.max_points);
  reader.rejectUnknownKeys();
  if (!(config.range_min_m >= 0.0)) reader.fail("range_min_m", "must not be negative");
  if (!(config.range_max_m > config.range_min_m)) {
    reader.fail("range_max_m", "must be greater than range_min_m");
  }
  for (std::size_t axis = 0; axis < 3; ++axis) {
    if (!std::isfinite(config.roi_min_m[axis]) || !std::isfinite(config.roi_max_m[axis]) ||
        !(config.roi_min_m[axis] < config.roi_max_m[axis])) {
      reader.fail("roi_max_m", "must be finite and greater than roi_min_m on every axis");
    }
  }
  if (!(config.voxel_m >= 0.0) || !std::isfinite(config.voxel_m)) {
    reader.fail("voxel_m", "must be finite and not negative");
  }
  for (std::size_t axis = 0; axis < 3 && config.voxel_m > 0.0; ++axis) {
    const double span = config.roi_max_m[axis] - config.roi_min_m[axis];
    if (span / config.voxel_m >= kMaxVoxelsPerAxis - 1.0) {
      reader.fail("voxel_m", "too fine for the ROI: at most 2^21 voxels per axis");
    }
  }
  if (config.max_points < 1) reader.fail("max_points", "must be at least 1");
}

PreprocessResult preprocess(const Points& points_in_lidar, const PreprocessConfig& config) {
  PreprocessResult result;
  PreprocessStats& stats = result.stats;
  stats.input = points_in_lidar.size();
  const std::size_t limit =
      std::min(points_in_lidar.size(), static_cast<std::size_t>(std::max(config.max_points, 0)));
  stats.over_limit = points_in_lidar.size() - limit;
  const double min_sq = config.range_min_m * config.range_min_m;
  const double max_sq = config.range_max_m * config.range_max_m;

  Points kept;
  kept.reserve(limit);
  for (std::size_t i = 0; i < limit; ++i) {
    const Eigen::Vector3f& p = points_in_lidar[i];
    if (!p.allFinite()) {
      ++stats.non_finite;
      continue;
    }
    const double range_sq = static_cast<double>(p.squaredNorm());
    if (range_sq < min_sq || range_sq > max_sq) {
      ++stats.out_of_range;
    } else if (!insideBox(p, config)) {
      ++stats.outside_roi;
    } else {
      kept.push_back(p);
    }
  }
  result.points_in_lidar = config.voxel_m > 0.0 ? voxelCentroids(kept, config) : std::move(kept);
  stats.output = result.points_in_lidar.size();
  return result;
}

}  // namespace mlm::leader
