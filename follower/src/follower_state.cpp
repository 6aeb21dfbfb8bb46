// The follower's state for checkpoints: the scan synchronizer, the gyro integral, the point maps
// and the mapper. Each loadState reads everything into locals first and assigns only at the
// end, so that bad bytes throw InputError and change nothing.
#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "multilevel_mapping/follower/point_map.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <cstring>

namespace mlm::follower {
namespace {

constexpr char kMapperMagic[4] = {'M', 'L', 'F', 'M'};
constexpr std::uint32_t kMapperFormat = 2;  // 2: the gyro span

}  // namespace

void writeScan(bytes::Writer& out, const Scan& scan) {
  out.f64(scan.stamp_s);
  out.f64(scan.angle_min_rad);
  out.f64(scan.angle_increment_rad);
  out.f64(scan.range_min_m);
  out.f64(scan.range_max_m);
  out.u64(scan.ranges_m.size());
  out.raw(scan.ranges_m.data(), scan.ranges_m.size() * sizeof(float));
}

Scan readScan(bytes::Reader& in) {
  Scan scan;
  scan.stamp_s = bytes::readFinite(in, "a scan stamp");
  scan.angle_min_rad = in.f64();
  scan.angle_increment_rad = in.f64();
  scan.range_min_m = in.f64();
  scan.range_max_m = in.f64();
  const std::size_t ranges = bytes::readCount(in, sizeof(float), "ranges");
  scan.ranges_m.resize(ranges);
  if (ranges > 0) std::memcpy(scan.ranges_m.data(), in.raw(ranges * sizeof(float)), ranges * sizeof(float));
  return scan;
}

void writeAttitude(bytes::Writer& out, const Attitude& attitude) {
  out.f64(attitude.roll_rad);
  out.f64(attitude.pitch_rad);
  out.u8(attitude.gyro_yaw_rad.has_value());
  out.f64(attitude.gyro_yaw_rad.value_or(0.0));
  out.u32(attitude.gyro_span);
}

Attitude readAttitude(bytes::Reader& in) {
  Attitude attitude;
  attitude.roll_rad = bytes::readFinite(in, "a roll");
  attitude.pitch_rad = bytes::readFinite(in, "a pitch");
  const bool has_gyro = bytes::readFlag(in, "has a gyro yaw");
  const double gyro = in.f64();
  if (has_gyro) attitude.gyro_yaw_rad = gyro;
  attitude.gyro_span = in.u32();
  return attitude;
}

void GyroYawIntegrator::saveState(bytes::Writer& out) const {
  out.u8(last_stamp_s_.has_value());
  out.f64(last_stamp_s_.value_or(0.0));
  out.f64(yaw_rad_);
  out.u32(span_);
}

void GyroYawIntegrator::loadState(bytes::Reader& in) {
  const bool has_stamp = bytes::readFlag(in, "has a gyro stamp");
  const double stamp_s = in.f64();
  const double yaw_rad = bytes::readFinite(in, "the gyro yaw");
  const std::uint32_t span = in.u32();
  last_stamp_s_ = has_stamp ? std::optional<double>(stamp_s) : std::nullopt;
  yaw_rad_ = yaw_rad;
  span_ = span;
  last_gap_s_.reset();
}

void ScanSynchronizer::saveState(bytes::Writer& out) const {
  out.u64(odometry_.size());
  for (const OdomSample& sample : odometry_) {
    out.f64(sample.stamp_s);
    bytes::writePose(out, sample.T_odom_base);
  }
  out.u64(attitude_.size());
  for (const AttitudeSample& sample : attitude_) {
    out.f64(sample.stamp_s);
    writeAttitude(out, sample.attitude);
  }
  out.u64(scans_.size());
  for (const Scan& scan : scans_) writeScan(out, scan);
  out.u8(last_scan_stamp_.has_value());
  out.f64(last_scan_stamp_.value_or(0.0));
  out.u64(dropped_scans_);
  out.u64(dropped_without_odometry_);
  out.u64(dropped_without_attitude_);
}

void ScanSynchronizer::loadState(bytes::Reader& in) {
  std::deque<OdomSample> odometry;
  for (std::size_t i = bytes::readCount(in, 56, "odometry samples"); i > 0; --i) {
    const double stamp_s = bytes::readFinite(in, "an odometry stamp");
    odometry.push_back({stamp_s, bytes::readPose<Pose2>(in, "an odometry sample")});
  }
  std::deque<AttitudeSample> attitude;
  for (std::size_t i = bytes::readCount(in, 37, "attitude samples"); i > 0; --i) {
    const double stamp_s = bytes::readFinite(in, "an attitude stamp");
    attitude.push_back({stamp_s, readAttitude(in)});
  }
  std::deque<Scan> scans;
  for (std::size_t i = bytes::readCount(in, 48, "scans"); i > 0; --i) scans.push_back(readScan(in));
  const bool has_last_scan = bytes::readFlag(in, "has a last scan");
  const double last_scan_stamp = bytes::readFinite(in, "the last scan's stamp");
  const std::uint64_t dropped_scans = in.u64();
  const std::uint64_t dropped_without_odometry = in.u64();
  const std::uint64_t dropped_without_attitude = in.u64();
  odometry_ = std::move(odometry);
  attitude_ = std::move(attitude);
  scans_ = std::move(scans);
  last_scan_stamp_ = has_last_scan ? std::optional<double>(last_scan_stamp) : std::nullopt;
  dropped_scans_ = dropped_scans;
  dropped_without_odometry_ = dropped_without_odometry;
  dropped_without_attitude_ = dropped_without_attitude;
}

void PointMap2d::saveState(bytes::Writer& out) const {
  out.f64(voxel_size_m_);
  out.u64(points_.size());
  for (const MapPoint& point : points_) {
    out.f64(point.position.x());
    out.f64(point.position.y());
    out.f64(point.normal.x());
    out.f64(point.normal.y());
    out.u32(point.observations);
  }
  // The buckets as they are: a fused point stays in the bucket it was added to.
  out.u64(voxels_.size());
  for (const auto& [key, indices] : voxels_) {
    out.u64(key);
    out.u64(indices.size());
    for (const std::uint32_t index : indices) out.u32(index);
  }
}

PointMap2d PointMap2d::loadState(bytes::Reader& in) {
  const double voxel_size_m = in.f64();
  if (!(voxel_size_m > 0.0) || !std::isfinite(voxel_size_m)) in.fail("a voxel size is not positive");
  PointMap2d map(voxel_size_m);
  map.points_.resize(bytes::readCount(in, 36, "map points"));
  for (MapPoint& point : map.points_) {
    point.position.x() = bytes::readFinite(in, "a map point");
    point.position.y() = bytes::readFinite(in, "a map point");
    point.normal.x() = bytes::readFinite(in, "a normal");
    point.normal.y() = bytes::readFinite(in, "a normal");
    point.observations = in.u32();
  }
  for (std::size_t i = bytes::readCount(in, 16, "voxels"); i > 0; --i) {
    const Key key = in.u64();
    std::vector<std::uint32_t>& indices = map.voxels_[key];
    indices.resize(bytes::readCount(in, 4, "bucket entries"));
    for (std::uint32_t& index : indices) {
      index = in.u32();
      if (index >= map.points_.size()) in.fail("a bucket holds point " + std::to_string(index) + " of " +
                                               std::to_string(map.points_.size()));
    }
  }
  return map;
}

void FollowerMapper::saveState(bytes::Writer& out) const {
  out.header(kMapperMagic, kMapperFormat);
  out.u8(initialized_);
  bytes::writePose(out, T_odom_base_prev_);
  out.u8(gyro_yaw_prev_.has_value());
  out.f64(gyro_yaw_prev_.value_or(0.0));
  out.u32(gyro_span_prev_);
  out.u8(gyro_turn_);
  bytes::writePose(out, T_map_base_);
  for (int i = 0; i < 3; ++i) out.f64(position_[i]);
  out.f64(yaw_rad_);
  out.i32(level_);
  out.i32(level_scans_);
  out.u64(grids_.size());
  for (const auto& [level, grid] : grids_) {
    out.i32(level);
    bytes::writeGrid(out, grid);
  }
  out.u64(point_maps_.size());
  for (const auto& [level, map] : point_maps_) {
    out.i32(level);
    map.saveState(out);
  }
  ramp_map_.saveState(out);
  out.u8(lost_);
  out.u64(last_good_correspondences_);
  out.u8(last_map_is_ramp_);
  writeAttitude(out, ramp_attitude_);
  out.i32(last_level_);
  writeAttitude(out, previous_attitude_);
  for (int i = 0; i < 9; ++i) out.f64(unmatched_covariance_.data()[i]);
}

void FollowerMapper::loadState(bytes::Reader& in) {
  in.expectHeader(kMapperMagic, kMapperFormat, "follower mapper state");
  const bool initialized = bytes::readFlag(in, "initialized");
  const Pose2 T_odom_base_prev = bytes::readPose<Pose2>(in, "the last odometry pose");
  const bool has_gyro = bytes::readFlag(in, "has a gyro yaw");
  const double gyro_yaw = in.f64();
  const std::uint32_t gyro_span = in.u32();
  const bool gyro_turn = bytes::readFlag(in, "gyro_turn");
  const Pose3 T_map_base = bytes::readPose<Pose3>(in, "the pose");
  Vector3 position;
  for (int i = 0; i < 3; ++i) position[i] = bytes::readFinite(in, "the position");
  const double yaw_rad = bytes::readFinite(in, "the yaw");
  const LevelId level = in.i32();
  const int level_scans = in.i32();
  std::map<LevelId, OccupancyGrid> grids;
  for (std::size_t i = bytes::readCount(in, 80, "grids"); i > 0; --i) {
    const LevelId id = in.i32();
    grids.emplace(id, bytes::readGrid(in));
  }
  std::map<LevelId, PointMap2d> point_maps;
  for (std::size_t i = bytes::readCount(in, 28, "point maps"); i > 0; --i) {
    const LevelId id = in.i32();
    point_maps.emplace(id, PointMap2d::loadState(in));
  }
  PointMap2d ramp_map = PointMap2d::loadState(in);
  const bool lost = bytes::readFlag(in, "lost");
  const std::uint64_t last_good_correspondences = in.u64();
  const bool last_map_is_ramp = bytes::readFlag(in, "last_map_is_ramp");
  const Attitude ramp_attitude = readAttitude(in);
  const LevelId last_level = in.i32();
  const Attitude previous_attitude = readAttitude(in);
  Eigen::Matrix3d unmatched_covariance;
  for (int i = 0; i < 9; ++i) unmatched_covariance.data()[i] = bytes::readFinite(in, "a covariance");

  initialized_ = initialized;
  T_odom_base_prev_ = T_odom_base_prev;
  gyro_yaw_prev_ = has_gyro ? std::optional<double>(gyro_yaw) : std::nullopt;
  gyro_span_prev_ = gyro_span;
  gyro_turn_ = gyro_turn;
  T_map_base_ = T_map_base;
  position_ = position;
  yaw_rad_ = yaw_rad;
  level_ = level;
  level_scans_ = level_scans;
  grids_ = std::move(grids);
  point_maps_ = std::move(point_maps);
  ramp_map_ = std::move(ramp_map);
  lost_ = lost;
  last_good_correspondences_ = last_good_correspondences;
  last_map_is_ramp_ = last_map_is_ramp;
  ramp_attitude_ = ramp_attitude;
  last_level_ = last_level;
  previous_attitude_ = previous_attitude;
  unmatched_covariance_ = unmatched_covariance;
}

}  // namespace mlm::follower
