// A robot's 2D scan as the localizer's observation: beam endpoints in base_link, tilted by the
// IMU's roll and pitch and projected to the horizontal, as the follower's own matcher sees
// them. ROS-free.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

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

}  // namespace mlm::base_station
