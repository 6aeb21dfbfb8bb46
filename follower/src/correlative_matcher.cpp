#include "multilevel_mapping/follower/correlative_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::follower {
namespace {

constexpr int kMaxLikelihood = 255;  // cells hold likelihood * 255, so that sums stay integers
constexpr int kMaxPyramidLevels = 16;
constexpr double kMaxCellsAcross = 65536.0;  // 3.3 km at 5 cm: a bigger target is a bug
constexpr int kMaxSourcePoints = std::numeric_limits<int>::max() / kMaxLikelihood;

void checkConfig(const CorrelativeMatcherConfig& config) {
  if (!(config.resolution_m > 0.0)) {
    throw std::invalid_argument("CorrelativeMatcher: resolution_m must be positive");
  }
  if (!(config.likelihood_sigma_m > 0.0)) {
    throw std::invalid_argument("CorrelativeMatcher: likelihood_sigma_m must be positive");
  }
  if (config.pyramid_levels < 1 || config.pyramid_levels > kMaxPyramidLevels) {
    throw std::invalid_argument("CorrelativeMatcher: pyramid_levels must be in [1, 16]");
  }
  if (!(config.min_score >= 0.0 && config.min_score <= 1.0)) {
    throw std::invalid_argument("CorrelativeMatcher: min_score must be in [0, 1]");
  }
}

void checkWindow(const CorrelativeSearchWindow& window) {
  for (const double half_width : {window.x_m, window.y_m, window.yaw_rad}) {
    if (!(half_width >= 0.0) || !std::isfinite(half_width)) {
      throw std::invalid_argument(
          "CorrelativeMatcher: a search window half-width is negative "
          "or not finite");
    }
  }
}

std::vector<Vector2> positionsOf(const PointMap2d& map) {
  std::vector<Vector2> positions;
  positions.reserve(map.size());
  for (const MapPoint& point : map.points()) positions.push_back(point.position);
  return positions;
}

// One cell of the Gaussian stamped around a target point: offset in a grid of `stride` columns.
struct KernelCell {
  std::ptrdiff_t offset;
  std::uint8_t value;
};

std::vector<KernelCell> gaussianKernel(const CorrelativeMatcherConfig& config, int reach,
                                       int stride) {
  const double inverse_two_sigma_squared =
      1.0 / (2.0 * config.likelihood_sigma_m * config.likelihood_sigma_m);
  std::vector<KernelCell> kernel;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      if (dx * dx + dy * dy > reach * reach) continue;
      const double squared_m = (dx * dx + dy * dy) * config.resolution_m * config.resolution_m;
      const auto value = static_cast<std::uint8_t>(
          std::lround(kMaxLikelihood * std::exp(-squared_m * inverse_two_sigma_squared)));
      if (value > 0) kernel.push_back({static_cast<std::ptrdiff_t>(dy) * stride + dx, value});
    }
  }
  return kernel;
}

// coarser(c) = max of finer over c + [0, 2 half)^2, from the four squares of `half` cells that
// make it up. Cells past the last row or column count as zero: they would be in the margin.
void maxPool(const std::uint8_t* finer, int stride, int rows, int half, std::uint8_t* coarser) {
  for (int row = 0; row < rows; ++row) {
    const std::uint8_t* a = finer + static_cast<std::size_t>(row) * stride;
    const std::uint8_t* b = row + half < rows ? a + static_cast<std::size_t>(half) * stride : a;
    std::uint8_t* out = coarser + static_cast<std::size_t>(row) * stride;
    for (int col = 0; col + half < stride; ++col) {
      out[col] = std::max(std::max(a[col], a[col + half]), std::max(b[col], b[col + half]));
    }
    for (int col = std::max(0, stride - half); col < stride; ++col)
      out[col] = std::max(a[col], b[col]);
  }
}

}  // namespace

void loadCorrelativeMatcherConfig(ConfigReader& reader, CorrelativeMatcherConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("likelihood_sigma_m", config.likelihood_sigma_m);
  reader.get("pyramid_levels", config.pyramid_levels);
  reader.get("min_score", config.min_score);
  reader.get("min_points", config.min_points);
  reader.get("max_step_range_m", config.max_step_range_m);
  reader.get("runner_up_exclusion_m", config.runner_up_exclusion_m);
  reader.get("runner_up_exclusion_rad", config.runner_up_exclusion_rad);
  reader.rejectUnknownKeys();
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (!(config.likelihood_sigma_m > 0.0)) reader.fail("likelihood_sigma_m", "must be positive");
  if (config.pyramid_levels < 1 || config.pyramid_levels > kMaxPyramidLevels) {
    reader.fail("pyramid_levels", "must be in [1, 16]");
  }
  if (!(config.min_score >= 0.0 && config.min_score <= 1.0)) {
    reader.fail("min_score", "must be in [0, 1]");
  }
  if (config.min_points < 1) reader.fail("min_points", "must be at least 1");
  if (!(config.max_step_range_m > 0.0)) reader.fail("max_step_range_m", "must be positive");
  if (!(config.runner_up_exclusion_m >= 0.0)) {
    reader.fail("runner_up_exclusion_m", "must not be negative");
  }
  if (!(config.runner_up_exclusion_rad >= 0.0)) {
    reader.fail("runner_up_exclusion_rad", "must not be negative");
  }
}

void loadCorrelativeSearchWindow(ConfigReader& reader, CorrelativeSearchWindow& window) {
  reader.get("x_m", window.x_m);
  reader.get("y_m", window.y_m);
  reader.get("yaw_rad", window.yaw_rad);
  reader.rejectUnknownKeys();
  if (!(window.x_m >= 0.0)) reader.fail("x_m", "must not be negative");
  if (!(window.y_m >= 0.0)) reader.fail("y_m", "must not be negative");
  if (!(window.yaw_rad >= 0.0)) reader.fail("yaw_rad", "must not be negative");
}

std::vector<Vector2> densifyContour(const std::vector<Vector2>& points_in_scan_order,
                                    double max_gap_m, double spacing_m) {
  if (!(spacing_m > 0.0)) throw std::invalid_argument("densifyContour: spacing_m must be positive");
  std::vector<Vector2> dense;
  dense.reserve(points_in_scan_order.size() * 2);
  for (std::size_t i = 0; i < points_in_scan_order.size(); ++i) {
    const Vector2& point = points_in_scan_order[i];
    if (i > 0) {
      const Vector2& previous = points_in_scan_order[i - 1];
      const double gap = (point - previous).norm();
      if (gap <= max_gap_m) {
        const int steps = static_cast<int>(std::ceil(gap / spacing_m));
        for (int k = 1; k < steps; ++k) {
          dense.push_back(previous + (point - previous) * (static_cast<double>(k) / steps));
        }
      }
    }
    dense.push_back(point);
  }
  return dense;
}

// One lattice node: a rotation and the lowest offset [cells] of the square of 2^level offsets
// it stands for; `sum` bounds the summed likelihood of every pose in that square from above.
struct CorrelativeMatcher::Candidate {
  int angle = -1;  // index into Search::cells; -1: none
  int x = 0;
  int y = 0;
  int sum = 0;
};

// The scan rotated by each angle of the lattice, as cells of the grid at the prior translation.
struct CorrelativeMatcher::Search {
  double first_yaw_rad = 0.0;
  double angular_step_rad = 0.0;
  std::vector<std::vector<Eigen::Array2i>> cells;  // per angle, per point
  int half_x = 0;                                  // window half-widths [cells]
  int half_y = 0;
  std::size_t scored = 0;
};

CorrelativeMatcher::CorrelativeMatcher(const PointMap2d& map_in_target,
                                       const CorrelativeMatcherConfig& config)
    : CorrelativeMatcher(positionsOf(map_in_target), config) {}

CorrelativeMatcher::CorrelativeMatcher(const std::vector<Vector2>& points_in_target,
                                       const CorrelativeMatcherConfig& config)
    : config_(config) {
  checkConfig(config_);
  if (points_in_target.empty()) return;
  // 1. Geometry: the points' bounding box, grown by the Gaussian's reach, and the pyramid's
  // margin around it. The lowest point lies at a cell centre, not on a border where rounding
  // would pick the cell.
  const double resolution = config_.resolution_m;
  const int reach = static_cast<int>(std::ceil(3.0 * config_.likelihood_sigma_m / resolution));
  Vector2 low = points_in_target.front();
  Vector2 high = low;
  for (const Vector2& point : points_in_target) {
    if (!point.allFinite())
      throw std::invalid_argument("CorrelativeMatcher: a target point is not finite");
    low = low.cwiseMin(point);
    high = high.cwiseMax(point);
  }
  if (((high - low) / resolution).maxCoeff() > kMaxCellsAcross) {
    throw std::invalid_argument("CorrelativeMatcher: the target spans more than 65536 cells");
  }
  origin_ = low - Vector2::Constant((reach + 0.5) * resolution);
  cols_ = static_cast<int>(std::floor((high.x() - origin_.x()) / resolution)) + 1 + reach;
  rows_ = static_cast<int>(std::floor((high.y() - origin_.y()) / resolution)) + 1 + reach;
  margin_ = 1 << (config_.pyramid_levels - 1);
  stride_ = cols_ + 2 * margin_;
  level_cells_ = static_cast<std::size_t>(stride_) * (rows_ + 2 * margin_);
  // Uninitialised: level 0 is zeroed, every cell of the others is written once.
  cells_.reset(new std::uint8_t[level_cells_ * static_cast<std::size_t>(config_.pyramid_levels)]);

  // 2. Level 0: each cell with a target point stamps the Gaussian; the nearest point wins.
  std::vector<std::size_t> hits;
  hits.reserve(points_in_target.size());
  for (const Vector2& point : points_in_target) {
    const Vector2 scaled = (point - origin_) / resolution;
    hits.push_back(static_cast<std::size_t>(static_cast<int>(scaled.y()) + margin_) * stride_ +
                   static_cast<std::size_t>(static_cast<int>(scaled.x()) + margin_));
  }
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  std::uint8_t* base = cells_.get();
  std::fill(base, base + level_cells_, std::uint8_t{0});
  const std::vector<KernelCell> kernel = gaussianKernel(config_, reach, stride_);
  for (const std::size_t index : hits) {
    for (const KernelCell& k : kernel) {
      std::uint8_t& cell = base[static_cast<std::ptrdiff_t>(index) + k.offset];
      cell = std::max(cell, k.value);
    }
  }

  // 3. The coarser levels, each from the one below.
  for (int level = 1; level < config_.pyramid_levels; ++level) {
    maxPool(cells_.get() + (level - 1) * level_cells_, stride_, rows_ + 2 * margin_,
            1 << (level - 1), cells_.get() + level * level_cells_);
  }
}

double CorrelativeMatcher::likelihood(const Vector2& point_in_target) const {
  if (empty()) return 0.0;
  const Vector2 scaled = (point_in_target - origin_) / config_.resolution_m;
  const double col = std::floor(scaled.x()) + margin_;
  const double row = std::floor(scaled.y()) + margin_;
  if (col < 0.0 || row < 0.0 || col >= stride_ || row >= rows_ + 2 * margin_) return 0.0;
  return cells_[static_cast<std::size_t>(row) * stride_ + static_cast<std::size_t>(col)] /
         static_cast<double>(kMaxLikelihood);
}

void CorrelativeMatcher::scoreCandidates(Search& search, int level,
                                         std::vector<Candidate>& candidates) const {
  const std::uint8_t* grid = cells_.get() + static_cast<std::size_t>(level) * level_cells_;
  const auto cols = static_cast<unsigned>(stride_);
  const auto rows = static_cast<unsigned>(rows_ + 2 * margin_);
  for (Candidate& candidate : candidates) {
    int sum = 0;
    const int shift_x = candidate.x + margin_;
    const int shift_y = candidate.y + margin_;
    for (const Eigen::Array2i& cell : search.cells[static_cast<std::size_t>(candidate.angle)]) {
      // Unsigned: a cell left of or below the grid wraps to a large index and reads as zero.
      const auto col = static_cast<unsigned>(cell.x() + shift_x);
      const auto row = static_cast<unsigned>(cell.y() + shift_y);
      if (col < cols && row < rows) sum += grid[row * cols + col];
    }
    candidate.sum = sum;
  }
  search.scored += candidates.size();
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.sum > b.sum; });
}

CorrelativeMatcher::Candidate CorrelativeMatcher::branchAndBound(
    Search& search, const std::vector<Candidate>& candidates, int level, int min_sum,
    const Candidate* excluded) const {
  // Inside the exclusion zone of a runner-up search: the whole square of a node at `level`.
  const auto isExcluded = [&](const Candidate& c, int size) {
    if (std::abs(c.angle - excluded->angle) * search.angular_step_rad >
        config_.runner_up_exclusion_rad) {
      return false;
    }
    const int far_x = std::max(std::abs(c.x - excluded->x), std::abs(c.x + size - 1 - excluded->x));
    const int far_y = std::max(std::abs(c.y - excluded->y), std::abs(c.y + size - 1 - excluded->y));
    return std::hypot(far_x, far_y) * config_.resolution_m <= config_.runner_up_exclusion_m;
  };
  Candidate best;
  best.sum = min_sum;
  for (const Candidate& candidate : candidates) {
    if (candidate.sum <= best.sum) break;  // sorted: no later node can do better
    if (excluded && isExcluded(candidate, 1 << level)) continue;
    if (level == 0) return candidate;
    const int half = 1 << (level - 1);
    std::vector<Candidate> children;
    children.reserve(4);
    for (const int dx : {0, half}) {
      for (const int dy : {0, half}) {
        if (candidate.x + dx > search.half_x || candidate.y + dy > search.half_y) continue;
        children.push_back({candidate.angle, candidate.x + dx, candidate.y + dy, 0});
      }
    }
    scoreCandidates(search, level - 1, children);
    const Candidate found = branchAndBound(search, children, level - 1, best.sum, excluded);
    if (found.angle >= 0 && found.sum > best.sum) best = found;
  }
  return best;
}

std::optional<CorrelativeMatch> CorrelativeMatcher::match(
    const std::vector<ScanPoint>& points_in_base, const Pose2& T_target_base_prior,
    const CorrelativeSearchWindow& window) const {
  std::vector<Vector2> positions;
  positions.reserve(points_in_base.size());
  for (const ScanPoint& point : points_in_base) positions.push_back(point.position);
  return match(positions, T_target_base_prior, window);
}

CorrelativeMatcher::Search CorrelativeMatcher::lattice(
    const std::vector<Vector2>& points_in_base, const Pose2& T_target_base_prior,
    const CorrelativeSearchWindow& window) const {
  // The angular step moves the farthest point by at most one cell.
  const double resolution = config_.resolution_m;
  double max_range = 0.0;
  for (const Vector2& point : points_in_base) {
    if (!point.allFinite())
      throw std::invalid_argument("CorrelativeMatcher: a source point is not finite");
    max_range = std::max(max_range, point.norm());
  }
  max_range = std::clamp(max_range, resolution, config_.max_step_range_m);
  const double max_step = std::acos(
      std::clamp(1.0 - resolution * resolution / (2.0 * max_range * max_range), -1.0, 1.0));
  const int half_angles = static_cast<int>(std::ceil(window.yaw_rad / max_step));
  Search search;
  search.angular_step_rad = half_angles > 0 ? window.yaw_rad / half_angles : max_step;
  search.first_yaw_rad = yawOf(T_target_base_prior) - half_angles * search.angular_step_rad;
  search.half_x = static_cast<int>(std::ceil(window.x_m / resolution));
  search.half_y = static_cast<int>(std::ceil(window.y_m / resolution));
  // Offsets are whole cells, so the cell of a point at any offset is its cell here plus it.
  const Vector2 translation = (T_target_base_prior.translation() - origin_) / resolution;
  search.cells.resize(static_cast<std::size_t>(2 * half_angles + 1));
  for (int k = 0; k <= 2 * half_angles; ++k) {
    const Eigen::Matrix2d R =
        Eigen::Rotation2Dd(search.first_yaw_rad + k * search.angular_step_rad).toRotationMatrix();
    std::vector<Eigen::Array2i>& cells = search.cells[static_cast<std::size_t>(k)];
    cells.reserve(points_in_base.size());
    for (const Vector2& point : points_in_base) {
      const Vector2 scaled = R * point / resolution + translation;
      cells.emplace_back(static_cast<int>(std::floor(scaled.x())),
                         static_cast<int>(std::floor(scaled.y())));
    }
  }
  return search;
}

std::optional<CorrelativeMatch> CorrelativeMatcher::match(
    const std::vector<Vector2>& points_in_base, const Pose2& T_target_base_prior,
    const CorrelativeSearchWindow& window) const {
  checkWindow(window);
  if (points_in_base.size() > static_cast<std::size_t>(kMaxSourcePoints)) {
    throw std::invalid_argument(
        "CorrelativeMatcher: more source points than the integer sums hold");
  }
  if (empty() ||
      points_in_base.size() < static_cast<std::size_t>(std::max(config_.min_points, 1))) {
    return std::nullopt;
  }
  // 1. The scan rotated by each angle of the lattice, in cells at the prior translation.
  Search search = lattice(points_in_base, T_target_base_prior, window);
  // 2. The coarsest nodes tile the window; branch and bound down from the best of them.
  const int top = config_.pyramid_levels - 1;
  std::vector<Candidate> roots;
  for (int k = 0; k < static_cast<int>(search.cells.size()); ++k) {
    for (int x = -search.half_x; x <= search.half_x; x += 1 << top) {
      for (int y = -search.half_y; y <= search.half_y; y += 1 << top) roots.push_back({k, x, y, 0});
    }
  }
  scoreCandidates(search, top, roots);
  const double full_sum = static_cast<double>(kMaxLikelihood) * points_in_base.size();
  const int min_sum = static_cast<int>(std::ceil(config_.min_score * full_sum));
  const Candidate best = branchAndBound(search, roots, top, min_sum - 1, nullptr);
  if (best.angle < 0) return std::nullopt;
  // 3. The lattice pose, and the best one away from it when asked.
  CorrelativeMatch result;
  const double resolution = config_.resolution_m;
  result.T_target_base = makePose2(T_target_base_prior.translation().x() + best.x * resolution,
                                   T_target_base_prior.translation().y() + best.y * resolution,
                                   search.first_yaw_rad + best.angle * search.angular_step_rad);
  result.score = best.sum / full_sum;
  if (config_.runner_up_exclusion_m > 0.0) {
    const Candidate runner_up = branchAndBound(search, roots, top, min_sum - 1, &best);
    if (runner_up.angle >= 0) result.runner_up_score = runner_up.sum / full_sum;
  }
  result.angular_step_rad = search.angular_step_rad;
  result.angles = search.cells.size();
  result.candidates_scored = search.scored;
  return result;
}

}  // namespace mlm::follower
