// Which follower drives to which ramp. Each leader reports the entrance of every new ramp it
// confirms, heading onto it; with several leaders, two of them may confirm the same ramp, and
// one leader may report both ends of a ramp it saw from its top and from its foot. The
// assigner takes the entrances in the merged map frame, sends each ramp to exactly one follower
// (the one sent the fewest so far, among those whose map is placed) and recognises a ramp it
// has already sent by either end, so that no two followers are sent to the same ramp.
#pragma once

#include "multilevel_mapping/base_station/level_layout.hpp"
#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mlm::base_station {

/// When two entrances are one ramp: both nearest to one ramp of the known layout (within
/// same_ramp_radius_m / 2 of its rectangle, see setKnownRamps), within same_ramp_radius_m of
/// each other (one end seen twice), or its two ends: heading onto the ramp from opposite sides (within 45 deg), each
/// ahead of the other at most max_ramp_length_m along the heading and same_ramp_radius_m
/// across it, at least min_ramp_slope_deg apart in height over that run.
struct RampGoalConfig {
  /// Two entrances this close (3D, in the merged map) are one ramp [m]. Ramps narrower apart
  /// than this count as one; the entrance of a ramp seen by two leaders differs by their
  /// placement errors plus the detector's (about 0.3 m).
  double same_ramp_radius_m = 2.0;
  double max_ramp_length_m = 20.0;  ///< the longest ramp whose two ends are recognised [m]
  double min_ramp_slope_deg = 3.0;  ///< ends of one ramp differ in height by this slope at least
};

class RampGoalAssigner {
 public:
  struct Ramp {
    Pose3 T_map_entrance;  ///< the first report of it, in the merged map
    std::string leader;    ///< who reported it first
    std::string follower;  ///< who was sent there
  };

  struct Decision {
    enum class Kind {
      kSend,      ///< send it to `follower`
      kSameRamp,  ///< already sent: ramps()[ramp] is the same ramp; send nothing
      kWait,      ///< no follower's map is placed yet: ask again later
    };
    Kind kind = Kind::kWait;
    std::string follower;  ///< kSend: the follower
    std::size_t ramp = 0;  ///< kSend, kSameRamp: index into ramps()
  };

  /// `followers` in order of preference on a tie. Throws InputError on a bad config.
  RampGoalAssigner(std::vector<std::string> followers, RampGoalConfig config = {});

  /// Decides about one leader's entrance (in the merged map). `placed(follower)` says whether
  /// that follower's map is placed in the merged map (a goal can be moved into its frame).
  /// A kSend is recorded: the same entrance asked again is kSameRamp.
  Decision assign(const std::string& leader, const Pose3& T_map_entrance,
                  const std::function<bool(const std::string&)>& placed);

  /// The ramps of the level layout in `map` (a leader's 2.5D map's, or a world file's), replacing
  /// those given before: an entrance seen so badly that neither its place nor its heading tells
  /// (a ramp fused from the side) is still recognised by the rectangle it lies at.
  void setKnownRamps(std::vector<base_station::Ramp> ramps) { known_ramps_ = std::move(ramps); }

  const std::vector<Ramp>& ramps() const { return ramps_; }
  /// Whether two entrances are one ramp (see RampGoalConfig).
  bool sameRamp(const Pose3& a, const Pose3& b) const;
  const std::vector<std::string>& followers() const { return followers_; }
  /// A follower that joined the team (discovered). Those added come after the ones given to the
  /// constructor, in name order, so that who wins a tie does not depend on who announced
  /// itself first. Adding a follower again changes nothing.
  void addFollower(const std::string& follower);
  /// Goals sent to `follower` so far (0 for a robot that is not a follower).
  int goalsSent(const std::string& follower) const;

  /// The ramps sent so far, for a checkpoint. load() is all or nothing: on bad bytes it throws
  /// InputError and changes nothing; a ramp sent to a robot that is not a follower is an error.
  void save(bytes::Writer& out) const;
  void load(bytes::Reader& in);

 private:
  std::vector<std::string> followers_;
  std::size_t given_followers_ = 0;  // the constructor's, first in followers_
  RampGoalConfig config_;
  std::vector<Ramp> ramps_;
  std::vector<base_station::Ramp> known_ramps_;
  /// The known ramp nearest the entrance, within same_ramp_radius_m / 2 of its rectangle.
  std::optional<std::size_t> knownRampAt(const Pose3& T_map_entrance) const;
};

}  // namespace mlm::base_station
