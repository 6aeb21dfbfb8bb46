// Distance from points to the nearest of a fixed set of plane segments (for evaluation: do a
// map's occupied cells lie on the world's cut at the LiDAR height?). ROS-free.
#pragma once

#include "multilevel_mapping/sim/geometry2d.hpp"

#include <vector>

namespace mlm::sim {

/// Nearest-segment distance over a uniform bucket grid: each segment is listed in every bucket
/// its bounding box overlaps, and a query searches rings of buckets outwards until no nearer
/// segment can remain. About 1e5 queries against 1e3 segments take well under a second.
class SegmentDistance {
 public:
  /// `bucket_size_m` <= 0 picks a size from the extent and the number of segments.
  explicit SegmentDistance(std::vector<Segment2> segments, double bucket_size_m = 0.0);

  /// Distance [m] from `point` to the nearest segment; +infinity when there are none.
  double distanceM(const Vector2& point) const;

  const std::vector<Segment2>& segments() const { return segments_; }

 private:
  Eigen::Array2i bucketOf(const Vector2& point) const;
  const std::vector<std::uint32_t>& bucket(int col, int row) const {
    return buckets_[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols_) +
                    static_cast<std::size_t>(col)];
  }

  std::vector<Segment2> segments_;
  Vector2 origin_{0, 0};  ///< lower-left corner of bucket (0, 0) [m]
  double bucket_size_m_ = 1.0;
  int cols_ = 0;
  int rows_ = 0;
  std::vector<std::vector<std::uint32_t>> buckets_;  ///< row-major segment indices
};

}  // namespace mlm::sim
