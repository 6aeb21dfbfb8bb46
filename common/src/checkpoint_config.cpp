#include "multilevel_mapping/common/checkpoint_config.hpp"

namespace mlm::checkpoint {

void loadCheckpointConfig(ConfigReader& reader, CheckpointConfig& config) {
  reader.get("dir", config.dir);
  reader.get("period_s", config.period_s);
  reader.get("resume", config.resume);
  reader.get("max_age_s", config.max_age_s);
  reader.rejectUnknownKeys();
  if (!(config.period_s > 0.0)) reader.fail("period_s", "must be positive");
  if (!(config.max_age_s >= 0.0)) reader.fail("max_age_s", "must not be negative");
}

}  // namespace mlm::checkpoint
