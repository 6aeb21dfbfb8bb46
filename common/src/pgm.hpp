// Reading 8-bit PGM images (P5 binary and P2 ASCII) for the map_server loader. Internal to
// mlm_common.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mlm::detail {

/// A PGM image as map_server reads it.
struct PgmImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, row 0 at the top, rescaled to 0..255
};

/// Reads a P5 or P2 file with maxval <= 255 (rescaled to 0..255; comments allowed). Throws
/// InputError naming `path` on anything else: another format (PNG is named as such), a
/// truncated file, a size of 0 or above 100000 pixels a side.
PgmImage readPgm(const std::string& path);

}  // namespace mlm::detail
