// The follower's point map M^i of one level: sparse 2D points with their surface normals, kept in
// a voxel hash for nearest-neighbour queries. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

namespace mlm::follower {

/// A map point: position in the level's map frame and the unit normal of the surface it lies on
/// (zero where the surface direction is unknown, e.g. an isolated return).
struct MapPoint {
  Vector2 position = Vector2::Zero();
  Vector2 normal = Vector2::Zero();
  std::uint32_t observations = 1;  ///< returns averaged into `position`
};

/// Nearest map point to a query.
struct Neighbour {
  std::uint32_t index;   ///< into `points()`
  double distance_m;     ///< Euclidean distance to the query
};

/// Points of one level in buckets of `voxel_size_m`. A nearest-neighbour query searches the
/// buckets that a circle of the query radius touches, so queries cost O(1) for radii up to a few
/// voxels, and adding points never rebuilds anything: the map grows scan by scan.
class PointMap2d {
 public:
  /// Throws std::invalid_argument on a non-positive voxel size.
  explicit PointMap2d(double voxel_size_m = 0.25);

  /// The nearest point within `max_distance_m` of `query_in_map`, if any.
  std::optional<Neighbour> nearest(const Vector2& query_in_map, double max_distance_m) const;
  /// Whether some point lies within `radius_m` of `query_in_map`.
  bool hasPointWithin(const Vector2& query_in_map, double radius_m) const {
    return nearest(query_in_map, radius_m).has_value();
  }

  void add(const MapPoint& point);
  /// Averages a new return of the surface at point `index` into it: the mean of its first
  /// `max_observations` returns, after which it no longer moves (the normal likewise when the
  /// return has one). The point stays in its bucket: callers only fuse returns that lie within
  /// a fraction of a bucket of it.
  void fuse(std::uint32_t index, const MapPoint& observation, std::uint32_t max_observations);
  const std::vector<MapPoint>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  double voxelSize() const { return voxel_size_m_; }

  /// The points and their buckets, for a checkpoint: loaded, queries answer as they did.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the bytes are not a point map
  /// (cut short, a voxel size that is not positive, a bucket holding a point that is not there).
  static PointMap2d loadState(bytes::Reader& in);

 private:
  using Key = std::uint64_t;
  Key keyOf(std::int64_t col, std::int64_t row) const {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(col)) << 32) |
           static_cast<std::uint32_t>(row);
  }
  struct KeyHash {
    std::size_t operator()(Key key) const { return static_cast<std::size_t>(key * 0x9E3779B97F4A7C15ull >> 16); }
  };

  double voxel_size_m_;
  double inverse_voxel_size_;
  std::vector<MapPoint> points_;
  std::unordered_map<Key, std::vector<std::uint32_t>, KeyHash> voxels_;
};

}  // namespace mlm::follower
