#include "multilevel_mapping/follower/navigator.hpp"

#include <cmath>

namespace mlm::follower {
namespace {

void check(const ConfigReader& reader, bool ok, const std::string& key, const char* problem) {
  if (!ok) reader.fail(key, problem);
}

void loadCostMapConfig(ConfigReader& reader, CostMapConfig& config) {
  reader.get("robot_radius_m", config.robot_radius_m);
  reader.get("clearance_m", config.clearance_m);
  reader.get("clearance_weight", config.clearance_weight);
  reader.get("unknown_traversable", config.unknown_traversable);
  reader.get("occupied_thresh", config.occupied_thresh);
  reader.get("free_thresh", config.free_thresh);
  reader.rejectUnknownKeys();
  check(reader, config.robot_radius_m >= 0.0, "robot_radius_m", "must not be negative");
  check(reader, config.clearance_m >= 0.0, "clearance_m", "must not be negative");
  check(reader, config.clearance_weight >= 0.0, "clearance_weight", "must not be negative");
  check(reader, 0.0 < config.free_thresh && config.free_thresh < config.occupied_thresh &&
                    config.occupied_thresh < 1.0,
        "free_thresh", "needs 0 < free_thresh < occupied_thresh < 1");
}

void loadPlannerConfig(ConfigReader& reader, PlannerConfig& config) {
  reader.get("escape_start", config.escape_start);
  reader.get("shortcut", config.shortcut);
  reader.rejectUnknownKeys();
}

void loadFrontierConfig(ConfigReader& reader, FrontierConfig& config) {
  reader.get("min_length_m", config.min_length_m);
  reader.get("size_gain", config.size_gain);
  reader.get("blacklist_radius_m", config.blacklist_radius_m);
  reader.rejectUnknownKeys();
  check(reader, config.min_length_m >= 0.0, "min_length_m", "must not be negative");
  check(reader, config.size_gain >= 0.0, "size_gain", "must not be negative");
  check(reader, config.blacklist_radius_m >= 0.0, "blacklist_radius_m", "must not be negative");
}

void loadPathFollowerConfig(ConfigReader& reader, PathFollowerConfig& config) {
  reader.get("lookahead_m", config.lookahead_m);
  reader.get("max_linear_mps", config.max_linear_mps);
  reader.get("min_linear_mps", config.min_linear_mps);
  reader.get("max_angular_radps", config.max_angular_radps);
  reader.get("max_lateral_accel_mps2", config.max_lateral_accel_mps2);
  reader.get("slow_down_distance_m", config.slow_down_distance_m);
  reader.get("rotate_in_place_rad", config.rotate_in_place_rad);
  reader.get("heading_gain", config.heading_gain);
  reader.get("goal_tolerance_m", config.goal_tolerance_m);
  reader.get("yaw_tolerance_rad", config.yaw_tolerance_rad);
  reader.get("blocked_check_m", config.blocked_check_m);
  reader.rejectUnknownKeys();
  check(reader, config.lookahead_m > 0.0, "lookahead_m", "must be positive");
  check(reader, config.max_linear_mps > 0.0, "max_linear_mps", "must be positive");
  check(reader, config.min_linear_mps >= 0.0 && config.min_linear_mps <= config.max_linear_mps,
        "min_linear_mps", "must lie in [0, max_linear_mps]");
  check(reader, config.max_angular_radps > 0.0, "max_angular_radps", "must be positive");
  check(reader, config.max_lateral_accel_mps2 > 0.0, "max_lateral_accel_mps2", "must be positive");
  check(reader, config.slow_down_distance_m >= 0.0, "slow_down_distance_m", "must not be negative");
  check(reader, config.rotate_in_place_rad > 0.0 && config.rotate_in_place_rad <= M_PI,
        "rotate_in_place_rad", "must lie in (0, pi]");
  check(reader, config.heading_gain > 0.0, "heading_gain", "must be positive");
  check(reader, config.goal_tolerance_m > 0.0, "goal_tolerance_m", "must be positive");
  check(reader, config.yaw_tolerance_rad > 0.0, "yaw_tolerance_rad", "must be positive");
  check(reader, config.blocked_check_m >= 0.0, "blocked_check_m", "must not be negative");
}

}  // namespace

void loadNavigationConfig(ConfigReader& reader, NavigationConfig& config) {
  reader.get("replan_period_s", config.replan_period_s);
  reader.get("progress_timeout_s", config.progress_timeout_s);
  reader.get("progress_distance_m", config.progress_distance_m);
  reader.getSection("cost_map", config.cost_map, loadCostMapConfig);
  reader.getSection("planner", config.planner, loadPlannerConfig);
  reader.getSection("frontiers", config.frontiers, loadFrontierConfig);
  reader.getSection("path_follower", config.follower, loadPathFollowerConfig);
  reader.rejectUnknownKeys();
  check(reader, config.replan_period_s > 0.0, "replan_period_s", "must be positive");
  check(reader, config.progress_timeout_s > 0.0, "progress_timeout_s", "must be positive");
  check(reader, config.progress_distance_m >= 0.0, "progress_distance_m", "must not be negative");
}

}  // namespace mlm::follower
