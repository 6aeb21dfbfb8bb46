#include "multilevel_mapping/base_station/node_config.hpp"

namespace mlm::base_station {

void loadBaseStationNodeConfig(ConfigReader& reader, BaseStationNodeConfig& config) {
  reader.get("robots", config.robots);
  reader.get("map_frame", config.map_frame);
  reader.get("output_dir", config.output_dir);
  reader.get("world", config.world);
  reader.get("seed", config.seed);
  reader.get("merge_period_s", config.merge_period_s);
  reader.get("finish_on_sim_done", config.finish_on_sim_done);
  reader.get("exit_when_done", config.exit_when_done);
  reader.get("final_data_timeout_s", config.final_data_timeout_s);
  if (reader.has("merger")) {
    ConfigReader merger = reader.child("merger");
    loadBaseStationConfig(merger, config.core);
    merger.rejectUnknownKeys();
  }
  reader.rejectUnknownKeys();
  if (config.robots.empty()) reader.fail("robots", "list at least one robot namespace");
  if (!(config.merge_period_s > 0.0)) reader.fail("merge_period_s", "must be positive");
  if (config.output_dir.empty()) reader.fail("output_dir", "must not be empty");
}

}  // namespace mlm::base_station
