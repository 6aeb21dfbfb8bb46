// Occupancy grids to and from map_server files: a YAML description beside a PGM image, with the
// conventions of ROS map_server / map_saver. ROS-free.
#pragma once

#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <string>

namespace mlm {

/// The keys of a map_server YAML file.
struct MapMetadata {
  std::string image;             ///< image file as written; a relative one is in the YAML's folder
  double resolution_m = 0.05;    ///< [m] per pixel
  Pose2 origin = Pose2::Identity();  ///< map frame pose of the lower-left pixel's corner: x, y, yaw
  bool negate = false;           ///< true: white is occupied and black is free
  double occupied_thresh = 0.65; ///< pixels with occupancy probability above this are occupied
  double free_thresh = 0.196;    ///< pixels with occupancy probability below this are free
  std::string mode = "trinary";  ///< "trinary", "scale" or "raw"
};

/// A grid read from disk with the metadata it was read with.
struct LoadedMap {
  OccupancyGrid grid;    ///< level 0, origin = metadata.origin
  MapMetadata metadata;  ///< the YAML's keys, defaults filled in
};

/// Writes `grid` as map_saver does in trinary mode: `<stem>.pgm` next to `yaml_path` (binary P5,
/// 8 bit, occupied 0, free 254, unknown 205, cells classified by `grid.state(cell,
/// occupied_thresh, free_thresh)`), and the YAML with the image name relative to it. PGM row 0
/// is the top of the map, i.e. the grid's highest row. Numbers are written so they read back
/// bit for bit.
/// Throws std::invalid_argument on an empty grid or thresholds outside 0 <= free < occupied <= 1,
/// and InputError naming the path when a file cannot be written.
void writeMap(const OccupancyGrid& grid, const std::string& yaml_path,
              double occupied_thresh = 0.65, double free_thresh = 0.196);

/// Reads a map_server YAML and its PGM image (P5 or P2, maxval up to 255; values below 255 are
/// rescaled to 0..255 as SDL_image does). Each pixel's occupancy probability is
/// p = negate ? value / 255 : (255 - value) / 255, and its cell gets the log-odds
///   occupied (p > occupied_thresh): LogOddsModel{}.clamp_max,
///   free (p < free_thresh):         LogOddsModel{}.clamp_min,
///   otherwise:                      0 (unknown) in "trinary" mode, logOddsFromProbability(p) in
///                                   "scale" mode.
/// In "raw" mode the (negated if asked) value is the occupancy percent: 0..100 gives
/// p = value / 100, classified as in "scale" mode; above 100 is unknown.
/// Grid row 0 is the bottom image row. The clamps keep the states that `grid.state()` reports
/// with the file's thresholds as long as free_thresh > 0.12 and occupied_thresh < 0.97 (the
/// defaults are).
/// Throws InputError naming the file and the problem: missing or unknown YAML keys, resolution
/// <= 0, thresholds outside 0 <= free < occupied <= 1, an unknown mode, a missing image, an image
/// that is not PGM, a size of 0 or above 100000 pixels, truncated or malformed pixel data.
LoadedMap readMap(const std::string& yaml_path);

}  // namespace mlm
