#include "multilevel_mapping/base_station/ramp_goals.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace mlm::base_station {
namespace {
// Two ends of one ramp head onto it from opposite sides within this. A ramp seen obliquely
// (eight_robots' leader_2 beside ground_to_b) is fused with its heading tens of degrees off.
constexpr double kOppositeHeadingsRad = 45.0 * M_PI / 180.0;
}  // namespace

RampGoalAssigner::RampGoalAssigner(std::vector<std::string> followers, RampGoalConfig config)
    : followers_(std::move(followers)), given_followers_(followers_.size()), config_(config) {
  const auto positive = [](const char* key, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(std::string("ramp goals: ") + key + " must be positive and finite, not " +
                       std::to_string(value));
    }
  };
  positive("same_ramp_radius_m", config_.same_ramp_radius_m);
  positive("max_ramp_length_m", config_.max_ramp_length_m);
  positive("min_ramp_slope_deg", config_.min_ramp_slope_deg);
  if (config_.min_ramp_slope_deg >= 90.0) {
    throw InputError("ramp goals: min_ramp_slope_deg must be below 90, not " +
                     std::to_string(config_.min_ramp_slope_deg));
  }
}

void RampGoalAssigner::addFollower(const std::string& follower) {
  if (std::find(followers_.begin(), followers_.end(), follower) != followers_.end()) return;
  const auto added = followers_.begin() + static_cast<std::ptrdiff_t>(given_followers_);
  followers_.insert(std::upper_bound(added, followers_.end(), follower), follower);
}

std::optional<std::size_t> RampGoalAssigner::knownRampAt(const Pose3& T_map_entrance) const {
  const Vector2 at = T_map_entrance.translation().head<2>();
  std::optional<std::size_t> nearest;
  double nearest_m = 0.5 * config_.same_ramp_radius_m;
  for (std::size_t i = 0; i < known_ramps_.size(); ++i) {
    const base_station::Ramp& ramp = known_ramps_[i];
    const RampCoordinates c = rampCoordinates(ramp, at);
    const double beyond_m = std::max({0.0, -c.along_m, c.along_m - ramp.length_m()});
    const double beside_m = std::max(0.0, std::abs(c.across_m) - 0.5 * ramp.width_m);
    const double distance_m = std::hypot(beyond_m, beside_m);
    if (distance_m <= nearest_m) {
      nearest = i;
      nearest_m = distance_m;
    }
  }
  return nearest;
}

bool RampGoalAssigner::sameRamp(const Pose3& a, const Pose3& b) const {
  if (const auto known_a = knownRampAt(a); known_a && known_a == knownRampAt(b)) return true;
  const Vector3 offset = b.translation() - a.translation();
  if (offset.norm() <= config_.same_ramp_radius_m) return true;
  // The two ends of one ramp: b lies ahead of a along a's heading, both head onto the ramp.
  const Vector2 heading_a = a.linear().col(0).head<2>().normalized();
  const Vector2 heading_b = b.linear().col(0).head<2>().normalized();
  if (heading_a.dot(heading_b) > -std::cos(kOppositeHeadingsRad)) return false;
  const double along_m = offset.head<2>().dot(heading_a);
  const double across_m = std::abs(heading_a.x() * offset.y() - heading_a.y() * offset.x());
  if (!(along_m > 0.0) || along_m > config_.max_ramp_length_m) return false;
  if (across_m > config_.same_ramp_radius_m) return false;
  return std::abs(offset.z()) >= along_m * std::tan(config_.min_ramp_slope_deg * M_PI / 180.0);
}

int RampGoalAssigner::goalsSent(const std::string& follower) const {
  return static_cast<int>(std::count_if(ramps_.begin(), ramps_.end(),
                                        [&](const Ramp& ramp) { return ramp.follower == follower; }));
}

RampGoalAssigner::Decision RampGoalAssigner::assign(
    const std::string& leader, const Pose3& T_map_entrance,
    const std::function<bool(const std::string&)>& placed) {
  Decision decision;
  for (std::size_t i = 0; i < ramps_.size(); ++i) {
    if (sameRamp(ramps_[i].T_map_entrance, T_map_entrance)) {
      decision.kind = Decision::Kind::kSameRamp;
      decision.ramp = i;
      return decision;
    }
  }
  const std::string* chosen = nullptr;
  int chosen_sent = 0;
  for (const std::string& follower : followers_) {
    if (!placed(follower)) continue;
    const int sent = goalsSent(follower);
    if (chosen == nullptr || sent < chosen_sent) {
      chosen = &follower;
      chosen_sent = sent;
    }
  }
  if (chosen == nullptr) return decision;  // kWait
  ramps_.push_back({T_map_entrance, leader, *chosen});
  decision.kind = Decision::Kind::kSend;
  decision.follower = *chosen;
  decision.ramp = ramps_.size() - 1;
  return decision;
}

namespace {
constexpr char kMagic[4] = {'M', 'L', 'R', 'G'};
constexpr std::uint32_t kFormat = 1;
}  // namespace

void RampGoalAssigner::save(bytes::Writer& out) const {
  out.header(kMagic, kFormat);
  out.u64(ramps_.size());
  for (const Ramp& ramp : ramps_) {
    bytes::writePose(out, ramp.T_map_entrance);
    out.str(ramp.leader);
    out.str(ramp.follower);
  }
}

void RampGoalAssigner::load(bytes::Reader& in) {
  in.expectHeader(kMagic, kFormat, "ramp goals");
  std::vector<Ramp> ramps(bytes::readCount(in, 12 * 8 + 2 * 4, "ramps"));
  for (Ramp& ramp : ramps) {
    ramp.T_map_entrance = bytes::readPose<Pose3>(in, "a ramp entrance");
    ramp.leader = in.str(256);
    ramp.follower = in.str(256);
    if (std::find(followers_.begin(), followers_.end(), ramp.follower) == followers_.end()) {
      in.fail("a ramp was sent to " + ramp.follower + ", who is not a follower");
    }
  }
  ramps_ = std::move(ramps);
}

}  // namespace mlm::base_station
