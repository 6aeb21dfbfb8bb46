// A correlative scan matcher (Olson 2009, "Real-time correlative scan matching"), searched by
// branch and bound over a pyramid of max-pooled grids (Hess et al. 2016, Cartographer's
// FastCorrelativeScanMatcher2D): the best pose of a scan over a whole window of x, y and yaw,
// exact on the search lattice, for priors too poor for ICP (raw odometry, loop closures). Its
// result is a lattice pose (to a cell and an angular step); `matchScan` refines it. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/follower/point_map.hpp"
#include "multilevel_mapping/follower/scan_matcher.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace mlm::follower {

struct CorrelativeMatcherConfig {
  double resolution_m = 0.05;  ///< [m] cell of the likelihood grid = translation step
  /// [m] std-dev of the Gaussian around each target point; the likelihood is
  /// exp(-d^2 / (2 sigma^2)) of the distance d to the nearest target point, cut at 3 sigma.
  double likelihood_sigma_m = 0.05;
  /// Grids in the pyramid: the coarsest max-pools 2^(levels-1) cells. More levels prune larger
  /// windows earlier; each costs one grid of memory and build time.
  int pyramid_levels = 5;
  double min_score = 0.5;  ///< a best mean likelihood below this is no match (nullopt)
  int min_points = 10;     ///< fewer source points: no match
  /// [m] range for the angular step acos(1 - r^2 / (2 d^2)) (r: resolution_m): the largest
  /// source range, but at most this, so that a few far returns do not multiply the angles.
  double max_step_range_m = 30.0;
  /// [m] > 0: also search the best pose farther than this (or runner_up_exclusion_rad) from the
  /// match, as `CorrelativeMatch::runner_up_score`; a score close to the best one means that the
  /// scan fits the target in two places (a corridor). 0: not searched (searching it costs
  /// about as much again as the match, more where the scan fits in many places).
  double runner_up_exclusion_m = 0.0;
  double runner_up_exclusion_rad = 0.1;  ///< [rad] see runner_up_exclusion_m
};

/// Reads the keys of CorrelativeMatcherConfig; throws InputError on an unknown key or a bad value.
void loadCorrelativeMatcherConfig(ConfigReader& reader, CorrelativeMatcherConfig& config);

/// Half-widths of the search around the prior: the lattice covers prior +- these.
struct CorrelativeSearchWindow {
  double x_m = 0.5;      ///< [m] along the target frame's x
  double y_m = 0.5;      ///< [m] along the target frame's y
  double yaw_rad = 0.4;  ///< [rad]
};

/// Reads the keys of CorrelativeSearchWindow; throws InputError on an unknown key or a negative
/// half-width.
void loadCorrelativeSearchWindow(ConfigReader& reader, CorrelativeSearchWindow& window);

/// The best lattice pose of a scan.
struct CorrelativeMatch {
  Pose2 T_target_base = Pose2::Identity();  ///< the scan's pose in the target frame
  double score = 0.0;  ///< mean likelihood of the source points there, in [0, 1]
  /// Best score outside the exclusion zone around the match, when searched (see
  /// runner_up_exclusion_m); 0 when not searched or when nothing there reaches min_score.
  double runner_up_score = 0.0;
  double angular_step_rad = 0.0;      ///< [rad] of the lattice; translation step: resolution_m
  std::size_t angles = 0;             ///< rotations of the scan searched
  std::size_t candidates_scored = 0;  ///< lattice nodes scored, all pyramid levels together
};

/// Inserts points along the segments joining consecutive `points_in_scan_order` that are at
/// most `max_gap_m` apart, every `spacing_m`: a wall seen by sparse beams becomes a line in the
/// likelihood grid rather than a row of dots. Returns the points and the inserted ones, in
/// order. Throws std::invalid_argument on a non-positive spacing.
std::vector<Vector2> densifyContour(const std::vector<Vector2>& points_in_scan_order,
                                    double max_gap_m, double spacing_m);

/// A likelihood grid of target points and its max-pooled pyramid; immutable once built, so one
/// target serves many matches (and threads); movable, not copyable. Frames: the grid lies in the
/// target's frame.
class CorrelativeMatcher {
 public:
  /// Builds the grids from `points_in_target` (densified with densifyContour when they are
  /// sparse). An empty target gives a matcher that never matches. Throws std::invalid_argument
  /// on a non-positive resolution or sigma, fewer than 1 or more than 16 pyramid levels, a
  /// min_score outside [0, 1], a non-finite point, or a target more than 65536 cells across.
  CorrelativeMatcher(const std::vector<Vector2>& points_in_target,
                     const CorrelativeMatcherConfig& config);
  /// The map's points as the target.
  CorrelativeMatcher(const PointMap2d& map_in_target, const CorrelativeMatcherConfig& config);

  /// The pose of `points_in_base` with the best score over the lattice around
  /// `T_target_base_prior` within `window`; nullopt when the target is empty, there are fewer
  /// than min_points, or no lattice pose reaches min_score. Throws std::invalid_argument on a
  /// negative or non-finite window or a non-finite point.
  std::optional<CorrelativeMatch> match(const std::vector<Vector2>& points_in_base,
                                        const Pose2& T_target_base_prior,
                                        const CorrelativeSearchWindow& window) const;
  std::optional<CorrelativeMatch> match(const std::vector<ScanPoint>& points_in_base,
                                        const Pose2& T_target_base_prior,
                                        const CorrelativeSearchWindow& window) const;

  /// Likelihood in [0, 1] of the finest grid at a point of the target frame (0 off the grid).
  double likelihood(const Vector2& point_in_target) const;
  bool empty() const { return cells_ == nullptr; }
  const CorrelativeMatcherConfig& config() const { return config_; }

 private:
  struct Candidate;
  struct Search;
  Search lattice(const std::vector<Vector2>& points_in_base, const Pose2& T_target_base_prior,
                 const CorrelativeSearchWindow& window) const;
  void scoreCandidates(Search& search, int level, std::vector<Candidate>& candidates) const;
  Candidate branchAndBound(Search& search, const std::vector<Candidate>& candidates, int level,
                           int min_sum, const Candidate* excluded) const;

  CorrelativeMatcherConfig config_;
  Vector2 origin_ = Vector2::Zero();  // target-frame corner of cell (0, 0)
  int cols_ = 0;                      // cells with target likelihood, margins excluded
  int rows_ = 0;
  int margin_ = 0;
  int stride_ = 0;               // cols_ + 2 * margin_
  std::size_t level_cells_ = 0;  // stride_ * (rows_ + 2 * margin_)
  // The levels one after the other, finest first, likelihood * 255. Level h holds, per cell c,
  // the largest likelihood of the cells c + [0, 2^h)^2; all share one layout, with `margin_`
  // cells around the target's, so that a node's square may start left of or below the target.
  std::unique_ptr<std::uint8_t[]> cells_;
};

}  // namespace mlm::follower
