#include "multilevel_mapping/leader/surface_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace mlm::leader {
namespace {

// The first setting outside its documented range, as (key, problem); nullopt when all are fine.
std::optional<std::pair<std::string, std::string>> configProblem(const SurfaceMapConfig& c) {
  const auto problem = [](const char* key, const char* text) {
    return std::make_optional(std::make_pair(std::string(key), std::string(text)));
  };
  if (!(c.resolution_m >= 0.01 && c.resolution_m <= 10.0)) {
    return problem("resolution_m", "must lie in [0.01, 10]");
  }
  if (!(c.height_gate_m > 0.0)) return problem("height_gate_m", "must be positive");
  if (!(c.max_range_m >= 0.0)) return problem("max_range_m", "must not be negative");
  if (c.min_patch_points < 1) return problem("min_patch_points", "must be >= 1");
  if (!(c.step_m > 0.0)) return problem("step_m", "must be positive");
  if (!(c.ramp_min_slope_deg > 0.0 && c.ramp_min_slope_deg < 90.0)) {
    return problem("ramp_min_slope_deg", "must lie in (0, 90)");
  }
  if (c.slope_window_cells < 1) return problem("slope_window_cells", "must be >= 1");
  if (!(c.level_height_tolerance_m > 0.0)) {
    return problem("level_height_tolerance_m", "must be positive");
  }
  if (!(c.level_merge_m > 0.0)) return problem("level_merge_m", "must be positive");
  if (c.min_level_cells < 1) return problem("min_level_cells", "must be >= 1");
  if (c.min_ramp_cells < 1) return problem("min_ramp_cells", "must be >= 1");
  if (c.min_ramp_contacts < 1) return problem("min_ramp_contacts", "must be >= 1");
  return std::nullopt;
}

// Two patches as one: Chan's parallel update of mean and variance.
SurfacePatch mergePatches(const SurfacePatch& a, const SurfacePatch& b) {
  SurfacePatch merged = a;
  const float na = static_cast<float>(a.points), nb = static_cast<float>(b.points);
  const float n = na + nb;
  const float delta = b.height_m - a.height_m;
  merged.points = a.points + b.points;
  merged.height_m = a.height_m + delta * nb / n;
  merged.variance_m2 = (a.variance_m2 * na + b.variance_m2 * nb + delta * delta * na * nb / n) / n;
  merged.min_z_m = std::min(a.min_z_m, b.min_z_m);
  merged.max_z_m = std::max(a.max_z_m, b.max_z_m);
  merged.mean_xy = (a.mean_xy * na + b.mean_xy * nb) / n;
  merged.first_scan = std::min(a.first_scan, b.first_scan);
  return merged;
}

}  // namespace

void loadSurfaceMapConfig(ConfigReader& reader, SurfaceMapConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("height_gate_m", config.height_gate_m);
  reader.get("max_range_m", config.max_range_m);
  reader.get("min_patch_points", config.min_patch_points);
  reader.get("step_m", config.step_m);
  reader.get("ramp_min_slope_deg", config.ramp_min_slope_deg);
  reader.get("slope_window_cells", config.slope_window_cells);
  reader.get("level_height_tolerance_m", config.level_height_tolerance_m);
  reader.get("level_merge_m", config.level_merge_m);
  reader.get("min_level_cells", config.min_level_cells);
  reader.get("open_levels", config.open_levels);
  reader.get("min_ramp_cells", config.min_ramp_cells);
  reader.get("min_ramp_contacts", config.min_ramp_contacts);
  reader.rejectUnknownKeys();
  if (const auto problem = configProblem(config)) reader.fail(problem->first, problem->second);
}

SurfaceMap::SurfaceMap(const SurfaceMapConfig& config) : config_(config) {
  if (const auto problem = configProblem(config)) {
    throw std::invalid_argument("SurfaceMapConfig: " + problem->first + ": " + problem->second);
  }
}

SurfaceInsertStats SurfaceMap::insert(const Points& ground_points_in_map, const Pose3& T_map_base) {
  if (!T_map_base.matrix().allFinite()) {
    throw std::invalid_argument("SurfaceMap::insert: T_map_base is not finite");
  }
  if (!first_pose_) first_pose_ = T_map_base;
  ++inserts_;
  SurfaceInsertStats stats;
  const Eigen::Vector3f base = T_map_base.translation().cast<float>();
  const float max_range_sq = static_cast<float>(config_.max_range_m * config_.max_range_m);
  for (const Eigen::Vector3f& point : ground_points_in_map) {
    const std::optional<CellIndex> cell = cellOf(point.head<2>());
    if (!cell || !std::isfinite(point.z()) ||
        (max_range_sq > 0.f && (point - base).squaredNorm() > max_range_sq)) {
      ++stats.points_rejected;
      continue;
    }
    addPoint(cells_[packCell(*cell)], point, stats);
    ++stats.points_used;
  }
  return stats;
}

void SurfaceMap::addPoint(std::vector<SurfacePatch>& cell_patches, const Eigen::Vector3f& point,
                          SurfaceInsertStats& stats) {
  const float z = point.z();
  const float gate = static_cast<float>(config_.height_gate_m);
  auto nearest = cell_patches.end();
  for (auto it = cell_patches.begin(); it != cell_patches.end(); ++it) {
    if (std::abs(it->height_m - z) <= gate &&
        (nearest == cell_patches.end() ||
         std::abs(it->height_m - z) < std::abs(nearest->height_m - z))) {
      nearest = it;
    }
  }
  if (nearest == cell_patches.end()) {
    SurfacePatch patch;
    patch.height_m = patch.min_z_m = patch.max_z_m = z;
    patch.points = 1;
    patch.mean_xy = point.head<2>();
    patch.first_scan = inserts_ - 1;
    const auto position =
        std::lower_bound(cell_patches.begin(), cell_patches.end(), z,
                         [](const SurfacePatch& p, float height) { return p.height_m < height; });
    cell_patches.insert(position, patch);
    ++stats.patches_created;
    return;
  }
  // Welford's update, with the variance kept instead of the sum of squares.
  SurfacePatch& patch = *nearest;
  const float n = static_cast<float>(patch.points + 1);
  const float delta = z - patch.height_m;
  patch.height_m += delta / n;
  patch.variance_m2 = (patch.variance_m2 * (n - 1.f) + delta * (z - patch.height_m)) / n;
  patch.min_z_m = std::min(patch.min_z_m, z);
  patch.max_z_m = std::max(patch.max_z_m, z);
  patch.mean_xy += (point.head<2>() - patch.mean_xy) / n;
  patch.points += 1;
  // Its mean moved: it may now lie within the gate of a neighbour (never past one without
  // meeting it, so the list stays sorted after the merge).
  const std::size_t i = static_cast<std::size_t>(nearest - cell_patches.begin());
  for (const std::size_t j : {i + 1, i - 1}) {
    if (j >= cell_patches.size()) continue;
    if (std::abs(cell_patches[j].height_m - cell_patches[i].height_m) <= gate) {
      const std::size_t low = std::min(i, j), high = std::max(i, j);
      cell_patches[low] = mergePatches(cell_patches[low], cell_patches[high]);
      cell_patches.erase(cell_patches.begin() + static_cast<std::ptrdiff_t>(high));
      ++stats.patches_merged;
      break;
    }
  }
}

std::optional<CellIndex> SurfaceMap::cellOf(const Eigen::Vector2f& xy_in_map) const {
  const double x = std::floor(static_cast<double>(xy_in_map.x()) / config_.resolution_m);
  const double y = std::floor(static_cast<double>(xy_in_map.y()) / config_.resolution_m);
  constexpr double kLimit = 2147483647.0;
  if (!(std::abs(x) < kLimit && std::abs(y) < kLimit)) return std::nullopt;  // NaN too
  return CellIndex(static_cast<int>(x), static_cast<int>(y));
}

Eigen::Vector2d SurfaceMap::cellCenter(const CellIndex& cell) const {
  return (cell.cast<double>() + 0.5) * config_.resolution_m;
}

const std::vector<SurfacePatch>& SurfaceMap::patches(const CellIndex& cell) const {
  static const std::vector<SurfacePatch> kNone;
  const auto it = cells_.find(packCell(cell));
  return it == cells_.end() ? kNone : it->second;
}

const SurfacePatch* SurfaceMap::patchNear(const CellIndex& cell, double z_m,
                                          double tolerance_m) const {
  const SurfacePatch* best = nullptr;
  for (const SurfacePatch& patch : patches(cell)) {
    const double error = std::abs(patch.height_m - z_m);
    if (error <= tolerance_m && (best == nullptr || error < std::abs(best->height_m - z_m))) {
      best = &patch;
    }
  }
  return best;
}

const SurfaceLevel* SurfaceMap::findLevel(LevelId id) const {
  for (const SurfaceLevel& level : levels_) {
    if (level.id == id) return &level;
  }
  return nullptr;
}

std::size_t SurfaceMap::patchCount() const {
  std::size_t count = 0;
  for (const auto& entry : cells_) count += entry.second.size();
  return count;
}

std::size_t SurfaceMap::memoryBytes() const {
  // libstdc++ nodes: next pointer, key, vector; plus about 16 bytes of malloc overhead for
  // each node and each patch array.
  constexpr std::size_t kNodeBytes = sizeof(void*) + sizeof(std::uint64_t) +
                                     sizeof(std::vector<SurfacePatch>) + 16;
  std::size_t bytes = sizeof(*this) + cells_.bucket_count() * sizeof(void*) +
                      cells_.size() * kNodeBytes;
  for (const auto& entry : cells_) bytes += entry.second.capacity() * sizeof(SurfacePatch) + 16;
  return bytes + levels_.capacity() * sizeof(SurfaceLevel) +
         ramps_.capacity() * sizeof(SurfaceRamp);
}

std::uint64_t SurfaceMap::packCell(const CellIndex& cell) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cell.x())) << 32) |
         static_cast<std::uint32_t>(cell.y());
}

CellIndex SurfaceMap::unpackCell(std::uint64_t key) {
  return CellIndex(static_cast<std::int32_t>(static_cast<std::uint32_t>(key >> 32)),
                   static_cast<std::int32_t>(static_cast<std::uint32_t>(key)));
}

}  // namespace mlm::leader
