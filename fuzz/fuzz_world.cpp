// Fuzz target: a world YAML as sim_node and the tools read it (sim::parseWorld: the layout, its
// geometry checks, the robots and their routes).
#include "fuzz_support.hpp"

#include "multilevel_mapping/sim/world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  mlm::fuzz::expectOnlyInputError("fuzz_world", [&] { mlm::sim::parseWorld(yaml, "fuzz.yaml"); });
  return 0;
}
