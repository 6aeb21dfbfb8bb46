// Recorded 2D laser logs: CARMEN text logs (`.log`, `.clf`, gzipped or not) and the JSON logs of
// xiaofeng419/SLAM-2D-LIDAR-SCAN (`*_gfs.json`, `*_corrected_log.json`). ROS-free; the library
// prints nothing, every oddity is counted in the returned LaserLog.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mlm {

/// One laser scan of a log, with the robot's odometry pose at its stamp.
struct LaserRecord {
  double stamp_s = 0.0;              ///< [s] CARMEN: the ipc timestamp; JSON: the "map" key
  double angle_min_rad = 0.0;        ///< [rad] bearing of the first reading, counter-clockwise
  double angle_increment_rad = 0.0;  ///< [rad] between consecutive readings
  double range_min_m = 0.0;          ///< [m] the logs give none: 0
  double range_max_m = 0.0;          ///< [m] readings at or beyond this are "no return"
  std::vector<float> ranges_m;       ///< [m] as logged, sentinels included
  Pose2 T_odom_base = Pose2::Identity();  ///< odometry pose of the robot at the scan
  /// Laser mount: T_odom_base^-1 * (logged laser pose), when the line gives a laser pose (FLASER,
  /// ROBOTLASER1); nullopt otherwise (RAWLASER1, JSON).
  std::optional<Pose2> T_base_laser;
};

/// The scans of one log and what was left out of it.
struct LaserLog {
  /// In time order: records are sorted by stamp (stable). GMapping's corrected Intel log lists 4
  /// pairs of scans with their stamps swapped; the sort puts them in stamp order.
  std::vector<LaserRecord> records;
  std::size_t reordered_records = 0;   ///< records with a stamp earlier than the one before
  std::size_t odometry_messages = 0;   ///< CARMEN ODOM lines
  std::size_t scans_without_odometry = 0;  ///< RAWLASER1 scans outside the ODOM stream, dropped
  std::map<std::string, std::size_t> skipped_messages;  ///< message type -> lines skipped
  std::map<std::string, std::string> params;  ///< CARMEN PARAM name -> value (the last one)
};

/// Reads a CARMEN log, plain text or gzip (recognised by its magic bytes, whatever the name).
/// Messages read:
///   FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp [host [logger_timestamp]]
///     bearings as CARMEN guesses them from n: from -90 deg in steps of 1 deg (n = 180, 181),
///     0.5 deg (360, 361), 0.25 deg (400, 401), else 180 deg / (n - 1); range_max 80 m;
///   ROBOTLASER1 type start fov resolution max_range accuracy remission_mode n r_1..r_n
///     m e_1..e_m laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety
///     side_safety turn_axis ipc_timestamp [host [logger_timestamp]];
///   RAWLASER1 (as ROBOTLASER1 up to the remissions, then ipc_timestamp ...): the odometry is
///     interpolated between the ODOM lines around its stamp;
///   ODOM x y theta tv rv accel ipc_timestamp [host [logger_timestamp]];
///   PARAM name value ...: kept in `params`.
/// Lines starting with '#' and blank lines are skipped; other message types are skipped and
/// counted. Throws InputError "<path>: line <n>: <TYPE>: <problem>" on a malformed line (too few
/// or too many fields, a field that is not a finite number, a reading count < 1), and
/// "<path>: ..." when the file cannot be read or its gzip data is corrupt. GMapping's `.gfs`
/// output (LASER_READING, ODOM with 4 fields) is not a CARMEN log: its first ODOM line throws.
LaserLog readCarmenLog(const std::string& path);

/// Reads a xiaofeng419 JSON log: {"map": {"<stamp>": {"range": [n numbers], "x": .., "y": ..,
/// "theta": ..}, ...}} where x, y, theta is the robot pose (raw odometry in `*_gfs.json`,
/// GMapping's estimate in `*_corrected_log.json`). The stamp key is parsed as a decimal to the
/// nearest double; bearings and range_max as for FLASER; no laser offset. Throws InputError
/// "<path>: ..." naming the entry on invalid JSON, a missing or mistyped field, a key that is
/// not a number.
LaserLog readJsonLaserLog(const std::string& path);

/// `readJsonLaserLog` for a name ending in ".json", `readCarmenLog` otherwise.
LaserLog readLaserLog(const std::string& path);

}  // namespace mlm
