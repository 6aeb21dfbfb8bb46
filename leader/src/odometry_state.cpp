// The LiDAR odometry's state for checkpoints: the local map, the pose graph and the odometry
// around them. Each loadState reads everything into locals first and assigns only at the end,
// so that bad bytes throw InputError and change nothing. Floats go as raw bytes, as the other
// states' ranges and cells do.
#include "multilevel_mapping/leader/lidar_odometry.hpp"
#include "multilevel_mapping/leader/local_map.hpp"
#include "multilevel_mapping/leader/pose_graph_3d.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include "points_state.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace mlm::leader {
namespace {

constexpr char kOdometryMagic[4] = {'M', 'L', 'L', 'O'};
constexpr std::uint32_t kOdometryFormat = 1;

// Least bytes of a saved voxel (key, stale flag, point count) and of a saved map point (18
// floats, the neighbour count, two flags).
constexpr std::size_t kVoxelBytes = 3 * 4 + 1 + 8;
constexpr std::size_t kMapPointBytes = 18 * 4 + 4 + 2;
// A pose graph node (writePose) and edge (ids, pose, information, kind).
constexpr std::size_t kNodeBytes = 12 * 8;
constexpr std::size_t kEdgeBytes = 2 * 4 + 12 * 8 + 36 * 8 + 1;
// Far above any real map (2^23 cells at its largest), small enough to allocate.
constexpr std::uint64_t kMaxBucketCount = std::uint64_t{1} << 24;

template <int N>
void writeFloats(bytes::Writer& out, const Eigen::Matrix<float, N, 1>& v) {
  out.raw(v.data(), N * sizeof(float));
}

template <int N>
Eigen::Matrix<float, N, 1> readFloats(bytes::Reader& in, const std::string& what) {
  Eigen::Matrix<float, N, 1> v;
  std::memcpy(v.data(), in.raw(N * sizeof(float)), N * sizeof(float));
  if (!v.allFinite()) in.fail(what + " is not finite");
  return v;
}

}  // namespace

void LocalMap::saveState(bytes::Writer& out) const {
  out.f64(config_.voxel_size_m);
  out.u64(voxels_.bucket_count());
  out.u64(voxels_.size());
  for (const auto& [key, voxel] : voxels_) {
    out.i32(key.x);
    out.i32(key.y);
    out.i32(key.z);
    out.u8(voxel.stale);
    out.u64(voxel.points.size());
    for (const MapPoint& point : voxel.points) {
      writeFloats(out, point.position);
      writeFloats(out, point.normal);
      writeFloats(out, point.towards_sensor);
      writeFloats(out, point.neighbourhood.offset_sum);
      writeFloats(out, point.neighbourhood.outer_sum);
      out.i32(point.neighbourhood.count);
      out.u8(point.has_normal);
      out.u8(point.stale);
    }
  }
  out.u64(point_count_);
}

void LocalMap::loadState(bytes::Reader& in) {
  if (const double voxel_size_m = in.f64(); voxel_size_m != config_.voxel_size_m) {
    in.fail("a local map of " + std::to_string(voxel_size_m) + " m voxels, this one's are " +
            std::to_string(config_.voxel_size_m) + " m");
  }
  const std::uint64_t bucket_count = in.u64();
  if (bucket_count > kMaxBucketCount) {
    in.fail("a local map of " + std::to_string(bucket_count) + " buckets, above 2^24");
  }
  std::vector<std::pair<VoxelKey, Voxel>> saved(bytes::readCount(in, kVoxelBytes, "map voxels"));
  std::size_t points = 0;
  for (auto& [key, voxel] : saved) {
    key.x = in.i32();
    key.y = in.i32();
    key.z = in.i32();
    voxel.stale = bytes::readFlag(in, "a voxel's stale flag");
    voxel.points.resize(bytes::readCount(in, kMapPointBytes, "map points of a voxel"));
    for (MapPoint& point : voxel.points) {
      point.position = readFloats<3>(in, "a map point");
      point.normal = readFloats<3>(in, "a map point's normal");
      point.towards_sensor = readFloats<3>(in, "a map point's sensor direction");
      point.neighbourhood.offset_sum = readFloats<3>(in, "a map point's moments");
      point.neighbourhood.outer_sum = readFloats<6>(in, "a map point's moments");
      point.neighbourhood.count = in.i32();
      if (point.neighbourhood.count < 1) in.fail("a map point has no neighbourhood");
      point.has_normal = bytes::readFlag(in, "a map point's has_normal");
      point.stale = bytes::readFlag(in, "a map point's stale flag");
      if (!(keyOf(point.position) == key)) in.fail("a map point lies outside its voxel");
    }
    points += voxel.points.size();
  }
  if (const std::uint64_t point_count = in.u64(); point_count != points) {
    in.fail("a local map of " + std::to_string(point_count) + " points holds " +
            std::to_string(points));
  }
  // The iteration order shows in planes() and, through the rehashes, in every later order, so
  // the hash is rebuilt in the saved order. libstdc++ keeps all elements in one list, each bucket's
  // elements next to each other: an insert into an empty bucket goes to the front of the list,
  // one into a non-empty bucket to the front of that bucket's group. With the saved bucket
  // count, so that no element changes bucket, inserting in the reverse of the saved order then
  // gives the saved order back. The check below catches a library that does otherwise.
  std::unordered_map<VoxelKey, Voxel, VoxelKeyHash> voxels;
  if (voxels.bucket_count() != bucket_count) voxels.rehash(bucket_count);
  if (voxels.bucket_count() != bucket_count) {
    in.fail("a local map of " + std::to_string(bucket_count) + " buckets is rebuilt with " +
            std::to_string(voxels.bucket_count()));
  }
  for (auto it = saved.rbegin(); it != saved.rend(); ++it) {
    if (!voxels.emplace(it->first, std::move(it->second)).second) in.fail("a voxel appears twice");
  }
  bool same_order = voxels.bucket_count() == bucket_count;
  auto expected = saved.begin();
  for (auto it = voxels.begin(); same_order && it != voxels.end(); ++it, ++expected) {
    same_order = it->first == expected->first;
  }
  if (!same_order) in.fail("this standard library does not rebuild the local map's order");
  voxels_ = std::move(voxels);
  point_count_ = points;
}

void PoseGraph3d::saveState(bytes::Writer& out) const {
  out.u64(poses_.size());
  for (const Pose3& pose : poses_) bytes::writePose(out, pose);
  out.u64(edges_.size());
  for (const PoseGraph3dEdge& edge : edges_) {
    out.i32(edge.from);
    out.i32(edge.to);
    bytes::writePose(out, edge.T_from_to);
    for (int i = 0; i < 36; ++i) out.f64(edge.information.data()[i]);
    out.u8(static_cast<std::uint8_t>(edge.kind));
  }
}

void PoseGraph3d::loadState(bytes::Reader& in) {
  PoseGraph3d loaded;
  for (std::size_t i = bytes::readCount(in, kNodeBytes, "pose graph nodes"); i > 0; --i) {
    loaded.addNode(bytes::readPose<Pose3>(in, "a pose graph node"));
  }
  for (std::size_t i = bytes::readCount(in, kEdgeBytes, "pose graph edges"); i > 0; --i) {
    PoseGraph3dEdge edge;
    edge.from = in.i32();
    edge.to = in.i32();
    edge.T_from_to = bytes::readPose<Pose3>(in, "a pose graph edge");
    for (int k = 0; k < 36; ++k) edge.information.data()[k] = in.f64();
    const std::uint8_t kind = in.u8();
    if (kind > static_cast<std::uint8_t>(PoseEdgeKind::kLoop)) {
      in.fail("pose graph edge kind " + std::to_string(kind) + " is unknown");
    }
    edge.kind = static_cast<PoseEdgeKind>(kind);
    try {
      loaded.addEdge(edge);
    } catch (const std::invalid_argument& error) {
      in.fail(error.what());
    }
  }
  *this = std::move(loaded);
}

void LidarOdometry::saveState(bytes::Writer& out) const {
  out.header(kOdometryMagic, kOdometryFormat);
  map_.saveState(out);
  graph_.saveState(out);
  out.u64(keyframes_.size());
  for (const Keyframe& keyframe : keyframes_) {
    out.f64(keyframe.stamp_s);
    out.f64(keyframe.travel_m);
    state::writePoints(out, keyframe.points_in_base);
  }
  out.u64(loop_closures_);
  // -infinity until the first loop: a flag instead, so that every number read back is finite.
  const bool had_loop = std::isfinite(last_loop_travel_m_);
  out.u8(had_loop);
  out.f64(had_loop ? last_loop_travel_m_ : 0.0);
  out.u8(started_);
  out.f64(last_stamp_s_);
  out.f64(travel_m_);
  bytes::writePose(out, last_T_wheel_base_);
  bytes::writePose(out, last_T_odom_base_);
  out.f64(tilt_residual_sum_.x());
  out.f64(tilt_residual_sum_.y());
  out.i32(tilt_residual_count_);
}

void LidarOdometry::loadState(bytes::Reader& in) {
  in.expectHeader(kOdometryMagic, kOdometryFormat, "LiDAR odometry state");
  LocalMap map(config_.local_map);
  map.loadState(in);
  PoseGraph3d graph;
  graph.loadState(in);
  std::vector<Keyframe> keyframes(bytes::readCount(in, 24, "keyframes"));
  for (Keyframe& keyframe : keyframes) {
    keyframe.stamp_s = bytes::readFinite(in, "a keyframe stamp");
    keyframe.travel_m = bytes::readFinite(in, "a keyframe's travel");
    keyframe.points_in_base = state::readPoints(in, "a keyframe", true);
  }
  const std::uint64_t loop_closures = in.u64();
  const bool had_loop = bytes::readFlag(in, "had a loop");
  const double last_loop_travel_m = bytes::readFinite(in, "the last loop's travel");
  const bool started = bytes::readFlag(in, "started");
  const double last_stamp_s = bytes::readFinite(in, "the last stamp");
  const double travel_m = bytes::readFinite(in, "the travel");
  const Pose2 last_T_wheel_base = bytes::readPose<Pose2>(in, "the last wheel odometry");
  const Pose3 last_T_odom_base = bytes::readPose<Pose3>(in, "the last pose");
  const double tilt_roll = bytes::readFinite(in, "a tilt residual");
  const double tilt_pitch = bytes::readFinite(in, "a tilt residual");
  const std::int32_t tilt_residual_count = in.i32();

  // Consistency: one graph node per keyframe, joined in a chain of odometry edges, one loop
  // edge per loop closed; keyframes in driving order.
  if (graph.size() != keyframes.size()) {
    in.fail(std::to_string(graph.size()) + " pose graph nodes for " +
            std::to_string(keyframes.size()) + " keyframes");
  }
  std::size_t odometry_edges = 0;
  for (const PoseGraph3dEdge& edge : graph.edges()) {
    odometry_edges += edge.kind == PoseEdgeKind::kOdometry;
  }
  if (odometry_edges + 1 != std::max<std::size_t>(keyframes.size(), 1) ||
      graph.edges().size() - odometry_edges != loop_closures) {
    in.fail(std::to_string(graph.edges().size()) + " pose graph edges for " +
            std::to_string(keyframes.size()) + " keyframes and " + std::to_string(loop_closures) +
            " loops");
  }
  if (had_loop != (loop_closures > 0) || (had_loop && last_loop_travel_m > travel_m)) {
    in.fail("the last loop does not match the loops closed");
  }
  if (!started && (!keyframes.empty() || !map.empty())) in.fail("keyframes before the first scan");
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    const bool in_order = keyframes[k].stamp_s <= last_stamp_s &&
                          keyframes[k].travel_m <= travel_m &&
                          (k == 0 || (keyframes[k - 1].stamp_s <= keyframes[k].stamp_s &&
                                      keyframes[k - 1].travel_m <= keyframes[k].travel_m));
    if (!in_order) in.fail("keyframe " + std::to_string(k) + " is out of order");
  }
  if (tilt_residual_count < 0) in.fail("a negative tilt residual count");

  map_ = std::move(map);
  graph_ = std::move(graph);
  keyframes_ = std::move(keyframes);
  loop_closures_ = static_cast<std::size_t>(loop_closures);
  last_loop_travel_m_ = had_loop ? last_loop_travel_m : -std::numeric_limits<double>::infinity();
  started_ = started;
  last_stamp_s_ = last_stamp_s;
  travel_m_ = travel_m;
  last_T_wheel_base_ = last_T_wheel_base;
  last_T_odom_base_ = last_T_odom_base;
  tilt_residual_sum_ = Eigen::Vector2d(tilt_roll, tilt_pitch);
  tilt_residual_count_ = tilt_residual_count;
}

}  // namespace mlm::leader
