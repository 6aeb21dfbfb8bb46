// The LiDAR odometry's local map: keyframe points in the odom frame, kept in a voxel hash, each
// with the normal of the surface around it (PCA of its map neighbours), and the search for the
// nearest planar map point that point-to-plane ICP needs. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

namespace mlm::leader {

/// How dense the map is, how far it reaches and when a point's neighbourhood counts as a plane.
struct LocalMapConfig {
  double voxel_size_m = 0.5;         ///< edge of a hash cell [m], > 0
  int max_points_per_voxel = 30;     ///< a full cell takes no more points, >= 1
  /// A new point closer than this to a point of its cell is dropped [m], >= 0: keeps the map
  /// at about the scan's density however often a surface is seen.
  double min_point_spacing_m = 0.08;
  /// Neighbours within this fit a point's plane [m], > 0. Wide enough to span two LiDAR rings
  /// on the floor: with one ring only, a floor point has no normal, and a map of few scans then
  /// lacks the floor that holds z, roll and pitch.
  double normal_radius_m = 0.6;
  int min_normal_neighbours = 6;     ///< fewer (the point included) give no normal, >= 3
  /// A plane needs smallest / middle eigenvalue of the neighbours' covariance below this
  /// (thickness; 0.01 is about 3 cm over a full 0.6 m patch, which leaves out the wall-floor
  /// edges whose tilted normals would bias z) and middle / largest above line_ratio (not a
  /// single LiDAR ring), both in (0, 1).
  double planarity_ratio = 0.01;
  double line_ratio = 0.05;
  double radius_m = 50.0;  ///< cells farther than this from the robot are dropped [m], > 0
};

/// Reads the keys of LocalMapConfig (all optional); throws InputError on an unknown key or a
/// value outside the ranges above.
void loadLocalMapConfig(ConfigReader& reader, LocalMapConfig& config);

/// `points` moved by T_to_from: from the frame `from` into the frame `to`.
Points transformPoints(const Points& points, const Pose3& T_to_from);

/// A map point with the plane through it, in the odom frame.
struct MapPlane {
  Eigen::Vector3f point_in_odom = Eigen::Vector3f::Zero();   ///< [m]
  /// Unit length, towards the side the point was seen from.
  Eigen::Vector3f normal_in_odom = Eigen::Vector3f::UnitZ();
};

/// Points in the odom frame with normals. Not thread-safe for writes; const queries may run
/// concurrently.
class LocalMap {
 public:
  /// Config values are trusted (loadLocalMapConfig validates them).
  explicit LocalMap(const LocalMapConfig& config = {});

  /// Adds points (see min_point_spacing_m and max_points_per_voxel), then refits the normal of
  /// every point that gained a neighbour. Each point keeps the moments of its neighbourhood, so
  /// the cost grows with the points taken, not with the points seen again.
  /// `sensor_in_odom` is where the points were seen from: normals point to that side, so that
  /// the two faces of a slab or a wall stay apart.
  void insert(const Points& points_in_odom, const Eigen::Vector3f& sensor_in_odom);
  /// Drops every cell whose centre lies farther than radius_m from `position_in_odom`; the
  /// points left keep their normals (those at the edge still count the dropped neighbours).
  void removeFarFrom(const Vector3& position_in_odom);
  void clear();

  /// The map point nearest to `query_in_odom` among those with a normal facing
  /// `sensor_in_odom` (a surface seen from the side the sensor is on), if one lies within
  /// max_distance_m [m]; nullopt otherwise (also on an empty map). Searches the cells ring by
  /// ring outwards and stops once no farther cell can hold a nearer point.
  std::optional<MapPlane> nearestPlane(const Eigen::Vector3f& query_in_odom,
                                       float max_distance_m,
                                       const Eigen::Vector3f& sensor_in_odom) const;

  std::size_t size() const { return point_count_; }  ///< points stored
  bool empty() const { return point_count_ == 0; }
  /// Every stored point with its normal (points without a normal are left out).
  std::vector<MapPlane> planes() const;
  const LocalMapConfig& config() const { return config_; }

  /// Every cell with its points (position, normal, neighbourhood moments, flags), in the hash's
  /// order, with the hash's bucket count. For a checkpoint: a map with the same config that
  /// loads it iterates (planes()) in the same order and answers and grows bit for bit as this
  /// one would.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the state is cut short, was
  /// saved with another voxel size, is inconsistent (a point outside its cell, a cell twice, a
  /// bucket count above 2^24) or cannot be rebuilt in the saved order by this standard library;
  /// the map is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  struct Moments {
    Eigen::Vector3f offset_sum = Eigen::Vector3f::Zero();
    Eigen::Matrix<float, 6, 1> outer_sum = Eigen::Matrix<float, 6, 1>::Zero();  // xx xy xz yy yz zz
    std::int32_t count = 1;
    void add(const Eigen::Vector3f& offset);
  };
  struct MapPoint {
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();
    Eigen::Vector3f towards_sensor = Eigen::Vector3f::UnitZ();  // at insertion, unit
    Moments neighbourhood;  // of the offsets (neighbour - position), itself included
    bool has_normal = false;
    bool stale = false;  // moments changed since the normal was fitted
  };
  struct Voxel {
    std::vector<MapPoint> points;
    bool stale = false;  // holds a stale point
  };
  struct VoxelKey {
    std::int32_t x = 0;
    std::int32_t y = 0;
    std::int32_t z = 0;
    bool operator==(const VoxelKey& other) const {
      return x == other.x && y == other.y && z == other.z;
    }
  };
  struct VoxelKeyHash {
    std::size_t operator()(const VoxelKey& key) const {
      return static_cast<std::size_t>((static_cast<std::uint32_t>(key.x) * 73856093u) ^
                                      (static_cast<std::uint32_t>(key.y) * 19349669u) ^
                                      (static_cast<std::uint32_t>(key.z) * 83492791u));
    }
  };

  VoxelKey keyOf(const Eigen::Vector3f& point) const;
  void fitNormal(MapPoint& point) const;
  /// The unit normal of the plane through `moments`, if they make one (see planarity_ratio).
  std::optional<Eigen::Vector3f> planeNormal(const Moments& moments) const;
  /// Adds `added` to the neighbourhood moments of every point within normal_radius_m seen from
  /// the same side (towards_sensor less than 90 deg apart) and theirs to `added`; marks them
  /// stale and queues their cells in `stale_voxels`.
  void linkNeighbours(MapPoint& added, std::vector<Voxel*>& stale_voxels);

  LocalMapConfig config_;
  float inverse_voxel_size_ = 2.0f;
  std::unordered_map<VoxelKey, Voxel, VoxelKeyHash> voxels_;
  std::size_t point_count_ = 0;
};

}  // namespace mlm::leader
