#include "multilevel_mapping/base_station/node_config.hpp"

#include <algorithm>
#include <cmath>

namespace mlm::base_station {

void loadLocalizationNodeConfig(ConfigReader& reader, LocalizationNodeConfig& config) {
  reader.get("enabled", config.enabled);
  reader.get("robots", config.robots);
  reader.get("level_layout_file", config.level_layout_file);
  reader.get("ramps_robot", config.ramps_robot);
  reader.get("max_range_m", config.observation.max_range_m);
  double max_tilt_deg = config.observation.max_tilt_rad * 180.0 / M_PI;
  reader.get("max_tilt_deg", max_tilt_deg);
  config.observation.max_tilt_rad = max_tilt_deg * M_PI / 180.0;
  reader.get("publish_tf", config.publish_tf);
  reader.get("global_without_start_pose", config.global_without_start_pose);
  reader.getSection("localizer", config.localizer, loadRobotLocalizerConfig);
  reader.get("max_height_mismatch_m", config.height_check.max_mismatch_m);
  reader.get("height_mismatch_give_up_s", config.height_check.give_up_s);
  if (!(config.height_check.max_mismatch_m >= 0.0)) reader.fail("max_height_mismatch_m", "must not be negative");
  if (!(config.height_check.give_up_s > 0.0)) reader.fail("height_mismatch_give_up_s", "must be positive");
  reader.getSection("traversed_ramps", config.traversed_ramps, [](ConfigReader& section, TraversedRampConfig& ramps) {
    section.get("enabled", ramps.enabled);
    section.get("on_level_tolerance_m", ramps.on_level_tolerance_m);
    section.get("landing_m", ramps.landing_m);
    section.get("width_m", ramps.width_m);
    section.get("min_slope_deg", ramps.min_slope_deg);
    section.get("max_slope_deg", ramps.max_slope_deg);
    section.get("max_length_m", ramps.max_length_m);
    section.get("min_straightness", ramps.min_straightness);
    section.rejectUnknownKeys();
    checkTraversedRampConfig(ramps, [&section](const char* key, const std::string& problem) {
      section.fail(key, problem);
    });
  });
  reader.rejectUnknownKeys();
  if (!(config.observation.max_range_m > 0.0)) reader.fail("max_range_m", "must be positive");
  if (!(max_tilt_deg > 0.0)) reader.fail("max_tilt_deg", "must be positive");
  if (!config.ramps_robot.empty() && !config.level_layout_file.empty()) {
    reader.fail("ramps_robot", "set either it or level_layout_file, not both");
  }
}

void loadBaseStationNodeConfig(ConfigReader& reader, BaseStationNodeConfig& config) {
  reader.get("robots", config.robots);
  reader.get("leaders", config.leaders);
  reader.get("linked_robots", config.linked_robots);
  reader.get("link_via_relay", config.link_via_relay);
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
  reader.getSection("localization", config.localization, loadLocalizationNodeConfig);
  reader.getSection("checkpoint", config.checkpoint, checkpoint::loadCheckpointConfig);
  reader.getSection("ramp_goals", config.ramp_goals, [](ConfigReader& section, RampGoalConfig& goals) {
    section.get("same_ramp_radius_m", goals.same_ramp_radius_m);
    section.get("max_ramp_length_m", goals.max_ramp_length_m);
    section.get("min_ramp_slope_deg", goals.min_ramp_slope_deg);
    section.rejectUnknownKeys();
    if (!(goals.same_ramp_radius_m > 0.0)) section.fail("same_ramp_radius_m", "must be positive");
    if (!(goals.max_ramp_length_m > 0.0)) section.fail("max_ramp_length_m", "must be positive");
    if (!(goals.min_ramp_slope_deg > 0.0 && goals.min_ramp_slope_deg < 90.0)) {
      section.fail("min_ramp_slope_deg", "must lie in (0, 90)");
    }
  });
  reader.getSection("discovery", config.discovery, [](ConfigReader& section, DiscoveryConfig& discovery) {
    section.get("enabled", discovery.enabled);
    section.get("localize", discovery.localize);
    section.get("wait_for_robots", discovery.wait_for_robots);
    section.rejectUnknownKeys();
    if (discovery.wait_for_robots < 0) section.fail("wait_for_robots", "must not be negative");
  });
  reader.rejectUnknownKeys();
  const bool discover = config.discovery.enabled;
  if (config.robots.empty() && !discover) {
    reader.fail("robots", "list at least one robot namespace, or set discovery/enabled");
  }
  for (const std::string& robot : config.robots) {
    if (robot.empty() || robot.front() == '/') reader.fail("robots", "'" + robot + "' is not a namespace without its leading slash");
  }
  for (const std::string& leader : config.leaders) {
    if (std::find(config.robots.begin(), config.robots.end(), leader) == config.robots.end()) {
      reader.fail("leaders", leader + " is not in robots");
    }
  }
  for (const std::string& robot : config.linked_robots) {
    if (std::find(config.robots.begin(), config.robots.end(), robot) == config.robots.end()) {
      reader.fail("linked_robots", robot + " is not in robots");
    }
  }
  // With discovery, the localization may name robots that are yet to announce themselves.
  const auto listed = [&config](const std::string& robot) {
    return std::find(config.robots.begin(), config.robots.end(), robot) != config.robots.end();
  };
  const std::string& ramps_robot = config.localization.ramps_robot;
  if (!ramps_robot.empty() && !discover && !listed(ramps_robot)) {
    reader.child("localization").fail("ramps_robot", ramps_robot + " is not in robots (and discovery is off)");
  }
  for (const std::string& robot : config.localization.robots) {
    if (config.localization.enabled && !discover && !listed(robot)) {
      reader.child("localization").fail("robots", robot + " is not in robots (and discovery is off)");
    }
  }
  if (!(config.merge_period_s > 0.0)) reader.fail("merge_period_s", "must be positive");
  if (config.output_dir.empty()) reader.fail("output_dir", "must not be empty");
}

}  // namespace mlm::base_station
