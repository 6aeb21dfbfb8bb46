// The likelihood-field range sensor model (Thrun, Burgard, Fox: Probabilistic Robotics, 6.4) of
// one level's occupancy grid, precomputed as a table of log-likelihoods per cell. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <cstdint>
#include <vector>

namespace mlm::base_station {

/// Parameters of the likelihood-field model. A beam endpoint at distance d from the nearest
/// occupied cell has p = z_hit * exp(-d^2 / (2 sigma_hit^2)) + z_rand / max_range_m (the
/// unnormalised Gaussian of ROS amcl's likelihood_field model), d capped at max_distance_m.
struct LikelihoodFieldConfig {
  double z_hit = 0.95;            ///< weight of the Gaussian around the nearest obstacle
  double z_rand = 0.05;           ///< weight of the uniform random-measurement part
  double sigma_hit_m = 0.2;       ///< std of the endpoint around the obstacle [m]
  double max_distance_m = 1.0;    ///< distances are capped here (amcl laser_likelihood_max_dist) [m]
  double max_range_m = 12.0;      ///< range of the scanner, sets the density z_rand / max_range [m]
  /// Endpoints in unknown cells or off the grid are scored as if they lay this far from the
  /// nearest obstacle [m]; capped at max_distance_m. The default (= max_distance_m) is amcl's
  /// likelihood_field behaviour off the map; 0 would treat unknown space as an obstacle.
  double unknown_distance_m = 1.0;
  double occupied_thresh = 0.65;  ///< a cell is occupied above this probability (map_server)
  double free_thresh = 0.196;     ///< a cell is free below this probability (map_server)
};

/// Fills `config` from a YAML section; throws InputError on unknown keys or bad values.
void loadLikelihoodFieldConfig(ConfigReader& reader, LikelihoodFieldConfig& config);

/// log p of an endpoint in an unknown cell or off the grid (at unknown_distance_m).
float unknownLogLikelihood(const LikelihoodFieldConfig& config);

/// log p of an endpoint at `distance_m` [m] from the nearest obstacle (capped at
/// max_distance_m).
double logLikelihoodAtDistance(const LikelihoodFieldConfig& config, double distance_m);

/// The log-likelihood table of one grid. Built in O(cells) with the exact Euclidean distance
/// transform of Felzenszwalb and Huttenlocher; the grid itself is not kept.
class LikelihoodField {
 public:
  LikelihoodField() = default;
  /// Throws std::invalid_argument when the config is inconsistent (checked by the loader).
  LikelihoodField(const OccupancyGrid& grid, const LikelihoodFieldConfig& config);

  int width() const { return width_; }    ///< columns
  int height() const { return height_; }  ///< rows
  double resolution() const { return resolution_m_; }  ///< [m] per cell
  /// Pose of the grid frame in `map`, as the grid's origin.
  const Pose2& T_map_grid() const { return T_map_grid_; }

  /// log p of an endpoint in the cell (col, row); the unknown value off the grid.
  float logLikelihood(int col, int row) const {
    if (col < 0 || row < 0 || col >= width_ || row >= height_) return off_grid_log_likelihood_;
    return table_[static_cast<std::size_t>(row) * static_cast<std::size_t>(width_) +
                  static_cast<std::size_t>(col)];
  }
  /// log p of an endpoint at a point in `map`.
  float logLikelihoodAt(const Vector2& point_in_map) const;
  /// Whether the cell under a point in `map` was observed (free or occupied); false off the grid.
  bool knownAt(const Vector2& point_in_map) const;
  /// log p given to endpoints off the grid and in unknown cells.
  float offGridLogLikelihood() const { return off_grid_log_likelihood_; }
  /// Row-major table, row 0 first: the hot loop of the localizer reads it directly.
  const float* table() const { return table_.data(); }

  /// Row-major indices of the free cells (for sampling poses in free space).
  const std::vector<std::uint32_t>& freeCells() const { return free_cells_; }
  /// Centre of a cell in `map`.
  Vector2 cellCenterInMap(std::uint32_t index) const;

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_m_ = 0.05;
  Pose2 T_map_grid_ = Pose2::Identity();
  float off_grid_log_likelihood_ = 0.0f;
  std::vector<float> table_;
  std::vector<std::uint8_t> known_;  // per cell: observed
  std::vector<std::uint32_t> free_cells_;
};

/// Exact squared Euclidean distance transform (Felzenszwalb-Huttenlocher) in cell units: element
/// i is the squared distance from cell i to the nearest cell with `occupied[...] != 0`, or
/// `cap_squared` where that is larger (also when no cell is occupied). Row-major, `width`
/// columns; exposed for tests.
std::vector<float> squaredDistanceTransform(const std::vector<std::uint8_t>& occupied, int width,
                                            int height, float cap_squared);

}  // namespace mlm::base_station
