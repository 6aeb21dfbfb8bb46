#include "multilevel_mapping/follower/scan_matcher.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <unordered_map>

namespace mlm::follower {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// The normal of the line through the neighbours of point i along the scan, or zero.
Vector2 lineNormal(const std::vector<Vector2>& points, std::size_t i, const Vector2& sensor,
                   const ScanPointsConfig& config) {
  const double radius_squared = config.normal_radius_m * config.normal_radius_m;
  const std::size_t first = i >= static_cast<std::size_t>(config.normal_half_window)
                                ? i - static_cast<std::size_t>(config.normal_half_window) : 0;
  const std::size_t last = std::min(points.size() - 1, i + static_cast<std::size_t>(config.normal_half_window));
  Vector2 sum = Vector2::Zero();
  Eigen::Matrix2d sum_outer = Eigen::Matrix2d::Zero();
  int count = 0;
  for (std::size_t j = first; j <= last; ++j) {
    if ((points[j] - points[i]).squaredNorm() > radius_squared) continue;
    sum += points[j];
    sum_outer += points[j] * points[j].transpose();
    ++count;
  }
  if (count < 3) return Vector2::Zero();
  const Vector2 mean = sum / count;
  const Eigen::Matrix2d covariance = sum_outer / count - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(covariance);
  const Eigen::Vector2d values = eigen.eigenvalues().cwiseMax(0.0);  // ascending
  if (!(values(1) > 0.0) || std::sqrt(values(0) / values(1)) > config.max_line_thickness) {
    return Vector2::Zero();
  }
  Vector2 normal = eigen.eigenvectors().col(0);
  if (normal.dot(sensor - points[i]) < 0.0) normal = -normal;
  return normal;
}

// Cauchy (Lorentzian) IRLS weight: large residuals, likely wrong pairs, count for little.
double cauchyWeight(double residual, double scale) {
  const double u = residual / scale;
  return 1.0 / (1.0 + u * u);
}

// Derivative of R(yaw) p with respect to yaw.
Vector2 rotatedDerivative(const Vector2& rotated) { return Vector2(-rotated.y(), rotated.x()); }

struct Normal3 {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double weighted_squared = 0.0;
  std::size_t pairs = 0;
};

// Builds the Gauss-Newton system of the scan terms at (translation, yaw).
Normal3 scanSystem(const std::vector<ScanPoint>& points, const PointMap2d& map,
                   const Vector2& translation, double yaw, double max_distance_m,
                   double cauchy_scale_m, bool allow_point_to_point,
                   const ScanMatcherConfig& config) {
  const Eigen::Rotation2Dd rotation(yaw);
  const Eigen::Matrix2d R = rotation.toRotationMatrix();
  const double information = 1.0 / (config.point_sigma_m * config.point_sigma_m);
  const double min_normal_cos = std::cos(config.max_normal_angle_deg * kDegToRad);
  Normal3 system;
  for (const ScanPoint& point : points) {
    const Vector2 rotated = R * point.position;
    const Vector2 in_map = rotated + translation;
    const auto neighbour = map.nearest(in_map, max_distance_m);
    if (!neighbour) continue;
    const MapPoint& target = map.points()[neighbour->index];
    const Vector2 d_yaw = rotatedDerivative(rotated);
    if (config.point_to_line && !target.normal.isZero()) {
      // Surfaces seen from opposite sides (both faces of a thin wall) do not pair.
      if (!point.normal.isZero() && (R * point.normal).dot(target.normal) < min_normal_cos) {
        continue;
      }
      const double residual = target.normal.dot(in_map - target.position);
      const Eigen::Vector3d J(target.normal.x(), target.normal.y(), target.normal.dot(d_yaw));
      const double w = information * cauchyWeight(residual, cauchy_scale_m);
      system.H += w * J * J.transpose();
      system.b += w * J * residual;
      system.weighted_squared += w * residual * residual;
    } else if (config.point_to_line && !allow_point_to_point) {
      // Map points without a normal (grazing or far returns) pair with whatever return is
      // nearest: point-to-point pairs along a corridor's walls fake a constraint along it.
      // They only help the coarse stage pull in from far.
      continue;
    } else {
      const Vector2 residual = in_map - target.position;
      Eigen::Matrix<double, 2, 3> J;
      J << 1.0, 0.0, d_yaw.x(), 0.0, 1.0, d_yaw.y();
      const double w = information * cauchyWeight(residual.norm(), cauchy_scale_m);
      system.H += w * J.transpose() * J;
      system.b += w * J.transpose() * residual;
      system.weighted_squared += w * residual.squaredNorm();
    }
    ++system.pairs;
  }
  return system;
}

}  // namespace

void loadScanPointsConfig(ConfigReader& reader, ScanPointsConfig& config) {
  reader.get("max_range_m", config.max_range_m);
  reader.get("normal_radius_m", config.normal_radius_m);
  reader.get("normal_half_window", config.normal_half_window);
  reader.get("max_line_thickness", config.max_line_thickness);
  reader.get("voxel_size_m", config.voxel_size_m);
  reader.rejectUnknownKeys();
  if (!(config.max_range_m > 0.0)) reader.fail("max_range_m", "must be positive");
  if (!(config.normal_radius_m > 0.0)) reader.fail("normal_radius_m", "must be positive");
  if (config.normal_half_window < 1) reader.fail("normal_half_window", "must be at least 1");
  if (config.voxel_size_m < 0.0) reader.fail("voxel_size_m", "must not be negative");
}

void loadScanMatcherConfig(ConfigReader& reader, ScanMatcherConfig& config) {
  reader.get("max_iterations", config.max_iterations);
  reader.get("coarse_correspondence_m", config.coarse_correspondence_m);
  reader.get("fine_correspondence_m", config.fine_correspondence_m);
  reader.get("point_sigma_m", config.point_sigma_m);
  reader.get("cauchy_scale_m", config.cauchy_scale_m);
  reader.get("coarse_cauchy_scale_m", config.coarse_cauchy_scale_m);
  reader.get("max_normal_angle_deg", config.max_normal_angle_deg);
  reader.get("point_to_line", config.point_to_line);
  reader.get("coarse_point_to_point", config.coarse_point_to_point);
  reader.get("min_correspondences", config.min_correspondences);
  reader.get("convergence_step_m", config.convergence_step_m);
  reader.get("convergence_step_rad", config.convergence_step_rad);
  reader.get("degeneracy_min_constraints", config.degeneracy_min_constraints);
  reader.rejectUnknownKeys();
  if (config.max_iterations < 1) reader.fail("max_iterations", "must be at least 1");
  if (!(config.fine_correspondence_m > 0.0) ||
      config.coarse_correspondence_m < config.fine_correspondence_m) {
    reader.fail("coarse_correspondence_m",
                "must be positive and at least fine_correspondence_m");
  }
  if (!(config.point_sigma_m > 0.0)) reader.fail("point_sigma_m", "must be positive");
  if (!(config.cauchy_scale_m > 0.0)) reader.fail("cauchy_scale_m", "must be positive");
  if (!(config.coarse_cauchy_scale_m > 0.0)) {
    reader.fail("coarse_cauchy_scale_m", "must be positive");
  }
  if (config.min_correspondences < 3) reader.fail("min_correspondences", "must be at least 3");
}

std::vector<ScanPoint> scanToPoints(const Scan& scan, const Pose3& T_base_lidar,
                                    const Attitude& attitude, const ScanPointsConfig& config,
                                    const std::vector<std::uint8_t>& keep) {
  // Gravity-aligned, yaw-free base frame: a tilted robot sees walls where they are in the plane.
  const Pose3 T_level_lidar =
      makePose3(Vector3::Zero(), attitude.roll_rad, attitude.pitch_rad, 0.0) * T_base_lidar;
  const Vector2 sensor = T_level_lidar.translation().head<2>();
  const double max_range = std::min(config.max_range_m, scan.range_max_m);
  std::vector<Vector2> positions;
  positions.reserve(scan.ranges_m.size());
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double range = scan.ranges_m[i];
    if (!std::isfinite(range) || range < scan.range_min_m || range > max_range) continue;
    if (!keep.empty() && (i >= keep.size() || !keep[i])) continue;
    const double angle = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Vector3 in_lidar(range * std::cos(angle), range * std::sin(angle), 0.0);
    positions.push_back((T_level_lidar * in_lidar).head<2>());
  }
  std::vector<ScanPoint> points(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    points[i].position = positions[i];
    points[i].normal = lineNormal(positions, i, sensor, config);
  }
  return config.voxel_size_m > 0.0 ? voxelSubsample(points, config.voxel_size_m) : points;
}

std::vector<ScanPoint> voxelSubsample(const std::vector<ScanPoint>& points, double voxel_size_m) {
  struct Best {
    std::size_t index;
    double squared_to_centre;
  };
  std::unordered_map<std::uint64_t, Best> voxels;
  voxels.reserve(points.size());
  const double inverse = 1.0 / voxel_size_m;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector2 scaled = points[i].position * inverse;
    const double col = std::floor(scaled.x());
    const double row = std::floor(scaled.y());
    const double squared = (scaled - Vector2(col + 0.5, row + 0.5)).squaredNorm();
    const std::uint64_t key =
        (static_cast<std::uint64_t>(static_cast<std::uint32_t>(static_cast<std::int64_t>(col))) << 32) |
        static_cast<std::uint32_t>(static_cast<std::int64_t>(row));
    const auto [it, inserted] = voxels.try_emplace(key, Best{i, squared});
    if (!inserted && squared < it->second.squared_to_centre) it->second = Best{i, squared};
  }
  std::vector<std::uint8_t> chosen(points.size(), 0);
  for (const auto& entry : voxels) chosen[entry.second.index] = 1;
  std::vector<ScanPoint> kept;
  kept.reserve(voxels.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (chosen[i]) kept.push_back(points[i]);
  }
  return kept;
}

MatchResult matchScan(const std::vector<ScanPoint>& points_in_base, const PointMap2d& map,
                      const Pose2& T_map_base_prior, const Eigen::Matrix3d& prior_information,
                      const ScanMatcherConfig& config) {
  MatchResult result;
  result.T_map_base = T_map_base_prior;
  const Vector2 prior_translation = T_map_base_prior.translation();
  const double prior_yaw = yawOf(T_map_base_prior);
  // The prior's residual lives in the prior's base frame: d(e)/d(x, y, yaw) = diag(R^T, 1).
  Eigen::Matrix3d J_prior = Eigen::Matrix3d::Identity();
  J_prior.topLeftCorner<2, 2>() = T_map_base_prior.linear().transpose();
  const Eigen::Matrix3d H_prior = J_prior.transpose() * prior_information * J_prior;

  Vector2 translation = prior_translation;
  double yaw = prior_yaw;
  Normal3 system;
  bool converged = false;
  // Stage 1 pulls in from far (a pose dead-reckoned over a ramp) with a wide kernel; stage 2
  // refines with close pairs and a narrow kernel that ignores what the map does not explain.
  const std::pair<double, double> stages[] = {
      {config.coarse_correspondence_m, config.coarse_cauchy_scale_m},
      {config.fine_correspondence_m, config.cauchy_scale_m}};
  bool coarse = true;
  for (const auto& [max_distance, kernel_scale] : stages) {
    converged = false;
    for (int iteration = 0; iteration < config.max_iterations && !converged; ++iteration) {
      ++result.iterations;
      system = scanSystem(points_in_base, map, translation, yaw, max_distance, kernel_scale,
                          coarse && config.coarse_point_to_point, config);
      if (system.pairs < static_cast<std::size_t>(config.min_correspondences)) {
        result.status = MatchStatus::kTooFewCorrespondences;
        result.correspondences = system.pairs;
        return result;
      }
      const Vector2 offset_in_prior =
          T_map_base_prior.linear().transpose() * (translation - prior_translation);
      const Eigen::Vector3d e_prior(offset_in_prior.x(), offset_in_prior.y(),
                                    wrapAngle(yaw - prior_yaw));
      const Eigen::Matrix3d H = system.H + H_prior;
      const Eigen::Vector3d b = system.b + J_prior.transpose() * prior_information * e_prior;
      const Eigen::Vector3d step = -H.ldlt().solve(b);
      translation += step.head<2>();
      yaw = wrapAngle(yaw + step.z());
      converged = step.head<2>().norm() < config.convergence_step_m &&
                  std::abs(step.z()) < config.convergence_step_rad;
    }
    coarse = false;
  }
  system = scanSystem(points_in_base, map, translation, yaw, config.fine_correspondence_m,
                      config.cauchy_scale_m, false, config);
  result.status = converged ? MatchStatus::kConverged : MatchStatus::kMaxIterations;
  result.correspondences = system.pairs;
  if (system.pairs < static_cast<std::size_t>(config.min_correspondences)) {
    result.status = MatchStatus::kTooFewCorrespondences;
    return result;
  }

  // Degeneracy: translation directions the scan hardly constrains keep the odometry's value,
  // rather than sliding along a corridor on the strength of a few noisy returns.
  const double sigma_squared = config.point_sigma_m * config.point_sigma_m;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(system.H.topLeftCorner<2, 2>());
  result.min_constraints = eigen.eigenvalues()(0) * sigma_squared;
  if (result.min_constraints < config.degeneracy_min_constraints) {
    const Vector2 direction = eigen.eigenvectors().col(0);
    translation -= direction * direction.dot(translation - prior_translation);
    result.degenerate = true;
    result.degenerate_direction_in_map = direction;
  }
  result.T_map_base = makePose2(translation.x(), translation.y(), yaw);
  result.rms_m = std::sqrt(system.weighted_squared * sigma_squared /
                           static_cast<double>(system.pairs));
  // Laplace approximation around the optimum: the inverse of the Gauss-Newton Hessian.
  result.covariance = (system.H + H_prior).inverse();
  return result;
}

}  // namespace mlm::follower
