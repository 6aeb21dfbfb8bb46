#include "map_alignment_spectra.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mlm::base_station::detail {

std::vector<double> houghSpectrum(const std::vector<Vector2>& points, int bins, double rho_step_m) {
  std::vector<double> spectrum(static_cast<std::size_t>(bins), 0.0);
  if (points.empty()) return spectrum;
  // Rho about the centroid keeps the accumulator small; the spectrum does not depend on it.
  Vector2 centroid = Vector2::Zero();
  for (const Vector2& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  double radius = 0.0;
  for (const Vector2& p : points) radius = std::max(radius, (p - centroid).norm());
  const int half = static_cast<int>(std::ceil(radius / rho_step_m)) + 1;
  std::vector<int> accumulator(static_cast<std::size_t>(2 * half + 1));
  std::vector<Vector2> scaled;
  scaled.reserve(points.size());
  for (const Vector2& p : points) scaled.push_back((p - centroid) / rho_step_m);
  for (int k = 0; k < bins; ++k) {
    const double theta = M_PI * k / bins;
    const double c = std::cos(theta);
    const double s = std::sin(theta);
    std::fill(accumulator.begin(), accumulator.end(), 0);
    for (const Vector2& p : scaled) {
      ++accumulator[static_cast<std::size_t>(std::lround(p.x() * c + p.y() * s) + half)];
    }
    double sum = 0.0;
    for (const int count : accumulator) sum += static_cast<double>(count) * count;
    spectrum[static_cast<std::size_t>(k)] = sum;
  }
  const double max = *std::max_element(spectrum.begin(), spectrum.end());
  if (max > 0.0) {
    for (double& value : spectrum) value /= max;
  }
  return spectrum;
}

std::vector<double> circularCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n == 0 || b.size() != n) return {};
  const double mean_a = std::accumulate(a.begin(), a.end(), 0.0) / static_cast<double>(n);
  const double mean_b = std::accumulate(b.begin(), b.end(), 0.0) / static_cast<double>(n);
  std::vector<double> result(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += (a[(i + k) % n] - mean_a) * (b[i] - mean_b);
    result[k] = sum;
  }
  return result;
}

std::vector<Peak> topPeaks(const std::vector<double>& signal, int count, bool circular) {
  const int n = static_cast<int>(signal.size());
  std::vector<Peak> peaks;
  const auto at = [&](int i) {
    if (circular) return signal[static_cast<std::size_t>(((i % n) + n) % n)];
    return signal[static_cast<std::size_t>(std::clamp(i, 0, n - 1))];
  };
  for (int i = 0; i < n; ++i) {
    const double left = (circular || i > 0) ? at(i - 1) : -INFINITY;
    const double right = (circular || i < n - 1) ? at(i + 1) : -INFINITY;
    // >= on one side only, so that a flat top gives one peak.
    if (!(signal[static_cast<std::size_t>(i)] > left && signal[static_cast<std::size_t>(i)] >= right)) {
      continue;
    }
    Peak peak{static_cast<double>(i), signal[static_cast<std::size_t>(i)]};
    if (std::isfinite(left) && std::isfinite(right)) {
      const double curvature = left - 2.0 * peak.value + right;
      if (curvature < 0.0) peak.position += std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
    }
    peaks.push_back(peak);
  }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& x, const Peak& y) { return x.value > y.value; });
  if (static_cast<int>(peaks.size()) > count) peaks.resize(static_cast<std::size_t>(count));
  return peaks;
}

}  // namespace mlm::base_station::detail
