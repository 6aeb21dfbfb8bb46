// A robot node's `link` parameters: how it sends the base station its grids and poses over the
// store-and-forward link. ROS-free, so that the node config tests load the shipped files.
#pragma once

#include "multilevel_mapping/common/config.hpp"

#include <string>

namespace mlm::link {

/// A robot node's `link` parameters (config/follower.yaml, config/leader.yaml).
struct LinkSenderConfig {
  /// Send grids and poses over the store-and-forward link instead of the plain level_grid and
  /// pose topics (which are still published, for rviz and local consumers).
  bool enabled = false;
  /// Folder of the on-disk queue ("": memory only). A restarted robot resumes it.
  std::string queue_dir;
  double resend_after_s = 2.0;       ///< resend what is not acknowledged after this [s]
  /// Each further resend of a packet waits twice as long, up to this; once acknowledgements
  /// come again after a silence, everything waiting is resent at once [s].
  double max_resend_after_s = 30.0;
  int max_queue_mb = 64;             ///< bound on the queue; oldest poses go first above it
  /// A grid goes whole once this many bytes of its level still wait unacknowledged (a long
  /// outage): the snapshot supersedes the increments in the queue.
  int snapshot_above_kb = 512;
  /// Before each frame's send, wait (up to downlink_wait_s of wall time) for the relay's
  /// acknowledgements of that frame: lockstep runs then repeat exactly. Only with a relay that
  /// sends one per frame (sim_node's).
  bool wait_for_downlink = false;
  double downlink_wait_s = 2.0;
};
void loadLinkSenderConfig(ConfigReader& reader, LinkSenderConfig& config);

}  // namespace mlm::link
