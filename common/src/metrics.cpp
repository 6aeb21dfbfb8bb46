#include "multilevel_mapping/common/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mlm {
namespace {

void requireSorted(const Trajectory& trajectory, const char* name) {
  for (std::size_t i = 1; i < trajectory.size(); ++i) {
    if (trajectory[i].stamp_s < trajectory[i - 1].stamp_s) {
      throw std::invalid_argument(std::string("associateByTime: ") + name +
                                  " stamps decrease at pose " + std::to_string(i));
    }
  }
}

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> associateByTime(const Trajectory& estimate,
                                                                 const Trajectory& ground_truth,
                                                                 double max_dt_s) {
  if (!(max_dt_s >= 0.0)) throw std::invalid_argument("associateByTime: max_dt_s must be >= 0");
  requireSorted(estimate, "estimate");
  requireSorted(ground_truth, "ground truth");
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (ground_truth.empty()) return pairs;
  const auto earlier = [](const StampedPose& pose, double stamp_s) {
    return pose.stamp_s < stamp_s;
  };
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const double stamp_s = estimate[i].stamp_s;
    const auto after =
        std::lower_bound(ground_truth.begin(), ground_truth.end(), stamp_s, earlier);
    std::size_t best = static_cast<std::size_t>(after - ground_truth.begin());
    // The nearest is the first pose at or after the stamp, or the one before it.
    if (best == ground_truth.size() ||
        (best > 0 && stamp_s - ground_truth[best - 1].stamp_s <=
                         ground_truth[best].stamp_s - stamp_s)) {
      --best;
    }
    if (std::abs(ground_truth[best].stamp_s - stamp_s) <= max_dt_s) pairs.emplace_back(i, best);
  }
  return pairs;
}

std::optional<AteResult> computeAte(const Trajectory& estimate, const Trajectory& ground_truth,
                                    double max_dt_s) {
  const auto pairs = associateByTime(estimate, ground_truth, max_dt_s);
  if (pairs.empty()) return std::nullopt;
  Vector3 sum_squared = Vector3::Zero();
  for (const auto& [estimate_index, truth_index] : pairs) {
    const Vector3 error = estimate[estimate_index].pose.translation() -
                          ground_truth[truth_index].pose.translation();
    sum_squared += error.cwiseAbs2();
  }
  const double n = static_cast<double>(pairs.size());
  AteResult result;
  result.x_m = std::sqrt(sum_squared.x() / n);
  result.y_m = std::sqrt(sum_squared.y() / n);
  result.z_m = std::sqrt(sum_squared.z() / n);
  result.xyz_m = std::sqrt(sum_squared.sum() / n);
  result.samples = pairs.size();
  return result;
}

std::optional<SummaryStats> summarize(std::vector<double> samples) {
  if (samples.empty()) return std::nullopt;
  if (std::any_of(samples.begin(), samples.end(), [](double v) { return std::isnan(v); })) {
    throw std::invalid_argument("summarize: a sample is NaN");
  }
  std::sort(samples.begin(), samples.end());
  const std::size_t n = samples.size();
  SummaryStats stats;
  stats.count = n;
  stats.median = n % 2 == 1 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
  // Integer ceil(0.99 n): floating point would round some n the wrong way.
  const std::size_t rank = (99 * n + 99) / 100;
  stats.p99 = samples[rank - 1];
  return stats;
}

}  // namespace mlm
