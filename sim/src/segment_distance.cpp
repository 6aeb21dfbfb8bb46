#include "multilevel_mapping/sim/segment_distance.hpp"

#include <cmath>
#include <limits>

namespace mlm::sim {
namespace {

constexpr int kMaxBucketsPerSide = 1024;

}  // namespace

SegmentDistance::SegmentDistance(std::vector<Segment2> segments, double bucket_size_m)
    : segments_(std::move(segments)) {
  if (segments_.empty()) return;
  Vector2 min = Vector2::Constant(std::numeric_limits<double>::infinity());
  Vector2 max = -min;
  for (const Segment2& s : segments_) {
    min = min.cwiseMin(s.a).cwiseMin(s.b);
    max = max.cwiseMax(s.a).cwiseMax(s.b);
  }
  const Vector2 extent = (max - min).cwiseMax(Vector2::Constant(1e-3));
  if (!(bucket_size_m > 0.0)) {
    // About one segment per bucket over the bounding box.
    bucket_size_m = std::sqrt(extent.prod() / static_cast<double>(segments_.size()));
  }
  bucket_size_m = std::max({bucket_size_m, extent.maxCoeff() / kMaxBucketsPerSide, 1e-3});
  bucket_size_m_ = bucket_size_m;
  origin_ = min;
  cols_ = static_cast<int>(std::floor(extent.x() / bucket_size_m_)) + 1;
  rows_ = static_cast<int>(std::floor(extent.y() / bucket_size_m_)) + 1;
  buckets_.resize(static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_));
  for (std::uint32_t i = 0; i < segments_.size(); ++i) {
    const Eigen::Array2i lo = bucketOf(segments_[i].a.cwiseMin(segments_[i].b));
    const Eigen::Array2i hi = bucketOf(segments_[i].a.cwiseMax(segments_[i].b));
    for (int row = lo.y(); row <= hi.y(); ++row) {
      for (int col = lo.x(); col <= hi.x(); ++col) {
        buckets_[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols_) +
                 static_cast<std::size_t>(col)]
            .push_back(i);
      }
    }
  }
}

Eigen::Array2i SegmentDistance::bucketOf(const Vector2& point) const {
  const Vector2 scaled = (point - origin_) / bucket_size_m_;
  return Eigen::Array2i(std::clamp(static_cast<int>(std::floor(scaled.x())), 0, cols_ - 1),
                        std::clamp(static_cast<int>(std::floor(scaled.y())), 0, rows_ - 1));
}

double SegmentDistance::distanceM(const Vector2& point) const {
  double best = std::numeric_limits<double>::infinity();
  if (segments_.empty()) return best;
  // A point outside the grid starts from the nearest bucket; `outside` is how far it is from
  // the grid, a lower bound on the distance to every segment.
  const Eigen::Array2i center = bucketOf(point);
  const Vector2 grid_max = origin_ + bucket_size_m_ * Vector2(cols_, rows_);
  const double outside = (point - point.cwiseMax(origin_).cwiseMin(grid_max)).norm();
  const int max_ring = std::max(cols_, rows_);
  for (int ring = 0; ring <= max_ring; ++ring) {
    const int row_lo = std::max(center.y() - ring, 0);
    const int row_hi = std::min(center.y() + ring, rows_ - 1);
    for (int row = row_lo; row <= row_hi; ++row) {
      const bool edge_row = std::abs(row - center.y()) == ring;
      const int step = edge_row ? 1 : 2 * ring;
      for (int col = center.x() - ring; col <= center.x() + ring; col += std::max(step, 1)) {
        if (col < 0 || col >= cols_) continue;
        for (const std::uint32_t i : bucket(col, row)) {
          best = std::min(best, distanceToSegment(point, segments_[i].a, segments_[i].b));
        }
      }
    }
    // Buckets beyond this ring lie >= `ring` buckets from the point's projection onto the grid,
    // and (projection onto a convex set) |p - x|^2 >= outside^2 + |projection - x|^2.
    if (best <= std::hypot(outside, ring * bucket_size_m_)) break;
  }
  return best;
}

}  // namespace mlm::sim
