// Fuzz target: a node parameter file through each of the loaders the nodes use (follower,
// leader, base station, simulator), so the shipped config/*.yaml are the seeds as they are.
#include "fuzz_support.hpp"

#include "multilevel_mapping/base_station/node_config.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/leader/node_config.hpp"
#include "multilevel_mapping/sim/node_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  const auto reader = [&] { return mlm::ConfigReader::fromString(yaml, "fuzz params"); };
  mlm::fuzz::expectOnlyInputError("fuzz_config follower", [&] {
    mlm::ConfigReader params = reader();
    mlm::follower::FollowerNodeConfig config;
    mlm::follower::loadFollowerNodeConfig(params, "follower", config);
  });
  mlm::fuzz::expectOnlyInputError("fuzz_config leader", [&] {
    mlm::ConfigReader params = reader();
    mlm::leader::LeaderNodeConfig config;
    mlm::leader::loadLeaderNodeConfig(params, "leader", config);
  });
  mlm::fuzz::expectOnlyInputError("fuzz_config base_station", [&] {
    mlm::ConfigReader params = reader();
    mlm::base_station::BaseStationNodeConfig config;
    mlm::base_station::loadBaseStationNodeConfig(params, config);
  });
  mlm::fuzz::expectOnlyInputError("fuzz_config sim", [&] {
    mlm::ConfigReader params = reader();
    mlm::sim::SimNodeConfig config;
    mlm::sim::loadSimNodeConfig(params, false, config);
  });
  return 0;
}
