#include "multilevel_mapping/leader/pose_graph_3d.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>

#include <array>
#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>

namespace mlm::leader {
namespace {

// Position (x, y, z) and unit quaternion (x, y, z, w, Eigen's storage order) of T_odom_node.
struct State {
  std::array<double, 3> position{};
  std::array<double, 4> rotation{};
};

State toState(const Pose3& pose) {
  State state;
  Eigen::Map<Vector3>(state.position.data()) = pose.translation();
  Eigen::Map<Quaternion>(state.rotation.data()) = Quaternion(pose.linear()).normalized();
  return state;
}

Pose3 toPose(const State& state) {
  Pose3 pose = Pose3::Identity();
  pose.translation() = Eigen::Map<const Vector3>(state.position.data());
  pose.linear() =
      Eigen::Map<const Quaternion>(state.rotation.data()).normalized().toRotationMatrix();
  return pose;
}

// The edge error in the `from` frame, whitened: W [R_from^T (t_to - t_from) - t_meas;
// 2 vec(q_meas * q_rel^-1)] with W^T W = information (the rotation part is the small-angle
// rotation vector from the measurement to the estimate).
class EdgeResidual {
 public:
  EdgeResidual(const Pose3& T_from_to, const Information6& sqrt_information)
      : t_measured_(T_from_to.translation()),
        q_measured_(Quaternion(T_from_to.linear()).normalized()),
        sqrt_information_(sqrt_information) {}

  template <class T>
  bool operator()(const T* t_from_data, const T* q_from_data, const T* t_to_data,
                  const T* q_to_data, T* residual_data) const {
    using Vector3T = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Vector3T> t_from(t_from_data);
    const Eigen::Map<const Vector3T> t_to(t_to_data);
    const Eigen::Map<const Eigen::Quaternion<T>> q_from(q_from_data);
    const Eigen::Map<const Eigen::Quaternion<T>> q_to(q_to_data);
    const Eigen::Quaternion<T> q_from_inverse = q_from.conjugate();
    const Eigen::Quaternion<T> q_relative = q_from_inverse * q_to;
    const Vector3T t_relative = q_from_inverse * (t_to - t_from);
    const Eigen::Quaternion<T> q_error = q_measured_.cast<T>() * q_relative.conjugate();
    Eigen::Matrix<T, 6, 1> error;
    error.template head<3>() = t_relative - t_measured_.cast<T>();
    error.template tail<3>() = T(2.0) * q_error.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(residual_data);
    residual = sqrt_information_.cast<T>() * error;
    return true;
  }

 private:
  Vector3 t_measured_;
  Quaternion q_measured_;
  Information6 sqrt_information_;
};

// Upper W with W^T W = information, or nullopt when it is not symmetric positive definite.
std::optional<Information6> sqrtInformation(const Information6& information) {
  if (!information.allFinite()) return std::nullopt;
  const double asymmetry = (information - information.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-9 * std::max(1.0, information.cwiseAbs().maxCoeff())) return std::nullopt;
  const Eigen::LLT<Information6> llt(information);
  if (llt.info() != Eigen::Success) return std::nullopt;
  return Information6(llt.matrixU());
}

const char* kindName(PoseEdgeKind kind) {
  return kind == PoseEdgeKind::kLoop ? "loop" : "odometry";
}

}  // namespace

void loadPoseGraph3dConfig(ConfigReader& reader, PoseGraph3dConfig& config) {
  reader.get("max_iterations", config.max_iterations);
  reader.get("loop_loss_scale", config.loop_loss_scale);
  reader.get("num_threads", config.num_threads);
  reader.rejectUnknownKeys();
  if (config.max_iterations < 1) reader.fail("max_iterations", "must be >= 1");
  if (!(config.loop_loss_scale > 0.0)) reader.fail("loop_loss_scale", "must be positive");
  if (config.num_threads < 1) reader.fail("num_threads", "must be >= 1");
}

Information6 diagonalInformation(double sigma_m, double sigma_rad) {
  Eigen::Matrix<double, 6, 1> diagonal;
  diagonal << Vector3::Constant(1.0 / (sigma_m * sigma_m)),
      Vector3::Constant(1.0 / (sigma_rad * sigma_rad));
  return diagonal.asDiagonal();
}

int PoseGraph3d::addNode(const Pose3& initial_guess) {
  if (!initial_guess.matrix().allFinite()) {
    throw std::invalid_argument("PoseGraph3d::addNode: non-finite pose");
  }
  poses_.push_back(initial_guess);
  return static_cast<int>(poses_.size()) - 1;
}

void PoseGraph3d::checkId(int id, const char* what) const {
  if (id < 0 || static_cast<std::size_t>(id) >= poses_.size()) {
    throw std::invalid_argument(std::string("PoseGraph3d: ") + what + ": no node " +
                                std::to_string(id));
  }
}

std::size_t PoseGraph3d::addEdge(const PoseGraph3dEdge& edge) {
  const std::string name = "PoseGraph3d::addEdge: edge " + std::to_string(edges_.size()) + " (" +
                           kindName(edge.kind) + ", " + std::to_string(edge.from) + " -> " +
                           std::to_string(edge.to) + ")";
  checkId(edge.from, name.c_str());
  checkId(edge.to, name.c_str());
  if (edge.from == edge.to) throw std::invalid_argument(name + ": joins a node to itself");
  if (!edge.T_from_to.matrix().allFinite()) {
    throw std::invalid_argument(name + ": non-finite measurement");
  }
  if (!sqrtInformation(edge.information)) {
    throw std::invalid_argument(name + ": information is not symmetric positive definite");
  }
  edges_.push_back(edge);
  return edges_.size() - 1;
}

const Pose3& PoseGraph3d::pose(int id) const {
  checkId(id, "pose");
  return poses_[static_cast<std::size_t>(id)];
}

PoseGraph3dSummary PoseGraph3d::optimize(const PoseGraph3dConfig& config) {
  const auto start = std::chrono::steady_clock::now();
  PoseGraph3dSummary result;
  if (edges_.empty()) {
    result.converged = true;
    return result;
  }
  std::vector<State> states;
  states.reserve(poses_.size());
  for (const Pose3& pose : poses_) states.push_back(toState(pose));
  ceres::Problem problem;
  for (const PoseGraph3dEdge& edge : edges_) {
    auto* cost = new ceres::AutoDiffCostFunction<EdgeResidual, 6, 3, 4, 3, 4>(
        new EdgeResidual(edge.T_from_to, *sqrtInformation(edge.information)));
    ceres::LossFunction* loss =
        edge.kind == PoseEdgeKind::kLoop ? new ceres::CauchyLoss(config.loop_loss_scale) : nullptr;
    State& from = states[static_cast<std::size_t>(edge.from)];
    State& to = states[static_cast<std::size_t>(edge.to)];
    problem.AddResidualBlock(cost, loss, from.position.data(), from.rotation.data(),
                             to.position.data(), to.rotation.data());
  }
  for (State& state : states) {
    // A node without edges is not in the problem, and Ceres refuses to touch what it lacks.
    if (problem.HasParameterBlock(state.rotation.data())) {
      problem.SetManifold(state.rotation.data(), new ceres::EigenQuaternionManifold);
    }
  }
  if (problem.HasParameterBlock(states.front().position.data())) {
    problem.SetParameterBlockConstant(states.front().position.data());
    problem.SetParameterBlockConstant(states.front().rotation.data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(
          options.sparse_linear_algebra_library_type)) {
    options.linear_solver_type = ceres::DENSE_QR;
  }
  options.max_num_iterations = config.max_iterations;
  options.num_threads = config.num_threads;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) {
    throw std::runtime_error("PoseGraph3d::optimize: Ceres failed: " + summary.message);
  }
  for (std::size_t i = 0; i < states.size(); ++i) poses_[i] = toPose(states[i]);
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.solve_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace mlm::leader
