// Parameters of sim_node, loaded from its private parameters (config/sim.yaml). ROS-free so
// that a unit test can load the shipped file.
#pragma once

#include "multilevel_mapping/sim/simulator.hpp"

#include <string>
#include <vector>

namespace mlm::sim {

struct SimNodeConfig {
  std::string world_file;                  ///< required
  bool lockstep = true;                    ///< wait for every ack before the next step
  std::vector<std::string> lockstep_acks;  ///< empty: /<robot>/frame_done for every robot
  std::vector<std::string> wait_for_topics;  ///< sim topics that need a subscriber at start
  /// Nodes (a rosbag recorder) that must be connected to every sim topic they subscribe to
  std::vector<std::string> wait_for_nodes;
  double lockstep_timeout_s = 10.0;        ///< wall time to wait for one step's acks [s]
  double wait_for_subscribers_s = 30.0;    ///< wall time to wait for consumers at start [s]
  double realtime_factor = 0.0;            ///< without lockstep: sim s per wall s (0: flat out)
  double progress_period_s = 2.0;          ///< wall time between progress lines [s]
  double linger_after_done_s = 60.0;       ///< stay up this long after the run [s]
  double max_sim_time_s = 0.0;             ///< end the run here (0: the world's, else route ends)
  /// Robots whose store-and-forward link (/<robot>/link/uplink, acknowledgements back) the sim
  /// relays to and from the base station through the world's `link` model (a perfect link when
  /// the world has none); in lockstep each frame waits for both directions.
  std::vector<std::string> link_robots;
  SimConfig sim;                           ///< section `sim`; key `seed` overrides sim.seed
};

/// Reads every key; `require_world_file` is false only for checking a config file on its own
/// (the launch file sets world_file). Throws InputError on an unknown key or a bad value.
void loadSimNodeConfig(ConfigReader& reader, bool require_world_file, SimNodeConfig& config);

}  // namespace mlm::sim
