#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/relations.hpp"
#include "multilevel_mapping/follower/scan_graph.hpp"
#include "benchdata.hpp"
#include "segment_world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <random>

namespace mlm::follower {
namespace {

using test::Segment;

// A scan as the Intel log's SICK takes them: 180 beams at 1 degree, from -90 degrees.
Scan scanOf(const std::vector<Segment>& walls, const Pose2& T_world_base, double range_max_m,
            double noise_sigma_m, std::mt19937& rng) {
  return test::scanOf(walls, T_world_base, test::sickLayout(range_max_m), noise_sigma_m, rng);
}

// A closed polygon's edges.
void addPolygon(std::vector<Segment>& walls, const std::vector<Vector2>& corners) {
  for (std::size_t i = 0; i < corners.size(); ++i) {
    walls.push_back({corners[i], corners[(i + 1) % corners.size()]});
  }
}

// A corridor 3 m wide around a 20 m x 10 m block, with a box on its walls every few metres and
// a pillar in the start corner; the laser reaches 10 m, so no scan sees the whole ring.
std::vector<Segment> ring() {
  std::vector<Segment> walls;
  addPolygon(walls, {{0, 0}, {26, 0}, {26, 16}, {0, 16}});
  addPolygon(walls, {{3, 3}, {23, 3}, {23, 13}, {3, 13}});
  const auto box = [&](double x, double y, double w, double h) {
    addPolygon(walls, {{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}});
  };
  for (double x = 5.0; x < 22.0; x += 3.0) {
    box(x, 0.0, 1.0, 0.5);         // on the outer wall, bottom
    box(x + 1.5, 15.5, 1.0, 0.5);  // top
  }
  for (double y = 4.5; y < 12.0; y += 3.0) {
    box(25.5, y, 0.5, 1.0);        // right
    box(0.0, y + 1.5, 0.5, 1.0);   // left
  }
  box(0.9, 2.2, 0.3, 0.3);  // pillars in the start corner
  box(2.4, 0.5, 0.3, 0.3);
  return walls;
}

// A straight corridor along x, 2 m wide, far longer than the scan's range.
std::vector<Segment> corridor() { return {{{-50, -1}, {50, -1}}, {{-50, 1}, {50, 1}}}; }

// Truth poses around the ring's centre line, anticlockwise from the start corner, `step_m`
// apart, turning on the spot in the corners, and on past the start for `overlap_m`.
std::vector<Pose2> ringPath(double step_m, double overlap_m) {
  const std::vector<Vector2> corners{{1.5, 1.5}, {24.5, 1.5}, {24.5, 14.5}, {1.5, 14.5}};
  std::vector<Pose2> path;
  double yaw = 0.0;
  for (std::size_t leg = 0; leg <= corners.size(); ++leg) {
    const Vector2 a = corners[leg % corners.size()];
    const Vector2 b = corners[(leg + 1) % corners.size()];
    const double length = leg < corners.size() ? (b - a).norm() : overlap_m;
    const Vector2 along = (b - a).normalized();
    for (double s = 0.0; s < length - 1e-9; s += step_m) {
      path.push_back(makePose2(a.x() + s * along.x(), a.y() + s * along.y(), yaw));
    }
    if (leg == corners.size()) break;
    for (int k = 1; k <= 3; ++k) path.push_back(makePose2(b.x(), b.y(), yaw + k * M_PI / 6.0));
    yaw += M_PI / 2.0;
  }
  return path;
}

// Odometry along a truth path: each increment scaled by `scale`, its yaw off by `yaw_bias_rad`
// per metre, plus noise.
std::vector<Pose2> odometryOf(const std::vector<Pose2>& truth, double scale, double yaw_bias_rad,
                              std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Pose2> odometry{Pose2::Identity()};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Pose2 d = truth[i - 1].inverse() * truth[i];
    const double length = d.translation().norm();
    // One draw per statement, in gcc's order: the arguments of a call are evaluated in an
    // order of the compiler's choosing, and the data must not depend on it.
    const double yaw_noise = noise(rng);
    const double y_noise = noise(rng);
    const double x_noise = noise(rng);
    odometry.push_back(odometry.back() *
                       makePose2(scale * d.translation().x() + 0.005 * x_noise,
                                 scale * d.translation().y() + 0.005 * y_noise,
                                 yawOf(d) + yaw_bias_rad * length + 0.002 * yaw_noise));
  }
  return odometry;
}

struct SyntheticRun {
  std::vector<StampedPose2> poses;
  ScanGraphSummary summary;
  double max_error_m = 0.0;   // over the trajectory, against the truth in the first pose's frame
  double last_error_m = 0.0;  // of the last pose
};

SyntheticRun runSynthetic(const std::vector<Segment>& walls, const std::vector<Pose2>& truth,
                          const std::vector<Pose2>& odometry, const ScanGraphConfig& config,
                          double range_max_m, double noise_sigma_m, std::uint32_t seed) {
  std::mt19937 rng(seed);
  ScanGraphSlam slam(config);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    Scan scan = scanOf(walls, truth[i], range_max_m, noise_sigma_m, rng);
    scan.stamp_s = 0.1 * static_cast<double>(i);
    slam.addScan(scan, odometry[i]);
  }
  SyntheticRun run{slam.poses(), slam.summary(), 0.0, 0.0};
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Pose2 expected = truth.front().inverse() * truth[i];
    run.last_error_m = (run.poses[i].T_map_base.translation() - expected.translation()).norm();
    run.max_error_m = std::max(run.max_error_m, run.last_error_m);
  }
  return run;
}

void printSynthetic(const char* name, const SyntheticRun& run) {
  const ScanGraphSummary& s = run.summary;
  std::printf("%s: %zu scans, max error %.3f m, last %.3f m; correlative misses %zu, ambiguous "
              "%zu, ICP misses %zu; loops tried %zu, added %zu, rejected %zu, ambiguous %zu, "
              "degenerate %zu, unmatched %zu\n",
              name, s.scans, run.max_error_m, run.last_error_m, s.correlative_misses,
              s.chain_ambiguous, s.icp_misses, s.loops_tried, s.loops_added, s.loops_rejected,
              s.loops_ambiguous, s.loops_degenerate, s.loops_unmatched);
}

// A noisy scanner (3 cm) matched to the 3 scans before: the chain drifts by decimetres around
// the ring (72 m), and the loop back into the start corner takes it out.
TEST(ScanGraphSlam, ALoopClosureCorrectsTheDriftAroundARing) {
  const std::vector<Pose2> truth = ringPath(0.5, 4.0);
  std::mt19937 rng(1);
  const std::vector<Pose2> odometry = odometryOf(truth, 1.03, 0.01, rng);
  ScanGraphConfig chain_only;
  chain_only.loop_every = 0;
  chain_only.target_scans = 3;
  ScanGraphConfig with_loops = chain_only;
  with_loops.loop_every = 3;
  const SyntheticRun drifting = runSynthetic(ring(), truth, odometry, chain_only, 10.0, 0.03, 2);
  const SyntheticRun closed = runSynthetic(ring(), truth, odometry, with_loops, 10.0, 0.03, 2);
  printSynthetic("ring, chained", drifting);
  printSynthetic("ring, with loops", closed);
  ASSERT_EQ(closed.poses.size(), truth.size());
  EXPECT_EQ(drifting.summary.icp_misses, 0u);
  EXPECT_GT(drifting.last_error_m, 0.25);  // measured 0.37 m: the drift to take out
  EXPECT_GE(closed.summary.loops_added, 1u);  // 1 of 5 tried: the others are degenerate or
  EXPECT_EQ(closed.summary.loops_rejected, 0u);  // unmatched in the bottom corridor
  EXPECT_GE(closed.summary.optimizations, 1u);
  EXPECT_LT(closed.last_error_m, 0.08);                       // 0.051 m
  EXPECT_LT(closed.max_error_m, 0.5 * drifting.max_error_m);  // 0.18 m against 0.49 m
}

// Driving down a featureless corridor and back (in reverse, so that the scans look the same
// way): every old scan nearby fits the new one anywhere along the axis. Such candidates are wrong
// loops waiting to happen; the runner-up check refuses them, and without it the degenerate ICP
// match does.
TEST(ScanGraphSlam, AmbiguousLoopCandidatesAreRefused) {
  std::vector<Pose2> truth;
  for (int i = 0; i <= 50; ++i) truth.push_back(makePose2(-10.0 + 0.4 * i, 0.1, 0.02));
  for (int i = 49; i >= 0; --i) truth.push_back(makePose2(-10.0 + 0.4 * i, -0.1, -0.02));
  std::mt19937 rng(3);
  const std::vector<Pose2> odometry = odometryOf(truth, 1.03, 0.0, rng);
  // The chain by ICP alone: it holds the odometry along the axis. (The chained correlative
  // search would not: a new scan sees farther ahead than the scans before it, and the lattice
  // pose that fits it into their walls lags behind.)
  ScanGraphConfig chain_only;
  chain_only.chain_correlative = false;
  chain_only.loop_every = 0;
  ScanGraphConfig with_loops = chain_only;
  with_loops.loop_every = 3;
  with_loops.loop_min_gap = 40;
  ScanGraphConfig without_runner_up_check = with_loops;
  without_runner_up_check.loop_max_runner_up = 1.0;
  const SyntheticRun chained = runSynthetic(corridor(), truth, odometry, chain_only, 30.0, 0.01, 4);
  const SyntheticRun checked = runSynthetic(corridor(), truth, odometry, with_loops, 30.0, 0.01, 4);
  const SyntheticRun unchecked =
      runSynthetic(corridor(), truth, odometry, without_runner_up_check, 30.0, 0.01, 4);
  printSynthetic("corridor, chained", chained);
  printSynthetic("corridor, with loops", checked);
  printSynthetic("corridor, no runner-up check", unchecked);
  EXPECT_GE(checked.summary.loops_tried, 8u);  // 11
  EXPECT_EQ(checked.summary.loops_ambiguous, checked.summary.loops_tried);
  EXPECT_EQ(checked.summary.loops_added, 0u);
  EXPECT_EQ(unchecked.summary.loops_ambiguous, 0u);
  EXPECT_EQ(unchecked.summary.loops_degenerate, unchecked.summary.loops_tried);
  EXPECT_EQ(unchecked.summary.loops_added, 0u);
  // Along the axis the chain holds the odometry (3 % long): it neither stalls nor races.
  EXPECT_LT(chained.max_error_m, 0.05 * 20.0);
  // Nothing added: the trajectory is the chain's.
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_TRUE(checked.poses[i].T_map_base.isApprox(chained.poses[i].T_map_base, 1e-12)) << i;
  }
}

TEST(ScanGraphSlam, StampsMustNotDecreaseAndPointsMustBeFinite) {
  ScanGraphSlam slam{ScanGraphConfig{}};
  const std::vector<ScanPoint> points{{Vector2(1.0, 0.0), Vector2(-1.0, 0.0)}};
  const ScanGraphStep first = slam.addScan(1.0, points, Pose2::Identity());
  EXPECT_EQ(first.node, 0);
  EXPECT_FALSE(first.chain_matched);
  EXPECT_THROW(slam.addScan(0.5, points, Pose2::Identity()), std::invalid_argument);
  const std::vector<ScanPoint> bad{{Vector2(std::nan(""), 0.0), Vector2::Zero()}};
  EXPECT_THROW(slam.addScan(2.0, bad, Pose2::Identity()), std::invalid_argument);
  // A scan without returns keeps the odometry; the failures are counted.
  const ScanGraphStep empty = slam.addScan(2.0, {}, makePose2(0.5, 0.0, 0.1));
  EXPECT_EQ(empty.node, 1);
  EXPECT_FALSE(empty.chain_matched);
  ASSERT_EQ(slam.poses().size(), 2u);
  EXPECT_TRUE(slam.poses()[1].T_map_base.isApprox(makePose2(0.5, 0.0, 0.1)));
  EXPECT_DOUBLE_EQ(slam.poses()[1].stamp_s, 2.0);
  EXPECT_EQ(slam.summary().scans, 2u);
  EXPECT_EQ(slam.summary().icp_misses, 1u);
  EXPECT_EQ(slam.summary().correlative_misses, 1u);
  EXPECT_EQ(slam.graph().edges().size(), 1u);
}

TEST(InsertScan, RayCastsHitsAndFreeSpaceAtThePose) {
  Scan scan;
  scan.angle_min_rad = -0.1;
  scan.angle_increment_rad = 0.1;
  scan.range_max_m = 30.0;
  scan.ranges_m = {2.0f, 2.0f, std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::quiet_NaN()};
  GridMappingConfig config;
  config.no_return_clear_range_m = 1.0;
  OccupancyGrid grid(0.05, 0, 0, Pose2::Identity());
  const Pose2 T_map_lidar = makePose2(3.0, -1.0, M_PI / 2.0);
  insertScan(grid, scan, T_map_lidar, config);
  ASSERT_GT(grid.width(), 0);
  const auto logOddsAt = [&](const Vector2& point_in_map) {
    return grid.logOdds(*grid.cellAt(point_in_map));
  };
  // The middle beam (bearing 0) points along the map's y from (3, -1): a hit, free before it.
  EXPECT_FLOAT_EQ(logOddsAt(T_map_lidar * Vector2(2.0, 0.0)), config.log_odds.hit);
  EXPECT_FLOAT_EQ(logOddsAt(T_map_lidar * Vector2(1.0, 0.0)), config.log_odds.miss);
  EXPECT_FLOAT_EQ(logOddsAt(T_map_lidar * Vector2(0.5, 0.0)), config.log_odds.miss);
  // The no-return beam clears 1 m only, the invalid one nothing.
  const Vector2 no_return = makePose2(0, 0, 0.1) * Vector2(1.0, 0.0);
  EXPECT_FLOAT_EQ(logOddsAt(T_map_lidar * (0.9 * no_return)), config.log_odds.miss);
  const auto beyond = grid.cellAt(T_map_lidar * (1.5 * no_return));
  EXPECT_TRUE(!beyond || grid.logOdds(*beyond) == 0.0f);
  const auto invalid = grid.cellAt(T_map_lidar * (makePose2(0, 0, 0.2) * Vector2(0.9, 0.0)));
  EXPECT_TRUE(!invalid || grid.logOdds(*invalid) == 0.0f);
}

TEST(ScanGraphConfig, RejectsUnknownKeysAndBadValues) {
  const auto load = [](const std::string& text) {
    ConfigReader reader(YAML::Load(text), "replay_log.yaml");
    LogMappingConfig config;
    loadLogMappingConfig(reader, config);
    return config;
  };
  EXPECT_EQ(load("scan_graph: {target_scans: 4}").scan_graph.target_scans, 4);
  EXPECT_DOUBLE_EQ(load("scan_graph: {loop_window: {x_m: 2.0}}").scan_graph.loop_window.x_m, 2.0);
  EXPECT_EQ(load("scan_graph: {pose_graph: {max_solves: 5}}").scan_graph.pose_graph.max_solves, 5);
  EXPECT_DOUBLE_EQ(load("map: {resolution_m: 0.1}").map.resolution_m, 0.1);
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("scan_grap: {}"); }), "scan_grap"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("scan_graph: {target_scan: 4}"); }),
                        "target_scan: unknown key"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("scan_graph: {target_scans: 0}"); }),
                        "target_scans"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("scan_graph: {loop_max_runner_up: 1.5}"); }),
                        "loop_max_runner_up"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("scan_graph: {icp: {max_iteration: 3}}"); }),
                        "max_iteration"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("map: {resolution_m: 0}"); }),
                        "resolution_m"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("map: {log_odds: {hit: 0.1, bad: 1}}"); }),
                        "bad"));
}

// The shipped file spells out the defaults (tuned on the Intel log): loading it changes nothing
// that this test checks, so the benchdata test below measures what mlm_replay_log runs.
TEST(ScanGraphConfig, ShippedReplayLogYamlLoads) {
  ConfigReader reader = ConfigReader::fromFile(std::string(MLM_SOURCE_DIR) +
                                               "/config/replay_log.yaml");
  LogMappingConfig config;
  loadLogMappingConfig(reader, config);
  const ScanGraphConfig defaults;
  const ScanGraphConfig& loaded = config.scan_graph;
  EXPECT_EQ(loaded.target_scans, defaults.target_scans);
  EXPECT_EQ(loaded.loop_every, defaults.loop_every);
  EXPECT_DOUBLE_EQ(loaded.scan_points.normal_radius_m, defaults.scan_points.normal_radius_m);
  EXPECT_DOUBLE_EQ(loaded.scan_points.voxel_size_m, defaults.scan_points.voxel_size_m);
  EXPECT_DOUBLE_EQ(loaded.loop_window.yaw_rad, defaults.loop_window.yaw_rad);
  EXPECT_DOUBLE_EQ(loaded.loop_sigma_m, defaults.loop_sigma_m);
  EXPECT_DOUBLE_EQ(loaded.chain_sigma_rad, defaults.chain_sigma_rad);
  EXPECT_DOUBLE_EQ(loaded.pose_graph.loop_gate_chi2, defaults.pose_graph.loop_gate_chi2);
  EXPECT_DOUBLE_EQ(config.map.resolution_m, 0.05);
}

// --- The Intel lab log, when benchdata is there. ---

// REP 117 ranges, as mlm_replay_log reads a log: at or beyond range_max no return, <= 0 invalid.
// All 90 relations of intel.relations whose two scans are in the log. GMapping's corrected poses
// score 0.037 m on them, Cartographer (published) 0.023 m, raw odometry 3.2 m.
TEST(ScanGraphSlamBenchdata, IntelFromRawOdometry) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_gfs.json");
  const std::vector<Relation> relations =
      readRelations(*data + "/kuemmerle_relations/intel.relations");
  ScanGraphSlam slam{ScanGraphConfig{}};
  for (const LaserRecord& record : log.records) {
    slam.addScan(scanFromRecord(record), record.T_odom_base);
  }
  Trajectory trajectory;
  for (const StampedPose2& pose : slam.poses()) {
    trajectory.push_back({pose.stamp_s, makePose3(Vector3(pose.T_map_base.translation().x(),
                                                          pose.T_map_base.translation().y(), 0.0),
                                                  0.0, 0.0, yawOf(pose.T_map_base))});
  }
  const RelationScore score = scoreRelations(relations, trajectory);
  const ScanGraphSummary& summary = slam.summary();
  const SummaryStats times = *summarize(summary.time_per_scan_ms);
  ASSERT_EQ(score.scored, 90u);
  std::printf("Intel, ScanGraphSlam: %zu relations %.4f +- %.4f m, %.3f +- %.3f deg; per scan "
              "median %.2f ms, p99 %.2f ms; correlative misses %zu, ICP misses %zu; loops tried "
              "%zu, added %zu, rejected %zu (ambiguous %zu, degenerate %zu, unmatched %zu), "
              "%zu optimisations\n",
              score.scored, score.translation_m->mean, score.translation_m->std,
              score.rotation_deg->mean, score.rotation_deg->std, times.median, times.p99,
              summary.correlative_misses, summary.icp_misses, summary.loops_tried,
              summary.loops_added, summary.loops_rejected, summary.loops_ambiguous,
              summary.loops_degenerate, summary.loops_unmatched, summary.optimizations);
  EXPECT_LT(score.translation_m->mean, 0.022);  // measured 0.0177 m
  EXPECT_LT(score.translation_m->std, 0.025);   // 0.0168 m
  EXPECT_LT(score.rotation_deg->mean, 0.30);    // 0.247 deg
  EXPECT_GT(summary.loops_added, 100u);         // 127
}

}  // namespace
}  // namespace mlm::follower
