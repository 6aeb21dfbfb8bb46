#include "multilevel_mapping/leader/lidar_odometry.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace mlm::leader {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Rotation and translation of the estimate apart: the rotation is perturbed on the left, about
// the odom axes, and the translation added, so a step rotates the scan about the robot and not
// about the far-away odom origin.
struct State {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vector3 t = Vector3::Zero();
};

Vector3 rotationError(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_seed) {
  const Eigen::AngleAxisd error(R * R_seed.transpose());
  return error.angle() * error.axis();
}

Eigen::Matrix3d expSo3(const Vector3& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

// Directions of one 3x3 block (rotation at 0, translation at 3) of the ICP information worth
// fewer than min_constraints points: the seed holds them through a stiff prior, so that noise
// along an unconstrained direction cannot slide the pose (solution remapping, Zhang et al.
// 2016). Returns the weakest direction's worth.
double holdDegenerate(const Matrix6& H_icp, int offset, const Vector6& error,
                      const IcpConfig& config, Matrix6& H, Vector6& b) {
  const double point_variance = config.point_sigma_m * config.point_sigma_m;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(H_icp.block<3, 3>(offset, offset));
  const double stiffness = 1e6 * std::max(1.0, H_icp.diagonal().maxCoeff());
  for (int k = 0; k < 3; ++k) {
    if (solver.eigenvalues()(k) * point_variance >= config.degeneracy_min_constraints) continue;
    const Vector3 direction = solver.eigenvectors().col(k);
    const Eigen::Matrix3d hold = stiffness * direction * direction.transpose();
    H.block<3, 3>(offset, offset) += hold;
    b.segment<3>(offset) += hold * error.segment<3>(offset);
  }
  return std::max(0.0, solver.eigenvalues()(0)) * point_variance;
}

// One linearisation: the normal equations of the matched plane distances.
struct Linearisation {
  Matrix6 H = Matrix6::Zero();
  Vector6 b = Vector6::Zero();
  std::size_t matches = 0;
  std::size_t inliers = 0;
  double inlier_sq_sum = 0.0;
};

Linearisation linearise(const Points& points_in_base, const Vector3& sensor_in_base,
                        const LocalMap& map, const State& state, double kernel_scale_m,
                        const IcpConfig& config) {
  Linearisation result;
  const Eigen::Matrix3f R = state.R.cast<float>();
  const Eigen::Vector3f t = state.t.cast<float>();
  const Eigen::Vector3f sensor = (state.R * sensor_in_base + state.t).cast<float>();
  // A plane distance beyond three kernel scales weighs under 1 %, so a far reach only pays while
  // the kernel is wide; the fine reach stays, as a match far from its map point may still lie
  // on the point's plane.
  const auto max_distance = static_cast<float>(std::min(
      config.max_correspondence_m, std::max(config.fine_correspondence_m, 3.0 * kernel_scale_m)));
  const double kernel_sq = kernel_scale_m * kernel_scale_m;
  const double point_weight = 1.0 / (config.point_sigma_m * config.point_sigma_m);
  const double inlier_m = config.inlier_kernel_scales * config.kernel_scale_m;
  for (const Eigen::Vector3f& point : points_in_base) {
    const Eigen::Vector3f rotated = R * point;
    const Eigen::Vector3f query = rotated + t;
    const std::optional<MapPlane> plane = map.nearestPlane(query, max_distance, sensor);
    if (!plane) continue;
    const Vector3 normal = plane->normal_in_odom.cast<double>();
    const double residual = normal.dot((query - plane->point_in_odom).cast<double>());
    Vector6 jacobian;
    jacobian << rotated.cast<double>().cross(normal), normal;
    const double kernel = kernel_sq / (kernel_sq + residual * residual);
    const double weight = point_weight * kernel * kernel;
    result.H.selfadjointView<Eigen::Upper>().rankUpdate(jacobian, weight);
    result.b += weight * residual * jacobian;
    ++result.matches;
    if (std::abs(residual) < inlier_m) {
      ++result.inliers;
      result.inlier_sq_sum += residual * residual;
    }
  }
  result.H = result.H.selfadjointView<Eigen::Upper>();
  return result;
}

Pose3 poseOf(const State& state) {
  Pose3 pose = Pose3::Identity();
  pose.linear() = state.R;
  pose.translation() = state.t;
  return pose;
}

}  // namespace

IcpResult alignPointToPlane(const Points& points_in_base, const Vector3& sensor_in_base,
                            const LocalMap& map, const Pose3& T_odom_base_seed,
                            const PriorInformation& prior, const IcpConfig& config) {
  IcpResult result;
  result.T_odom_base = T_odom_base_seed;
  if (points_in_base.empty() || map.empty()) return result;
  const Eigen::Matrix3d R_seed = T_odom_base_seed.linear();
  const Vector3 t_seed = T_odom_base_seed.translation();
  State state{R_seed, t_seed};
  Linearisation last;
  bool converged = false;
  // A seed a few decimetres off sees its true matches far out in the kernel's tail, where they
  // weigh nothing: the kernel starts wide and halves down to its own scale.
  double kernel_scale_m = std::max(config.coarse_kernel_scale_m, config.kernel_scale_m);
  while (result.iterations < config.max_iterations && !converged) {
    ++result.iterations;
    last = linearise(points_in_base, sensor_in_base, map, state, kernel_scale_m, config);
    if (last.matches < static_cast<std::size_t>(std::max(config.min_matches, 6))) break;
    Vector6 error;
    error << rotationError(state.R, R_seed), state.t - t_seed;
    Matrix6 H = last.H;
    H.diagonal() += prior;
    Vector6 b = last.b + prior.cwiseProduct(error);
    result.rotation_constraints = holdDegenerate(last.H, 0, error, config, H, b);
    result.translation_constraints = holdDegenerate(last.H, 3, error, config, H, b);
    const Vector6 step = -H.ldlt().solve(b);
    if (!step.allFinite()) break;
    state.R = (expSo3(step.head<3>()) * state.R).eval();
    state.t += step.tail<3>();
    converged = kernel_scale_m == config.kernel_scale_m &&
                step.head<3>().norm() < config.convergence_rad &&
                step.tail<3>().norm() < config.convergence_m;
    kernel_scale_m = std::max(0.5 * kernel_scale_m, config.kernel_scale_m);
  }
  result.matches = last.matches;
  result.inlier_fraction =
      static_cast<double>(last.inliers) / static_cast<double>(points_in_base.size());
  result.rms_m =
      last.inliers > 0 ? std::sqrt(last.inlier_sq_sum / static_cast<double>(last.inliers)) : 0.0;
  result.degenerate = result.rotation_constraints < config.degeneracy_min_constraints ||
                      result.translation_constraints < config.degeneracy_min_constraints;
  if (last.matches < static_cast<std::size_t>(config.min_matches) ||
      result.inlier_fraction < config.min_inlier_fraction) {
    result.status = IcpStatus::kTooFewMatches;
    return result;
  }
  if ((state.t - t_seed).norm() > config.max_correction_m ||
      rotationError(state.R, R_seed).norm() > config.max_correction_rad || !state.t.allFinite()) {
    result.status = IcpStatus::kDiverged;
    return result;
  }
  result.status = converged ? IcpStatus::kConverged : IcpStatus::kMaxIterations;
  result.T_odom_base = poseOf(state);
  return result;
}

}  // namespace mlm::leader
