#include "multilevel_mapping/leader/lidar_odometry.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace mlm::leader {
namespace {

struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& other) const {
    return x == other.x && y == other.y && z == other.z;
  }
};

struct CellKeyHash {
  std::size_t operator()(const CellKey& key) const {
    return static_cast<std::size_t>(key.x * 73856093) ^ static_cast<std::size_t>(key.y * 19349669) ^
           static_cast<std::size_t>(key.z * 83492791);
  }
};

// The first point of each voxel, order kept: the scan is already evenly voxelised, so the first
// is as good as a centroid and costs one hash look-up.
Points voxelThin(const Points& points, double voxel_m) {
  if (voxel_m <= 0.0) return points;
  const double inverse = 1.0 / voxel_m;
  std::unordered_set<CellKey, CellKeyHash> taken;
  taken.reserve(points.size());
  Points thinned;
  for (const Eigen::Vector3f& point : points) {
    const CellKey key{static_cast<std::int64_t>(std::floor(point.x() * inverse)),
                      static_cast<std::int64_t>(std::floor(point.y() * inverse)),
                      static_cast<std::int64_t>(std::floor(point.z() * inverse))};
    if (taken.insert(key).second) thinned.push_back(point);
  }
  return thinned;
}

double rotationAngle(const Pose3& a, const Pose3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

}  // namespace

LidarOdometry::LidarOdometry(const LidarOdometryConfig& config)
    : config_(config), map_(config.local_map) {
  T_base_lidar_ = makePose3(Vector3(config.lidar_xyz_in_base_m[0], config.lidar_xyz_in_base_m[1],
                                    config.lidar_xyz_in_base_m[2]),
                            config.lidar_rpy_in_base_rad[0], config.lidar_rpy_in_base_rad[1],
                            config.lidar_rpy_in_base_rad[2]);
}

OdometryResult LidarOdometry::registerScan(const OdometryInput& input) {
  checkStamp(input.stamp_s);
  OdometryResult result;
  result.stamp_s = input.stamp_s;
  // The points in base_link within range, and the thinner set that is matched.
  const Points points_in_base = preprocess(input.points_in_lidar);
  const Points matched = voxelThin(points_in_base, config_.registration_voxel_m);
  // Seed: the last estimate moved by the wheel increment, tilted as the IMU says.
  result.T_odom_base_seed = predict(input);
  // Register against the local map; a failure keeps the seed and says why.
  registerToMap(points_in_base.size(), matched, input, result);
  // A keyframe, levelled towards gravity, grows the map and the pose graph, and may close a loop.
  if (result.status != OdometryStatus::kTooFewPoints && isKeyframe(result.T_odom_base)) {
    result.T_odom_base = levelled(result.T_odom_base);
    addKeyframe(input.stamp_s, points_in_base, result.T_odom_base);
    result.keyframe = true;
    result.loop_closed = closeLoop(matched, result.T_odom_base);
  }
  // Keep what the next scan's seed starts from.
  remember(input, result.T_odom_base);
  return result;
}

void LidarOdometry::checkStamp(double stamp_s) const {
  if (started_ && stamp_s < last_stamp_s_) {
    throw std::invalid_argument("LidarOdometry::registerScan: stamp " + std::to_string(stamp_s) +
                                " s is before the last scan's " + std::to_string(last_stamp_s_) +
                                " s");
  }
}

void LidarOdometry::registerToMap(std::size_t points_in_range, const Points& matched,
                                  const OdometryInput& input, OdometryResult& result) {
  result.T_odom_base = result.T_odom_base_seed;
  result.points = matched.size();
  if (points_in_range < static_cast<std::size_t>(config_.min_points)) {
    result.status = OdometryStatus::kTooFewPoints;
    return;
  }
  if (map_.empty()) {
    result.status = OdometryStatus::kFirstScan;
    return;
  }
  const IcpResult icp = alignPointToPlane(matched, T_base_lidar_.translation(), map_,
                                          result.T_odom_base_seed, priorFor(input), config_.icp);
  result.T_odom_base = icp.T_odom_base;
  result.iterations = icp.iterations;
  result.converged = icp.status == IcpStatus::kConverged;
  result.inlier_fraction = icp.inlier_fraction;
  result.rms_m = icp.rms_m;
  result.degenerate = icp.degenerate;
  if (!icp.ok()) {
    result.status = icp.status == IcpStatus::kDiverged ? OdometryStatus::kDiverged
                                                       : OdometryStatus::kTooFewMatches;
    return;
  }
  result.status = OdometryStatus::kRegistered;
  if (input.imu_tilt) {
    const Vector3 rpy = rollPitchYawOf(result.T_odom_base);
    tilt_residual_sum_ += Eigen::Vector2d(input.imu_tilt->roll_rad - rpy.x(),
                                          input.imu_tilt->pitch_rad - rpy.y());
    ++tilt_residual_count_;
  }
}

void LidarOdometry::remember(const OdometryInput& input, const Pose3& T_odom_base) {
  if (started_) {
    travel_m_ += (last_T_wheel_base_.inverse() * input.T_wheel_base).translation().norm();
  }
  started_ = true;
  last_stamp_s_ = input.stamp_s;
  last_T_wheel_base_ = input.T_wheel_base;
  last_T_odom_base_ = T_odom_base;
}

Points LidarOdometry::preprocess(const Points& points_in_lidar) const {
  const float min_sq = static_cast<float>(config_.min_range_m * config_.min_range_m);
  const float max_sq = static_cast<float>(config_.max_range_m * config_.max_range_m);
  Points in_range;
  in_range.reserve(points_in_lidar.size());
  for (const Eigen::Vector3f& point : points_in_lidar) {
    const float range_sq = point.squaredNorm();
    if (point.allFinite() && range_sq >= min_sq && range_sq <= max_sq) in_range.push_back(point);
  }
  return transformPoints(in_range, T_base_lidar_);
}

Pose3 LidarOdometry::predict(const OdometryInput& input) const {
  if (!started_) return Pose3::Identity();
  const Pose2 increment = last_T_wheel_base_.inverse() * input.T_wheel_base;
  // The wheels measure along the surface they roll on, so the planar step is taken in the
  // tilted base frame: on a ramp it climbs.
  const Vector3 step_in_base(increment.translation().x(), increment.translation().y(), 0.0);
  const Vector3 translation = last_T_odom_base_ * step_in_base;
  const Vector3 last_rpy = rollPitchYawOf(last_T_odom_base_);
  const double roll = input.imu_tilt ? input.imu_tilt->roll_rad : last_rpy.x();
  const double pitch = input.imu_tilt ? input.imu_tilt->pitch_rad : last_rpy.y();
  return makePose3(translation, roll, pitch, last_rpy.z() + yawOf(increment));
}

PriorInformation LidarOdometry::priorFor(const OdometryInput& input) const {
  const double tilt_sigma =
      input.imu_tilt ? config_.imu_tilt_sigma_rad : config_.no_imu_tilt_sigma_rad;
  PriorInformation prior;
  // Roll and pitch errors are the horizontal components of the rotation error, whatever the
  // yaw, because both have the same sigma.
  prior << 1.0 / (tilt_sigma * tilt_sigma), 1.0 / (tilt_sigma * tilt_sigma),
      1.0 / (config_.seed_yaw_sigma_rad * config_.seed_yaw_sigma_rad),
      Vector3::Constant(1.0 / (config_.seed_sigma_m * config_.seed_sigma_m));
  return prior;
}

// The ICP's roll and pitch follow the map, which holds every keyframe's tilt error; the IMU's are
// noisy (milliradians) but unbiased. Their mean difference since the last keyframe is the map's
// tilt error seen from here, so a share of it is taken out of the new keyframe, and the map
// stays level over a long corridor.
Pose3 LidarOdometry::levelled(const Pose3& T_odom_base) {
  if (tilt_residual_count_ == 0) return T_odom_base;
  const Eigen::Vector2d correction =
      config_.keyframe_gravity_gain * tilt_residual_sum_ / tilt_residual_count_;
  tilt_residual_sum_.setZero();
  tilt_residual_count_ = 0;
  const Vector3 rpy = rollPitchYawOf(T_odom_base);
  return makePose3(T_odom_base.translation(), rpy.x() + correction.x(), rpy.y() + correction.y(),
                   rpy.z());
}

bool LidarOdometry::isKeyframe(const Pose3& T_odom_base) const {
  if (map_.empty() || graph_.size() == 0) return true;
  const Pose3& last = graph_.poses().back();
  return (T_odom_base.translation() - last.translation()).norm() >= config_.keyframe_distance_m ||
         rotationAngle(last, T_odom_base) >= config_.keyframe_angle_rad;
}

void LidarOdometry::addKeyframe(double stamp_s, const Points& points_in_base,
                                const Pose3& T_odom_base) {
  const LoopClosureConfig& loops = config_.loop_closure;
  const int id = graph_.addNode(T_odom_base);
  if (id > 0) {
    PoseGraph3dEdge edge;
    edge.from = id - 1;
    edge.to = id;
    edge.T_from_to = graph_.pose(id - 1).inverse() * T_odom_base;
    edge.information = diagonalInformation(loops.odometry_sigma_m, loops.odometry_sigma_rad);
    graph_.addEdge(edge);
  }
  const Eigen::Vector3f lidar = T_base_lidar_.translation().cast<float>();
  const auto reach_sq = static_cast<float>(config_.map_max_range_m * config_.map_max_range_m);
  Points near;
  near.reserve(points_in_base.size());
  for (const Eigen::Vector3f& point : points_in_base) {
    if ((point - lidar).squaredNorm() <= reach_sq) near.push_back(point);
  }
  keyframes_.push_back({stamp_s, std::move(near), travel_m_});
  insertKeyframe(map_, id);
  map_.removeFarFrom(T_odom_base.translation());
}

}  // namespace mlm::leader
