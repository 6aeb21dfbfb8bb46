#include "multilevel_mapping/base_station/likelihood_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mlm::base_station {
namespace {

// Lower envelope of the parabolas (q - i)^2 + f[i] along one row (Felzenszwalb-Huttenlocher
// 2012, algorithm 1); `v` and `z` are scratch of n and n + 1 entries.
void distanceTransform1d(const float* f, int n, float* d, int* v, float* z) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  // With finite f every intersection s is finite, so z[0] = -inf stops the pop loop.
  auto intersection = [&](int q, int r) {
    return ((f[q] + static_cast<float>(q) * static_cast<float>(q)) -
            (f[r] + static_cast<float>(r) * static_cast<float>(r))) /
           static_cast<float>(2 * (q - r));
  };
  for (int q = 1; q < n; ++q) {
    float s = intersection(q, v[k]);
    while (s <= z[k]) {
      --k;
      s = intersection(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

double logLikelihoodAtDistance(const LikelihoodFieldConfig& config, double distance_m) {
  const double d = std::min(distance_m, config.max_distance_m);
  const double two_sigma2 = 2.0 * config.sigma_hit_m * config.sigma_hit_m;
  return std::log(config.z_hit * std::exp(-d * d / two_sigma2) +
                  config.z_rand / config.max_range_m);
}

float unknownLogLikelihood(const LikelihoodFieldConfig& config) {
  return static_cast<float>(logLikelihoodAtDistance(config, config.unknown_distance_m));
}

void loadLikelihoodFieldConfig(ConfigReader& reader, LikelihoodFieldConfig& config) {
  reader.get("z_hit", config.z_hit);
  reader.get("z_rand", config.z_rand);
  reader.get("sigma_hit_m", config.sigma_hit_m);
  reader.get("max_distance_m", config.max_distance_m);
  reader.get("max_range_m", config.max_range_m);
  reader.get("unknown_distance_m", config.unknown_distance_m);
  reader.get("occupied_thresh", config.occupied_thresh);
  reader.get("free_thresh", config.free_thresh);
  reader.rejectUnknownKeys();
  if (!(config.z_hit >= 0.0 && config.z_rand > 0.0)) {
    reader.fail("z_rand", "needs z_hit >= 0 and z_rand > 0");
  }
  if (!(config.sigma_hit_m > 0.0)) reader.fail("sigma_hit_m", "must be positive");
  if (!(config.max_distance_m > 0.0)) reader.fail("max_distance_m", "must be positive");
  if (!(config.max_range_m > 0.0)) reader.fail("max_range_m", "must be positive");
  if (!(config.unknown_distance_m >= 0.0)) reader.fail("unknown_distance_m", "must be >= 0");
  if (!(config.free_thresh > 0.0 && config.free_thresh <= config.occupied_thresh &&
        config.occupied_thresh < 1.0)) {
    reader.fail("free_thresh", "needs 0 < free_thresh <= occupied_thresh < 1");
  }
}

std::vector<float> squaredDistanceTransform(const std::vector<std::uint8_t>& occupied, int width,
                                            int height, float cap_squared) {
  const std::size_t w = static_cast<std::size_t>(width);
  const std::size_t h = static_cast<std::size_t>(height);
  std::vector<float> result(w * h, cap_squared);
  if (w == 0 || h == 0) return result;
  // Columns first by two sweeps (binary input: the 1D transform is a running distance), kept
  // row-major so that every pass reads memory in order; then the exact transform along rows.
  const int far = std::max(width, height) + 1;
  std::vector<int> run(w, far);
  std::vector<int> up(w * h);
  for (std::size_t r = 0; r < h; ++r) {
    for (std::size_t c = 0; c < w; ++c) {
      run[c] = occupied[r * w + c] ? 0 : std::min(run[c] + 1, far);
      up[r * w + c] = run[c];
    }
  }
  std::fill(run.begin(), run.end(), far);
  for (std::size_t r = h; r-- > 0;) {
    for (std::size_t c = 0; c < w; ++c) {
      run[c] = occupied[r * w + c] ? 0 : std::min(run[c] + 1, far);
      const float dy = static_cast<float>(std::min(run[c], up[r * w + c]));
      result[r * w + c] = std::min(dy * dy, cap_squared);
    }
  }
  // The cap keeps every value finite, so the envelope needs no infinities; a capped input
  // still gives exact output below the cap.
  std::vector<float> row(w);
  std::vector<int> v(w);
  std::vector<float> z(w + 1);
  for (std::size_t r = 0; r < h; ++r) {
    float* out = result.data() + r * w;
    std::copy(out, out + w, row.begin());
    distanceTransform1d(row.data(), width, out, v.data(), z.data());
    for (std::size_t c = 0; c < w; ++c) out[c] = std::min(out[c], cap_squared);
  }
  return result;
}

LikelihoodField::LikelihoodField(const OccupancyGrid& grid, const LikelihoodFieldConfig& config)
    : width_(grid.width()),
      height_(grid.height()),
      resolution_m_(grid.resolution()),
      T_map_grid_(grid.origin()) {
  if (!(config.sigma_hit_m > 0.0 && config.max_distance_m > 0.0 && config.max_range_m > 0.0 &&
        config.z_rand > 0.0)) {
    throw std::invalid_argument("LikelihoodField: sigma_hit, max_distance, max_range and z_rand "
                                "must be positive");
  }
  // Thresholds in log-odds, so that the cells are classified without exp().
  const float occupied_above = logOddsFromProbability(config.occupied_thresh);
  const float free_below = logOddsFromProbability(config.free_thresh);
  const std::vector<float>& cells = grid.cells();
  const std::size_t n = cells.size();
  std::vector<std::uint8_t> occupied(n);
  for (std::size_t i = 0; i < n; ++i) occupied[i] = cells[i] > occupied_above ? 1 : 0;

  // The transform gives integer squared distances, so the table maps through a small lookup of
  // log p per squared distance: no exp/log per cell.
  const double cap_cells = config.max_distance_m / resolution_m_;
  const int cap_squared = static_cast<int>(std::ceil(cap_cells * cap_cells));
  auto logP = [&](double distance_m) {
    return static_cast<float>(logLikelihoodAtDistance(config, distance_m));
  };
  std::vector<float> lookup(static_cast<std::size_t>(cap_squared) + 1);
  for (int i = 0; i <= cap_squared; ++i) {
    lookup[static_cast<std::size_t>(i)] = logP(std::sqrt(static_cast<double>(i)) * resolution_m_);
  }
  off_grid_log_likelihood_ = logP(config.unknown_distance_m);

  const std::vector<float> squared =
      squaredDistanceTransform(occupied, width_, height_, static_cast<float>(cap_squared));
  table_.resize(n);
  known_.assign(n, 0);
  free_cells_.clear();
  free_cells_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float l = cells[i];
    if (occupied[i] || (l < free_below && l != 0.0f)) {
      table_[i] = lookup[static_cast<std::size_t>(squared[i])];
      known_[i] = 1;
      if (!occupied[i]) free_cells_.push_back(static_cast<std::uint32_t>(i));
    } else {
      table_[i] = off_grid_log_likelihood_;  // unknown
    }
  }
}

bool LikelihoodField::knownAt(const Vector2& point_in_map) const {
  const Vector2 in_grid = T_map_grid_.inverse() * point_in_map / resolution_m_;
  const int col = static_cast<int>(std::floor(in_grid.x()));
  const int row = static_cast<int>(std::floor(in_grid.y()));
  if (col < 0 || row < 0 || col >= width_ || row >= height_) return false;
  return known_[static_cast<std::size_t>(row) * static_cast<std::size_t>(width_) +
                static_cast<std::size_t>(col)] != 0;
}

float LikelihoodField::logLikelihoodAt(const Vector2& point_in_map) const {
  const Vector2 in_grid = T_map_grid_.inverse() * point_in_map / resolution_m_;
  return logLikelihood(static_cast<int>(std::floor(in_grid.x())),
                       static_cast<int>(std::floor(in_grid.y())));
}

Vector2 LikelihoodField::cellCenterInMap(std::uint32_t index) const {
  const double col = static_cast<double>(index % static_cast<std::uint32_t>(width_));
  const double row = static_cast<double>(index / static_cast<std::uint32_t>(width_));
  return T_map_grid_ * Vector2((col + 0.5) * resolution_m_, (row + 0.5) * resolution_m_);
}

}  // namespace mlm::base_station
