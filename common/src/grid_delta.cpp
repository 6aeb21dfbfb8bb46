#include "multilevel_mapping/common/grid_delta.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <zlib.h>

#include <cmath>
#include <stdexcept>

namespace mlm::link {

namespace {

// Wire layout: "MLGZ", u32 length of the body, the zlib stream of the body. The body: "MLGD",
// u8 format, u8 flags (bit 0: has a base), the grid's place, when it has a base the base's
// size, where the base's cell (0, 0) lies in this grid and the CRC-32 of the base's cells, then
// runs up to the end: varint cells skipped (unchanged), varint count, count cell values.
constexpr char kWireMagic[4] = {'M', 'L', 'G', 'Z'};
constexpr char kBodyMagic[4] = {'M', 'L', 'G', 'D'};
constexpr std::uint8_t kFormat = 1;
constexpr std::uint8_t kHasBase = 1;
constexpr std::size_t kMaxCells = std::size_t{1} << 26;  // 410 m x 410 m at 0.05 m: above any real level

std::uint32_t crcOf(const std::vector<std::int8_t>& cells) {
  return static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(cells.data()), static_cast<uInt>(cells.size())));
}

// Where base's cell (0, 0) lies in current's cells, when base fits current's lattice: same
// resolution and yaw, origins a whole number of cells apart, and base inside current.
bool baseOffset(const GridImage& base, const GridImage& current, int& col, int& row) {
  if (base.resolution_m != current.resolution_m) return false;
  if (std::abs(yawOf(base.origin) - yawOf(current.origin)) > 1e-9) return false;
  const Vector2 offset = current.origin.inverse() * base.origin.translation();
  const Vector2 cells = offset / current.resolution_m;
  const Vector2 rounded = cells.array().round();
  if ((cells - rounded).cwiseAbs().maxCoeff() > 1e-6) return false;
  col = static_cast<int>(rounded.x());
  row = static_cast<int>(rounded.y());
  return col >= 0 && row >= 0 && col + base.width <= current.width &&
         row + base.height <= current.height;
}

// The cells a receiver holding `base` starts from: base placed at (col, row), unknown elsewhere.
std::vector<std::int8_t> startingCells(const GridImage* base, int width, int height, int col,
                                       int row) {
  std::vector<std::int8_t> cells(static_cast<std::size_t>(width) * height, -1);
  if (base == nullptr) return cells;
  for (int r = 0; r < base->height; ++r) {
    const auto* src = base->cells.data() + static_cast<std::size_t>(r) * base->width;
    std::copy(src, src + base->width,
              cells.begin() + static_cast<std::size_t>(r + row) * width + col);
  }
  return cells;
}

void writeVarint(bytes::Writer& out, std::uint64_t value) {
  while (value >= 0x80) {
    out.u8(static_cast<std::uint8_t>(value | 0x80));
    value >>= 7;
  }
  out.u8(static_cast<std::uint8_t>(value));
}

std::uint64_t readVarint(bytes::Reader& in) {
  std::uint64_t value = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    const std::uint8_t byte = in.u8();
    value |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  in.fail("a run length is longer than 64 bits");
}

}  // namespace

bool GridImage::operator==(const GridImage& other) const {
  return level == other.level && level_height_m == other.level_height_m &&
         resolution_m == other.resolution_m && width == other.width && height == other.height &&
         origin.matrix() == other.origin.matrix() && cells == other.cells;
}

std::vector<std::uint8_t> encodeGrid(const GridImage* base, const GridImage& current,
                                     bool* used_base) {
  if (current.width < 0 || current.height < 0 ||
      current.cells.size() != static_cast<std::size_t>(current.width) * current.height) {
    throw std::invalid_argument("encodeGrid: the grid holds " +
                                std::to_string(current.cells.size()) + " cells, not " +
                                std::to_string(current.width) + " x " +
                                std::to_string(current.height));
  }
  int col = 0, row = 0;
  if (base != nullptr && !baseOffset(*base, current, col, row)) base = nullptr;
  if (used_base != nullptr) *used_base = base != nullptr;

  bytes::Writer body;
  body.raw(kBodyMagic, 4);
  body.u8(kFormat);
  body.u8(base != nullptr ? kHasBase : 0);
  body.i32(current.level);
  body.f64(current.level_height_m);
  body.f64(current.resolution_m);
  body.i32(current.width);
  body.i32(current.height);
  body.f64(current.origin.translation().x());
  body.f64(current.origin.translation().y());
  body.f64(yawOf(current.origin));
  if (base != nullptr) {
    body.i32(base->width);
    body.i32(base->height);
    body.i32(col);
    body.i32(row);
    body.u32(crcOf(base->cells));
  }
  const std::vector<std::int8_t> start =
      startingCells(base, current.width, current.height, col, row);
  const std::size_t n = current.cells.size();
  std::size_t i = 0;
  while (i < n) {
    std::size_t same = i;
    while (same < n && current.cells[same] == start[same]) ++same;
    if (same == n) break;
    std::size_t end = same;
    // A run ends at the first stretch of 8 unchanged cells: shorter stretches cost less
    // inside the run than as a new skip + count.
    std::size_t unchanged = 0;
    while (end < n && unchanged < 8) {
      unchanged = current.cells[end] == start[end] ? unchanged + 1 : 0;
      ++end;
    }
    end -= unchanged;
    writeVarint(body, same - i);
    writeVarint(body, end - same);
    body.raw(current.cells.data() + same, end - same);
    i = end;
  }

  const std::vector<std::uint8_t>& raw = body.data();
  uLongf compressed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> packet(8 + compressed_size);
  std::copy(kWireMagic, kWireMagic + 4, packet.begin());
  const auto length = static_cast<std::uint32_t>(raw.size());
  for (int b = 0; b < 4; ++b) packet[4 + b] = static_cast<std::uint8_t>(length >> (8 * b));
  if (compress2(packet.data() + 8, &compressed_size, raw.data(), static_cast<uLong>(raw.size()),
                Z_DEFAULT_COMPRESSION) != Z_OK) {
    throw std::runtime_error("encodeGrid: zlib could not compress the grid");
  }
  packet.resize(8 + compressed_size);
  return packet;
}

namespace {

std::vector<std::uint8_t> inflateBody(const std::vector<std::uint8_t>& packet,
                                      const std::string& where) {
  if (packet.size() < 8 || !std::equal(kWireMagic, kWireMagic + 4, packet.begin())) {
    throw InputError(where + ": not an encoded grid (no MLGZ header)");
  }
  std::uint32_t length = 0;
  for (int b = 0; b < 4; ++b) length |= static_cast<std::uint32_t>(packet[4 + b]) << (8 * b);
  if (length > kMaxCells + 4096) {
    throw InputError(where + ": encoded grid claims " + std::to_string(length) +
                     " bytes, more than any grid");
  }
  std::vector<std::uint8_t> body(length);
  uLongf body_size = length;
  const int status = uncompress(body.data(), &body_size, packet.data() + 8,
                                static_cast<uLong>(packet.size() - 8));
  if (status != Z_OK || body_size != length) {
    throw InputError(where + ": encoded grid is corrupt or truncated (zlib: " +
                     (status == Z_OK ? std::string("short body") : std::string(zError(status))) +
                     ")");
  }
  return body;
}

}  // namespace

bool gridPacketNeedsBase(const std::vector<std::uint8_t>& packet, const std::string& where) {
  const std::vector<std::uint8_t> body = inflateBody(packet, where);
  bytes::Reader in(body, where);
  in.expectMagic(kBodyMagic, "grid body");
  in.u8();
  return (in.u8() & kHasBase) != 0;
}

GridImage decodeGrid(const GridImage* base, const std::vector<std::uint8_t>& packet,
                     const std::string& where) {
  const std::vector<std::uint8_t> body = inflateBody(packet, where);
  bytes::Reader in(body, where);
  in.expectMagic(kBodyMagic, "grid body");
  const std::uint8_t format = in.u8();
  if (format != kFormat) in.fail("grid format " + std::to_string(format) + " is not known");
  const bool has_base = (in.u8() & kHasBase) != 0;
  GridImage grid;
  grid.level = in.i32();
  grid.level_height_m = in.f64();
  grid.resolution_m = in.f64();
  grid.width = in.i32();
  grid.height = in.i32();
  const double x = in.f64(), y = in.f64(), yaw = in.f64();
  if (!(grid.resolution_m > 0.0) || !std::isfinite(grid.resolution_m) || grid.width < 0 ||
      grid.height < 0 || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw) ||
      !std::isfinite(grid.level_height_m)) {
    in.fail("grid place is invalid (resolution, size or origin)");
  }
  if (static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height) > kMaxCells) {
    in.fail("grid of " + std::to_string(grid.width) + " x " + std::to_string(grid.height) +
            " cells is larger than any grid");
  }
  grid.origin = makePose2(x, y, yaw);
  int col = 0, row = 0;
  if (has_base) {
    const int base_width = in.i32(), base_height = in.i32();
    col = in.i32();
    row = in.i32();
    const std::uint32_t crc = in.u32();
    if (base == nullptr) in.fail("increment needs the grid it was made against, and none is held");
    if (base->width != base_width || base->height != base_height || crcOf(base->cells) != crc) {
      in.fail("increment was made against another grid (" + std::to_string(base_width) + " x " +
              std::to_string(base_height) + " cells) than the one held (" +
              std::to_string(base->width) + " x " + std::to_string(base->height) + ")");
    }
    if (col < 0 || row < 0 || col + base_width > grid.width || row + base_height > grid.height) {
      in.fail("increment places its base outside the grid");
    }
  } else {
    base = nullptr;
  }
  grid.cells = startingCells(base, grid.width, grid.height, col, row);
  std::size_t i = 0;
  while (!in.atEnd()) {
    const std::uint64_t skip = readVarint(in);
    const std::uint64_t count = readVarint(in);
    if (skip > grid.cells.size() - i || count > grid.cells.size() - i - skip) {
      in.fail("a run goes past the grid's last cell");
    }
    i += skip;
    const std::uint8_t* values = in.raw(count);
    for (std::uint64_t k = 0; k < count; ++k, ++i) {
      const auto value = static_cast<std::int8_t>(values[k]);
      if (value < -1 || value > 100) {
        in.fail("cell " + std::to_string(i) + " holds " + std::to_string(value) +
                ", not -1 or 0..100");
      }
      grid.cells[i] = value;
    }
  }
  return grid;
}

}  // namespace mlm::link
