#include "multilevel_mapping/follower/scan_sync.hpp"

#include <cmath>

#include <algorithm>
#include <limits>

namespace mlm::follower {
namespace {

// Index of the first sample with stamp >= t, or size() when none.
template <class Samples>
std::size_t firstAtOrAfter(const Samples& samples, double stamp_s) {
  const auto it = std::lower_bound(samples.begin(), samples.end(), stamp_s,
                                   [](const auto& s, double t) { return s.stamp_s < t; });
  return static_cast<std::size_t>(it - samples.begin());
}

Pose2 interpolate(const Pose2& a, const Pose2& b, double w) {
  const Vector2 t = (1.0 - w) * a.translation() + w * b.translation();
  const double yaw = yawOf(a) + w * wrapAngle(yawOf(b) - yawOf(a));
  return makePose2(t.x(), t.y(), yaw);
}

}  // namespace

bool ScanSynchronizer::addOdometry(double stamp_s, const Pose2& T_odom_base) {
  if (!odometry_.empty() && stamp_s <= odometry_.back().stamp_s) return false;
  odometry_.push_back({stamp_s, T_odom_base});
  return true;
}

bool ScanSynchronizer::addAttitude(double stamp_s, const Attitude& attitude) {
  if (!attitude_.empty() && stamp_s <= attitude_.back().stamp_s) return false;
  attitude_.push_back({stamp_s, attitude});
  return true;
}

bool ScanSynchronizer::addScan(Scan scan) {
  if (last_scan_stamp_ && scan.stamp_s <= *last_scan_stamp_) return false;
  last_scan_stamp_ = scan.stamp_s;
  scans_.push_back(std::move(scan));
  return true;
}

std::optional<std::string> scanShapeProblem(double angle_min_rad, double angle_max_rad,
                                            double angle_increment_rad, std::size_t ranges) {
  if (!std::isfinite(angle_increment_rad) || angle_increment_rad == 0.0) {
    return "angle_increment " + std::to_string(angle_increment_rad) + " is not a usable step";
  }
  const double announced = std::round((angle_max_rad - angle_min_rad) / angle_increment_rad) + 1.0;
  if (!std::isfinite(announced) || std::abs(static_cast<double>(ranges) - announced) > 1.0) {
    return std::to_string(ranges) + " ranges, but angle_min/angle_max/angle_increment announce " +
           std::to_string(static_cast<long long>(announced));
  }
  return std::nullopt;
}

double GyroYawIntegrator::add(double stamp_s, const Vector3& angular_velocity_in_base_radps,
                              double roll_rad, double pitch_rad) {
  last_gap_s_.reset();
  if (last_stamp_s_ && stamp_s - *last_stamp_s_ > max_gap_s_) {
    last_gap_s_ = stamp_s - *last_stamp_s_;
    ++span_;
  } else if (last_stamp_s_ && stamp_s > *last_stamp_s_) {
    // Z-Y-X Euler rates: d(yaw)/dt = (w_y sin(roll) + w_z cos(roll)) / cos(pitch).
    const double yaw_rate = (angular_velocity_in_base_radps.y() * std::sin(roll_rad) +
                             angular_velocity_in_base_radps.z() * std::cos(roll_rad)) /
                            std::cos(pitch_rad);
    yaw_rad_ += yaw_rate * (stamp_s - *last_stamp_s_);
  }
  if (!last_stamp_s_ || stamp_s > *last_stamp_s_) last_stamp_s_ = stamp_s;
  return yaw_rad_;
}

std::optional<Pose2> ScanSynchronizer::odometryAt(double stamp_s) const {
  const std::size_t i = firstAtOrAfter(odometry_, stamp_s);
  if (i == odometry_.size()) return std::nullopt;
  if (odometry_[i].stamp_s == stamp_s || i == 0) {
    if (odometry_[i].stamp_s != stamp_s) return std::nullopt;  // nothing before the scan
    return odometry_[i].T_odom_base;
  }
  const OdomSample& a = odometry_[i - 1];
  const OdomSample& b = odometry_[i];
  return interpolate(a.T_odom_base, b.T_odom_base, (stamp_s - a.stamp_s) / (b.stamp_s - a.stamp_s));
}

std::optional<Attitude> ScanSynchronizer::attitudeAt(double stamp_s) const {
  const std::size_t i = firstAtOrAfter(attitude_, stamp_s);
  if (i == attitude_.size()) return std::nullopt;
  if (attitude_[i].stamp_s == stamp_s) return attitude_[i].attitude;
  if (i == 0) return std::nullopt;
  const AttitudeSample& a = attitude_[i - 1];
  const AttitudeSample& b = attitude_[i];
  const double w = (stamp_s - a.stamp_s) / (b.stamp_s - a.stamp_s);
  Attitude attitude{(1.0 - w) * a.attitude.roll_rad + w * b.attitude.roll_rad,
                    (1.0 - w) * a.attitude.pitch_rad + w * b.attitude.pitch_rad, std::nullopt};
  attitude.gyro_span = b.attitude.gyro_span;
  if (a.attitude.gyro_yaw_rad && b.attitude.gyro_yaw_rad &&
      a.attitude.gyro_span == b.attitude.gyro_span) {
    attitude.gyro_yaw_rad = (1.0 - w) * *a.attitude.gyro_yaw_rad + w * *b.attitude.gyro_yaw_rad;
  }
  return attitude;
}

std::vector<SyncedScan> ScanSynchronizer::popReady() {
  std::vector<SyncedScan> ready;
  while (!scans_.empty()) {
    const double t = scans_.front().stamp_s;
    const auto odom = odometryAt(t);
    const auto attitude = attitudeAt(t);
    if (odom && attitude) {
      ready.push_back({std::move(scans_.front()), *odom, *attitude});
      scans_.pop_front();
      continue;
    }
    // Unmatchable: the streams have moved on past the scan without a sample before it, or the
    // scan has waited too long for samples after it.
    // A stream that never delivered (no IMU at all) is measured against the newest scan, so
    // that its scans are dropped and counted instead of queueing without end.
    const double latest_scan = scans_.back().stamp_s;
    const double newest = std::min(odometry_.empty() ? latest_scan : odometry_.back().stamp_s,
                                   attitude_.empty() ? latest_scan : attitude_.back().stamp_s);
    const bool passed = (!odom && !odometry_.empty() && odometry_.front().stamp_s > t) ||
                        (!attitude && !attitude_.empty() && attitude_.front().stamp_s > t);
    if (passed || newest - t > max_wait_s_) {
      scans_.pop_front();
      ++dropped_scans_;
      dropped_without_odometry_ += !odom;
      dropped_without_attitude_ += !attitude;
      continue;
    }
    break;
  }
  trim(scans_.empty() ? std::numeric_limits<double>::infinity() : scans_.front().stamp_s);
  return ready;
}

void ScanSynchronizer::trim(double oldest_needed_s) {
  // A scan can arrive after samples newer than it (each topic has its own connection), so keep
  // max_wait_s of history behind the newest sample, and always the last sample at or before
  // the oldest scan still waiting, for interpolation.
  const auto trim_stream = [&](auto& samples) {
    if (samples.empty()) return;
    const double keep_from = std::min(oldest_needed_s, samples.back().stamp_s - max_wait_s_);
    while (samples.size() > 1 && samples[1].stamp_s <= keep_from) samples.pop_front();
  };
  trim_stream(odometry_);
  trim_stream(attitude_);
}

}  // namespace mlm::follower
