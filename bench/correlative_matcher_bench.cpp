// The follower's correlative scan matcher on the Intel lab log (180 beams at 1 degree, SICK
// returns to 40 m), when benchdata is there: every 20th scan is matched to the 10 scans before
// it, placed at GMapping's corrected poses, from a prior 0.3 m and 0.2 rad off. Families:
//   CorrelativeTarget/ours                 likelihood grid + pyramid of the 10 scans' contours
//   CorrelativeMatch/ours/scan_to_scan     window +-0.5 m, +-0.4 rad
//   CorrelativeMatch/ours/loop_closure     window +-1 m, +-0.6 rad
//   CorrelativeMatch/ours/loop_closure_runner_up   the same, with the runner-up searched (0.3 m)
// Counters: mean score, translation error of the lattice pose [mm], and nodes scored.
// Without benchdata the suite reports an error and skips.
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/follower/correlative_matcher.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

namespace {

using mlm::Pose2;
using mlm::Vector2;
using mlm::follower::CorrelativeMatcher;
using mlm::follower::CorrelativeMatcherConfig;
using mlm::follower::CorrelativeSearchWindow;
using mlm::follower::ScanPoint;

struct MatchCase {
  std::vector<Vector2> target_in_map;  // densified contours of the 10 scans before
  std::vector<ScanPoint> source_points;
  Pose2 truth;  // GMapping's T_map_base of the source scan
  Pose2 prior;
};

mlm::follower::Scan scanOf(const mlm::LaserRecord& record) {
  mlm::follower::Scan scan{record.stamp_s,     record.angle_min_rad, record.angle_increment_rad,
                           record.range_min_m, record.range_max_m,   {}};
  for (const float range : record.ranges_m) {
    scan.ranges_m.push_back(!(range > 0.0f)               ? std::numeric_limits<float>::quiet_NaN()
                            : range >= record.range_max_m ? std::numeric_limits<float>::infinity()
                                                          : range);
  }
  return scan;
}

// The ScanPointsConfig that suits 180 beams (see correlative_matcher_test.cpp).
mlm::follower::ScanPointsConfig sparseScanPoints() {
  mlm::follower::ScanPointsConfig config;
  config.max_range_m = 40.0;
  config.normal_radius_m = 0.5;
  config.normal_half_window = 3;
  config.voxel_size_m = 0.05;
  return config;
}

const std::vector<MatchCase>& cases() {
  static const std::vector<MatchCase> all = [] {
    std::vector<MatchCase> result;
    const char* env = std::getenv("MLM_BENCHDATA");
    const std::string dir = env && *env ? env : MLM_SOURCE_DIR "/../shared/benchdata";
    const std::string path = dir + "/carmen_json_xiaofeng419/intel_corrected_log.json";
    if (!std::filesystem::exists(path)) return result;
    const mlm::LaserLog log = mlm::readLaserLog(path);
    mlm::follower::ScanPointsConfig dense = sparseScanPoints();
    dense.voxel_size_m = 0.0;
    for (std::size_t i = 10; i < log.records.size(); i += 20) {
      MatchCase match;
      for (std::size_t j = i - 10; j < i; ++j) {
        const Pose2& T_map_base = log.records[j].T_odom_base;  // GMapping's corrected pose
        std::vector<Vector2> in_map;
        for (const ScanPoint& point : mlm::follower::scanToPoints(
                 scanOf(log.records[j]), mlm::Pose3::Identity(), {}, dense)) {
          in_map.push_back(T_map_base * point.position);
        }
        const auto contour = mlm::follower::densifyContour(in_map, 0.5, 0.025);
        match.target_in_map.insert(match.target_in_map.end(), contour.begin(), contour.end());
      }
      match.source_points = mlm::follower::scanToPoints(
          scanOf(log.records[i]), mlm::Pose3::Identity(), {}, sparseScanPoints());
      match.truth = log.records[i].T_odom_base;
      match.prior = match.truth * mlm::makePose2(0.25, -0.15, 0.2);
      result.push_back(std::move(match));
    }
    return result;
  }();
  return all;
}

void CorrelativeTarget(benchmark::State& state) {
  if (cases().empty()) {
    state.SkipWithError("benchdata absent: set MLM_BENCHDATA");
    return;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const CorrelativeMatcher matcher(cases()[i++ % cases().size()].target_in_map,
                                     CorrelativeMatcherConfig{});
    benchmark::DoNotOptimize(matcher);
  }
}

void CorrelativeMatch(benchmark::State& state, CorrelativeSearchWindow window, double exclusion_m) {
  if (cases().empty()) {
    state.SkipWithError("benchdata absent: set MLM_BENCHDATA");
    return;
  }
  CorrelativeMatcherConfig config;
  config.runner_up_exclusion_m = exclusion_m;
  std::vector<CorrelativeMatcher> matchers;
  for (const MatchCase& match : cases())
    matchers.emplace_back(match.target_in_map, config);
  double score = 0.0;
  double error_mm = 0.0;
  double scored = 0.0;
  std::size_t found = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % cases().size();
    const auto result = matchers[k].match(cases()[k].source_points, cases()[k].prior, window);
    if (!result) continue;
    ++found;
    score += result->score;
    error_mm += 1e3 * (result->T_target_base.translation() - cases()[k].truth.translation()).norm();
    scored += static_cast<double>(result->candidates_scored);
  }
  const double n = static_cast<double>(std::max<std::size_t>(found, 1));
  state.counters["score"] = score / n;
  state.counters["error_mm"] = error_mm / n;
  state.counters["nodes"] = scored / n;
  state.counters["found"] =
      static_cast<double>(found) / static_cast<double>(std::max<std::size_t>(i, 1));
}

BENCHMARK(CorrelativeTarget)->Name("CorrelativeTarget/ours")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(CorrelativeMatch, scan_to_scan, CorrelativeSearchWindow{0.5, 0.5, 0.4}, 0.0)
    ->Name("CorrelativeMatch/ours/scan_to_scan")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(CorrelativeMatch, loop_closure, CorrelativeSearchWindow{1.0, 1.0, 0.6}, 0.0)
    ->Name("CorrelativeMatch/ours/loop_closure")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(CorrelativeMatch, loop_closure_runner_up, CorrelativeSearchWindow{1.0, 1.0, 0.6},
                  0.3)
    ->Name("CorrelativeMatch/ours/loop_closure_runner_up")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
