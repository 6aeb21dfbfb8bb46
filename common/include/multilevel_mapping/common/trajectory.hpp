// Stamped 3D trajectories and the TUM text format ("timestamp tx ty tz qx qy qz qw" per line),
// which evo and the TUM RGB-D tools read. ROS-free.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <string>
#include <vector>

namespace mlm {

/// One pose of a body at a time.
struct StampedPose {
  double stamp_s = 0.0;            ///< [s], simulated time
  Pose3 pose = Pose3::Identity();  ///< T_frame_body: the body in the trajectory's frame [m]
};

/// Poses in non-decreasing time order, all in one frame.
using Trajectory = std::vector<StampedPose>;

/// Reads a TUM file. Blank lines and lines starting with '#' are skipped. A quaternion whose norm
/// is within 1e-3 of 1 is normalised. Throws InputError "<path>: line <n>: <problem>" on a line
/// without exactly 8 fields, a field that is not a finite number, a quaternion norm further from
/// 1, or a stamp earlier than the line before; and "<path>: ..." when the file cannot be read.
Trajectory readTum(const std::string& path);

/// Writes a TUM file with a '#' header line: stamp and translation with 9 decimals, the
/// quaternion (qw >= 0) with 17 significant digits, so a read back is within 1e-9 of the input.
/// Throws std::invalid_argument when stamps decrease (the file could not be read back), and
/// InputError naming the path when it cannot be written.
void writeTum(const Trajectory& trajectory, const std::string& path);

}  // namespace mlm
