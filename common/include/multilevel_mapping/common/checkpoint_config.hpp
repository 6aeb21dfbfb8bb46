// Parameters of a node's checkpoints (section `checkpoint` of the base station's and the
// follower's config). ROS-free so that a unit test can load the shipped files.
#pragma once

#include "multilevel_mapping/common/config.hpp"

#include <string>

namespace mlm::checkpoint {

/// Checkpoints, so that a node killed mid-run (and restarted, e.g. by roslaunch's respawn)
/// resumes with what it had gathered.
struct CheckpointConfig {
  /// Folder for the node's checkpoint and its inputs.journal ("": no checkpoints).
  std::string dir;
  /// Sim (or ROS) time between checkpoints [s].
  double period_s = 10.0;
  /// At start, resume from the checkpoint in `dir` if one is there and at most max_age_s old
  /// (wall time); else it is moved aside and the run starts empty.
  bool resume = true;
  double max_age_s = 120.0;  ///< [s]
};

/// Reads the keys of CheckpointConfig; throws InputError on an unknown key or a bad value.
void loadCheckpointConfig(ConfigReader& reader, CheckpointConfig& config);

}  // namespace mlm::checkpoint
