#include "multilevel_mapping/common/link_config.hpp"

#include <cmath>

namespace mlm::link {

void loadLinkSenderConfig(ConfigReader& reader, LinkSenderConfig& config) {
  reader.get("enabled", config.enabled);
  reader.get("queue_dir", config.queue_dir);
  reader.get("resend_after_s", config.resend_after_s);
  reader.get("max_resend_after_s", config.max_resend_after_s);
  reader.get("max_queue_mb", config.max_queue_mb);
  reader.get("snapshot_above_kb", config.snapshot_above_kb);
  reader.get("wait_for_downlink", config.wait_for_downlink);
  reader.get("downlink_wait_s", config.downlink_wait_s);
  reader.rejectUnknownKeys();
  if (!(config.resend_after_s > 0.0) || !std::isfinite(config.resend_after_s)) {
    reader.fail("resend_after_s", "must be a positive number of seconds");
  }
  if (!(config.max_resend_after_s >= config.resend_after_s) || !std::isfinite(config.max_resend_after_s)) {
    reader.fail("max_resend_after_s", "must be a number of seconds >= resend_after_s");
  }
  if (config.max_queue_mb < 1 || config.max_queue_mb > 65536) {
    reader.fail("max_queue_mb", "must be in [1, 65536]");
  }
  if (config.snapshot_above_kb < 1) reader.fail("snapshot_above_kb", "must be at least 1");
  if (!(config.downlink_wait_s > 0.0) || !std::isfinite(config.downlink_wait_s)) {
    reader.fail("downlink_wait_s", "must be a positive number of seconds");
  }
}

}  // namespace mlm::link
