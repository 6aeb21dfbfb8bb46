// BaseStation::saveState / loadState: everything the base station gathered, for its checkpoint.
// Layout (little-endian, mlm::bytes): "MLBS", u32 format, the level heights, the timings, then
// per robot its start pose, grids, alignment, trajectories, global localizations and link
// figures. Doubles and floats are copied bit for bit, so a restored station exports the same
// maps and figures.
#include "multilevel_mapping/base_station/base_station.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mlm::base_station {

namespace {

constexpr char kMagic[4] = {'M', 'L', 'B', 'S'};
constexpr std::uint32_t kFormat = 1;
constexpr std::size_t kMaxName = 256;

void writeTrajectory(bytes::Writer& out, const Trajectory& trajectory) {
  out.u64(trajectory.size());
  for (const StampedPose& p : trajectory) {
    out.f64(p.stamp_s);
    bytes::writePose(out, p.pose);
  }
}

Trajectory readTrajectory(bytes::Reader& in) {
  const std::size_t n = bytes::readCount(in, 13 * 8, "poses");
  Trajectory trajectory(n);
  for (StampedPose& p : trajectory) {
    p.stamp_s = bytes::readFinite(in, "a stamp");
    p.pose = bytes::readPose<Pose3>(in, "a pose");
  }
  return trajectory;
}

void writeDoubles(bytes::Writer& out, const std::vector<double>& values) {
  out.u64(values.size());
  for (const double v : values) out.f64(v);
}

std::vector<double> readDoubles(bytes::Reader& in) {
  std::vector<double> values(bytes::readCount(in, 8, "values"));
  for (double& v : values) v = in.f64();
  return values;
}

void writeAlignment(bytes::Writer& out, const RobotAlignment& a) {
  out.f64(a.last_try_s);
  out.u64(a.grid_version);
  out.u8(a.known_start);
  out.i32(a.best.level);
  out.f64(a.best.height_m);
  const MapAlignment& m = a.best.alignment;
  out.u8(m.merged);
  bytes::writePose(out, m.T_a_b);
  out.f64(m.acceptance_index);
  out.f64(m.wall_agreement);
  out.i32(m.hypotheses);
  out.u64(m.overlap_cells);
  out.f64(m.wall_share);
  out.str(m.reason);
  out.u8(a.error.has_value());
  if (a.error) {
    out.f64(a.error->rotation_deg);
    out.f64(a.error->translation_cells);
  }
}

RobotAlignment readAlignment(bytes::Reader& in) {
  RobotAlignment a;
  a.last_try_s = in.f64();
  a.grid_version = in.u64();
  a.known_start = in.u8() != 0;
  a.best.level = in.i32();
  a.best.height_m = in.f64();
  MapAlignment& m = a.best.alignment;
  m.merged = in.u8() != 0;
  m.T_a_b = bytes::readPose<Pose2>(in, "a pose");
  m.acceptance_index = in.f64();
  m.wall_agreement = in.f64();
  m.hypotheses = in.i32();
  m.overlap_cells = static_cast<std::size_t>(in.u64());
  m.wall_share = in.f64();
  m.reason = in.str(64 * 1024);
  if (in.u8() != 0) a.error = StartPoseError{in.f64(), in.f64()};
  return a;
}

}  // namespace

void BaseStation::saveState(bytes::Writer& out) const {
  out.header(kMagic, kFormat);
  std::vector<double> heights;
  for (std::size_t level = 0; level < levels_.size(); ++level) {
    heights.push_back(levels_.heightOf(static_cast<LevelId>(level)));
  }
  writeDoubles(out, heights);
  out.u64(timings_ms_.size());
  for (const auto& [module, samples] : timings_ms_) {
    out.str(module);
    writeDoubles(out, samples);
  }
  out.u64(robots_.size());
  for (const auto& [name, robot] : robots_) {
    out.str(name);
    out.u8(robot.T_map_robotmap.has_value());
    if (robot.T_map_robotmap) bytes::writePose(out, *robot.T_map_robotmap);
    out.u8(robot.start_known);
    out.u64(robot.grids.size());
    for (const auto& [level, grid] : robot.grids) {
      out.i32(level);
      bytes::writeGrid(out, grid);
    }
    out.u64(robot.start_grid_version);
    out.u8(robot.alignment.has_value());
    if (robot.alignment) writeAlignment(out, *robot.alignment);
    writeTrajectory(out, robot.estimate_in_robotmap);
    writeTrajectory(out, robot.ground_truth_in_map);
    writeTrajectory(out, robot.localization_in_map);
    writeDoubles(out, robot.global_localizations_s);
    out.u64(robot.bytes_received);
    out.u8(robot.link.has_value());
    if (robot.link) link::writeLinkFigures(out, *robot.link);
  }
}

void BaseStation::loadState(bytes::Reader& in) {
  in.expectHeader(kMagic, kFormat, "base station state");
  // Read into new members and swap them in at the end: a state that fails halfway changes nothing.
  LevelRegistry levels(config_.level_tolerance_m);
  for (const double height : readDoubles(in)) {
    if (!std::isfinite(height)) in.fail("a level height is not finite");
    if (levels.levelAt(height) != static_cast<LevelId>(levels.size() - 1)) {
      in.fail("two levels closer than level_tolerance_m");
    }
  }
  std::map<std::string, std::vector<double>> timings;
  for (std::size_t i = bytes::readCount(in, 12, "timing modules"); i > 0; --i) {
    std::string module = in.str(kMaxName);
    timings[module] = readDoubles(in);
  }
  std::map<std::string, Robot> robots;
  for (std::size_t i = bytes::readCount(in, 16, "robots"); i > 0; --i) {
    const std::string name = in.str(kMaxName);
    Robot& robot = robots[name];
    if (in.u8() != 0) robot.T_map_robotmap = bytes::readPose<Pose3>(in, "a pose");
    robot.start_known = in.u8() != 0;
    for (std::size_t g = bytes::readCount(in, 80, "grids"); g > 0; --g) {
      const LevelId level = in.i32();
      robot.grids[level] = bytes::readGrid(in);
    }
    robot.start_grid_version = in.u64();
    if (in.u8() != 0) robot.alignment = readAlignment(in);
    robot.estimate_in_robotmap = readTrajectory(in);
    robot.ground_truth_in_map = readTrajectory(in);
    robot.localization_in_map = readTrajectory(in);
    robot.global_localizations_s = readDoubles(in);
    robot.bytes_received = in.u64();
    if (in.u8() != 0) robot.link = link::readLinkFigures(in);
  }
  levels_ = std::move(levels);
  timings_ms_ = std::move(timings);
  robots_ = std::move(robots);
  last_merged_.clear();
  warnings_.clear();
}

}  // namespace mlm::base_station
