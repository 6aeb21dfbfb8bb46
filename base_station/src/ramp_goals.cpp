#include "multilevel_mapping/base_station/ramp_goals.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace mlm::base_station {

RampGoalAssigner::RampGoalAssigner(std::vector<std::string> followers, RampGoalConfig config)
    : followers_(std::move(followers)), config_(config) {
  if (!(config_.same_ramp_radius_m > 0.0) || !std::isfinite(config_.same_ramp_radius_m)) {
    throw InputError("ramp goals: same_ramp_radius_m must be positive and finite, not " +
                     std::to_string(config_.same_ramp_radius_m));
  }
}

int RampGoalAssigner::goalsSent(const std::string& follower) const {
  return static_cast<int>(std::count_if(ramps_.begin(), ramps_.end(),
                                        [&](const Ramp& ramp) { return ramp.follower == follower; }));
}

RampGoalAssigner::Decision RampGoalAssigner::assign(
    const std::string& leader, const Pose3& T_map_entrance,
    const std::function<bool(const std::string&)>& placed) {
  Decision decision;
  const double radius_sq = config_.same_ramp_radius_m * config_.same_ramp_radius_m;
  for (std::size_t i = 0; i < ramps_.size(); ++i) {
    const Vector3 offset = ramps_[i].T_map_entrance.translation() - T_map_entrance.translation();
    if (offset.squaredNorm() <= radius_sq) {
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
