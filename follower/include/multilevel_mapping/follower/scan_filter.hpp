// Removes spurious returns from a 2D scan before scan matching: isolated returns, mixed pixels
// at depth discontinuities and small scattered clusters, found on the Delaunay triangulation of
// the scan points; optionally evens out the point density (drops points whose Voronoi cell is
// narrower than a target spacing). ROS-free; CGAL stays in the .cpp.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <cstdint>
#include <vector>

namespace mlm::follower {

/// Thresholds of `filterScan`. Lengths that must scale with range are factors of the expected
/// spacing of a beam, max(r * |angle_increment|, min_spacing_m): the distance between the
/// returns of two adjacent beams on a surface that faces the sensor at range r. The defaults
/// suit a 0.5 deg scanner with 1 cm range noise (config/sim.yaml).
struct ScanFilterConfig {
  double min_spacing_m = 0.01;         ///< floor of the expected spacing [m], > 0
  double link_spacing_factor = 3.0;    ///< a Delaunay edge links two points when it is shorter
                                       ///< than this times their larger expected spacing plus
                                       ///< link_noise_m (and max_link_beams holds), > 0
  double link_noise_m = 0.05;          ///< range noise allowance of links and mixed pixels
                                       ///< [m], >= 0
  int max_link_beams = 2;              ///< only points at most this many beams apart link, >= 1
  int min_cluster_points = 8;          ///< linked groups of this many points are surfaces, >= 1
  double min_object_size_m = 0.3;      ///< smaller groups are when smooth and holding as many
                                       ///< points as an object this wide gives at their range,
                                       ///< and at least 3 [m], >= 0
  double line_tolerance_m = 0.05;      ///< a point lies on the line through two others when
                                       ///< the line meets its beam within this of its range
                                       ///< [m], >= 0
  int line_run_beams = 4;              ///< points on one line along this many adjacent beams
                                       ///< are kept whatever their group, in [3, 16]
  double mixed_pixel_jump_factor = 4.0;  ///< a point whose range lies between its two beam
                                         ///< neighbours' and more than this times its expected
                                         ///< spacing plus link_noise_m from both is a mixed
                                         ///< pixel, > 0
  double thin_spacing_m = 0.0;         ///< keep points about this far apart where returns are
                                       ///< denser [m], >= 0; 0: no thinning
};

/// Reads the keys of ScanFilterConfig (all optional). Throws InputError on an unknown key or a
/// value outside the range given in its doc.
void loadScanFilterConfig(ConfigReader& reader, ScanFilterConfig& config);

/// What the filter did with one scan. Every beam is counted under exactly one of `kept`,
/// `invalid`, `isolated`, `cluster`, `mixed_pixel` and `thinned`.
struct ScanFilterResult {
  std::vector<std::uint8_t> keep;  ///< one per beam of the scan, 1 = kept
  std::size_t kept = 0;            ///< beams kept
  std::size_t invalid = 0;         ///< not a finite range in [range_min_m, range_max_m]
  std::size_t isolated = 0;        ///< removed: linked to no other point
  std::size_t cluster = 0;         ///< removed: in a linked group that is not a surface
  std::size_t mixed_pixel = 0;     ///< removed: a mixed pixel
  std::size_t thinned = 0;         ///< removed: closer than thin_spacing_m to a kept point
};

/// Filters one scan. Beams that are not finite hits within [range_min_m, range_max_m] are never
/// kept. A point is kept when it lies on a straight run of line_run_beams adjacent beams (so
/// walls seen at a grazing angle, whose returns lie far apart, stay), or else when it is not a
/// mixed pixel and its linked group is a surface (see ScanFilterConfig). A scan that covers a
/// full turn treats its first and last beams as neighbours. Any number of beams works,
/// including none. Values outside the ranges that loadScanFilterConfig checks give unspecified
/// (but memory-safe) results.
ScanFilterResult filterScan(const Scan& scan, const ScanFilterConfig& config);

}  // namespace mlm::follower
