#include "multilevel_mapping/leader/floor_removal.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <utility>

namespace mlm::leader {
namespace {

constexpr std::uint32_t kNone = 0xffffffffu;
constexpr double kDegToRad = M_PI / 180.0;
constexpr float kMaxCoordinateM = 1e6f;  // beyond, cell indices would overflow
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

bool usable(const Eigen::Vector3f& p) {
  return p.allFinite() && std::abs(p.x()) < kMaxCoordinateM && std::abs(p.y()) < kMaxCoordinateM;
}

CellIndex cellOf(const Eigen::Vector3f& p, float inv_cell) {
  return {static_cast<int>(std::floor(p.x() * inv_cell)),
          static_cast<int>(std::floor(p.y() * inv_cell))};
}

// Open addressing keyed by x-y cell: one probe per point and no allocation per cell, which
// keeps a lookup for every raw point of a turn far below a millisecond. Grows at half full.
class CellTable {
 public:
  explicit CellTable(std::size_t cells) { resize(cells); }
  // The cell's slot, numbered in order of insertion; a new one when absent.
  std::uint32_t slot(const CellIndex& cell) {
    if (2 * (used_ + 1) > keys_.size()) resize(2 * used_ + 2);
    const std::size_t i = probe(key(cell));
    if (slots_[i] == kNone) std::tie(keys_[i], slots_[i]) = std::make_pair(key(cell), used_++);
    return slots_[i];
  }
  std::uint32_t find(const CellIndex& cell) const { return slots_[probe(key(cell))]; }

 private:
  static std::uint64_t key(const CellIndex& cell) {
    return (std::uint64_t{static_cast<std::uint32_t>(cell.x())} << 32) |
           static_cast<std::uint32_t>(cell.y());
  }
  // The entry holding `key`, or the empty one where it would go.
  std::size_t probe(std::uint64_t key) const {
    std::size_t i =
        static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & (keys_.size() - 1);
    while (slots_[i] != kNone && keys_[i] != key) i = (i + 1) & (keys_.size() - 1);
    return i;
  }
  void resize(std::size_t cells) {
    std::size_t size = 16;
    while (size < 2 * cells) size *= 2;
    std::vector<std::uint64_t> keys(size);
    std::vector<std::uint32_t> slots(size, kNone);
    std::swap(keys, keys_);
    std::swap(slots, slots_);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (slots[i] == kNone) continue;
      const std::size_t j = probe(keys[i]);
      keys_[j] = keys[i];
      slots_[j] = slots[i];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> slots_;
  std::uint32_t used_ = 0;
};

// The lowest point of each cell, and the fit's candidates among them: cells that nothing
// rises above (up to the probe height, so that a floor under a ceiling counts) more than a
// steepest ramp could within the cell. A wall stacks every ring's hits in the same cells and a
// box rises above the floor around it; what stays is floors, ramps and a few scraps.
struct Candidates {
  Cloud::Ptr cloud{new Cloud};
  std::vector<Eigen::Vector3f> lowest;  // per occupied cell, raised ones included
};

// Near the robot a ramp it stands on or faces rises above the LiDAR; farther away, what shows
// above it is mostly a wall's top over a nearer obstacle, a scrap that misleads RANSAC.
bool mayBeGround(const Eigen::Vector3f& p, const FloorRemovalConfig& config) {
  const double slope = std::tan((config.max_slope_deg + config.slope_margin_deg) * kDegToRad);
  const double r = p.head<2>().norm();
  const double limit = r <= config.near_radius_m
                           ? std::max(config.max_candidate_z_m, r * slope - config.mount_height_m)
                           : config.max_candidate_z_m;
  return p.z() <= limit;
}

Candidates findCandidates(const Points& points, const FloorRemovalConfig& config) {
  const auto inv_cell = static_cast<float>(1.0 / config.cell_m);
  const double slope = std::tan((config.max_slope_deg + config.slope_margin_deg) * kDegToRad);
  const double max_rise = config.cell_m * std::sqrt(2.0) * slope + config.fit_distance_m;
  CellTable table(points.size() / 4);
  std::vector<std::uint32_t> slot_of(points.size(), kNone);
  Candidates candidates;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!usable(points[i])) continue;
    slot_of[i] = table.slot(cellOf(points[i], inv_cell));
    if (slot_of[i] == candidates.lowest.size()) candidates.lowest.push_back(points[i]);
    if (points[i].z() < candidates.lowest[slot_of[i]].z())
      candidates.lowest[slot_of[i]] = points[i];
  }
  std::vector<std::uint8_t> raised(candidates.lowest.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (slot_of[i] == kNone) continue;
    const float rise = points[i].z() - candidates.lowest[slot_of[i]].z();
    if (rise > max_rise && rise <= config.probe_height_m) raised[slot_of[i]] = 1;
  }
  for (std::size_t slot = 0; slot < candidates.lowest.size(); ++slot) {
    const Eigen::Vector3f& p = candidates.lowest[slot];
    if (!raised[slot] && mayBeGround(p, config)) candidates.cloud->push_back({p.x(), p.y(), p.z()});
  }
  return candidates;
}

// The largest group of pool candidates linked through 8-connected cells of link_m: a ramp or
// platform beside the floor is one group; scraps coplanar with it elsewhere are others.
pcl::IndicesPtr largestGroup(const Cloud& cloud, const pcl::Indices& pool, double link_m) {
  const auto inv_cell = static_cast<float>(1.0 / link_m);
  CellTable table(pool.size());
  std::vector<std::uint32_t> cell_of(pool.size());
  std::vector<CellIndex> cells;
  for (std::size_t k = 0; k < pool.size(); ++k) {
    const CellIndex cell =
        cellOf(cloud[static_cast<std::size_t>(pool[k])].getVector3fMap(), inv_cell);
    cell_of[k] = table.slot(cell);
    if (cell_of[k] == cells.size()) cells.push_back(cell);
  }
  std::vector<std::uint32_t> group(cells.size(), kNone);
  std::vector<std::uint32_t> size;
  for (std::uint32_t seed = 0; seed < cells.size(); ++seed) {
    if (group[seed] != kNone) continue;
    group[seed] = static_cast<std::uint32_t>(size.size());
    for (std::vector<std::uint32_t> queue{seed}; !queue.empty();) {
      const CellIndex cell = cells[queue.back()];
      queue.pop_back();
      for (int d = 0; d < 9; ++d) {
        const std::uint32_t next = table.find(cell + CellIndex(d % 3 - 1, d / 3 - 1));
        if (next == kNone || group[next] != kNone) continue;
        group[next] = group[seed];
        queue.push_back(next);
      }
    }
    size.push_back(0);
  }
  for (const std::uint32_t cell : cell_of) ++size[group[cell]];
  const auto largest =
      static_cast<std::uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  pcl::IndicesPtr members(new pcl::Indices);
  for (std::size_t k = 0; k < pool.size(); ++k) {
    if (group[cell_of[k]] == largest) members->push_back(pool[k]);
  }
  return members;
}

// PCL's console muted while any thread of ours runs RANSAC: a group of scraps that admits no
// ground-like plane is a normal outcome here, which PCL would print as an error.
class QuietPcl {
 public:
  QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (users()++ == 0) saved() = pcl::console::getVerbosityLevel();
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  }
  ~QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (--users() == 0) pcl::console::setVerbosityLevel(saved());
  }
  QuietPcl(const QuietPcl&) = delete;
  QuietPcl& operator=(const QuietPcl&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& users() {
    static int n = 0;
    return n;
  }
  static pcl::console::VERBOSITY_LEVEL& saved() {
    static auto level = pcl::console::L_INFO;
    return level;
  }
};

GroundPlane toGroundPlane(const pcl::ModelCoefficients& coefficients) {
  Eigen::Vector4f plane(coefficients.values.data());
  plane /= plane.head<3>().norm();
  if (plane.z() < 0.0f) plane = -plane;
  GroundPlane ground;
  ground.normal = plane.head<3>();
  ground.offset_m = plane.w();
  ground.tilt_deg = static_cast<float>(std::acos(std::min(ground.normal.z(), 1.0f)) / kDegToRad);
  return ground;
}

// Sequential RANSAC: the first plane over all candidates (the dominant floor, which may show
// in pieces), each further one within the largest remaining group, where three samples from a
// small ramp are likely. Inliers, and groups that yield no plane, leave the pool. A plane the
// LiDAR is not above is a ceiling or a box top at its height, and is dropped.
std::vector<GroundPlane> fitPlanes(const Cloud::Ptr& cloud, const FloorRemovalConfig& config) {
  pcl::SACSegmentation<pcl::PointXYZ> segmentation;
  segmentation.setOptimizeCoefficients(true);
  segmentation.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  segmentation.setMethodType(pcl::SAC_RANSAC);
  segmentation.setAxis(Eigen::Vector3f::UnitZ());
  segmentation.setEpsAngle((config.max_slope_deg + config.slope_margin_deg) * kDegToRad);
  segmentation.setDistanceThreshold(config.fit_distance_m);
  segmentation.setMaxIterations(config.max_iterations);
  segmentation.setInputCloud(cloud);

  pcl::Indices pool(cloud->size());
  for (std::size_t i = 0; i < pool.size(); ++i) pool[i] = static_cast<pcl::index_t>(i);
  const auto min_cells = static_cast<std::size_t>(config.min_plane_cells);
  std::vector<std::uint8_t> used(cloud->size(), 0);
  std::vector<GroundPlane> planes;
  for (int attempt = 0; attempt < 4 * config.max_planes && pool.size() >= min_cells &&
                        planes.size() < static_cast<std::size_t>(config.max_planes);
       ++attempt) {
    const pcl::IndicesPtr group = attempt == 0 ? pcl::IndicesPtr(new pcl::Indices(pool))
                                               : largestGroup(*cloud, pool, config.link_m);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    if (group->size() >= min_cells) {
      const QuietPcl quiet;
      segmentation.setIndices(group);
      segmentation.segment(inliers, coefficients);
    }
    const bool found = inliers.indices.size() >= min_cells && coefficients.values.size() == 4;
    if (!found && attempt == 0) break;
    for (const pcl::index_t i : found ? inliers.indices : *group)
      used[static_cast<std::size_t>(i)] = 1;
    pool.erase(
        std::remove_if(pool.begin(), pool.end(),
                       [&](pcl::index_t i) { return used[static_cast<std::size_t>(i)] != 0; }),
        pool.end());
    if (!found) continue;
    GroundPlane plane = toGroundPlane(coefficients);
    if (plane.offset_m >= config.min_clearance_m) planes.push_back(std::move(plane));
  }
  return planes;
}

// A plane holds in the cells whose lowest point lies on it, those at a wall's foot included;
// each cell goes to its closest plane.
void assignFootprints(const Candidates& candidates, const FloorRemovalConfig& config,
                      std::vector<GroundPlane>& planes) {
  const auto inv_cell = static_cast<float>(1.0 / config.cell_m);
  const int side = 2 * config.footprint_margin_cells + 1;
  CellTable table(2 * candidates.lowest.size());
  std::vector<std::uint8_t> bits;  // per cell of the table: the planes it went to
  for (const Eigen::Vector3f& p : candidates.lowest) {
    auto best = static_cast<float>(config.fit_distance_m);
    std::size_t owner = planes.size();
    for (std::size_t k = 0; k < planes.size() && k < 8; ++k) {
      const float distance = std::abs(planes[k].normal.dot(p) + planes[k].offset_m);
      if (distance <= best) std::tie(best, owner) = std::make_pair(distance, k);
    }
    for (int d = 0; owner < planes.size() && d < side * side; ++d) {
      const CellIndex cell = cellOf(p, inv_cell) + CellIndex(d % side, d / side) -
                             CellIndex::Constant(config.footprint_margin_cells);
      const std::uint32_t slot = table.slot(cell);
      if (slot == bits.size()) bits.push_back(0);
      if (bits[slot] & (1u << owner)) continue;
      bits[slot] = static_cast<std::uint8_t>(bits[slot] | (1u << owner));
      planes[owner].footprint.push_back(cell);
    }
  }
}

// Points chained per x-y cell of the structure radius: is anything right above a point?
class NeighbourGrid {
 public:
  NeighbourGrid(const Points& points, const FloorRemovalConfig& config)
      : points_(points),
        config_(config),
        inv_cell_(static_cast<float>(1.0 / config.structure_radius_m)),
        table_(points.size() / 2),
        next_(points.size(), kNone) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!usable(points[i])) continue;
      const std::uint32_t slot = table_.slot(cellOf(points[i], inv_cell_));
      if (slot == head_.size()) head_.push_back(kNone);
      next_[i] = std::exchange(head_[slot], static_cast<std::uint32_t>(i));
    }
  }

  bool somethingAbove(const Eigen::Vector3f& p) const { return somethingAtRise(p, 1.0f); }
  bool somethingBelow(const Eigen::Vector3f& p) const { return somethingAtRise(p, -1.0f); }

 private:
  // A point `sign` * (structure_rise_m to probe_height_m) from p, within the radius in x-y.
  bool somethingAtRise(const Eigen::Vector3f& p, float sign) const {
    const double radius_sq = config_.structure_radius_m * config_.structure_radius_m;
    for (int d = 0; d < 9; ++d) {
      const std::uint32_t slot =
          table_.find(cellOf(p, inv_cell_) + CellIndex(d % 3 - 1, d / 3 - 1));
      for (std::uint32_t j = slot == kNone ? kNone : head_[slot]; j != kNone; j = next_[j]) {
        const float above = sign * (points_[j].z() - p.z());
        if (above > config_.structure_rise_m && above <= config_.probe_height_m &&
            (points_[j] - p).head<2>().squaredNorm() <= radius_sq) {
          return true;
        }
      }
    }
    return false;
  }

  const Points& points_;
  const FloorRemovalConfig& config_;
  float inv_cell_;
  CellTable table_;
  std::vector<std::uint32_t> head_;  // per cell: its last point; next_ chains to kNone
  std::vector<std::uint32_t> next_;  // per point: the cell's point before it
};

}  // namespace

void loadFloorRemovalConfig(ConfigReader& reader, FloorRemovalConfig& config) {
  enum class Range { kFinite, kNotNegative, kPositive };
  const struct {
    const char* key;
    double* value;
    Range range;
  } reals[] = {{"max_slope_deg", &config.max_slope_deg, Range::kNotNegative},
               {"slope_margin_deg", &config.slope_margin_deg, Range::kNotNegative},
               {"cell_m", &config.cell_m, Range::kPositive},
               {"probe_height_m", &config.probe_height_m, Range::kNotNegative},
               {"max_candidate_z_m", &config.max_candidate_z_m, Range::kFinite},
               {"near_radius_m", &config.near_radius_m, Range::kNotNegative},
               {"mount_height_m", &config.mount_height_m, Range::kNotNegative},
               {"fit_distance_m", &config.fit_distance_m, Range::kPositive},
               {"link_m", &config.link_m, Range::kPositive},
               {"min_clearance_m", &config.min_clearance_m, Range::kNotNegative},
               {"ground_distance_m", &config.ground_distance_m, Range::kPositive},
               {"near_distance_m", &config.near_distance_m, Range::kNotNegative},
               {"range_noise_m", &config.range_noise_m, Range::kNotNegative},
               {"noise_sigmas", &config.noise_sigmas, Range::kNotNegative},
               {"structure_radius_m", &config.structure_radius_m, Range::kPositive},
               {"structure_rise_m", &config.structure_rise_m, Range::kPositive}};
  const struct {
    const char* key;
    int* value;
    int min;
    int max;
  } integers[] = {{"max_planes", &config.max_planes, 1, 8},
                  {"max_iterations", &config.max_iterations, 1, 1000000},
                  {"min_plane_cells", &config.min_plane_cells, 3, 1000000},
                  {"footprint_margin_cells", &config.footprint_margin_cells, 0, 8}};
  for (const auto& real : reals) reader.get(real.key, *real.value);
  for (const auto& integer : integers) reader.get(integer.key, *integer.value);
  reader.rejectUnknownKeys();
  for (const auto& real : reals) {
    const double v = *real.value;
    if (!std::isfinite(v)) reader.fail(real.key, "must be finite");
    if (real.range == Range::kNotNegative && v < 0.0) reader.fail(real.key, "must not be negative");
    if (real.range == Range::kPositive && v <= 0.0) reader.fail(real.key, "must be positive");
  }
  for (const auto& integer : integers) {
    if (*integer.value < integer.min || *integer.value > integer.max) {
      reader.fail(integer.key, "must be in [" + std::to_string(integer.min) + ", " +
                                   std::to_string(integer.max) + "]");
    }
  }
  if (config.max_slope_deg > 60.0) reader.fail("max_slope_deg", "must be in [0, 60]");
}

Points toGravity(const Points& points_in_lidar, const Eigen::Matrix3f& R_gravity_lidar) {
  Points points_in_gravity(points_in_lidar.size());
  for (std::size_t i = 0; i < points_in_lidar.size(); ++i) {
    points_in_gravity[i] = R_gravity_lidar * points_in_lidar[i];
  }
  return points_in_gravity;
}

FloorRemovalResult removeFloor(const Points& points_in_gravity, const FloorRemovalConfig& config) {
  FloorRemovalResult result;
  const Candidates candidates = findCandidates(points_in_gravity, config);
  result.planes = fitPlanes(candidates.cloud, config);
  assignFootprints(candidates, config, result.planes);
  result.ground = classify(points_in_gravity, result.planes, config);
  for (const std::uint8_t label : result.ground) {
    if (label == 0) continue;
    ++result.ground_points;
    ++result.planes[label - 1u].inliers;
  }
  return result;
}

std::vector<std::uint8_t> classify(const Points& points_in_gravity,
                                   const std::vector<GroundPlane>& planes,
                                   const FloorRemovalConfig& config) {
  std::vector<std::uint8_t> ground(points_in_gravity.size(), 0);
  const std::size_t count = std::min<std::size_t>(planes.size(), 8);
  std::size_t cells = 0;
  for (std::size_t k = 0; k < count; ++k) cells += planes[k].footprint.size();
  // One bit per plane and cell: a point costs one lookup whatever the number of planes.
  CellTable table(cells);
  std::vector<std::uint8_t> plane_bits;
  for (std::size_t k = 0; k < count; ++k) {
    for (const CellIndex& cell : planes[k].footprint) {
      const std::uint32_t slot = table.slot(cell);
      if (slot == plane_bits.size()) plane_bits.push_back(0);
      plane_bits[slot] = static_cast<std::uint8_t>(plane_bits[slot] | (1u << k));
    }
  }
  const auto inv_cell = static_cast<float>(1.0 / config.cell_m);
  const auto noise = static_cast<float>(config.noise_sigmas * config.range_noise_m);
  std::vector<std::uint32_t> doubtful;  // ground by distance, off the plane beyond floor noise
  for (std::size_t i = 0; i < points_in_gravity.size(); ++i) {
    const Eigen::Vector3f& p = points_in_gravity[i];
    if (!usable(p)) continue;
    const std::uint32_t slot = table.find(cellOf(p, inv_cell));
    if (slot == kNone) continue;
    auto best = static_cast<float>(config.ground_distance_m);
    bool sure = false;
    for (std::size_t k = 0; k < count; ++k) {
      if ((plane_bits[slot] & (1u << k)) == 0) continue;
      const float along_normal = planes[k].normal.dot(p);
      const float distance = std::abs(along_normal + planes[k].offset_m);
      if (distance > best) continue;
      best = distance;
      ground[i] = static_cast<std::uint8_t>(k + 1);
      // Range noise moves a point along its beam, so off the plane by the beam's share along
      // the normal: most near the robot, little where beams graze the floor far away.
      sure = distance <=
             config.near_distance_m + noise * std::abs(along_normal) / std::max(p.norm(), 1e-3f);
    }
    if (ground[i] != 0 && !sure) doubtful.push_back(static_cast<std::uint32_t>(i));
  }
  // A floor hides what lies under it: a point with others right below it is a wall's face
  // (a top edge seen over an obstacle, lying by chance on a plane's extension). A wall's foot
  // lies as close to the floor as the floor's own far points: a point beyond the floor's noise
  // is ground only where nothing rises right above it.
  if (count == 0) return ground;
  const NeighbourGrid grid(points_in_gravity, config);
  for (std::size_t i = 0; i < points_in_gravity.size(); ++i) {
    if (ground[i] != 0 && grid.somethingBelow(points_in_gravity[i])) ground[i] = 0;
  }
  for (const std::uint32_t i : doubtful) {
    if (grid.somethingAbove(points_in_gravity[i])) ground[i] = 0;
  }
  return ground;
}

std::vector<std::uint8_t> groundUnderStructure(const Points& points_in_gravity,
                                               const std::vector<std::uint8_t>& ground,
                                               const FloorRemovalConfig& config) {
  std::vector<std::uint8_t> under(points_in_gravity.size(), 0);
  if (std::none_of(ground.begin(), ground.end(), [](std::uint8_t g) { return g != 0; })) {
    return under;
  }
  const NeighbourGrid grid(points_in_gravity, config);
  for (std::size_t i = 0; i < points_in_gravity.size(); ++i) {
    under[i] = ground[i] != 0 && grid.somethingAbove(points_in_gravity[i]);
  }
  return under;
}

}  // namespace mlm::leader
