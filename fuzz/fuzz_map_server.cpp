// Fuzz target: a map_server map (mlm::readMap), YAML and PGM in one input. The bytes up to a
// line "#PGM" are the YAML, the rest the image it names as map.pgm; without that line the whole
// input is the YAML and map.pgm a valid 2x2 image.
#include "fuzz_support.hpp"

#include "multilevel_mapping/common/map_io.hpp"

#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char kSeparator[] = "\n#PGM\n";
  const std::size_t separator_size = std::strlen(kSeparator);
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find(kSeparator);
  std::string yaml = input, pgm = std::string("P5\n2 2\n255\n") + '\0' + '\xfe' + '\xcd' + '\0';
  if (split != std::string::npos) {
    yaml = input.substr(0, split);
    pgm = input.substr(split + separator_size);
  }
  mlm::fuzz::writeFile("map.pgm", pgm);
  const std::string yaml_path = mlm::fuzz::writeFile("map.yaml", yaml);
  mlm::fuzz::expectOnlyInputError("fuzz_map_server", [&] { mlm::readMap(yaml_path); });
  return 0;
}
