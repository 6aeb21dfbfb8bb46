#include "multilevel_mapping/follower/pose_graph.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace mlm::follower {
namespace {

using State = std::array<double, 3>;  // x [m], y [m], yaw [rad] of T_map_node

State toState(const Pose2& pose) {
  return {pose.translation().x(), pose.translation().y(), yawOf(pose)};
}

// The SE(2) error of one edge, whitened: W * [R_from^T (t_to - t_from) - t_meas;
// wrap(yaw_to - yaw_from - yaw_meas)] with W^T W = information. Yaw enters only through sin, cos
// and the wrapped difference, so the parameters need no manifold: any real yaw is a valid pose.
class EdgeResidual {
 public:
  EdgeResidual(const Pose2& T_from_to, const Eigen::Matrix3d& sqrt_information)
      : measured_(toState(T_from_to)), sqrt_information_(sqrt_information) {}

  template <class T>
  bool operator()(const T* from, const T* to, T* residual) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    const T c = cos(from[2]);
    const T s = sin(from[2]);
    const T dx = to[0] - from[0];
    const T dy = to[1] - from[1];
    const T dyaw = to[2] - from[2] - T(measured_[2]);
    Eigen::Matrix<T, 3, 1> error;
    error << c * dx + s * dy - T(measured_[0]), -s * dx + c * dy - T(measured_[1]),
        atan2(sin(dyaw), cos(dyaw));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> whitened(residual);
    whitened = sqrt_information_.cast<T>() * error;
    return true;
  }

 private:
  State measured_;
  Eigen::Matrix3d sqrt_information_;
};

// Upper W with W^T W = information (information = L L^T, W = L^T), or nullopt when the
// information is not symmetric positive definite.
std::optional<Eigen::Matrix3d> sqrtInformation(const Eigen::Matrix3d& information) {
  if (!information.allFinite()) return std::nullopt;
  const double asymmetry = (information - information.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-9 * std::max(1.0, information.cwiseAbs().maxCoeff())) return std::nullopt;
  const Eigen::LLT<Eigen::Matrix3d> llt(information);
  if (llt.info() != Eigen::Success) return std::nullopt;
  return Eigen::Matrix3d(llt.matrixU());
}

// e^T * information * e of an edge at the given states.
double chi2Of(const PoseGraphEdge& edge, const State& from, const State& to) {
  const EdgeResidual residual(edge.T_from_to, *sqrtInformation(edge.information));
  Eigen::Vector3d whitened;
  residual(from.data(), to.data(), whitened.data());
  return whitened.squaredNorm();
}

ceres::LossFunction* makeLoopLoss(const PoseGraphConfig& config) {
  switch (config.loop_loss) {
    case RobustLoss::kNone:
      return nullptr;
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(config.loop_loss_scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(config.loop_loss_scale);
  }
  return nullptr;
}

// SuiteSparse where the Ceres build has it, else Eigen's sparse Cholesky, else dense QR (slow
// beyond a few hundred nodes, but correct).
void chooseLinearSolver(ceres::Solver::Options& options) {
  for (const auto library : {ceres::SUITE_SPARSE, ceres::EIGEN_SPARSE, ceres::CX_SPARSE}) {
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(library)) {
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      options.sparse_linear_algebra_library_type = library;
      return;
    }
  }
  options.linear_solver_type = ceres::DENSE_QR;
}

const char* kindName(EdgeKind kind) { return kind == EdgeKind::kLoop ? "loop" : "odometry"; }

std::vector<State> statesOf(const std::vector<Pose2>& poses) {
  std::vector<State> states;
  states.reserve(poses.size());
  for (const Pose2& pose : poses) states.push_back(toState(pose));
  return states;
}

// One Ceres solve over the edges not rejected, in place on `states`; nullopt when no edge takes
// part. Throws std::runtime_error when Ceres fails.
std::optional<ceres::Solver::Summary> solve(const std::vector<PoseGraphEdge>& edges,
                                            const std::vector<char>& rejected,
                                            const std::vector<char>& fixed,
                                            const PoseGraphConfig& config,
                                            std::vector<State>& states) {
  ceres::Problem problem;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (rejected[e]) continue;
    const PoseGraphEdge& edge = edges[e];
    auto* cost = new ceres::AutoDiffCostFunction<EdgeResidual, 3, 3, 3>(
        new EdgeResidual(edge.T_from_to, *sqrtInformation(edge.information)));
    ceres::LossFunction* loss = edge.kind == EdgeKind::kLoop ? makeLoopLoss(config) : nullptr;
    problem.AddResidualBlock(cost, loss, states[static_cast<std::size_t>(edge.from)].data(),
                             states[static_cast<std::size_t>(edge.to)].data());
  }
  if (problem.NumResidualBlocks() == 0) return std::nullopt;
  for (std::size_t i = 0; i < states.size(); ++i) {
    // A node without edges is not in the problem, and Ceres refuses to fix what it lacks.
    if (fixed[i] && problem.HasParameterBlock(states[i].data())) {
      problem.SetParameterBlockConstant(states[i].data());
    }
  }
  ceres::Solver::Options options;
  chooseLinearSolver(options);
  options.max_num_iterations = config.max_iterations;
  options.num_threads = config.num_threads;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) {
    throw std::runtime_error("PoseGraph2d::optimize: Ceres failed: " + summary.message);
  }
  return summary;
}

// Marks the loops whose chi-square at `states` exceeds the gate; whether any was marked. The gate
// is on the plain error: the robust loss has already down-weighted exactly these loops.
bool rejectLoops(const std::vector<PoseGraphEdge>& edges, const std::vector<State>& states,
                 double gate_chi2, std::vector<char>& rejected) {
  bool rejected_any = false;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const PoseGraphEdge& edge = edges[e];
    if (edge.kind != EdgeKind::kLoop || rejected[e]) continue;
    const double chi2 = chi2Of(edge, states[static_cast<std::size_t>(edge.from)],
                               states[static_cast<std::size_t>(edge.to)]);
    if (chi2 > gate_chi2) {
      rejected[e] = true;
      rejected_any = true;
    }
  }
  return rejected_any;
}

}  // namespace

void loadPoseGraphConfig(ConfigReader& reader, PoseGraphConfig& config) {
  reader.get("max_iterations", config.max_iterations);
  std::string loss;
  reader.get("loop_loss", loss);
  reader.get("loop_loss_scale", config.loop_loss_scale);
  reader.get("loop_gate_chi2", config.loop_gate_chi2);
  reader.get("max_solves", config.max_solves);
  reader.get("recheck_rejected_loops", config.recheck_rejected_loops);
  reader.get("num_threads", config.num_threads);
  reader.rejectUnknownKeys();
  if (loss == "none") {
    config.loop_loss = RobustLoss::kNone;
  } else if (loss == "huber") {
    config.loop_loss = RobustLoss::kHuber;
  } else if (loss == "cauchy") {
    config.loop_loss = RobustLoss::kCauchy;
  } else if (!loss.empty()) {
    reader.fail("loop_loss", "expected none, huber or cauchy, got '" + loss + "'");
  }
  if (config.max_iterations < 1) reader.fail("max_iterations", "must be at least 1");
  if (!(config.loop_loss_scale > 0.0)) reader.fail("loop_loss_scale", "must be positive");
  if (!(config.loop_gate_chi2 > 0.0)) reader.fail("loop_gate_chi2", "must be positive");
  if (config.max_solves < 1) reader.fail("max_solves", "must be at least 1");
  if (config.num_threads < 1) reader.fail("num_threads", "must be at least 1");
}

int PoseGraph2d::addNode(const Pose2& initial_guess) {
  if (!initial_guess.matrix().allFinite()) {
    throw std::invalid_argument("PoseGraph2d::addNode: node " + std::to_string(poses_.size()) +
                                ": initial guess is not finite");
  }
  poses_.push_back(initial_guess);
  fixed_.push_back(poses_.size() == 1);
  return static_cast<int>(poses_.size() - 1);
}

std::size_t PoseGraph2d::addEdge(const PoseGraphEdge& edge) {
  const std::size_t index = edges_.size();
  const auto fail = [&](const std::string& problem) {
    throw std::invalid_argument("PoseGraph2d::addEdge: edge " + std::to_string(index) + " (" +
                                kindName(edge.kind) + " " + std::to_string(edge.from) + " -> " +
                                std::to_string(edge.to) + "): " + problem);
  };
  const auto exists = [&](int id) { return id >= 0 && static_cast<std::size_t>(id) < size(); };
  if (!exists(edge.from) || !exists(edge.to)) {
    fail("node ids must be in [0, " + std::to_string(size()) + ")");
  }
  if (edge.from == edge.to) fail("an edge must join two different nodes");
  if (!edge.T_from_to.matrix().allFinite()) fail("measurement is not finite");
  if (!sqrtInformation(edge.information)) fail("information is not symmetric positive definite");
  edges_.push_back(edge);
  loop_rejected_.push_back(false);
  return index;
}

void PoseGraph2d::setFixed(int id, bool fixed) {
  checkId(id, "setFixed");
  fixed_[static_cast<std::size_t>(id)] = fixed;
}

bool PoseGraph2d::isFixed(int id) const {
  checkId(id, "isFixed");
  return fixed_[static_cast<std::size_t>(id)] != 0;
}

const Pose2& PoseGraph2d::pose(int id) const {
  checkId(id, "pose");
  return poses_[static_cast<std::size_t>(id)];
}

bool PoseGraph2d::loopRejected(std::size_t edge_index) const {
  if (edge_index >= edges_.size()) {
    throw std::invalid_argument("PoseGraph2d::loopRejected: no edge " +
                                std::to_string(edge_index) + " (" +
                                std::to_string(edges_.size()) + " edges)");
  }
  return loop_rejected_[edge_index] != 0;
}

void PoseGraph2d::checkId(int id, const char* what) const {
  if (id < 0 || static_cast<std::size_t>(id) >= size()) {
    throw std::invalid_argument(std::string("PoseGraph2d::") + what + ": no node " +
                                std::to_string(id) + " (" + std::to_string(size()) + " nodes)");
  }
}

PoseGraphSummary PoseGraph2d::optimize(const PoseGraphConfig& config) {
  const auto start_time = std::chrono::steady_clock::now();
  // Work on copies, so that a Ceres failure leaves the graph as it was.
  std::vector<char> rejected = loop_rejected_;
  if (config.recheck_rejected_loops) std::fill(rejected.begin(), rejected.end(), 0);
  // 1. Solve from the current poses; while the gate rejects loops, solve again without them and
  //    from the same start, since the wrong loops may have pulled the poses. An unconverged
  //    solve is not gated: its large errors would reject correct loops.
  const std::vector<State> start_states = statesOf(poses_);
  std::vector<State> states;
  PoseGraphSummary summary;
  summary.converged = true;
  do {
    states = start_states;
    const auto solved = solve(edges_, rejected, fixed_, config, states);
    if (!solved) break;
    if (summary.solves++ == 0) summary.initial_cost = solved->initial_cost;
    summary.final_cost = solved->final_cost;
    summary.iterations += static_cast<int>(solved->iterations.size()) - 1;  // less iteration 0
    summary.converged = solved->termination_type == ceres::CONVERGENCE;
  } while (summary.converged && summary.solves < config.max_solves &&
           rejectLoops(edges_, states, config.loop_gate_chi2, rejected));
  // 2. Commit the poses and the rejections.
  if (summary.solves > 0) {
    for (std::size_t i = 0; i < size(); ++i) {
      poses_[i] = makePose2(states[i][0], states[i][1], states[i][2]);
    }
    loop_rejected_ = std::move(rejected);
  }
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    if (edges_[e].kind != EdgeKind::kLoop) continue;
    ++(loop_rejected_[e] ? summary.loops_rejected : summary.loops_kept);
  }
  summary.solve_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_time)
          .count();
  return summary;
}

}  // namespace mlm::follower
