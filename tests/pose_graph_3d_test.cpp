#include "multilevel_mapping/leader/pose_graph_3d.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace mlm::leader {
namespace {

constexpr double kSigmaM = 0.01;
constexpr double kSigmaRad = 0.002;

// Ground truth: a square lap of 10 m sides at 1 m steps that climbs 1 m on its second side (a
// ramp, pitched) and comes back down on its fourth, ending where it started.
std::vector<Pose3> rampLap() {
  std::vector<Pose3> poses;
  Vector3 at = Vector3::Zero();
  for (int side = 0; side < 4; ++side) {
    const double yaw = side * M_PI / 2.0;
    const double rise = side == 1 ? 0.1 : side == 3 ? -0.1 : 0.0;  // per metre
    for (int k = 0; k < 10; ++k) {
      poses.push_back(makePose3(at, 0.0, -std::atan(rise), yaw));
      at += Vector3(std::cos(yaw), std::sin(yaw), rise);
    }
  }
  poses.push_back(makePose3(at, 0.0, 0.0, 0.0));
  return poses;
}

Pose3 perturbed(const Pose3& pose, double sigma_m, double sigma_rad, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const Vector3 rotation(normal(rng), normal(rng), normal(rng));
  Pose3 noise = Pose3::Identity();
  noise.translation() = sigma_m * Vector3(normal(rng), normal(rng), normal(rng));
  noise.linear() = Eigen::AngleAxisd(sigma_rad * rotation.norm(), rotation.normalized())
                       .toRotationMatrix();
  return pose * noise;
}

PoseGraph3dEdge edgeOf(const std::vector<Pose3>& truth, int from, int to, PoseEdgeKind kind) {
  PoseGraph3dEdge edge;
  edge.from = from;
  edge.to = to;
  edge.T_from_to = truth[static_cast<std::size_t>(from)].inverse() *
                   truth[static_cast<std::size_t>(to)];
  edge.information = diagonalInformation(kSigmaM, kSigmaRad);
  edge.kind = kind;
  return edge;
}

double maxPositionError(const PoseGraph3d& graph, const std::vector<Pose3>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    worst = std::max(worst, (graph.poses()[i].translation() - truth[i].translation()).norm());
  }
  return worst;
}

// A graph of noisy odometry, dead-reckoned from the true start, optionally closed by a loop from
// the last node back to the first.
PoseGraph3d driftedGraph(const std::vector<Pose3>& truth, std::mt19937& rng) {
  PoseGraph3d graph;
  graph.addNode(truth.front());
  for (int i = 1; i < static_cast<int>(truth.size()); ++i) {
    PoseGraph3dEdge edge = edgeOf(truth, i - 1, i, PoseEdgeKind::kOdometry);
    edge.T_from_to = perturbed(edge.T_from_to, kSigmaM, kSigmaRad, rng);
    graph.addNode(graph.pose(i - 1) * edge.T_from_to);
    graph.addEdge(edge);
  }
  return graph;
}

TEST(PoseGraph3d, ExactEdgesPullPerturbedNodesOntoTheTruth) {
  const std::vector<Pose3> truth = rampLap();
  std::mt19937 rng(3);
  PoseGraph3d graph;
  graph.addNode(truth.front());
  for (std::size_t i = 1; i < truth.size(); ++i) graph.addNode(perturbed(truth[i], 0.2, 0.05, rng));
  for (int i = 1; i < static_cast<int>(truth.size()); ++i) {
    graph.addEdge(edgeOf(truth, i - 1, i, PoseEdgeKind::kOdometry));
  }
  const PoseGraph3dSummary summary = graph.optimize(PoseGraph3dConfig{});
  EXPECT_TRUE(summary.converged);
  EXPECT_GT(summary.initial_cost, summary.final_cost);
  EXPECT_LT(maxPositionError(graph, truth), 1e-6);
  EXPECT_TRUE(graph.pose(0).isApprox(truth.front()));  // node 0 is fixed
}

TEST(PoseGraph3d, LoopClosureRemovesMostOfTheDrift) {
  const std::vector<Pose3> truth = rampLap();
  std::mt19937 rng(5);
  PoseGraph3d graph = driftedGraph(truth, rng);
  const double drift = (graph.poses().back().translation() - truth.back().translation()).norm();
  graph.addEdge(edgeOf(truth, 0, static_cast<int>(truth.size()) - 1, PoseEdgeKind::kLoop));
  graph.optimize(PoseGraph3dConfig{});
  const double closed = (graph.poses().back().translation() - truth.back().translation()).norm();
  EXPECT_GT(drift, 0.05);
  EXPECT_LT(closed, 0.3 * drift);
  EXPECT_LT(maxPositionError(graph, truth), drift);
}

TEST(PoseGraph3d, CauchyLossLimitsAWrongLoop) {
  const std::vector<Pose3> truth = rampLap();
  std::mt19937 rng(11);
  PoseGraph3d graph = driftedGraph(truth, rng);
  graph.addEdge(edgeOf(truth, 0, static_cast<int>(truth.size()) - 1, PoseEdgeKind::kLoop));
  PoseGraph3dEdge wrong = edgeOf(truth, 5, 25, PoseEdgeKind::kLoop);
  wrong.T_from_to.translation() += Vector3(2.0, 0.0, 0.0);  // a false match 2 m off
  graph.addEdge(wrong);
  graph.optimize(PoseGraph3dConfig{});
  EXPECT_LT(maxPositionError(graph, truth), 0.5);
}

TEST(PoseGraph3d, WithoutEdgesNothingMoves) {
  PoseGraph3d graph;
  const Pose3 pose = makePose3(Vector3(1.0, 2.0, 3.0), 0.1, 0.2, 0.3);
  graph.addNode(Pose3::Identity());
  graph.addNode(pose);
  const PoseGraph3dSummary summary = graph.optimize(PoseGraph3dConfig{});
  EXPECT_TRUE(summary.converged);
  EXPECT_EQ(summary.iterations, 0);
  EXPECT_TRUE(graph.pose(1).isApprox(pose));
}

TEST(PoseGraph3d, RejectsBadNodesAndEdges) {
  PoseGraph3d graph;
  Pose3 bad = Pose3::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THROW(graph.addNode(bad), std::invalid_argument);
  graph.addNode(Pose3::Identity());
  graph.addNode(Pose3::Identity());
  PoseGraph3dEdge edge;
  edge.from = 0;
  edge.to = 2;
  EXPECT_THROW(graph.addEdge(edge), std::invalid_argument);  // no node 2
  edge.to = 0;
  EXPECT_THROW(graph.addEdge(edge), std::invalid_argument);  // a self loop
  edge.to = 1;
  edge.information(0, 0) = -1.0;
  EXPECT_THROW(graph.addEdge(edge), std::invalid_argument);  // not positive definite
  edge.information = Information6::Identity();
  edge.information(0, 1) = 0.5;
  EXPECT_THROW(graph.addEdge(edge), std::invalid_argument);  // not symmetric
  EXPECT_THROW(graph.pose(5), std::invalid_argument);
}

TEST(PoseGraph3d, ConfigRejectsUnknownKeysAndBadValues) {
  PoseGraph3dConfig config;
  ConfigReader good = ConfigReader::fromString("{max_iterations: 20, loop_loss_scale: 2.0}", "t");
  loadPoseGraph3dConfig(good, config);
  EXPECT_EQ(config.max_iterations, 20);
  EXPECT_DOUBLE_EQ(config.loop_loss_scale, 2.0);
  ConfigReader unknown = ConfigReader::fromString("{max_iteration: 20}", "t");
  EXPECT_THROW(loadPoseGraph3dConfig(unknown, config), InputError);
  ConfigReader negative = ConfigReader::fromString("{loop_loss_scale: -1}", "t");
  EXPECT_THROW(loadPoseGraph3dConfig(negative, config), InputError);
}

}  // namespace
}  // namespace mlm::leader
