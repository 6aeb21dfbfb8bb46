#include "multilevel_mapping/follower/pose_graph.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace mlm::follower {
namespace {

// One sigma of the synthetic measurements.
struct Noise {
  double xy_m;
  double yaw_rad;
};
constexpr Noise kOdometryNoise{0.02, 0.01};
constexpr Noise kLoopNoise{0.05, 0.01};

constexpr int kLaps = 4;
constexpr double kSideM = 10.0;
constexpr double kStepM = 0.25;
constexpr int kPerLap = 160;  // 4 sides of 10 m / 0.25 m
constexpr int kLoopStride = 20;

Eigen::Matrix3d informationOf(const Noise& noise) {
  const double xy = 1.0 / (noise.xy_m * noise.xy_m);
  return Eigen::Vector3d(xy, xy, 1.0 / (noise.yaw_rad * noise.yaw_rad)).asDiagonal();
}

Pose2 noisy(const Pose2& T, const Noise& noise, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const double dx = noise.xy_m * normal(rng);
  const double dy = noise.xy_m * normal(rng);
  return T * makePose2(dx, dy, noise.yaw_rad * normal(rng));
}

// Ground truth: laps counter-clockwise around a square, a pose every kStepM, each lap shifted by
// 0.1 m in x and y so that loop measurements are not identities. Yaw crosses +-pi on side 2.
std::vector<Pose2> squareLaps(int laps) {
  std::vector<Pose2> poses;
  for (int lap = 0; lap < laps; ++lap) {
    Vector2 corner(0.1 * lap, 0.1 * lap);
    for (int side = 0; side < 4; ++side) {
      const double yaw = side * M_PI / 2;
      const Vector2 direction(std::cos(yaw), std::sin(yaw));
      for (int k = 0; k < kPerLap / 4; ++k) {
        const Vector2 position = corner + k * kStepM * direction;
        poses.push_back(makePose2(position.x(), position.y(), yaw));
      }
      corner += kSideM * direction;
    }
  }
  return poses;
}

PoseGraphEdge edgeBetween(const std::vector<Pose2>& truth, int from, int to, EdgeKind kind,
                          const Noise& noise, std::mt19937& rng) {
  PoseGraphEdge edge;
  edge.from = from;
  edge.to = to;
  edge.T_from_to = noisy(truth[from].inverse() * truth[to], noise, rng);
  edge.information = informationOf(noise);
  edge.kind = kind;
  return edge;
}

// Noisy odometry between consecutive poses; initial guesses by dead reckoning from the true start.
PoseGraph2d odometryGraph(const std::vector<Pose2>& truth, std::mt19937& rng) {
  PoseGraph2d graph;
  graph.addNode(truth[0]);
  for (int i = 1; i < static_cast<int>(truth.size()); ++i) {
    const PoseGraphEdge edge =
        edgeBetween(truth, i - 1, i, EdgeKind::kOdometry, kOdometryNoise, rng);
    graph.addNode(graph.pose(i - 1) * edge.T_from_to);
    graph.addEdge(edge);
  }
  return graph;
}

// Loops from every kLoopStride-th pose of lap 0 to the same place in every later lap present.
void addLoops(PoseGraph2d& graph, const std::vector<Pose2>& truth, std::mt19937& rng) {
  for (int to = kPerLap; to < static_cast<int>(graph.size()); ++to) {
    const int from = to % kPerLap;
    if (from % kLoopStride == 0) {
      graph.addEdge(edgeBetween(truth, from, to, EdgeKind::kLoop, kLoopNoise, rng));
    }
  }
}

// A loop that claims the far corner of lap 2 is the start: 14 m off.
PoseGraphEdge wrongLoop() {
  PoseGraphEdge edge;
  edge.from = 0;
  edge.to = 2 * kPerLap + kPerLap / 2;
  edge.information = informationOf(kLoopNoise);
  edge.kind = EdgeKind::kLoop;
  return edge;
}

// Root mean square of the position errors [m], without alignment: node 0 is fixed at the truth.
double ateOf(const PoseGraph2d& graph, const std::vector<Pose2>& truth) {
  double sum = 0.0;
  for (std::size_t i = 0; i < graph.size(); ++i) {
    sum += (graph.poses()[i].translation() - truth[i].translation()).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(graph.size()));
}

double maxPositionDifference(const PoseGraph2d& a, const PoseGraph2d& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, (a.poses()[i].translation() - b.poses()[i].translation()).norm());
  }
  return worst;
}

class PoseGraphLaps : public ::testing::Test {
 protected:
  // The same seed gives the same measurements to every graph built here.
  PoseGraph2d graphWithLoops() {
    std::mt19937 rng(42);
    PoseGraph2d graph = odometryGraph(truth_, rng);
    addLoops(graph, truth_, rng);
    return graph;
  }

  const std::vector<Pose2> truth_ = squareLaps(kLaps);
};

TEST_F(PoseGraphLaps, LoopsPullTheDriftedOdometryBack) {
  PoseGraph2d graph = graphWithLoops();
  ASSERT_EQ(graph.size(), 640u);
  const double ate_odometry = ateOf(graph, truth_);
  const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
  const double ate_optimized = ateOf(graph, truth_);
  RecordProperty("ate_odometry_m", std::to_string(ate_odometry));
  RecordProperty("ate_optimized_m", std::to_string(ate_optimized));
  RecordProperty("solve_time_ms", std::to_string(summary.solve_time_ms));
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.solves, 1);
  EXPECT_EQ(summary.loops_kept, 24u);
  EXPECT_EQ(summary.loops_rejected, 0u);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  EXPECT_GT(ate_odometry, 1.5);    // measured 1.90 m
  EXPECT_LT(ate_optimized, 0.12);  // measured 0.088 m
  EXPECT_NEAR(graph.pose(0).translation().norm(), 0.0, 1e-12);  // node 0 held
}

TEST_F(PoseGraphLaps, IterationLimitIsNotConvergence) {
  PoseGraph2d graph = graphWithLoops();
  PoseGraphConfig config;
  config.max_iterations = 1;
  const PoseGraphSummary summary = graph.optimize(config);
  EXPECT_FALSE(summary.converged);
  EXPECT_EQ(summary.iterations, 1);
  EXPECT_LT(summary.final_cost, summary.initial_cost);  // the step is kept
  EXPECT_EQ(summary.loops_rejected, 0u);  // far from the optimum, the gate would be wrong
}

TEST_F(PoseGraphLaps, WrongLoopIsRejectedAndDoesNotBendTheMap) {
  PoseGraph2d clean = graphWithLoops();
  clean.optimize(PoseGraphConfig{});
  PoseGraph2d graph = graphWithLoops();
  const std::size_t gross = graph.addEdge(wrongLoop());
  // A subtler one: lap 1 at 0.5 m from where its measurement says, amid correct loops.
  std::mt19937 rng(3);
  PoseGraphEdge offset = edgeBetween(truth_, 50, kPerLap + 50, EdgeKind::kLoop, kLoopNoise, rng);
  offset.T_from_to = offset.T_from_to * makePose2(0.0, 0.5, 0.0);
  const std::size_t subtle = graph.addEdge(offset);

  const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.solves, 2);
  EXPECT_EQ(summary.loops_kept, 24u);
  EXPECT_EQ(summary.loops_rejected, 2u);
  EXPECT_TRUE(graph.loopRejected(gross));
  EXPECT_TRUE(graph.loopRejected(subtle));
  EXPECT_FALSE(graph.loopRejected(graph.edges().size() - 3));  // a correct loop
  // Re-solved from the same start without the wrong loops: the clean optimum.
  RecordProperty("ate_with_wrong_loops_m", std::to_string(ateOf(graph, truth_)));
  EXPECT_LT(maxPositionDifference(graph, clean), 1e-3);
}

TEST_F(PoseGraphLaps, WithoutLossAndGateAWrongLoopBendsTheMap) {
  PoseGraphConfig config;
  config.loop_loss = RobustLoss::kNone;
  config.max_solves = 1;
  PoseGraph2d clean = graphWithLoops();
  clean.optimize(config);
  PoseGraph2d graph = graphWithLoops();
  graph.addEdge(wrongLoop());
  graph.optimize(config);
  RecordProperty("ate_bent_m", std::to_string(ateOf(graph, truth_)));
  RecordProperty("max_bend_m", std::to_string(maxPositionDifference(graph, clean)));
  EXPECT_GT(maxPositionDifference(graph, clean), 1.0);  // what the gate protects against
  EXPECT_GT(ateOf(graph, truth_), 5 * ateOf(clean, truth_));
}

TEST_F(PoseGraphLaps, RejectedLoopStaysOutUnlessRechecked) {
  PoseGraph2d graph = graphWithLoops();
  const std::size_t wrong = graph.addEdge(wrongLoop());
  PoseGraphConfig config;
  ASSERT_EQ(graph.optimize(config).loops_rejected, 1u);
  const PoseGraphSummary again = graph.optimize(config);
  EXPECT_EQ(again.solves, 1);
  EXPECT_EQ(again.loops_rejected, 1u);
  EXPECT_TRUE(graph.loopRejected(wrong));
  config.recheck_rejected_loops = true;
  const PoseGraphSummary rechecked = graph.optimize(config);
  EXPECT_EQ(rechecked.solves, 2);
  EXPECT_EQ(rechecked.loops_rejected, 1u);
  EXPECT_TRUE(graph.loopRejected(wrong));
}

// The follower's use: nodes arrive in order, optimize() after each loop closure, a wrong one
// among them.
TEST_F(PoseGraphLaps, IncrementalOptimizeReachesTheBatchResult) {
  PoseGraph2d batch = graphWithLoops();
  batch.addEdge(wrongLoop());
  batch.optimize(PoseGraphConfig{});
  const PoseGraph2d reference = graphWithLoops();  // the same measurements, in order
  PoseGraph2d graph;
  graph.addNode(truth_[0]);
  double slowest_ms = 0.0;
  int optimizations = 0;
  const auto closeLoop = [&](const PoseGraphEdge& loop) {
    const std::size_t index = graph.addEdge(loop);
    const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
    EXPECT_TRUE(summary.converged);
    slowest_ms = std::max(slowest_ms, summary.solve_time_ms);
    ++optimizations;
    return index;
  };
  for (const PoseGraphEdge& odometry : reference.edges()) {
    if (odometry.kind != EdgeKind::kOdometry) continue;
    graph.addNode(graph.pose(odometry.from) * odometry.T_from_to);
    graph.addEdge(odometry);
    for (const PoseGraphEdge& loop : reference.edges()) {
      if (loop.kind == EdgeKind::kLoop && loop.to == odometry.to) {
        EXPECT_FALSE(graph.loopRejected(closeLoop(loop))) << loop.from << " -> " << loop.to;
      }
    }
    if (odometry.to == wrongLoop().to) {
      EXPECT_TRUE(graph.loopRejected(closeLoop(wrongLoop())));
    }
  }
  RecordProperty("slowest_optimize_ms", std::to_string(slowest_ms));
  EXPECT_EQ(optimizations, 25);
  ASSERT_EQ(graph.size(), batch.size());
  EXPECT_LT(maxPositionDifference(graph, batch), 1e-3);
}

TEST(PoseGraph, WithoutLoopsStaysAtOdometry) {
  std::mt19937 rng(1);
  const std::vector<Pose2> truth = squareLaps(1);
  PoseGraph2d graph = odometryGraph(truth, rng);
  const std::vector<Pose2> before = graph.poses();
  const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.loops_kept + summary.loops_rejected, 0u);
  EXPECT_LT(summary.final_cost, 1e-12);
  for (std::size_t i = 0; i < graph.size(); ++i) {
    EXPECT_TRUE(graph.poses()[i].isApprox(before[i], 1e-9)) << "node " << i;
  }
}

TEST(PoseGraph, SingleNodeAndEmptyGraphAreLeftAlone) {
  PoseGraph2d empty;
  EXPECT_TRUE(empty.optimize(PoseGraphConfig{}).converged);
  PoseGraph2d graph;
  const Pose2 start = makePose2(1.0, 2.0, 3.0);
  EXPECT_EQ(graph.addNode(start), 0);
  EXPECT_TRUE(graph.isFixed(0));
  const PoseGraphSummary summary = graph.optimize(PoseGraphConfig{});
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.solves, 0);
  EXPECT_TRUE(graph.pose(0).isApprox(start));
}

TEST(PoseGraph, FixedNodesHoldAndFreeNodesFollowTheEdges) {
  PoseGraph2d graph;
  graph.addNode(Pose2::Identity());
  graph.addNode(makePose2(5.0, 0.0, 0.0));
  graph.setFixed(0, false);
  graph.setFixed(1);
  PoseGraphEdge edge;
  edge.from = 0;
  edge.to = 1;
  edge.T_from_to = makePose2(1.0, 0.0, M_PI / 2);
  graph.addEdge(edge);
  EXPECT_TRUE(graph.optimize(PoseGraphConfig{}).converged);
  EXPECT_TRUE(graph.pose(1).isApprox(makePose2(5.0, 0.0, 0.0)));
  // T_map_0 = T_map_1 * T_from_to^-1.
  const Pose2 expected = makePose2(5.0, 0.0, 0.0) * edge.T_from_to.inverse();
  EXPECT_TRUE(graph.pose(0).isApprox(expected, 1e-6)) << graph.pose(0).matrix();
}

std::string invalidArgumentOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

TEST(PoseGraph, BadInputThrowsNamingTheEdge) {
  PoseGraph2d graph;
  graph.addNode(Pose2::Identity());
  graph.addNode(makePose2(1.0, 0.0, 0.0));
  PoseGraphEdge edge;
  edge.from = 0;
  edge.to = 2;
  edge.kind = EdgeKind::kLoop;
  std::string error = invalidArgumentOf([&] { graph.addEdge(edge); });
  EXPECT_TRUE(test::has(error, "edge 0 (loop 0 -> 2): node ids must be in [0, 2)")) << error;
  edge.to = 0;
  error = invalidArgumentOf([&] { graph.addEdge(edge); });
  EXPECT_TRUE(test::has(error, "edge 0 (loop 0 -> 0)")) << error;

  edge.to = 1;
  edge.kind = EdgeKind::kOdometry;
  EXPECT_EQ(graph.addEdge(edge), 0u);
  edge.information(0, 1) = 0.5;  // not symmetric
  error = invalidArgumentOf([&] { graph.addEdge(edge); });
  EXPECT_TRUE(test::has(error, "edge 1 (odometry 0 -> 1): information is not symmetric positive "
                               "definite")) << error;
  edge.information = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();  // indefinite
  error = invalidArgumentOf([&] { graph.addEdge(edge); });
  EXPECT_TRUE(test::has(error, "edge 1 (odometry 0 -> 1): information")) << error;
  edge.information = Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();  // only semi-definite
  error = invalidArgumentOf([&] { graph.addEdge(edge); });
  EXPECT_TRUE(test::has(error, "edge 1 (odometry 0 -> 1): information")) << error;
  edge.information.setIdentity();
  edge.T_from_to.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(test::has(invalidArgumentOf([&] { graph.addEdge(edge); }), "not finite"));
  EXPECT_EQ(graph.edges().size(), 1u);

  EXPECT_TRUE(test::has(invalidArgumentOf([&] { graph.setFixed(7); }), "no node 7"));
  EXPECT_TRUE(test::has(invalidArgumentOf([&] { graph.pose(-1); }), "no node -1"));
  EXPECT_TRUE(test::has(invalidArgumentOf([&] { graph.loopRejected(1); }), "no edge 1"));
}

TEST(PoseGraph, ConfigRejectsUnknownKeysAndBadValues) {
  PoseGraphConfig config;
  ConfigReader good = ConfigReader::fromString(
      "max_iterations: 20\nloop_loss: huber\nloop_loss_scale: 2.0\nloop_gate_chi2: 7.81\n"
      "max_solves: 2\nrecheck_rejected_loops: true\nnum_threads: 2",
      "p.yaml");
  loadPoseGraphConfig(good, config);
  EXPECT_EQ(config.max_iterations, 20);
  EXPECT_EQ(config.loop_loss, RobustLoss::kHuber);
  EXPECT_EQ(config.loop_loss_scale, 2.0);
  EXPECT_EQ(config.loop_gate_chi2, 7.81);
  EXPECT_EQ(config.max_solves, 2);
  EXPECT_TRUE(config.recheck_rejected_loops);
  EXPECT_EQ(config.num_threads, 2);

  ConfigReader unknown = ConfigReader::fromString("max_iterations: 5\nloop_gate: 3", "p.yaml");
  std::string error = test::inputErrorOf([&] { loadPoseGraphConfig(unknown, config); });
  EXPECT_TRUE(test::has(error, "loop_gate")) << error;
  ConfigReader loss = ConfigReader::fromString("loop_loss: tukey", "p.yaml");
  error = test::inputErrorOf([&] { loadPoseGraphConfig(loss, config); });
  EXPECT_TRUE(test::has(error, "p.yaml: loop_loss: expected none, huber or cauchy")) << error;
  ConfigReader scale = ConfigReader::fromString("loop_loss_scale: 0", "p.yaml");
  error = test::inputErrorOf([&] { loadPoseGraphConfig(scale, config); });
  EXPECT_TRUE(test::has(error, "p.yaml: loop_loss_scale: must be positive")) << error;
}

}  // namespace
}  // namespace mlm::follower
