// The level grids' and the cloud synchronizer's states for checkpoints. Each loadState reads
// everything into locals first and assigns only at the end, so that bad bytes throw InputError
// and change nothing.
#include "multilevel_mapping/leader/cloud_sync.hpp"
#include "multilevel_mapping/leader/level_grids.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include "points_state.hpp"

#include <cstring>
#include <string>
#include <utility>

namespace mlm::leader {
namespace {

constexpr std::size_t kGridBytes = 80;      // its level and the smallest grid
constexpr std::size_t kOdometryBytes = 56;  // stamp and pose
constexpr std::size_t kAttitudeBytes = 37;  // stamp and attitude
constexpr std::size_t kCloudBytes = 24;     // stamp and the two counts

void writeCloud(bytes::Writer& out, const Cloud& cloud) {
  out.f64(cloud.stamp_s);
  state::writePoints(out, cloud.points_in_lidar);
  out.u64(cloud.surface.size());
  out.raw(cloud.surface.data(), cloud.surface.size());
}

// Points as they came: a real cloud may hold NaN returns, which the stages skip.
Cloud readCloud(bytes::Reader& in) {
  Cloud cloud;
  cloud.stamp_s = bytes::readFinite(in, "a cloud stamp");
  cloud.points_in_lidar = state::readPoints(in, "cloud points", false);
  cloud.surface.resize(bytes::readCount(in, 1, "surface classes"));
  if (!cloud.surface.empty()) {
    std::memcpy(cloud.surface.data(), in.raw(cloud.surface.size()), cloud.surface.size());
  }
  return cloud;
}

// Every stream must be in time order: the synchronizer's bracketing search relies on it.
template <class Items>
void expectIncreasing(bytes::Reader& in, const Items& items, const std::string& what) {
  for (std::size_t i = 1; i < items.size(); ++i) {
    if (!(items[i].stamp_s > items[i - 1].stamp_s)) in.fail(what + " out of time order");
  }
}

}  // namespace

void LevelGrids::saveState(bytes::Writer& out) const {
  out.u64(grids_.size());
  for (const auto& [level, grid] : grids_) {
    out.i32(level);
    bytes::writeGrid(out, grid);
  }
  out.i32(level_);
  out.i32(flat_scans_);
}

void LevelGrids::loadState(bytes::Reader& in) {
  std::map<LevelId, OccupancyGrid> grids;
  for (std::size_t i = bytes::readCount(in, kGridBytes, "level grids"); i > 0; --i) {
    const LevelId id = in.i32();
    OccupancyGrid grid = bytes::readGrid(in);
    if (grid.level() != id) in.fail("the grid of level " + std::to_string(id) + " is of another");
    if (!grids.emplace(id, std::move(grid)).second) in.fail("a level grid held twice");
  }
  const LevelId level = in.i32();
  const int flat_scans = in.i32();
  if (!grids.empty() && grids.count(level) == 0) {
    in.fail("the current level " + std::to_string(level) + " has no grid");
  }
  if (flat_scans < 0) in.fail("a negative count of flat scans");
  grids_ = std::move(grids);
  level_ = level;
  flat_scans_ = flat_scans;
}

void CloudSynchronizer::saveState(bytes::Writer& out) const {
  out.u64(odometry_.size());
  for (const OdomSample& sample : odometry_) {
    out.f64(sample.stamp_s);
    bytes::writePose(out, sample.T_odom_base);
  }
  out.u64(attitude_.size());
  for (const AttitudeSample& sample : attitude_) {
    out.f64(sample.stamp_s);
    follower::writeAttitude(out, sample.attitude);
  }
  out.u64(clouds_.size());
  for (const Cloud& cloud : clouds_) writeCloud(out, cloud);
  out.u8(newest_stamp_s_.has_value());
  out.f64(newest_stamp_s_.value_or(0.0));
  out.u64(dropped_);
  out.u64(without_attitude_);
  out.u8(imu_expected_);
}

void CloudSynchronizer::loadState(bytes::Reader& in) {
  std::deque<OdomSample> odometry;
  for (std::size_t i = bytes::readCount(in, kOdometryBytes, "odometry samples"); i > 0; --i) {
    const double stamp_s = bytes::readFinite(in, "an odometry stamp");
    odometry.push_back({stamp_s, bytes::readPose<Pose2>(in, "an odometry sample")});
  }
  expectIncreasing(in, odometry, "odometry samples");
  std::deque<AttitudeSample> attitude;
  for (std::size_t i = bytes::readCount(in, kAttitudeBytes, "attitude samples"); i > 0; --i) {
    const double stamp_s = bytes::readFinite(in, "an attitude stamp");
    attitude.push_back({stamp_s, follower::readAttitude(in)});
  }
  expectIncreasing(in, attitude, "attitude samples");
  std::deque<Cloud> clouds;
  for (std::size_t i = bytes::readCount(in, kCloudBytes, "clouds"); i > 0; --i) {
    clouds.push_back(readCloud(in));
  }
  expectIncreasing(in, clouds, "waiting clouds");
  const bool has_newest = bytes::readFlag(in, "has a newest cloud stamp");
  const double newest_stamp_s = bytes::readFinite(in, "the newest cloud stamp");
  const std::uint64_t dropped = in.u64();
  const std::uint64_t without_attitude = in.u64();
  const bool imu_expected = bytes::readFlag(in, "imu_expected");
  if (!clouds.empty() && (!has_newest || clouds.back().stamp_s > newest_stamp_s)) {
    in.fail("a waiting cloud is newer than the newest cloud added");
  }
  odometry_ = std::move(odometry);
  attitude_ = std::move(attitude);
  clouds_ = std::move(clouds);
  newest_stamp_s_ = has_newest ? std::optional<double>(newest_stamp_s) : std::nullopt;
  dropped_ = static_cast<std::size_t>(dropped);
  without_attitude_ = static_cast<std::size_t>(without_attitude);
  imu_expected_ = imu_expected;
}

}  // namespace mlm::leader
