#include "multilevel_mapping/leader/node_config.hpp"

namespace mlm::leader {
namespace {

void loadRampDetectorConfig(ConfigReader& reader, RampDetectorConfig& config) {
  reader.get("model", config.model_path);
  reader.get("score_threshold", config.score_threshold);
  reader.get("nms_iou", config.nms_iou);
  reader.get("max_detections", config.max_detections);
  reader.get("mirror_test", config.mirror_test);
  reader.rejectUnknownKeys();
}

}  // namespace

void loadLeaderNodeConfig(ConfigReader& reader, const std::string& default_robot_id,
                          LeaderNodeConfig& config) {
  config.robot_id = default_robot_id;
  reader.get("robot_id", config.robot_id);
  if (config.robot_id.empty()) reader.fail("robot_id", "must not be empty");
  config.map_frame = config.robot_id + "/map";
  config.odom_frame = config.robot_id + "/odom";
  config.base_frame = config.robot_id + "/base_link";
  reader.get("map_frame", config.map_frame);
  reader.get("odom_frame", config.odom_frame);
  reader.get("base_frame", config.base_frame);
  reader.get("publish_period_s", config.publish_period_s);
  reader.get("ramps_period_s", config.ramps_period_s);
  reader.get("export_dir", config.export_dir);
  reader.get("max_cloud_points", config.max_cloud_points);
  reader.getSection("mapper", config.mapper, loadLeaderMapperConfig);
  reader.getSection("ramp_detector", config.ramp_detector, loadRampDetectorConfig);
  reader.getSection("link", config.link, link::loadLinkSenderConfig);
  reader.getSection("checkpoint", config.checkpoint, checkpoint::loadCheckpointConfig);
  reader.get("ramp_match_m", config.ramp_match_m);
  reader.get("ramp_confirmations", config.ramp_confirmations);
  reader.rejectUnknownKeys();
  if (!(config.publish_period_s > 0.0)) reader.fail("publish_period_s", "must be positive");
  if (!(config.ramps_period_s > 0.0)) reader.fail("ramps_period_s", "must be positive");
  if (!(config.ramp_match_m > 0.0)) reader.fail("ramp_match_m", "must be positive");
  if (config.ramp_confirmations < 1) reader.fail("ramp_confirmations", "must be at least 1");
  if (config.max_cloud_points < 1) reader.fail("max_cloud_points", "must be at least 1");
  config.mapper.preprocess.max_points = config.max_cloud_points;
}

}  // namespace mlm::leader
