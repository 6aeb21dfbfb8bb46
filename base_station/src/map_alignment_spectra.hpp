// The Hough spectrum of Carpin's map merging, on point sets of occupied cells, its circular
// cross-correlation and the local maxima of that. Internal to mlm_map_alignment.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <vector>

namespace mlm::base_station::detail {

/// Hough spectrum of `points` [m] over `bins` normal directions in [0, pi), with rho binned at
/// `rho_step_m`: HS(k) = sum over rho of HT(rho, k)^2, scaled to a maximum of 1 (all zero when
/// there are no points).
std::vector<double> houghSpectrum(const std::vector<Vector2>& points, int bins, double rho_step_m);

/// Circular cross-correlation CC(k) = sum_i a[(i + k) mod n] * b[i] of two equally long signals
/// with their means removed: a peak at k means that b shifted by k overlays a.
std::vector<double> circularCorrelation(const std::vector<double>& a, const std::vector<double>& b);

/// A local maximum of a sampled signal.
struct Peak {
  double position = 0.0;  ///< sample index, refined by a parabola through the neighbours
  double value = 0.0;
};

/// The `count` highest local maxima, highest first; `circular` wraps the ends around.
std::vector<Peak> topPeaks(const std::vector<double>& signal, int count, bool circular);

}  // namespace mlm::base_station::detail
