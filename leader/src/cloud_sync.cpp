#include "multilevel_mapping/leader/cloud_sync.hpp"

#include <algorithm>
#include <utility>

namespace mlm::leader {
namespace {

template <class Samples>
std::size_t firstAtOrAfter(const Samples& samples, double stamp_s) {
  const auto it = std::lower_bound(samples.begin(), samples.end(), stamp_s,
                                   [](const auto& s, double t) { return s.stamp_s < t; });
  return static_cast<std::size_t>(it - samples.begin());
}

// The pair of samples around t and the weight of the later one; nullopt when t is not covered.
template <class Samples>
std::optional<std::pair<std::size_t, double>> bracket(const Samples& samples, double stamp_s) {
  const std::size_t i = firstAtOrAfter(samples, stamp_s);
  if (i == samples.size()) return std::nullopt;
  if (samples[i].stamp_s == stamp_s) return std::make_pair(i, 0.0);
  if (i == 0) return std::nullopt;
  const double w = (stamp_s - samples[i - 1].stamp_s) / (samples[i].stamp_s - samples[i - 1].stamp_s);
  return std::make_pair(i - 1, w);
}

}  // namespace

bool CloudSynchronizer::addOdometry(double stamp_s, const Pose2& T_odom_base) {
  if (!odometry_.empty() && stamp_s <= odometry_.back().stamp_s) return false;
  odometry_.push_back({stamp_s, T_odom_base});
  return true;
}

bool CloudSynchronizer::addAttitude(double stamp_s, const follower::Attitude& attitude) {
  if (!attitude_.empty() && stamp_s <= attitude_.back().stamp_s) return false;
  attitude_.push_back({stamp_s, attitude});
  return true;
}

bool CloudSynchronizer::addCloud(Cloud cloud) {
  // Against every cloud added, not only the waiting ones: a cloud older than one already
  // handed out would find its odometry gone and vanish without a word.
  if (newest_stamp_s_ && cloud.stamp_s <= *newest_stamp_s_) return false;
  newest_stamp_s_ = cloud.stamp_s;
  clouds_.push_back(std::move(cloud));
  return true;
}

std::optional<Pose2> CloudSynchronizer::odometryAt(double stamp_s) const {
  const auto at = bracket(odometry_, stamp_s);
  if (!at) return std::nullopt;
  const Pose2& a = odometry_[at->first].T_odom_base;
  if (at->second == 0.0) return a;
  const Pose2& b = odometry_[at->first + 1].T_odom_base;
  const double w = at->second;
  const Vector2 t = (1.0 - w) * a.translation() + w * b.translation();
  return makePose2(t.x(), t.y(), yawOf(a) + w * wrapAngle(yawOf(b) - yawOf(a)));
}

std::optional<follower::Attitude> CloudSynchronizer::attitudeAt(double stamp_s) const {
  const auto at = bracket(attitude_, stamp_s);
  if (!at) return std::nullopt;
  const follower::Attitude& a = attitude_[at->first].attitude;
  if (at->second == 0.0) return a;
  const follower::Attitude& b = attitude_[at->first + 1].attitude;
  const double w = at->second;
  follower::Attitude out;
  out.roll_rad = (1.0 - w) * a.roll_rad + w * b.roll_rad;
  out.pitch_rad = (1.0 - w) * a.pitch_rad + w * b.pitch_rad;
  out.gyro_span = b.gyro_span;
  if (a.gyro_yaw_rad && b.gyro_yaw_rad && a.gyro_span == b.gyro_span) {  // no gap between
    out.gyro_yaw_rad = (1.0 - w) * *a.gyro_yaw_rad + w * *b.gyro_yaw_rad;
  }
  return out;
}

std::vector<SyncedCloud> CloudSynchronizer::popReady() {
  std::vector<SyncedCloud> ready;
  while (!clouds_.empty()) {
    const double t = clouds_.front().stamp_s;
    const std::optional<Pose2> odometry = odometryAt(t);
    if (!odometry) {
      const bool stale = !odometry_.empty() && odometry_.back().stamp_s > t + max_wait_s_;
      const bool before_all = !odometry_.empty() && odometry_.front().stamp_s > t;
      if (!stale && !before_all) break;  // its odometry may still come
      clouds_.pop_front();
      ++dropped_;
      continue;
    }
    std::optional<follower::Attitude> attitude = attitudeAt(t);
    if (!attitude && imu_expected_ && odometry_.back().stamp_s < t + imu_wait_s_ &&
        (attitude_.empty() || attitude_.back().stamp_s < t)) {
      break;  // the IMU sample of this stamp is probably on its way
    }
    if (!attitude) ++without_attitude_;
    ready.push_back({std::move(clouds_.front()), *odometry, attitude});
    clouds_.pop_front();
  }
  // Samples older than the oldest waiting cloud (but the one before it) are of no more use.
  const double oldest = clouds_.empty() ? (ready.empty() ? -1e300 : ready.back().cloud.stamp_s)
                                        : clouds_.front().stamp_s;
  while (odometry_.size() > 2 && odometry_[1].stamp_s <= oldest) odometry_.pop_front();
  while (attitude_.size() > 2 && attitude_[1].stamp_s <= oldest) attitude_.pop_front();
  return ready;
}

}  // namespace mlm::leader
