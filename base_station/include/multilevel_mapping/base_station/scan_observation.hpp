// A robot's 2D scan as the localizer's observation: beam endpoints in base_link, tilted by the
// IMU's roll and pitch and projected to the horizontal, as the follower's own matcher sees
// them. ROS-free.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <optional>

namespace mlm::base_station {

/// How a scan becomes an observation.
struct ScanObservationConfig {
  double max_range_m = 12.0;  ///< returns farther than this are not used [m]
  /// Above this roll or pitch the scan plane cuts the floor or the ramp (at a ramp's foot, on
  /// it, at its top): such a scan gives no endpoints, and the localizer predicts from odometry
  /// alone, as the follower keeps such scans out of its level grids [rad].
  double max_tilt_rad = 1.0 * M_PI / 180.0;
};

/// The finite returns of `scan` within range (beams without a return are left out, as the
/// likelihood field wants), and the sensor origin, in base_link; no endpoints when tilted.
Observation observationFromScan(const follower::Scan& scan, const follower::Attitude& attitude,
                                const Pose3& T_base_lidar, const ScanObservationConfig& config);

/// Wheel odometry counts the distance along the surface: on a ramp of pitch p only cos(p) of it
/// is horizontal, 2 % too much on an 11 degree ramp (0.3 m over the mezzanine's 15 m ramp). This
/// integrates the odometry's increments with their translation scaled by cos(pitch), for the
/// localizer's planar motion model.
class HorizontalOdometry {
 public:
  /// The horizontal odometry pose for the raw one, `pitch_rad` from the IMU at the same stamp;
  /// the first call returns the raw pose itself.
  Pose2 update(const Pose2& T_odom_base, double pitch_rad);

  /// What it integrated so far, for a checkpoint: loaded, it goes on where it was. loadState
  /// throws InputError (changing nothing) when the bytes are cut short or not finite.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  std::optional<Pose2> last_raw_;
  Pose2 horizontal_ = Pose2::Identity();
};

}  // namespace mlm::base_station
