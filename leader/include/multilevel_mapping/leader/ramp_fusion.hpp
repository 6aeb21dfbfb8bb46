// Fusion of a camera detection with the 3D LiDAR: the points that project into the box give the
// ramp's plane (RANSAC), slope, width, foot and top edges and the entrance pose, and a box whose
// points hold no inclined walkable plane is rejected. ROS-free, Eigen only.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mlm::leader {

/// A pinhole camera in the ROS optical frame (z forward, x right, y down), as CameraInfo's K.
struct PinholeCamera {
  int width = 0;    ///< [px]
  int height = 0;   ///< [px]
  double fx = 0.0;  ///< [px]
  double fy = 0.0;
  double cx = 0.0;  ///< [px], pixel centres at integer coordinates
  double cy = 0.0;
};

struct RampFusionConfig {
  double min_slope_deg = 3.0;        ///< flatter is floor, not ramp [deg]
  double max_slope_deg = 20.0;       ///< steeper is no walkable ramp [deg]
  double max_range_m = 12.0;         ///< points farther from the camera are not used [m]
  double inlier_distance_m = 0.04;   ///< of a point from the plane, for RANSAC [m]
  int ransac_iterations = 300;       ///< plane hypotheses
  int min_inliers = 40;              ///< fewer plane points: rejected
  /// The plane's points are binned in cells of these sizes along and across the slope, and only
  /// the largest 8-connected patch of cells is the ramp [m]. Along is coarse: a LiDAR's rings
  /// 2 deg apart graze a ramp 5 m away some 0.7 m apart.
  double patch_along_m = 1.0;
  double patch_across_m = 0.35;
  double min_length_m = 0.6;         ///< plane extent up the slope, at least [m]
  double min_width_m = 0.4;          ///< plane extent across the slope, at least [m]
  /// The foot lies where the plane meets the highest known floor (the one under the robot, or
  /// a level's) from this below the plane's lowest points to just above them, otherwise at
  /// those points; the top likewise at the lowest known floor just below to this above the
  /// highest points [m].
  double floor_snap_m = 0.3;
  std::uint64_t seed = 1;            ///< of RANSAC's draws
};

/// A box is measured with the points of the LiDAR turns this long before its image, up to the
/// turn nearest it: a moving LiDAR's rings cross a ramp in other places each turn, and one turn
/// alone often spans too little of its slope [s].
constexpr double kRampFusionWindowS = 0.35;

/// A ramp found by the camera and measured by the LiDAR, in the map frame.
struct FusedRamp {
  Vector3 normal{0, 0, 1};      ///< unit, up
  double slope_rad = 0.0;
  Vector3 foot{0, 0, 0};        ///< centre of the foot edge [m]
  Vector3 top{0, 0, 0};         ///< centre of the highest edge the LiDAR saw [m]
  double width_m = 0.0;         ///< across the slope, of the points seen [m]
  double yaw_rad = 0.0;         ///< of the uphill direction
  int inliers = 0;              ///< plane points
  int box_points = 0;           ///< points that projected into the box
  bool foot_on_floor = false;   ///< the foot lies on a known floor
  bool top_on_floor = false;    ///< the top lies on a known floor
  /// The top lies on the floor under the robot: it looks down the ramp, and enters at the top.
  /// (Otherwise the entrance is the foot, on the robot's floor or not.)
  bool entrance_at_top = false;
  /// Where a robot on the seeing robot's floor drives onto the ramp: the foot heading uphill,
  /// or (entrance_at_top) the top heading downhill.
  Pose2 entrance() const;
  /// Whether the entrance end lies on a known floor (else it is the last point the LiDAR saw).
  bool entranceOnFloor() const { return entrance_at_top ? top_on_floor : foot_on_floor; }
};

struct RampFusionResult {
  bool accepted = false;
  std::string rejection;  ///< why not, when not accepted (for logs and tests)
  FusedRamp ramp;
};

/// The floors a robot knows, in the map frame.
struct KnownFloors {
  std::optional<double> under_robot;  ///< the floor it stands on; none while on a ramp [m]
  std::vector<double> levels;         ///< the heights of its map's levels [m]
};

/// Fuses `detection` (in the pixels of `camera`) with `points_in_map`: the points in front of
/// the camera (T_map_optical) that project into the box, the plane with the most inliers among
/// those of a slope in [min_slope_deg, max_slope_deg], refined by least squares.
/// The ramp's ends are put on `floors` where they are near (an end on the floor under the robot
/// is its entrance). Rejects (with the reason) a box
/// with too few points, no inclined plane, or a plane patch shorter or narrower than the
/// config's.
RampFusionResult fuseRampDetection(const RampDetection& detection, const PinholeCamera& camera,
                                   const Pose3& T_map_optical,
                                   const std::vector<Eigen::Vector3f>& points_in_map,
                                   const KnownFloors& floors, const RampFusionConfig& config);

/// The ramps seen so far. A sighting heading within 30 deg of a ramp is that ramp when one of
/// its ends lies within `match_m` (in x-y) of the ramp's estimated centre line, or when it lies
/// on the line's extension (both ends within match_m / 2 of it, at most 3 m beyond the ramp's
/// ends: a ramp seen from its foot and from its top); else it starts a new one. When a sighting
/// makes a ramp's estimate match another ramp's, the younger is merged into the older (it keeps
/// its slot and id, with merged_into set, and takes no more sightings). A ramp is confirmed at
/// its `confirmations`-th sighting whose entrance lies on a known floor: only then is it worth
/// sending a robot to. Its estimate is the per-coordinate median of its sightings' feet (of
/// those on a known floor, when there are such) and tops (likewise), the median slope and
/// width, and the mean heading.
class RampTracker {
 public:
  struct Ramp {
    int id = 0;
    FusedRamp estimate;
    std::vector<FusedRamp> sightings;
    int entrances_on_floor = 0;  ///< sightings whose entrance lay on a known floor
    bool confirmed = false;
    int merged_into = -1;        ///< the older ramp it turned out to be, if any
  };
  struct Update {
    int id = 0;                  ///< the ramp the sighting went to
    bool confirmed_now = false;  ///< this sighting confirmed it
    Pose2 entrance;              ///< confirmed_now: the estimate's end the sighting entered by
  };

  explicit RampTracker(double match_m = 1.5, int confirmations = 3);
  Update add(const FusedRamp& sighting);
  /// Every ramp ever started, at the index of its id, merged ones included.
  const std::vector<Ramp>& ramps() const { return ramps_; }
  /// The ramps not merged into another.
  std::size_t distinctRamps() const;

  /// The ramps with every field, not match_m and confirmations, for a checkpoint
  /// (ramp_fusion_state.cpp): loaded into a tracker of the same settings, it goes on where it
  /// was. loadState throws InputError, changing nothing, on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  /// How far `sighting` lies from the ramp of `estimate` (infinity when it is not that ramp).
  double matchDistance(const FusedRamp& sighting, const FusedRamp& estimate) const;
  /// Merges the ramps that `grown` now matches; returns the one they all became.
  Ramp& mergeInto(Ramp& grown);

  double match_m_;
  int confirmations_;
  std::vector<Ramp> ramps_;
};

}  // namespace mlm::leader
