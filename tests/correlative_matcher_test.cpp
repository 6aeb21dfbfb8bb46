#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/relations.hpp"
#include "multilevel_mapping/follower/correlative_matcher.hpp"
#include "multilevel_mapping/follower/pose_graph.hpp"
#include "benchdata.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <random>

namespace mlm::follower {
namespace {

struct Segment {
  Vector2 a, b;
};

// Range along `direction` from `origin` to the nearest segment (+inf if none).
float rangeTo(const std::vector<Segment>& walls, const Vector2& origin, const Vector2& direction) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment& wall : walls) {
    const Vector2 e = wall.b - wall.a;
    const double denominator = direction.x() * e.y() - direction.y() * e.x();
    if (std::abs(denominator) < 1e-12) continue;
    const Vector2 w = wall.a - origin;
    const double t = (w.x() * e.y() - w.y() * e.x()) / denominator;
    const double s = (w.x() * direction.y() - w.y() * direction.x()) / denominator;
    if (t > 0.0 && s >= 0.0 && s <= 1.0) best = std::min(best, t);
  }
  return static_cast<float>(best);
}

// A scan as the Intel log's SICK takes them: 180 beams at 1 degree, from -90 degrees.
Scan scanOf(const std::vector<Segment>& walls, const Pose2& T_map_base, double noise_sigma_m,
            std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma_m);
  constexpr int kBeams = 180;
  Scan scan;
  scan.angle_min_rad = -M_PI / 2.0;
  scan.angle_increment_rad = M_PI / kBeams;
  scan.range_min_m = 0.1;
  scan.range_max_m = 30.0;
  for (int i = 0; i < kBeams; ++i) {
    const double angle = scan.angle_min_rad + i * scan.angle_increment_rad;
    const Vector2 direction = T_map_base.linear() * Vector2(std::cos(angle), std::sin(angle));
    const float range = rangeTo(walls, T_map_base.translation(), direction);
    scan.ranges_m.push_back(std::isfinite(range) ? static_cast<float>(range + noise(rng)) : range);
  }
  return scan;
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
Scan scanOf(const LaserRecord& record) {
  Scan scan{record.stamp_s,     record.angle_min_rad, record.angle_increment_rad,
            record.range_min_m, record.range_max_m,   {}};
  for (const float range : record.ranges_m) {
    scan.ranges_m.push_back(!(range > 0.0f)               ? std::numeric_limits<float>::quiet_NaN()
                            : range >= record.range_max_m ? std::numeric_limits<float>::infinity()
                                                          : range);
  }
  return scan;
}

// One scan of the log: points to match (voxel-subsampled) and every return (for targets).
struct LogScan {
  double stamp_s = 0.0;
  Pose2 T_odom_base = Pose2::Identity();
  std::vector<ScanPoint> points;
  std::vector<ScanPoint> dense;
};

std::vector<LogScan> logScans(const LaserLog& log, const ScanPointsConfig& config) {
  ScanPointsConfig dense_config = config;
  dense_config.voxel_size_m = 0.0;
  std::vector<LogScan> scans;
  for (const LaserRecord& record : log.records) {
    const Scan scan = scanOf(record);
    scans.push_back({record.stamp_s, record.T_odom_base,
                     scanToPoints(scan, Pose3::Identity(), Attitude{}, config),
                     scanToPoints(scan, Pose3::Identity(), Attitude{}, dense_config)});
  }
  return scans;
}

// Scans [first, last) placed at their poses, in the map frame: contours for the correlative
// matcher, points with normals for ICP.
ScanTarget targetOf(const std::vector<LogScan>& scans, const std::vector<Pose2>& T_map_base,
                    std::size_t first, std::size_t last) {
  ScanTarget target;
  for (std::size_t i = first; i < last; ++i) {
    std::vector<Vector2> in_map;
    for (const ScanPoint& point : scans[i].dense) {
      in_map.push_back(T_map_base[i] * point.position);
      if (!target.map.hasPointWithin(in_map.back(), 0.03)) {
        target.map.add({in_map.back(), T_map_base[i].linear() * point.normal});
      }
    }
    const std::vector<Vector2> dense = densifyContour(in_map, 0.5, 0.025);
    target.contour.insert(target.contour.end(), dense.begin(), dense.end());
  }
  return target;
}

struct SlamSettings {
  std::size_t target_scans = 10;                  // the last scans the next one is matched to
  CorrelativeSearchWindow window{0.5, 0.5, 0.4};  // around the odometry prediction
  CorrelativeMatcherConfig correlative;
  ScanMatcherConfig icp;
  bool correlative_on = true;  // false: ICP from the odometry guess
  // Loop closures (0: none): every `loop_every` scans, old scans nearby are matched.
  std::size_t loop_every = 0;
  std::size_t loop_min_gap = 80;     // scans between the two ends
  double loop_radius_m = 2.0;        // estimated distance between them
  std::size_t loop_candidates = 3;   // per search, nearest first, 20 scans apart
  std::size_t loop_target_half = 5;  // neighbours on each side in its target
  CorrelativeSearchWindow loop_window{1.0, 1.0, 0.6};
  double loop_min_score = 0.6;
  double loop_max_runner_up = 0.9;  // of the score: above, ambiguous
};

struct SlamRun {
  std::vector<Pose2> T_map_base;  // per scan (the laser: no mount in the JSON log)
  std::vector<double> times_ms;   // per scan: targets, matches, graph
  std::size_t correlative_misses = 0;
  std::size_t icp_misses = 0;
  std::size_t loops_tried = 0;
  std::size_t loops_added = 0;
  std::size_t loops_rejected = 0;  // by the pose graph's gate
};

// Correlative search around `prior`, then ICP from its lattice pose (or from the prior).
Pose2 registerScan(const LogScan& scan, const ScanTarget& target, const Pose2& prior,
                   const CorrelativeSearchWindow& window, const SlamSettings& settings,
                   SlamRun& run) {
  Pose2 start = prior;
  if (settings.correlative_on) {
    const auto coarse =
        CorrelativeMatcher(target.contour, settings.correlative).match(scan.points, prior, window);
    if (coarse) start = coarse->T_target_base;
    run.correlative_misses += coarse ? 0 : 1;
  }
  const MatchResult fine = matchScan(scan.points, target.map, start, weakPrior(), settings.icp);
  run.icp_misses += fine.ok() ? 0 : 1;
  return fine.ok() ? fine.T_map_base : start;
}

// A loop edge from scan `from` (and its neighbours) to scan `to`, when the match is unambiguous.
std::optional<PoseGraphEdge> loopEdge(const std::vector<LogScan>& scans,
                                      const std::vector<Pose2>& T_map_base, std::size_t from,
                                      std::size_t to, const SlamSettings& settings) {
  const ScanTarget target =
      targetOf(scans, T_map_base, from - std::min(from, settings.loop_target_half),
               std::min(scans.size(), from + settings.loop_target_half + 1));
  CorrelativeMatcherConfig config = settings.correlative;
  config.min_score = settings.loop_min_score;
  config.runner_up_exclusion_m = 0.3;
  const auto coarse = CorrelativeMatcher(target.contour, config)
                          .match(scans[to].points, T_map_base[to], settings.loop_window);
  if (!coarse || coarse->runner_up_score > settings.loop_max_runner_up * coarse->score) {
    return std::nullopt;
  }
  const MatchResult fine =
      matchScan(scans[to].points, target.map, coarse->T_target_base, weakPrior(), settings.icp);
  if (!fine.ok() || fine.degenerate) return std::nullopt;
  PoseGraphEdge edge;
  edge.from = static_cast<int>(from);
  edge.to = static_cast<int>(to);
  edge.T_from_to = T_map_base[from].inverse() * fine.T_map_base;
  edge.information =
      Eigen::Vector3d(1.0 / (0.05 * 0.05), 1.0 / (0.05 * 0.05), 1.0 / (0.01 * 0.01)).asDiagonal();
  edge.kind = EdgeKind::kLoop;
  return edge;
}

// Old scans within loop_radius_m of scan `to`, nearest first, at least 20 scans apart.
std::vector<std::size_t> loopCandidates(const std::vector<Pose2>& T_map_base, std::size_t to,
                                        const SlamSettings& settings) {
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t i = 0; i + settings.loop_min_gap <= to; ++i) {
    const double distance = (T_map_base[i].translation() - T_map_base[to].translation()).norm();
    if (distance < settings.loop_radius_m) near.emplace_back(distance, i);
  }
  std::sort(near.begin(), near.end());
  std::vector<std::size_t> chosen;
  for (const auto& [distance, i] : near) {
    const bool apart = std::all_of(chosen.begin(), chosen.end(), [&](std::size_t c) {
      return std::max(c, i) - std::min(c, i) >= 20;
    });
    if (apart) chosen.push_back(i);
    if (chosen.size() == settings.loop_candidates) break;
  }
  return chosen;
}

// Each scan is registered, from the raw-odometry increment, to the last scans placed before it;
// with loops on, a pose graph of these increments and the loop edges is optimised as loops come.
SlamRun runSlam(const std::vector<LogScan>& scans, const SlamSettings& settings) {
  const Eigen::Matrix3d odometry_information =
      Eigen::Vector3d(1.0 / (0.02 * 0.02), 1.0 / (0.02 * 0.02), 1.0 / (0.005 * 0.005)).asDiagonal();
  SlamRun run;
  PoseGraph2d graph;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    Pose2 T_map_base = Pose2::Identity();
    if (i > 0) {
      const Pose2 prior =
          run.T_map_base[i - 1] * scans[i - 1].T_odom_base.inverse() * scans[i].T_odom_base;
      const ScanTarget target =
          targetOf(scans, run.T_map_base, i - std::min(i, settings.target_scans), i);
      T_map_base = registerScan(scans[i], target, prior, settings.window, settings, run);
    }
    run.T_map_base.push_back(T_map_base);
    graph.addNode(T_map_base);
    if (i > 0) {
      graph.addEdge({static_cast<int>(i - 1), static_cast<int>(i),
                     run.T_map_base[i - 1].inverse() * T_map_base, odometry_information,
                     EdgeKind::kOdometry});
    }
    if (settings.loop_every > 0 && i % settings.loop_every == 0) {
      bool added = false;
      for (const std::size_t from : loopCandidates(run.T_map_base, i, settings)) {
        ++run.loops_tried;
        if (const auto edge = loopEdge(scans, run.T_map_base, from, i, settings)) {
          graph.addEdge(*edge);
          added = true;
          ++run.loops_added;
        }
      }
      if (added) {
        const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
        run.loops_rejected = summary.loops_rejected;
        run.T_map_base = graph.poses();
      }
    }
    run.times_ms.push_back(millisecondsSince(start));
  }
  return run;
}

Trajectory trajectoryOf(const std::vector<LogScan>& scans, const std::vector<Pose2>& T_map_base) {
  Trajectory trajectory;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Pose2& pose = T_map_base[i];
    trajectory.push_back(
        {scans[i].stamp_s, makePose3(Vector3(pose.translation().x(), pose.translation().y(), 0.0),
                                     0.0, 0.0, yawOf(pose))});
  }
  return trajectory;
}

// Relations between scans at most `max_gap` scans apart (or, with `far`, further apart).
std::vector<Relation> relationsByGap(const std::vector<Relation>& relations,
                                     const std::vector<LogScan>& scans, std::size_t max_gap,
                                     bool far) {
  std::map<double, std::size_t> index_of;
  for (std::size_t i = 0; i < scans.size(); ++i) index_of[scans[i].stamp_s] = i;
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

struct IntelScores {
  RelationScore all, local, loops;
};

IntelScores scoreOnIntel(const std::vector<Relation>& relations, const std::vector<LogScan>& scans,
                         const std::vector<Pose2>& T_map_base) {
  const Trajectory trajectory = trajectoryOf(scans, T_map_base);
  return {scoreRelations(relations, trajectory),
          scoreRelations(relationsByGap(relations, scans, 10, false), trajectory),
          scoreRelations(relationsByGap(relations, scans, 10, true), trajectory)};
}

void printRun(const char* name, const IntelScores& scores, const SlamRun& run) {
  const SummaryStats times = *summarize(run.times_ms);
  std::printf(
      "%s: %zu relations %.4f +- %.4f m, %.3f +- %.3f deg; %zu local (<= 10 scans apart) "
      "%.4f m, %.3f deg; %zu loop %.4f m, %.3f deg; per scan median %.2f ms, p99 %.2f ms; "
      "correlative misses %zu, ICP misses %zu; loops tried %zu, added %zu, rejected %zu\n",
      name, scores.all.scored, scores.all.translation_m->mean, scores.all.translation_m->std,
      scores.all.rotation_deg->mean, scores.all.rotation_deg->std, scores.local.scored,
      scores.local.translation_m->mean, scores.local.rotation_deg->mean, scores.loops.scored,
      scores.loops.translation_m->mean, scores.loops.rotation_deg->mean, times.median, times.p99,
      run.correlative_misses, run.icp_misses, run.loops_tried, run.loops_added, run.loops_rejected);
}

struct IntelData {
  std::vector<LogScan> scans;
  std::vector<Relation> relations;
};

std::optional<IntelData> intelData() {
  const auto data = test::benchdataDir();
  if (!data) return std::nullopt;
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_gfs.json");
  return IntelData{logScans(log, sparseScanPoints()),
                   readRelations(*data + "/kuemmerle_relations/intel.relations")};
}

// On the 90 relations both of whose scans are in the log, GMapping scores 0.037 m (0.035 m on
// the 69 between scans at most 10 apart, 0.044 m on the 21 between scans 84-513 apart), raw
// odometry 3.2 m. Chained matching holds the local ones; the others measure its drift.
TEST(CorrelativeMatcherBenchdata, IntelChainedScanToScan) {
  const auto intel = intelData();
  if (!intel) GTEST_SKIP() << test::kBenchdataAbsent;
  SlamSettings icp_only;
  icp_only.correlative_on = false;
  for (const SlamSettings& settings : {SlamSettings{}, icp_only}) {
    const SlamRun run = runSlam(intel->scans, settings);
    const IntelScores scores = scoreOnIntel(intel->relations, intel->scans, run.T_map_base);
    ASSERT_EQ(scores.all.scored, 90u);
    ASSERT_EQ(scores.local.scored, 69u);
    printRun(settings.correlative_on ? "Intel, correlative + ICP" : "Intel, ICP only", scores, run);
    if (!settings.correlative_on) continue;
    EXPECT_LT(scores.local.translation_m->mean, 0.025);  // measured 0.014 m (ICP only: 0.020 m)
    EXPECT_LT(scores.local.rotation_deg->mean, 0.3);     // 0.20 deg
    EXPECT_LT(scores.all.translation_m->mean, 0.4);      // 0.10-0.14 m: drift on the loop relations
  }
}

// The same chain with loop closures: every 3 scans, up to 3 scans at least 80 before and within
// 2 m are matched (+-1 m, +-0.6 rad), and a pose graph of the increments and loops optimised.
TEST(CorrelativeMatcherBenchdata, IntelWithLoopClosures) {
  const auto intel = intelData();
  if (!intel) GTEST_SKIP() << test::kBenchdataAbsent;
  SlamSettings settings;
  settings.loop_every = 3;
  const SlamRun run = runSlam(intel->scans, settings);
  const IntelScores scores = scoreOnIntel(intel->relations, intel->scans, run.T_map_base);
  ASSERT_EQ(scores.all.scored, 90u);
  printRun("Intel, correlative + ICP + loops", scores, run);
  EXPECT_GT(run.loops_added, 50u);                  // measured 124-126
  EXPECT_LT(scores.all.translation_m->mean, 0.05);  // 0.016-0.020 m; up to 0.036 nearby
  EXPECT_LT(scores.all.rotation_deg->mean, 0.4);    // 0.24-0.25 deg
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
