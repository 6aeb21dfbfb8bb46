// The navigator's state for the follower's checkpoints. Each loadState reads everything into
// locals first and assigns only at the end, so that bad bytes throw InputError and change
// nothing.
#include "multilevel_mapping/follower/navigator.hpp"
#include "multilevel_mapping/follower/path_follower.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

namespace mlm::follower {
namespace {

constexpr char kNavigatorMagic[4] = {'M', 'L', 'N', 'V'};
constexpr std::uint32_t kNavigatorFormat = 1;

void writePoint(bytes::Writer& out, const Vector2& point) {
  out.f64(point.x());
  out.f64(point.y());
}

Vector2 readPoint(bytes::Reader& in, const std::string& what) {
  const double x = bytes::readFinite(in, what);
  return Vector2(x, bytes::readFinite(in, what));
}

void writeOptionalDouble(bytes::Writer& out, const std::optional<double>& value) {
  out.u8(value.has_value());
  out.f64(value.value_or(0.0));
}

std::optional<double> readOptionalDouble(bytes::Reader& in, const std::string& what) {
  const bool has = bytes::readFlag(in, "has " + what);
  const double value = has ? bytes::readFinite(in, what) : in.f64();
  return has ? std::optional<double>(value) : std::nullopt;
}

template <typename Enum>
Enum readEnum(bytes::Reader& in, Enum last, const std::string& what) {
  const std::uint8_t value = in.u8();
  if (value > static_cast<std::uint8_t>(last)) in.fail(what + " " + std::to_string(value) + " is none");
  return static_cast<Enum>(value);
}

}  // namespace

void PathFollower::saveState(bytes::Writer& out) const {
  out.u64(path_.points_in_map.size());
  for (const Vector2& point : path_.points_in_map) writePoint(out, point);
  writeOptionalDouble(out, goal_yaw_rad_);
  out.f64(progress_m_);
  out.u8(position_reached_);
}

void PathFollower::loadState(bytes::Reader& in) {
  Path path;
  path.points_in_map.resize(bytes::readCount(in, 16, "path points"));
  if (path.points_in_map.size() == 1) in.fail("a path of one point");
  for (Vector2& point : path.points_in_map) point = readPoint(in, "a path point");
  const std::optional<double> goal_yaw_rad = readOptionalDouble(in, "a goal yaw");
  const double progress_m = bytes::readFinite(in, "the progress along the path");
  const bool position_reached = bytes::readFlag(in, "position reached");
  if (path.points_in_map.empty()) {
    clear();
    return;
  }
  setPath(std::move(path), goal_yaw_rad);
  progress_m_ = progress_m;
  position_reached_ = position_reached;
}

void Navigator::saveState(bytes::Writer& out) const {
  out.header(kNavigatorMagic, kNavigatorFormat);
  out.u8(goal_.has_value());
  if (goal_) {
    bytes::writePose(out, goal_->T_map_goal);
    out.f64(goal_->drive_through_m);
  }
  out.u8(static_cast<std::uint8_t>(state_));
  out.u8(static_cast<std::uint8_t>(plan_status_));
  out.u8(target_in_map_.has_value());
  writePoint(out, target_in_map_.value_or(Vector2::Zero()));
  out.u64(blacklist_in_map_.size());
  for (const Vector2& point : blacklist_in_map_) writePoint(out, point);
  out.u8(replan_now_);
  writeOptionalDouble(out, last_plan_s_);
  writeOptionalDouble(out, progress_stamp_s_);
  writePoint(out, progress_anchor_in_map_);
  follower_.saveState(out);
}

void Navigator::loadState(bytes::Reader& in) {
  in.expectHeader(kNavigatorMagic, kNavigatorFormat, "navigator state");
  std::optional<Goal> goal;
  if (bytes::readFlag(in, "has a goal")) {
    const Pose2 T_map_goal = bytes::readPose<Pose2>(in, "the goal");
    goal = Goal{T_map_goal, bytes::readFinite(in, "the drive-through length")};
  }
  const auto state = readEnum(in, NavigationState::kGoalReached, "navigation state");
  const auto plan_status = readEnum(in, PlanStatus::kUnreachable, "plan status");
  const bool has_target = bytes::readFlag(in, "has a target");
  const Vector2 target = readPoint(in, "the target");
  std::vector<Vector2> blacklist(bytes::readCount(in, 16, "blacklisted points"));
  for (Vector2& point : blacklist) point = readPoint(in, "a blacklisted point");
  const bool replan_now = bytes::readFlag(in, "replan now");
  const std::optional<double> last_plan_s = readOptionalDouble(in, "the last plan's stamp");
  const std::optional<double> progress_stamp_s = readOptionalDouble(in, "the progress stamp");
  const Vector2 progress_anchor = readPoint(in, "the progress anchor");
  PathFollower follower(config_.follower);
  follower.loadState(in);
  goal_ = goal;
  state_ = state;
  plan_status_ = plan_status;
  target_in_map_ = has_target ? std::optional<Vector2>(target) : std::nullopt;
  frontiers_.clear();
  blacklist_in_map_ = std::move(blacklist);
  replan_now_ = replan_now;
  last_plan_s_ = last_plan_s;
  progress_stamp_s_ = progress_stamp_s;
  progress_anchor_in_map_ = progress_anchor;
  follower_ = std::move(follower);
}

}  // namespace mlm::follower
