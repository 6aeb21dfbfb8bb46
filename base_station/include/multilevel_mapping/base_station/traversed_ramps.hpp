// Ramps that robots drove: a robot whose own height estimate leaves one level's floor and
// arrives on another's, along a straight climb, has crossed a ramp there. Until a leader's 2.5D
// map holds that ramp (it may be a hundred seconds behind a follower that drives ahead), the
// localization lets particles change level only where some ramp is known, and would keep the
// robot on the floor it left. ROS-free; points are in `map`, metres.
#pragma once

#include "multilevel_mapping/base_station/level_layout.hpp"
#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mlm::base_station {

struct TraversedRampConfig {
  bool enabled = true;
  /// A robot whose height is this close to a known level's floor is on that level [m].
  double on_level_tolerance_m = 0.03;
  /// ... once it drove this far at that height: a ramp up to a higher floor passes the heights
  /// of those between (a ramp flatter than atan(2 tolerance / landing), 3.4 deg, looks flat) [m].
  double landing_m = 1.0;
  /// The ramp's width as the layout takes it: the track of one robot says nothing of the real
  /// width, so a narrow rectangle about it, which the particles of that robot lie in [m].
  double width_m = 1.0;
  double min_slope_deg = 3.0;    ///< a climb less steep is not a ramp (a bump, height noise)
  double max_slope_deg = 30.0;   ///< a climb steeper is not a ramp (a robot cannot)
  double max_length_m = 30.0;    ///< the longest drive between two levels that is one ramp [m]
  /// The climb's straight-line run over the path driven along it, at least: a ramp is straight.
  double min_straightness = 0.9;
};

/// Calls fail(key, problem) for each bad value (the first, when fail throws).
void checkTraversedRampConfig(const TraversedRampConfig& config,
                              const std::function<void(const char*, const std::string&)>& fail);

/// A level the robot may be on: its id and floor height in `map` [m].
struct LevelFloor {
  LevelId id = 0;
  double height_m = 0.0;
};

class TraversedRamps {
 public:
  /// Throws InputError on a bad config.
  explicit TraversedRamps(TraversedRampConfig config = {});

  /// One position of `robot` in `map`, in time order, and the levels known now. Returns the
  /// index into ramps() of a ramp found now: the robot arrived on another level's floor along a
  /// straight climb. A ramp already found (by any robot, either way) is not found again. A
  /// robot not yet seen on a floor, or off the floors for longer than a ramp, finds nothing.
  std::optional<std::size_t> addPosition(const std::string& robot, const Vector3& p_map,
                                         const std::vector<LevelFloor>& levels);

  /// In the order found; from_level at the foot (`start`), to_level at the top.
  const std::vector<Ramp>& ramps() const { return ramps_; }

  /// The ramps and each robot's climb so far, for a checkpoint. load() is all or nothing: on
  /// bad bytes it throws InputError and changes nothing.
  void save(bytes::Writer& out) const;
  void load(bytes::Reader& in);

 private:
  struct Track {
    std::optional<LevelFloor> level;  // the floor it was last on
    std::vector<Vector3> path;        // since it left that floor (the last point on it first)
    std::optional<LevelFloor> landing;  // the floor at whose height it drives now
    double landing_m = 0.0;             // driven at that height so far [m]
    std::optional<Vector3> last;        // its last position
  };

  std::optional<Ramp> rampOf(const LevelFloor& from, const LevelFloor& to,
                             const std::vector<Vector3>& path) const;
  bool known(const Ramp& ramp) const;

  TraversedRampConfig config_;
  std::map<std::string, Track> tracks_;
  std::vector<Ramp> ramps_;
};

/// Whether a robot's own height estimate (its pose, in `map`) disagrees with the height of its
/// localization estimate: then it has climbed onto a floor that no known ramp joins yet, and its
/// scans, weighed against the map of the floor it left, would pull the estimate to a look-alike
/// there. A robot whose own height disagrees for longer than give_up_s is taken to have no
/// height estimate of its use (a planar robot reporting z = 0) and is not checked again.
struct HeightCheckConfig {
  double max_mismatch_m = 0.3;  ///< more than this apart: a mismatch; 0: no check [m]
  double give_up_s = 60.0;      ///< [s]
};

class HeightCheck {
 public:
  explicit HeightCheck(HeightCheckConfig config = {}) : config_(config) {}
  /// True while the two heights disagree (and the check has not given up).
  bool mismatch(double stamp_s, double own_z_m, double estimate_z_m);
  bool gaveUp() const { return gave_up_; }

 private:
  HeightCheckConfig config_;
  std::optional<double> first_mismatch_s_;
  bool gave_up_ = false;
};

/// A layout's levels (outlines included) and ramps, for a checkpoint; readLayout throws
/// InputError on bad bytes.
void writeLayout(bytes::Writer& out, const LevelLayout& layout);
LevelLayout readLayout(bytes::Reader& in);

/// `base` with `extra`'s ramps added where none of `base` lies (neither's midpoint in the
/// other's rectangle), and the levels those join: a leader's mapped ramp wins over a driven
/// one of the same place.
LevelLayout withRampsAdded(LevelLayout base, const std::vector<Ramp>& extra,
                           const std::vector<LevelFloor>& levels);

}  // namespace mlm::base_station
