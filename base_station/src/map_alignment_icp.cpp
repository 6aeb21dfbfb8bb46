#include "map_alignment_icp.hpp"

#include <nanoflann.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mlm::base_station::detail {
namespace {

struct PointCloud {
  std::vector<Vector2> points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>,
                                                   PointCloud, 2>;

// Share of the point-to-point error kept along a wall, so that a corridor's walls alone do not
// leave the shift along it free.
constexpr double kAlongWallWeight = 0.1;

Vector2 perpendicular(const Vector2& v) { return Vector2(-v.y(), v.x()); }

}  // namespace

struct WallIcp::Impl {
  PointCloud cloud;
  std::vector<Eigen::Matrix2d> information;  // n n^T + kAlongWallWeight I on walls, I elsewhere
  KdTree tree;
  explicit Impl(PointCloud points) : cloud(std::move(points)), tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

WallIcp::WallIcp(const StateGrid& a) : a_(a) {
  PointCloud cloud;
  std::vector<Eigen::Matrix2d> information;
  for (int row = 0; row < a.height; ++row) {
    for (int col = 0; col < a.width; ++col) {
      if (a.at(col, row) != kOccupied) continue;
      // The wall's direction from the scatter of the occupied cells within two cells.
      Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
      for (int dr = -2; dr <= 2; ++dr) {
        for (int dc = -2; dc <= 2; ++dc) {
          if (a.at(col + dc, row + dr) == kOccupied) scatter += Vector2(dc, dr) * Vector2(dc, dr).transpose();
        }
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
      const bool line = solver.eigenvalues()(1) > 0.0 && solver.eigenvalues()(0) < 0.2 * solver.eigenvalues()(1);
      const Vector2 normal = solver.eigenvectors().col(0);
      cloud.points.push_back(a.center(col, row));
      information.push_back(line ? Eigen::Matrix2d(normal * normal.transpose() + kAlongWallWeight * Eigen::Matrix2d::Identity())
                                 : Eigen::Matrix2d::Identity());
    }
  }
  impl_ = std::make_unique<Impl>(std::move(cloud));
  impl_->information = std::move(information);
}

WallIcp::~WallIcp() = default;

Pose2 WallIcp::refine(const std::vector<Vector2>& source, Pose2 T, int iterations, double max_distance_m) const {
  const double min_gate = 2.0 * a_.cell_m;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    const double progress = std::min(1.0, 2.0 * iteration / std::max(1, iterations));
    const double gate = std::max(min_gate, max_distance_m * (1.0 - progress) + min_gate * progress);
    // Pairs, and the Gauss-Newton step about their centroid (for conditioning).
    std::vector<std::pair<Vector2, std::uint32_t>> pairs;
    Vector2 centroid = Vector2::Zero();
    for (const Vector2& p : source) {
      const Vector2 q = T * p;
      if (a_.lookup(q) == kUnknown) continue;
      std::uint32_t index = 0;
      double distance_sq = 0.0;
      if (impl_->tree.knnSearch(q.data(), 1, &index, &distance_sq) == 1 && distance_sq <= gate * gate) {
        pairs.emplace_back(q, index);
        centroid += q;
      }
    }
    if (pairs.size() < 10) break;
    centroid /= static_cast<double>(pairs.size());
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const auto& [q, index] : pairs) {
      Eigen::Matrix<double, 2, 3> J;
      J << 1.0, 0.0, perpendicular(q - centroid).x(), 0.0, 1.0, perpendicular(q - centroid).y();
      const Eigen::Matrix2d& omega = impl_->information[index];
      const Vector2 error = q - impl_->cloud.points[index];
      H += J.transpose() * omega * J;
      g += J.transpose() * omega * error;
    }
    const Eigen::Vector3d step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    // q -> R (q - centroid) + centroid + shift.
    const Pose2 update = makePose2(centroid.x() + step.x(), centroid.y() + step.y(), step.z()) *
                         makePose2(-centroid.x(), -centroid.y(), 0.0);
    T = update * T;
    if (std::abs(step.z()) < 1e-5 && step.head<2>().norm() < 1e-3 * a_.cell_m && progress >= 1.0) break;
  }
  return T;
}

}  // namespace mlm::base_station::detail
