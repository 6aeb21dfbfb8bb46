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

std::vector<double> trajectoryJumps(const Trajectory& ground_truth, double max_step_m) {
  if (!(max_step_m > 0.0)) throw std::invalid_argument("trajectoryJumps: max_step_m must be positive");
  requireSorted(ground_truth, "ground truth");
  std::vector<double> jumps;
  for (std::size_t i = 1; i < ground_truth.size(); ++i) {
    const Vector3 step = ground_truth[i].pose.translation() - ground_truth[i - 1].pose.translation();
    if (step.head<2>().norm() > max_step_m) jumps.push_back(ground_truth[i].stamp_s);
  }
  return jumps;
}

std::optional<double> timeToFind(const Trajectory& estimate, const Trajectory& ground_truth,
                                 double from_s, double until_s, const FoundTolerance& tolerance,
                                 double max_dt_s) {
  const auto pairs = associateByTime(estimate, ground_truth, max_dt_s);
  std::vector<std::pair<double, bool>> found;  // (stamp, within tolerance), in time order
  for (const auto& [estimate_index, truth_index] : pairs) {
    const double stamp_s = estimate[estimate_index].stamp_s;
    if (stamp_s < from_s || stamp_s >= until_s) continue;
    const Pose3& pose = estimate[estimate_index].pose;
    const Pose3& truth = ground_truth[truth_index].pose;
    const double dxy = (pose.translation() - truth.translation()).head<2>().norm();
    const double dyaw = std::abs(wrapAngle(yawOf(toPose2(pose)) - yawOf(toPose2(truth))));
    found.emplace_back(stamp_s, dxy <= tolerance.position_m && dyaw <= tolerance.yaw_rad);
  }
  const bool window_ends_run = estimate.empty() || estimate.back().stamp_s < until_s;
  for (std::size_t first = 0; first < found.size(); ++first) {
    if (!found[first].second) continue;
    const double hold_until_s = found[first].first + tolerance.hold_s;
    if (hold_until_s >= until_s) return std::nullopt;  // cannot hold within the window
    bool held = true;
    std::size_t i = first + 1;
    for (; i < found.size() && found[i].first <= hold_until_s; ++i) {
      if (!found[i].second) {
        held = false;
        break;
      }
    }
    // The hold must be seen to its end, unless the run itself ended before.
    const bool seen_to_end = i < found.size() || window_ends_run;
    if (held && seen_to_end) return found[first].first - from_s;
    if (!held) first = i;  // no pose before the miss can start a hold that spans it
  }
  return std::nullopt;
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
