#include "multilevel_mapping/base_station/scan_observation.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/follower/scan_matcher.hpp"

#include <cmath>

namespace mlm::base_station {

Observation observationFromScan(const follower::Scan& scan, const follower::Attitude& attitude,
                                const Pose3& T_base_lidar, const ScanObservationConfig& config) {
  Observation observation;
  observation.sensor_in_base = T_base_lidar.translation().head<2>();
  if (std::abs(attitude.roll_rad) > config.max_tilt_rad ||
      std::abs(attitude.pitch_rad) > config.max_tilt_rad) {
    return observation;
  }
  follower::ScanPointsConfig points;
  points.max_range_m = config.max_range_m;
  points.normal_half_window = 0;  // the likelihood field needs no normals
  points.voxel_size_m = 0.0;      // the localizer subsamples its beams itself
  for (const follower::ScanPoint& point :
       follower::scanToPoints(scan, T_base_lidar, attitude, points)) {
    observation.endpoints_in_base.push_back(point.position);
  }
  return observation;
}

Pose2 HorizontalOdometry::update(const Pose2& T_odom_base, double pitch_rad) {
  if (!last_raw_) {
    horizontal_ = T_odom_base;
  } else {
    Pose2 step = last_raw_->inverse() * T_odom_base;
    step.translation() *= std::cos(pitch_rad);
    horizontal_ = horizontal_ * step;
  }
  last_raw_ = T_odom_base;
  return horizontal_;
}

void HorizontalOdometry::saveState(bytes::Writer& out) const {
  bytes::writeOptionalPose(out, last_raw_);
  bytes::writePose(out, horizontal_);
}

void HorizontalOdometry::loadState(bytes::Reader& in) {
  std::optional<Pose2> last_raw = bytes::readOptionalPose<Pose2>(in, "the last odometry pose");
  const Pose2 horizontal = bytes::readPose<Pose2>(in, "the horizontal odometry pose");
  last_raw_ = last_raw;
  horizontal_ = horizontal;
}

}  // namespace mlm::base_station
