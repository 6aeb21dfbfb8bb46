// Fuzz target: what arrives over the robot -> base station link: a store-and-forward packet
// (mlm::link::parsePacket) and a grid increment (mlm::link::decodeGrid), on its own and against
// a held 16 x 8 grid. Bytes from a radio must only ever be an InputError, never a crash or a
// wrong grid size.
#include "fuzz_support.hpp"

#include "multilevel_mapping/common/grid_delta.hpp"
#include "multilevel_mapping/common/store_forward.hpp"

#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> bytes(data, data + size);
  static const mlm::link::GridImage base = [] {
    mlm::link::GridImage grid;
    grid.width = 16;
    grid.height = 8;
    grid.cells.assign(16 * 8, -1);
    for (std::size_t i = 0; i < grid.cells.size(); i += 3) grid.cells[i] = static_cast<std::int8_t>(i % 101);
    return grid;
  }();
  mlm::fuzz::expectOnlyInputError("fuzz_link", [&] { mlm::link::parsePacket(bytes, "packet"); });
  for (const mlm::link::GridImage* held : {static_cast<const mlm::link::GridImage*>(nullptr), &base}) {
    mlm::fuzz::expectOnlyInputError("fuzz_link", [&] {
      const mlm::link::GridImage grid = mlm::link::decodeGrid(held, bytes, "grid");
      if (grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height) std::abort();
    });
  }
  return 0;
}
