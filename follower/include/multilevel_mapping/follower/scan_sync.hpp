// Pairs each 2D scan with the wheel odometry and the IMU attitude at its stamp. ROS-free.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace mlm::follower {

/// A planar 2D LiDAR scan, REP 117 ranges: +inf no return, -inf too close, NaN invalid.
struct Scan {
  double stamp_s = 0.0;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  std::vector<float> ranges_m;
};

/// Roll and pitch [rad] of base_link in a gravity-aligned frame, as the IMU reports them, and
/// the heading change the gyro measured since some fixed start (the integral of the yaw rate;
/// only differences between two scans mean anything). Without a gyro it is absent.
struct Attitude {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  std::optional<double> gyro_yaw_rad;
  /// The stretch of gyro samples without a gap it belongs to (GyroYawIntegrator::span): the
  /// heading change between two attitudes of different spans is unknown.
  std::uint32_t gyro_span = 0;
};
void writeAttitude(bytes::Writer& out, const Attitude& attitude);
Attitude readAttitude(bytes::Reader& in);
/// A scan whole, for the checkpoints; readScan throws InputError on bytes cut short.
void writeScan(bytes::Writer& out, const Scan& scan);
Scan readScan(bytes::Reader& in);

/// What is wrong with a scan's shape, if anything: a zero or non-finite angle increment, or a
/// number of ranges that differs from what angle_min, angle_max and angle_increment announce by
/// more than one (drivers disagree on whether angle_max is the last beam's angle or the end of
/// the sweep). A scan with lost beams has no bearing that can be trusted.
std::optional<std::string> scanShapeProblem(double angle_min_rad, double angle_max_rad,
                                            double angle_increment_rad, std::size_t ranges);

/// Integrates a gyro's heading: each sample's angular velocity (in base_link) is turned into the
/// rate of the world-frame yaw at the sample's roll and pitch and counted over the time since
/// the previous sample. Samples must come in time order; an older one is ignored. Over a gap
/// of more than `max_gap_s` between samples (an IMU that dropped out) the turn is unknown: it
/// counts nothing and starts a new span, so that no heading change is taken across the gap.
class GyroYawIntegrator {
 public:
  explicit GyroYawIntegrator(double max_gap_s = 0.5) : max_gap_s_(max_gap_s) {}

  /// The integral so far [rad], for Attitude::gyro_yaw_rad.
  double add(double stamp_s, const Vector3& angular_velocity_in_base_radps, double roll_rad,
             double pitch_rad);
  /// The gaps so far, for Attitude::gyro_span.
  std::uint32_t span() const { return span_; }
  /// The gap the last add() closed [s], if it was one.
  std::optional<double> lastGapS() const { return last_gap_s_; }

  /// What it integrated so far, for a checkpoint: loaded, it goes on where it was. loadState
  /// throws InputError (changing nothing) when the bytes are cut short or not finite.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  double max_gap_s_;
  std::optional<double> last_stamp_s_;
  double yaw_rad_ = 0.0;
  std::uint32_t span_ = 0;
  std::optional<double> last_gap_s_;
};

/// A scan with the odometry pose T_odom_base and the attitude interpolated at its stamp.
struct SyncedScan {
  Scan scan;
  Pose2 T_odom_base = Pose2::Identity();
  Attitude attitude;
};

/// Holds scans until odometry and IMU samples at or after their stamp have arrived, then
/// interpolates both at the scan stamp. Works for simulated data with identical stamps and for
/// drivers that stamp independently. Samples must arrive in time order per stream; older ones
/// are dropped (the result of `add*` says so).
class ScanSynchronizer {
 public:
  /// Scans waiting longer than `max_wait_s` (in stamp time) behind the newest sample of every
  /// stream are dropped as unmatched.
  explicit ScanSynchronizer(double max_wait_s = 1.0) : max_wait_s_(max_wait_s) {}

  /// False when the sample is not newer than the newest one of its stream (it is ignored); for
  /// scans, than every scan added before, matched or waiting (a scan delivered twice is
  /// matched once).
  bool addOdometry(double stamp_s, const Pose2& T_odom_base);
  bool addAttitude(double stamp_s, const Attitude& attitude);
  bool addScan(Scan scan);

  /// The scans that can now be matched, oldest first.
  std::vector<SyncedScan> popReady();
  /// Scans dropped because no odometry or IMU sample came around their stamp.
  std::size_t droppedScans() const { return dropped_scans_; }
  /// Of those, the ones that found no odometry, and no IMU attitude, around their stamp.
  std::size_t droppedWithoutOdometry() const { return dropped_without_odometry_; }
  std::size_t droppedWithoutAttitude() const { return dropped_without_attitude_; }

  /// The samples and scans waiting to be matched and the counts, for a checkpoint: loaded, it
  /// goes on where it was. loadState throws InputError (changing nothing) on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  struct OdomSample {
    double stamp_s;
    Pose2 T_odom_base;
  };
  struct AttitudeSample {
    double stamp_s;
    Attitude attitude;
  };
  std::optional<Pose2> odometryAt(double stamp_s) const;
  std::optional<Attitude> attitudeAt(double stamp_s) const;
  void trim(double oldest_needed_s);

  double max_wait_s_;
  std::deque<OdomSample> odometry_;
  std::deque<AttitudeSample> attitude_;
  std::deque<Scan> scans_;
  std::optional<double> last_scan_stamp_;  // of every scan added
  std::size_t dropped_scans_ = 0;
  std::size_t dropped_without_odometry_ = 0;
  std::size_t dropped_without_attitude_ = 0;
};

}  // namespace mlm::follower
