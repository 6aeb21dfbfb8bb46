// The leader's 2D edge features F_L:A (Section 2.2 of the paper): the floor-free points of a
// height band projected to the plane, ordered in polar coordinates, split into segments where
// neighbours are too far apart (the paper's Eq. 1), and fitted with oriented line features.
// The same nearest-per-bearing contour is also given as a pseudo-scan, a planar LaserScan-like
// sweep that the follower's grid mapping and the base station's localizer take as they are.
// ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace mlm::leader {

struct EdgeFeatureConfig {
  /// Height band above the robot's floor whose points count as edges [m]. Its foot clears the
  /// floor's noise and the lowest kerbs; its top stays under door lintels and ceilings.
  double band_min_m = 0.1;
  double band_max_m = 2.0;
  double range_min_m = 0.4;   ///< horizontal range below which points are the robot itself [m]
  double range_max_m = 30.0;  ///< horizontal range beyond which points are dropped [m]
  /// Polar ordering: one bin per this bearing step; the nearest point of each bin is the edge
  /// point of that bearing (what a planar scanner would see) [rad]. 0.2 deg is the VLP-16's
  /// azimuth step at 10 Hz.
  double bin_rad = 0.2 * 3.14159265358979323846 / 180.0;
  /// D_thd of Eq. 1 is scaled with range and bearing step (see splitThresholdM): the paper's
  /// fixed 0.02 m is under the spacing of neighbouring returns beyond 6 m at 0.2 deg, so it cuts
  /// every far wall into single points. This is its lower bound [m].
  double split_min_m = 0.02;
  /// Largest angle between a beam and a surface's normal at which neighbouring returns of that
  /// surface still join one segment [rad]; beyond it the spacing grows as 1 / cos.
  double split_max_incidence_rad = 75.0 * 3.14159265358979323846 / 180.0;
  /// Added to the threshold for the range noise of both points (3 sigma of the difference of
  /// two 0.02 m range errors, rounded) [m].
  double split_noise_m = 0.09;
  /// Split-and-merge: a segment is cut at its farthest point while that point is farther than
  /// this from the chord [m].
  double line_tolerance_m = 0.05;
  int min_line_points = 4;        ///< fewer points make no line feature
  double min_line_length_m = 0.2;  ///< shorter lines are dropped [m]
  /// Bearing step of the pseudo-scan [rad]: 0.5 deg, 720 beams, as the follower's 2D LiDAR.
  double scan_increment_rad = 0.5 * 3.14159265358979323846 / 180.0;
};

/// Reads the keys of EdgeFeatureConfig; throws InputError on an unknown key or a bad value
/// (an empty band, a non-positive step, a range interval that is empty).
void loadEdgeFeatureConfig(ConfigReader& reader, EdgeFeatureConfig& config);

/// A fitted line of one segment, in the gravity frame at the LiDAR (x along the heading).
struct LineFeature {
  Eigen::Vector2f start;      ///< end of the line at the smaller bearing [m]
  Eigen::Vector2f end;        ///< end at the larger bearing [m]
  float orientation_rad = 0;  ///< direction start -> end, in (-pi, pi]
  int points = 0;             ///< edge points the line was fitted to
  float rms_m = 0;            ///< RMS distance of those points from the line [m]
  int segment = 0;            ///< index of the segment it belongs to
};

/// The features of one scan. Edge points are in bearing order, one per occupied bin; segments
/// do not wrap across the bearing -pi / pi (a wall there is two segments).
struct EdgeFeatures {
  std::vector<Eigen::Vector2f> edge_points;  ///< (x, y) in the gravity frame at the LiDAR [m]
  std::vector<int> segment_of_point;         ///< segment index of each edge point
  int segments = 0;
  std::vector<LineFeature> lines;
  /// Nearest edge per scan_increment_rad bearing over (-pi, pi], +inf where the band is empty;
  /// range_min_m / range_max_m as configured.
  follower::Scan pseudo_scan;
};

/// D_thd of Eq. 1 for two neighbours at ranges r1, r2 [m] that are dtheta [rad] apart: the
/// spacing of returns of one surface seen at the largest incidence over min(dtheta, 2 bins),
/// plus the noise term, at least split_min_m. For neighbouring 0.2 deg bins and 75 deg it is 0.13 m at
/// 3 m and 0.23 m at 10 m, where the paper's fixed 0.02 m would split every neighbour pair past 6 m.
double splitThresholdM(double r1_m, double r2_m, double dtheta_rad, const EdgeFeatureConfig& config);

/// Extracts the features of one scan. `points_in_gravity` are the scan's points rotated into
/// the gravity frame at the LiDAR (see gravityAlignment); `ground[i]` != 0 marks a point the
/// floor removal took out (empty: none); `floor_z_m` is the height of the robot's own floor in
/// that frame (minus the LiDAR's mount height on flat ground). Non-finite points are skipped.
/// Throws std::invalid_argument when `ground` is neither empty nor as long as the points.
EdgeFeatures extractEdgeFeatures(const Points& points_in_gravity,
                                 const std::vector<std::uint8_t>& ground, double floor_z_m,
                                 double stamp_s, const EdgeFeatureConfig& config);

}  // namespace mlm::leader
