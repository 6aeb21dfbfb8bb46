#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/relations.hpp"
#include "multilevel_mapping/follower/correlative_matcher.hpp"
#include "multilevel_mapping/follower/scan_graph.hpp"
#include "benchdata.hpp"
#include "segment_world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <random>

namespace mlm::follower {
namespace {

using test::Segment;

// A scan as the Intel log's SICK takes them: 180 beams at 1 degree, from -90 degrees.
Scan scanOf(const std::vector<Segment>& walls, const Pose2& T_map_base, double noise_sigma_m,
            std::uint32_t seed) {
  std::mt19937 rng(seed);
  return test::scanOf(walls, T_map_base, test::sickLayout(), noise_sigma_m, rng);
}

// An L-shaped room with a pillar: every direction constrained.
std::vector<Segment> room() {
  return {{{-3, -2}, {5, -2}},  {{5, -2}, {5, 1}},        {{5, 1}, {1, 1}},
          {{1, 1}, {1, 4}},     {{1, 4}, {-3, 4}},        {{-3, 4}, {-3, -2}},
          {{-1, 0}, {-0.6, 0}}, {{-0.6, 0}, {-0.6, 0.4}}, {{-0.6, 0.4}, {-1, 0.4}},
          {{-1, 0.4}, {-1, 0}}};
}

// A straight corridor along x, 2 m wide, far longer than the scan's range.
std::vector<Segment> corridor() { return {{{-50, -1}, {50, -1}}, {{-50, 1}, {50, 1}}}; }

// What works for 180-beam scans at 1 degree (the defaults suit 720 beams at 0.5 degree): a
// wider normal radius, since neighbours at 10 m lie 17 cm apart, over fewer beams.
ScanPointsConfig sparseScanPoints() {
  ScanPointsConfig config;
  config.max_range_m = 40.0;
  config.normal_radius_m = 0.5;
  config.normal_half_window = 3;
  config.voxel_size_m = 0.05;
  return config;
}

std::vector<Vector2> positionsOf(const std::vector<ScanPoint>& points) {
  std::vector<Vector2> positions;
  for (const ScanPoint& point : points) positions.push_back(point.position);
  return positions;
}

// The target of one scan taken at the target frame's origin: its returns joined into lines.
struct ScanTarget {
  std::vector<Vector2> contour;
  PointMap2d map{0.25};
};

ScanTarget targetOf(const Scan& scan) {
  ScanPointsConfig dense = sparseScanPoints();
  dense.voxel_size_m = 0.0;
  const std::vector<ScanPoint> points = scanToPoints(scan, Pose3::Identity(), Attitude{}, dense);
  ScanTarget target;
  target.contour = densifyContour(positionsOf(points), 0.5, 0.025);
  for (const ScanPoint& point : points) target.map.add({point.position, point.normal});
  return target;
}

double translationError(const Pose2& a, const Pose2& b) {
  return (a.translation() - b.translation()).norm();
}
double yawError(const Pose2& a, const Pose2& b) { return std::abs(wrapAngle(yawOf(a) - yawOf(b))); }

Eigen::Matrix3d weakPrior() { return Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal(); }

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

TEST(CorrelativeMatcher, RecoversAPoseFarOutsideTheIcpBasinAndIcpRefinesIt) {
  const ScanTarget target = targetOf(scanOf(room(), Pose2::Identity(), 0.01, 1));
  const Pose2 truth = makePose2(0.7, -0.4, 0.35);
  const std::vector<ScanPoint> points = scanToPoints(
      scanOf(room(), truth, 0.01, 2), Pose3::Identity(), Attitude{}, sparseScanPoints());
  const Pose2 prior = truth * makePose2(0.6, -0.8, -0.5);  // 1.0 m and 0.5 rad off
  const CorrelativeMatcher matcher(target.contour, CorrelativeMatcherConfig{});
  const auto coarse = matcher.match(points, prior, {1.2, 1.2, 0.6});
  ASSERT_TRUE(coarse);
  EXPECT_GT(coarse->score, 0.8);
  // On the lattice: within a cell and an angular step, a few of each with the noise.
  EXPECT_LT(translationError(coarse->T_target_base, truth), 0.06);
  EXPECT_LT(yawError(coarse->T_target_base, truth), 3.0 * coarse->angular_step_rad);
  // ICP from the odometry guess stays off; from the correlative pose it lands.
  const MatchResult from_prior =
      matchScan(points, target.map, prior, weakPrior(), ScanMatcherConfig{});
  EXPECT_GT(translationError(from_prior.T_map_base, truth), 0.1);
  const MatchResult refined =
      matchScan(points, target.map, coarse->T_target_base, weakPrior(), ScanMatcherConfig{});
  ASSERT_TRUE(refined.ok());
  EXPECT_LT(translationError(refined.T_map_base, truth), 0.005);
  EXPECT_LT(yawError(refined.T_map_base, truth), 0.002);
  std::printf(
      "recovery from 1.0 m / 0.5 rad: lattice %.1f mm %.2f mrad (step %.2f mrad, score "
      "%.3f), refined %.2f mm %.3f mrad\n",
      1e3 * translationError(coarse->T_target_base, truth),
      1e3 * yawError(coarse->T_target_base, truth), 1e3 * coarse->angular_step_rad, coarse->score,
      1e3 * translationError(refined.T_map_base, truth), 1e3 * yawError(refined.T_map_base, truth));
}

TEST(CorrelativeMatcher, BranchAndBoundFindsTheExhaustiveSearchsBest) {
  const ScanTarget target = targetOf(scanOf(room(), Pose2::Identity(), 0.01, 3));
  const std::vector<Vector2> points =
      positionsOf(scanToPoints(scanOf(room(), makePose2(0.3, 0.2, -0.2), 0.02, 4),
                               Pose3::Identity(), Attitude{}, sparseScanPoints()));
  CorrelativeMatcherConfig exhaustive;
  exhaustive.pyramid_levels = 1;  // every lattice pose scored
  const CorrelativeSearchWindow window{0.5, 0.5, 0.3};
  const auto reference =
      CorrelativeMatcher(target.contour, exhaustive).match(points, Pose2::Identity(), window);
  ASSERT_TRUE(reference);
  for (const int levels : {2, 4, 6, 8}) {
    const std::size_t most_scored =
        levels >= 4 ? reference->candidates_scored / 4 : reference->candidates_scored;
    CorrelativeMatcherConfig config;
    config.pyramid_levels = levels;
    const auto found =
        CorrelativeMatcher(target.contour, config).match(points, Pose2::Identity(), window);
    ASSERT_TRUE(found) << levels;
    EXPECT_DOUBLE_EQ(found->score, reference->score) << levels;
    EXPECT_TRUE(found->T_target_base.isApprox(reference->T_target_base, 1e-12)) << levels;
    EXPECT_LT(found->candidates_scored, most_scored) << levels;
  }
}

TEST(CorrelativeMatcher, EmptyOrForeignTargetGivesNoMatch) {
  const std::vector<ScanPoint> points =
      scanToPoints(scanOf(room(), Pose2::Identity(), 0.01, 5), Pose3::Identity(), Attitude{},
                   sparseScanPoints());
  const CorrelativeSearchWindow window{0.5, 0.5, 0.4};
  EXPECT_FALSE(
      CorrelativeMatcher(std::vector<Vector2>{}, {}).match(points, Pose2::Identity(), window));
  EXPECT_FALSE(CorrelativeMatcher(PointMap2d(), {}).match(points, Pose2::Identity(), window));
  // A different place: scattered posts, nothing like the room's walls.
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> coordinate(-6.0, 6.0);
  std::vector<Vector2> posts;
  for (int i = 0; i < 60; ++i) posts.emplace_back(coordinate(rng), coordinate(rng));
  const CorrelativeMatcher foreign(posts, CorrelativeMatcherConfig{});
  EXPECT_FALSE(foreign.match(points, Pose2::Identity(), window));
  CorrelativeMatcherConfig accept_all;
  accept_all.min_score = 0.0;
  const auto forced =
      CorrelativeMatcher(posts, accept_all).match(points, Pose2::Identity(), window);
  ASSERT_TRUE(forced);
  EXPECT_LT(forced->score, 0.2);
  // Too few points.
  const ScanTarget target = targetOf(scanOf(room(), Pose2::Identity(), 0.01, 7));
  const std::vector<ScanPoint> few(points.begin(), points.begin() + 5);
  EXPECT_FALSE(CorrelativeMatcher(target.contour, {}).match(few, Pose2::Identity(), window));
}

TEST(CorrelativeMatcher, CorridorMatchesAlongItsAxisEquallyWell) {
  const ScanTarget target = targetOf(scanOf(corridor(), Pose2::Identity(), 0.01, 8));
  const std::vector<ScanPoint> points =
      scanToPoints(scanOf(corridor(), makePose2(0.3, 0.1, 0.05), 0.01, 9), Pose3::Identity(),
                   Attitude{}, sparseScanPoints());
  CorrelativeMatcherConfig config;
  config.runner_up_exclusion_m = 0.2;
  const auto found =
      CorrelativeMatcher(target.contour, config).match(points, Pose2::Identity(), {0.5, 0.5, 0.3});
  ASSERT_TRUE(found);
  EXPECT_NEAR(found->T_target_base.translation().y(), 0.1, 0.06);  // across: constrained
  EXPECT_GT(found->runner_up_score, 0.95 * found->score);          // along: ambiguous
  // In the room the runner-up is clearly worse.
  const ScanTarget room_target = targetOf(scanOf(room(), Pose2::Identity(), 0.01, 10));
  const std::vector<ScanPoint> room_points =
      scanToPoints(scanOf(room(), makePose2(0.3, 0.1, 0.05), 0.01, 11), Pose3::Identity(),
                   Attitude{}, sparseScanPoints());
  const auto unique = CorrelativeMatcher(room_target.contour, config)
                          .match(room_points, Pose2::Identity(), {0.5, 0.5, 0.3});
  ASSERT_TRUE(unique);
  EXPECT_LT(unique->runner_up_score, 0.8 * unique->score);
}

TEST(CorrelativeMatcher, LikelihoodIsOneOnTargetPointsAndFallsOffAsTheGaussian) {
  const CorrelativeMatcher matcher(std::vector<Vector2>{Vector2(1.025, 2.025)},
                                   CorrelativeMatcherConfig{});
  EXPECT_DOUBLE_EQ(matcher.likelihood(Vector2(1.025, 2.025)), 1.0);
  EXPECT_NEAR(matcher.likelihood(Vector2(1.075, 2.025)), std::exp(-0.5), 0.01);  // one sigma
  EXPECT_EQ(matcher.likelihood(Vector2(1.5, 2.0)), 0.0);
  EXPECT_EQ(matcher.likelihood(Vector2(-100.0, 2.0)), 0.0);
}

TEST(CorrelativeMatcher, DensifyContourJoinsOnlyCloseNeighbours) {
  const std::vector<Vector2> dense =
      densifyContour({Vector2(0, 0), Vector2(0.1, 0), Vector2(2.0, 0)}, 0.5, 0.025);
  ASSERT_EQ(dense.size(), 6u);  // 3 inserted in the 0.1 m gap, none in the 1.9 m one
  EXPECT_TRUE(dense[1].isApprox(Vector2(0.025, 0)));
  EXPECT_TRUE(dense.back().isApprox(Vector2(2.0, 0)));
  EXPECT_THROW(densifyContour({}, 0.5, 0.0), std::invalid_argument);
}

// A scan-to-scan window (+-0.5 m, +-0.4 rad) and a loop-closure one (+-1 m, +-0.6 rad), on a
// 180-beam scan. Printed for the record; the bounds are loose, for slow and Debug builds.
TEST(CorrelativeMatcher, SearchesItsWindowsQuickly) {
  const ScanTarget target = targetOf(scanOf(room(), Pose2::Identity(), 0.01, 12));
  const Pose2 truth = makePose2(0.4, -0.3, 0.25);
  const std::vector<ScanPoint> points = scanToPoints(
      scanOf(room(), truth, 0.01, 13), Pose3::Identity(), Attitude{}, sparseScanPoints());
  const Pose2 prior = truth * makePose2(0.3, -0.2, -0.2);
  for (const auto& [window, bound_ms] :
       {std::pair{CorrelativeSearchWindow{0.5, 0.5, 0.4}, 100.0},
        std::pair{CorrelativeSearchWindow{1.0, 1.0, 0.6}, 300.0}}) {
    const auto start = std::chrono::steady_clock::now();
    const CorrelativeMatcher matcher(target.contour, CorrelativeMatcherConfig{});
    const double build_ms = millisecondsSince(start);
    constexpr int kRepeats = 20;
    std::optional<CorrelativeMatch> found;
    const auto search_start = std::chrono::steady_clock::now();
    for (int i = 0; i < kRepeats; ++i) found = matcher.match(points, prior, window);
    const double match_ms = millisecondsSince(search_start) / kRepeats;
    ASSERT_TRUE(found);
    EXPECT_LT(translationError(found->T_target_base, truth), 0.06);
    EXPECT_LT(match_ms, bound_ms);
    std::printf(
        "window +-%.1f m +-%.1f rad: build %.2f ms, match %.2f ms (%zu angles, %zu nodes "
        "scored, %zu points)\n",
        window.x_m, window.yaw_rad, build_ms, match_ms, found->angles, found->candidates_scored,
        points.size());
  }
}

// --- The Intel lab log, when benchdata is there. ---

// REP 117 ranges, as mlm_replay_log reads a log: at or beyond range_max no return, <= 0 invalid.
Trajectory trajectoryOf(const std::vector<StampedPose2>& poses) {
  Trajectory trajectory;
  for (const StampedPose2& pose : poses) {
    const Pose2& T = pose.T_map_base;
    trajectory.push_back(
        {pose.stamp_s,
         makePose3(Vector3(T.translation().x(), T.translation().y(), 0.0), 0.0, 0.0, yawOf(T))});
  }
  return trajectory;
}

// Relations between scans at most `max_gap` scans apart (or, with `far`, further apart).
std::vector<Relation> relationsByGap(const std::vector<Relation>& relations,
                                     const Trajectory& trajectory, std::size_t max_gap, bool far) {
  std::map<double, std::size_t> index_of;
  for (std::size_t i = 0; i < trajectory.size(); ++i) index_of[trajectory[i].stamp_s] = i;
  std::vector<Relation> kept;
  for (const Relation& relation : relations) {
    const auto a = index_of.find(relation.stamp1_s);
    const auto b = index_of.find(relation.stamp2_s);
    if (a == index_of.end() || b == index_of.end()) continue;
    const std::size_t gap = std::max(a->second, b->second) - std::min(a->second, b->second);
    if ((gap > max_gap) == far) kept.push_back(relation);
  }
  return kept;
}

// On the 90 relations both of whose scans are in the log, GMapping scores 0.037 m (0.035 m on
// the 69 between scans at most 10 apart, 0.044 m on the 21 between scans 84-513 apart), raw
// odometry 3.2 m. Chained matching (ScanGraphSlam without loops: each scan registered to the 10
// before it, from the raw-odometry increment) holds the local ones; the others measure its
// drift. Starting ICP from the odometry where the correlative match is ambiguous (the default)
// drifts more without loops, but it is what scores best with them: scan_graph_test.
TEST(CorrelativeMatcherBenchdata, IntelChainedScanToScan) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_gfs.json");
  const std::vector<Relation> relations =
      readRelations(*data + "/kuemmerle_relations/intel.relations");
  ScanGraphConfig with_runner_up_check;
  with_runner_up_check.loop_every = 0;
  ScanGraphConfig correlative_and_icp = with_runner_up_check;
  correlative_and_icp.chain_max_runner_up = 1.0;
  ScanGraphConfig icp_only = with_runner_up_check;
  icp_only.chain_correlative = false;
  for (const ScanGraphConfig& config : {correlative_and_icp, with_runner_up_check, icp_only}) {
    ScanGraphSlam slam(config);
    for (const LaserRecord& record : log.records) {
    slam.addScan(scanFromRecord(record), record.T_odom_base);
  }
    const Trajectory trajectory = trajectoryOf(slam.poses());
    const RelationScore all = scoreRelations(relations, trajectory);
    const RelationScore local =
        scoreRelations(relationsByGap(relations, trajectory, 10, false), trajectory);
    const RelationScore loops =
        scoreRelations(relationsByGap(relations, trajectory, 10, true), trajectory);
    ASSERT_EQ(all.scored, 90u);
    ASSERT_EQ(local.scored, 69u);
    const ScanGraphSummary& summary = slam.summary();
    const SummaryStats times = *summarize(summary.time_per_scan_ms);
    std::printf(
        "Intel, %s: 90 relations %.4f +- %.4f m, %.3f +- %.3f deg; 69 local (<= 10 scans apart) "
        "%.4f m, %.3f deg; 21 loop %.4f m, %.3f deg; per scan median %.2f ms, p99 %.2f ms; "
        "correlative misses %zu, ambiguous %zu, ICP misses %zu\n",
        !config.chain_correlative         ? "ICP only"
        : config.chain_max_runner_up < 1.0 ? "correlative (runner-up checked) + ICP"
                                           : "correlative + ICP",
        all.translation_m->mean,
        all.translation_m->std, all.rotation_deg->mean, all.rotation_deg->std,
        local.translation_m->mean, local.rotation_deg->mean, loops.translation_m->mean,
        loops.rotation_deg->mean, times.median, times.p99, summary.correlative_misses,
        summary.chain_ambiguous, summary.icp_misses);
    if (!config.chain_correlative) continue;
    // Measured 0.014-0.015 m, 0.20 deg (ICP only: 0.020 m); overall 0.10 m (0.18 m with the
    // runner-up check): the drift on the loop relations.
    EXPECT_LT(local.translation_m->mean, 0.025);
    EXPECT_LT(local.rotation_deg->mean, 0.3);
    EXPECT_LT(all.translation_m->mean, 0.4);
  }
}

TEST(CorrelativeMatcherConfig, RejectsUnknownKeysAndBadValues) {
  const auto load = [](const std::string& text) {
    ConfigReader reader(YAML::Load(text), "correlative.yaml");
    CorrelativeMatcherConfig config;
    loadCorrelativeMatcherConfig(reader, config);
    return config;
  };
  EXPECT_EQ(load("pyramid_levels: 7").pyramid_levels, 7);
  EXPECT_DOUBLE_EQ(load("likelihood_sigma_m: 0.1").likelihood_sigma_m, 0.1);
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("pyramid_level: 7"); }), "pyramid_level"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("pyramid_levels: 0"); }), "pyramid_levels"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("min_score: 1.5"); }), "min_score"));
  ConfigReader window_reader(YAML::Load("x_m: -1"), "window.yaml");
  CorrelativeSearchWindow window;
  EXPECT_TRUE(test::has(
      test::inputErrorOf([&] { loadCorrelativeSearchWindow(window_reader, window); }), "x_m"));
  CorrelativeMatcherConfig bad;
  bad.resolution_m = 0.0;
  EXPECT_THROW(CorrelativeMatcher(std::vector<Vector2>{Vector2::Zero()}, bad),
               std::invalid_argument);
  const CorrelativeMatcher matcher(std::vector<Vector2>{Vector2::Zero()},
                                   CorrelativeMatcherConfig{});
  EXPECT_THROW(
      matcher.match(std::vector<Vector2>(20, Vector2::Ones()), Pose2::Identity(), {-1.0, 0.5, 0.1}),
      std::invalid_argument);
}

}  // namespace
}  // namespace mlm::follower
