// Fuzz target: recorded laser logs as mlm_replay_log reads them. An input starting with '{' is a
// xiaofeng419 JSON log (readJsonLaserLog), any other a CARMEN log, gzipped or not
// (readCarmenLog).
#include "fuzz_support.hpp"

#include "multilevel_mapping/common/laser_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool json = size > 0 && data[0] == '{';
  const std::string path = mlm::fuzz::writeFile(json ? "log.json" : "log.clf", data, size);
  mlm::fuzz::expectOnlyInputError("fuzz_laser_log", [&] {
    if (json) {
      mlm::readJsonLaserLog(path);
    } else {
      mlm::readCarmenLog(path);
    }
  });
  return 0;
}
