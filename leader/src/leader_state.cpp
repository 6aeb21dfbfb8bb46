// The leader mapper's state for checkpoints: its maps (the LiDAR odometry, the voxel map, the
// surface map, the level grids, each through its own saveState), the motion filter's last
// moving turn and its result, and the floor removal's score. loadState reads everything into a
// mapper of its own first and moves it in only at the end, so that bad bytes throw InputError
// and change nothing.
#include "multilevel_mapping/leader/leader_mapper.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

namespace mlm::leader {
namespace {

constexpr char kMapperMagic[4] = {'M', 'L', 'L', 'M'};
constexpr std::uint32_t kMapperFormat = 1;

using bytes::writeFloat;

void writeVector2f(bytes::Writer& out, const Eigen::Vector2f& v) {
  writeFloat(out, v.x());
  writeFloat(out, v.y());
}

Eigen::Vector2f readVector2f(bytes::Reader& in, const std::string& what) {
  const float x = bytes::readFiniteFloat(in, what);
  return {x, bytes::readFiniteFloat(in, what)};
}

void writeOdometryResult(bytes::Writer& out, const OdometryResult& r) {
  out.f64(r.stamp_s);
  bytes::writePose(out, r.T_odom_base);
  bytes::writePose(out, r.T_odom_base_seed);
  out.u8(static_cast<std::uint8_t>(r.status));
  out.i32(r.iterations);
  out.u8(r.converged);
  out.u64(r.points);
  out.f64(r.inlier_fraction);
  out.f64(r.rms_m);
  out.u8(r.degenerate);
  out.u8(r.keyframe);
  out.u8(r.loop_closed);
}

OdometryResult readOdometryResult(bytes::Reader& in) {
  OdometryResult r;
  r.stamp_s = bytes::readFinite(in, "an odometry stamp");
  r.T_odom_base = bytes::readPose<Pose3>(in, "an odometry pose");
  r.T_odom_base_seed = bytes::readPose<Pose3>(in, "an odometry seed");
  const std::uint8_t status = in.u8();
  if (status > static_cast<std::uint8_t>(OdometryStatus::kDiverged)) {
    in.fail("odometry status " + std::to_string(status) + " is unknown");
  }
  r.status = static_cast<OdometryStatus>(status);
  r.iterations = in.i32();
  r.converged = bytes::readFlag(in, "converged");
  r.points = in.u64();
  r.inlier_fraction = bytes::readFinite(in, "an inlier fraction");
  r.rms_m = bytes::readFinite(in, "an ICP rms");
  r.degenerate = bytes::readFlag(in, "degenerate");
  r.keyframe = bytes::readFlag(in, "keyframe");
  r.loop_closed = bytes::readFlag(in, "loop closed");
  return r;
}

void writeFeatures(bytes::Writer& out, const EdgeFeatures& f) {
  out.u64(f.edge_points.size());
  for (const Eigen::Vector2f& p : f.edge_points) writeVector2f(out, p);
  out.u64(f.segment_of_point.size());
  for (const int segment : f.segment_of_point) out.i32(segment);
  out.i32(f.segments);
  out.u64(f.lines.size());
  for (const LineFeature& line : f.lines) {
    writeVector2f(out, line.start);
    writeVector2f(out, line.end);
    writeFloat(out, line.orientation_rad);
    out.i32(line.points);
    writeFloat(out, line.rms_m);
    out.i32(line.segment);
  }
  follower::writeScan(out, f.pseudo_scan);
}

EdgeFeatures readFeatures(bytes::Reader& in) {
  EdgeFeatures f;
  f.edge_points.resize(bytes::readCount(in, 2 * sizeof(float), "edge points"));
  for (Eigen::Vector2f& p : f.edge_points) p = readVector2f(in, "an edge point");
  f.segment_of_point.resize(bytes::readCount(in, 4, "edge point segments"));
  for (int& segment : f.segment_of_point) segment = in.i32();
  f.segments = in.i32();
  f.lines.resize(bytes::readCount(in, 32, "lines"));
  for (LineFeature& line : f.lines) {
    line.start = readVector2f(in, "a line's start");
    line.end = readVector2f(in, "a line's end");
    line.orientation_rad = bytes::readFiniteFloat(in, "a line's orientation");
    line.points = in.i32();
    line.rms_m = bytes::readFiniteFloat(in, "a line's rms");
    line.segment = in.i32();
  }
  f.pseudo_scan = follower::readScan(in);
  return f;
}

void writeResult(bytes::Writer& out, const LeaderScanResult& r) {
  out.f64(r.stamp_s);
  bytes::writePose(out, r.T_map_base);
  writeOdometryResult(out, r.odometry);
  const PreprocessStats& s = r.preprocess;
  for (const std::size_t count : {s.input, s.non_finite, s.out_of_range, s.outside_roi,
                                  s.over_limit, s.output}) {
    out.u64(count);
  }
  out.u64(r.ground_points);
  out.u64(r.ground_planes);
  writeFeatures(out, r.features);
  out.i32(r.level.level);
  out.u8(r.level.mapped);
  out.u8(r.level.new_level);
  out.u8(r.stood_still);
  // Not the stage times: wall time, and a standing turn's result has none.
}

LeaderScanResult readResult(bytes::Reader& in) {
  LeaderScanResult r;
  r.stamp_s = bytes::readFinite(in, "a result stamp");
  r.T_map_base = bytes::readPose<Pose3>(in, "a result pose");
  r.odometry = readOdometryResult(in);
  PreprocessStats& s = r.preprocess;
  for (std::size_t* count : {&s.input, &s.non_finite, &s.out_of_range, &s.outside_roi,
                             &s.over_limit, &s.output}) {
    *count = in.u64();
  }
  r.ground_points = in.u64();
  r.ground_planes = in.u64();
  r.features = readFeatures(in);
  r.level.level = in.i32();
  r.level.mapped = bytes::readFlag(in, "level mapped");
  r.level.new_level = bytes::readFlag(in, "new level");
  r.stood_still = bytes::readFlag(in, "stood still");
  return r;
}

}  // namespace

void LeaderMapper::saveState(bytes::Writer& out) const {
  out.header(kMapperMagic, kMapperFormat);
  out.u8(last_moving_.has_value());
  if (last_moving_) {
    out.f64(last_moving_->cloud.stamp_s);
    bytes::writePose(out, last_moving_->T_odom_base);
    out.u8(last_moving_->attitude.has_value());
    if (last_moving_->attitude) follower::writeAttitude(out, *last_moving_->attitude);
    writeResult(out, last_result_);
  }
  for (const std::size_t count : {floor_score_.ground_points, floor_score_.ground_removed,
                                  floor_score_.other_points, floor_score_.other_kept}) {
    out.u64(count);
  }
  odometry_.saveState(out);
  voxel_map_.saveState(out);
  surface_map_.saveState(out);
  grids_.saveState(out);
}

void LeaderMapper::loadState(bytes::Reader& in) {
  in.expectHeader(kMapperMagic, kMapperFormat, "leader mapper state");
  LeaderMapper loaded(config_);
  if (bytes::readFlag(in, "has a last moving turn")) {
    SyncedCloud last;
    last.cloud.stamp_s = bytes::readFinite(in, "the last moving turn's stamp");
    last.T_odom_base = bytes::readPose<Pose2>(in, "the last moving turn's odometry");
    if (bytes::readFlag(in, "the last moving turn has an attitude")) {
      last.attitude = follower::readAttitude(in);
    }
    loaded.last_moving_ = std::move(last);
    loaded.last_result_ = readResult(in);
  }
  FloorRemovalScore& score = loaded.floor_score_;
  for (std::size_t* count : {&score.ground_points, &score.ground_removed, &score.other_points,
                             &score.other_kept}) {
    *count = in.u64();
  }
  loaded.odometry_.loadState(in);
  loaded.voxel_map_.loadState(in);
  loaded.surface_map_.loadState(in);
  loaded.grids_.loadState(in);
  *this = std::move(loaded);
}

}  // namespace mlm::leader
