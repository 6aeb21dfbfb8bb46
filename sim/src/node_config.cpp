#include "multilevel_mapping/sim/node_config.hpp"

namespace mlm::sim {

void loadSimNodeConfig(ConfigReader& reader, bool require_world_file, SimNodeConfig& config) {
  if (require_world_file) {
    reader.require("world_file", config.world_file);
  } else {
    reader.get("world_file", config.world_file);
  }
  int seed = -1;
  reader.get("seed", seed);
  reader.get("lockstep", config.lockstep);
  reader.get("lockstep_acks", config.lockstep_acks);
  reader.get("wait_for_topics", config.wait_for_topics);
  reader.get("wait_for_nodes", config.wait_for_nodes);
  reader.get("lockstep_timeout_s", config.lockstep_timeout_s);
  reader.get("wait_for_subscribers_s", config.wait_for_subscribers_s);
  reader.get("realtime_factor", config.realtime_factor);
  reader.get("progress_period_s", config.progress_period_s);
  reader.get("linger_after_done_s", config.linger_after_done_s);
  reader.get("max_sim_time_s", config.max_sim_time_s);
  reader.get("link_robots", config.link_robots);
  reader.getSection("sim", config.sim, loadSimConfig);
  reader.rejectUnknownKeys();
  if (seed >= 0) config.sim.seed = static_cast<std::uint32_t>(seed);
  if (config.max_sim_time_s < 0.0) reader.fail("max_sim_time_s", "must not be negative");
  if (config.realtime_factor < 0.0) reader.fail("realtime_factor", "must not be negative");
  if (!(config.progress_period_s > 0.0)) reader.fail("progress_period_s", "must be positive");
}

}  // namespace mlm::sim
