// Parameters of base_station_node, loaded from its private parameters
// (config/base_station.yaml). ROS-free so that a unit test can load the shipped file.
#pragma once

#include "multilevel_mapping/base_station/base_station.hpp"

#include <string>
#include <vector>

namespace mlm::base_station {

struct BaseStationNodeConfig {
  std::vector<std::string> robots{"follower"};  ///< robot namespaces to listen to
  std::string map_frame = "map";                ///< merged map frame
  std::string output_dir = "output/run";        ///< where the run is exported
  std::string world;                  ///< world name for the report ("": from /sim/status)
  int seed = -1;                      ///< seed for the report (< 0: from /sim/status)
  double merge_period_s = 2.0;        ///< wall time between merged-map publications [s]
  bool finish_on_sim_done = true;     ///< export when /sim/status says done
  bool exit_when_done = false;        ///< shut down after that export
  double final_data_timeout_s = 15.0; ///< wall time to wait for the robots' last grids [s]
  BaseStationConfig core;             ///< section `merger`
};

/// Reads every key; throws InputError on an unknown key or a bad value.
void loadBaseStationNodeConfig(ConfigReader& reader, BaseStationNodeConfig& config);

}  // namespace mlm::base_station
