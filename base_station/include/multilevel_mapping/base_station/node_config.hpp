// Parameters of base_station_node, loaded from its private parameters
// (config/base_station.yaml). ROS-free so that a unit test can load the shipped file.
#pragma once

#include "multilevel_mapping/base_station/base_station.hpp"
#include "multilevel_mapping/base_station/ramp_goals.hpp"
#include "multilevel_mapping/base_station/robot_localizer.hpp"
#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/base_station/traversed_ramps.hpp"
#include "multilevel_mapping/common/checkpoint_config.hpp"

#include <string>
#include <vector>

namespace mlm::base_station {

/// The base station's Monte Carlo localization of the robots in the merged map.
struct LocalizationNodeConfig {
  bool enabled = true;                          ///< run it at all
  /// Robots localized from their 2D `scan`: of `robots`, or with discovery ones to be discovered.
  std::vector<std::string> robots{"follower"};
  /// World file whose `levels` and `ramps` say where particles may change level ("": every
  /// merged level is its own place and no particle changes level, unless ramps_robot is set).
  std::string level_layout_file;
  /// Robot (of `robots`, or one to be discovered) whose 2.5D map's ramps, on /<robot>/surface_ramps, say where particles
  /// may change level, replacing the layout as the map grows; "": none. Not with
  /// level_layout_file.
  std::string ramps_robot;
  ScanObservationConfig observation;  ///< keys max_range_m, max_tilt_deg
  /// Publish tf map -> <robot>/odom as amcl does. Off by default: the robots of this stack
  /// publish <robot>/map -> <robot>/odom themselves, and a frame has one parent in tf.
  bool publish_tf = false;
  /// Without a start pose on <robot>/initial_pose, localize globally once a map exists.
  bool global_without_start_pose = true;
  RobotLocalizerConfig localizer;  ///< section `localizer`
  /// Section `traversed_ramps`: where a robot drove from one floor to another, its particles
  /// may change level too, until a leader's map holds the ramp. Not with level_layout_file.
  TraversedRampConfig traversed_ramps;
  /// Keys max_height_mismatch_m, height_mismatch_give_up_s: a robot whose own height is this far
  /// off its estimate's floor is localized by odometry alone (no scan weighting, no search)
  /// until a ramp joins the two (HeightCheck).
  HeightCheckConfig height_check;
};

using checkpoint::CheckpointConfig;

/// Robots that announce themselves on /team/members (their mapping nodes do) join the team at
/// run time, besides those listed in `robots`.
struct DiscoveryConfig {
  bool enabled = true;
  /// Localize every discovered robot from its 2D `scan`; false: only those in
  /// localization/robots.
  bool localize = true;
  /// Lockstep: the first frame is acknowledged once this many robots are known (listed or
  /// discovered), so that a simulated team starts with every robot heard from.
  int wait_for_robots = 0;
};

struct BaseStationNodeConfig {
  /// Robot namespaces to listen to from the start; may be empty with discovery.
  std::vector<std::string> robots{"follower"};
  /// Robots of `robots` in the paper's leader role (their ramp goals go to the followers, and
  /// the report's paper_tables).
  std::vector<std::string> leaders;
  /// Robots of `robots` whose grids and poses come over the store-and-forward link
  /// (LinkUplink messages) rather than their level_grid and pose topics.
  std::vector<std::string> linked_robots;
  /// true: the link goes through a relay (sim_node's link model): uplinks on
  /// ~link/<robot>/uplink, acknowledgements on ~link/<robot>/ack. false: straight from and to
  /// the robot, /<robot>/link/uplink and /<robot>/link/downlink.
  bool link_via_relay = true;
  std::string map_frame = "map";                ///< merged map frame
  std::string output_dir = "output/run";        ///< where the run is exported
  std::string world;                  ///< world name for the report ("": from /sim/status)
  int seed = -1;                      ///< seed for the report (< 0: from /sim/status)
  double merge_period_s = 2.0;        ///< sim time between merges (and their publication) [s]
  bool finish_on_sim_done = true;     ///< export when /sim/status says done
  bool exit_when_done = false;        ///< shut down after that export
  double final_data_timeout_s = 15.0; ///< wall time to wait for the robots' last grids [s]
  CheckpointConfig checkpoint;        ///< section `checkpoint`
  BaseStationConfig core;             ///< section `merger`
  LocalizationNodeConfig localization;  ///< section `localization`
  RampGoalConfig ramp_goals;          ///< section `ramp_goals`: the leaders' ramps to followers
  DiscoveryConfig discovery;          ///< section `discovery`
};

/// Reads the keys of LocalizationNodeConfig; throws InputError on an unknown key or a bad value.
void loadLocalizationNodeConfig(ConfigReader& reader, LocalizationNodeConfig& config);

/// Reads every key; throws InputError on an unknown key or a bad value.
void loadBaseStationNodeConfig(ConfigReader& reader, BaseStationNodeConfig& config);

}  // namespace mlm::base_station
