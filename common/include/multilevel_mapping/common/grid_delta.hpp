// Grid updates as compressed increments for the robot -> base station link: a robot sends the
// cells of a level that changed since the grid the base station already holds, instead of the
// whole grid every time. ROS-free; zlib stays out of this header.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mlm::link {

/// A level's grid as it travels on the link: map_server cell values (-1 unknown, 0..100,
/// those of nav_msgs/OccupancyGrid), row-major from row 0, and the grid's place.
struct GridImage {
  LevelId level = 0;
  double level_height_m = 0.0;  ///< nominal floor height [m]
  double resolution_m = 0.05;   ///< [m] per cell
  int width = 0;                ///< columns
  int height = 0;               ///< rows
  Pose2 origin = Pose2::Identity();  ///< T_frame_grid, yaw included (map_server's origin)
  std::vector<std::int8_t> cells;    ///< width * height values

  /// Same level, place and cells, bit for bit.
  bool operator==(const GridImage& other) const;
  bool operator!=(const GridImage& other) const { return !(*this == other); }
};

/// Encodes `current` for a receiver that holds `base` (nullptr: it holds nothing of this
/// level). When `current` has the resolution and yaw of `base` and its origin lies a whole
/// number of cells away (a grid that grew), `base` is placed in `current`'s cells and only the
/// cells that differ are coded, as runs; otherwise every known cell is. The result is
/// zlib-compressed with a checksum. `used_base`, when given, says whether it was coded against
/// `base` (and so needs it to decode). Throws std::invalid_argument when `current.cells` does
/// not hold width * height values.
std::vector<std::uint8_t> encodeGrid(const GridImage* base, const GridImage& current,
                                     bool* used_base = nullptr);

/// Whether `packet` needs a base grid to decode (it was encoded against one).
/// Throws InputError "<where>: ..." on a packet that is not an encoded grid.
bool gridPacketNeedsBase(const std::vector<std::uint8_t>& packet, const std::string& where);

/// Decodes a packet of `encodeGrid`. `base` must be the grid it was encoded against (nullptr
/// for a packet that needs none). Throws InputError "<where>: <problem>" on a corrupt or
/// truncated packet, one that needs a base and got none, or a base of another size.
GridImage decodeGrid(const GridImage* base, const std::vector<std::uint8_t>& packet,
                     const std::string& where);

}  // namespace mlm::link
