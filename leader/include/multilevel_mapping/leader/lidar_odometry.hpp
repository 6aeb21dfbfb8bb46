// The leader's 6-DoF LiDAR odometry: each scan is registered to a local map of keyframe points
// (point-to-plane ICP, Gauss-Newton with a Geman-McClure kernel), seeded with the wheel
// odometry's increment tilted by the IMU's roll and pitch; keyframes also feed a pose graph
// that closes loops when the leader comes back to an old keyframe. When a scan cannot be
// registered the result is the dead-reckoned seed with a status that says why, never an
// identity pose. ROS-free.
//
// Frames: `odom` is base_link at the first scan, which must stand level (the IMU's roll and
// pitch are taken as those of T_odom_base); `base` is base_link; `lidar` is the scanner, at
// T_base_lidar from the config; `wheel` is the wheel odometry's own planar frame.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/local_map.hpp"
#include "multilevel_mapping/leader/points.hpp"
#include "multilevel_mapping/leader/pose_graph_3d.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace mlm::leader {

/// Point-to-plane ICP settings, shared by the odometry and the loop closure.
struct IcpConfig {
  int max_iterations = 15;             ///< Gauss-Newton iterations, >= 1
  /// A map point farther than this from a scan point is no match [m], > 0. While the kernel is
  /// coarse the reach is 3 kernel scales within [fine_correspondence_m, max_correspondence_m]:
  /// a wide first reach (a loop, KITTI from the identity) costs only the first iterations.
  double max_correspondence_m = 0.4;
  double fine_correspondence_m = 0.4;  ///< [m], > 0
  double kernel_scale_m = 0.05;        ///< Geman-McClure scale on the plane distance [m], > 0
  /// Kernel scale of the first iteration, halved each iteration down to kernel_scale_m [m]:
  /// pulls in a seed a few decimetres off (a loop closure). <= kernel_scale_m: no annealing.
  double coarse_kernel_scale_m = 0.2;
  double point_sigma_m = 0.03;         ///< std-dev of one plane distance, weighs the priors [m]
  double convergence_m = 1e-4;         ///< stop when the step is below this [m] ...
  double convergence_rad = 1e-4;       ///< ... and this [rad]; both > 0
  /// A match counts as an inlier when its plane distance is below this many kernel scales.
  double inlier_kernel_scales = 2.0;
  int min_matches = 50;                ///< fewer matches: the registration fails, >= 6
  double min_inlier_fraction = 0.2;    ///< of the scan's points; below: it fails, in [0, 1]
  double max_correction_m = 0.5;       ///< farther from the seed: diverged [m], > 0
  double max_correction_rad = 0.25;    ///< likewise for the rotation [rad], > 0
  /// A direction of the translation (or rotation) block of the ICP information worth fewer
  /// than this many ideal constraints (eigenvalue * point_sigma_m^2: points whose plane faces
  /// that way, at a 1 m lever arm for rotations) is degenerate: the pose keeps the seed there.
  /// Noisy floor normals alone give a corridor's length about one constraint, and would let it
  /// slide. >= 0.
  double degeneracy_min_constraints = 10.0;
};

/// Reads the keys of IcpConfig (all optional); throws InputError on an unknown key or a value
/// outside the ranges above.
void loadIcpConfig(ConfigReader& reader, IcpConfig& config);

enum class IcpStatus : std::uint8_t {
  kConverged,       ///< the step fell below the convergence thresholds
  kMaxIterations,   ///< iterations ran out; the pose is the last iterate
  kTooFewMatches,   ///< below min_matches or min_inlier_fraction: the seed is returned
  kDiverged,        ///< the correction passed max_correction_*: the seed is returned
};

struct IcpResult {
  Pose3 T_odom_base = Pose3::Identity();  ///< the estimate; the seed when it failed
  IcpStatus status = IcpStatus::kTooFewMatches;
  int iterations = 0;
  std::size_t matches = 0;        ///< points with a map plane within reach, last iteration
  double inlier_fraction = 0.0;   ///< inliers / points given, last iteration, in [0, 1]
  double rms_m = 0.0;             ///< of the inliers' plane distances [m]
  bool degenerate = false;        ///< see IcpConfig::degeneracy_min_constraints
  /// The weakest translation (then rotation) direction, in ideal constraints (see
  /// IcpConfig::degeneracy_min_constraints), last iteration.
  double translation_constraints = 0.0;
  double rotation_constraints = 0.0;

  bool ok() const { return status == IcpStatus::kConverged || status == IcpStatus::kMaxIterations; }
};

/// Diagonal information of a prior on (rx, ry, rz [rad], x, y, z [m]) about the seed: rotation
/// errors log(R R_seed^T) and translation errors t - t_seed, both in the odom frame.
using PriorInformation = Eigen::Matrix<double, 6, 1>;

/// Registers `points_in_base`, seen from `sensor_in_base`, to `map` from `T_odom_base_seed`,
/// anchored to the seed by `prior` (zeros: no prior). Gauss-Newton on the plane distances
/// n^T (T p - q) to the nearest map planes that face the sensor, weighted by the Geman-McClure
/// kernel over point_sigma_m^2. Config values are trusted (loadIcpConfig validates them). Never
/// throws on bad geometry: an empty scan or map gives kTooFewMatches with the seed.
IcpResult alignPointToPlane(const Points& points_in_base, const Vector3& sensor_in_base,
                            const LocalMap& map, const Pose3& T_odom_base_seed,
                            const PriorInformation& prior, const IcpConfig& config);

/// When keyframes close a loop. The loop's ICP starts from the odometry's estimate, so it closes
/// drift up to about IcpConfig::max_correspondence_m (and never past max_correction_m).
struct LoopClosureConfig {
  bool enabled = true;
  double search_radius_m = 4.0;   ///< old keyframes nearer than this are candidates [m], > 0
  double min_travel_m = 15.0;     ///< path driven since the candidate, at least [m], >= 0
  double min_travel_between_loops_m = 5.0;  ///< path since the last accepted loop [m], >= 0
  int neighbour_keyframes = 3;    ///< the candidate's map: it and this many on each side, >= 0
  double min_inlier_fraction = 0.5;  ///< a loop's ICP must do at least this well, in [0, 1]
  double max_rms_m = 0.04;        ///< and its inliers' rms below this [m], > 0
  double loop_sigma_m = 0.02;     ///< loop edge: translation std-dev [m], > 0
  double loop_sigma_rad = 0.005;  ///< loop edge: rotation std-dev [rad], > 0
  double odometry_sigma_m = 0.01;     ///< odometry edge per keyframe step [m], > 0
  double odometry_sigma_rad = 0.003;  ///< odometry edge per keyframe step [rad], > 0
  /// The local map is rebuilt from the optimised keyframes when one of them moved by more
  /// than this [m], >= 0.
  double rebuild_map_m = 0.02;
};

/// Reads the keys of LoopClosureConfig (all optional); throws InputError on an unknown key or a
/// value outside the ranges above.
void loadLoopClosureConfig(ConfigReader& reader, LoopClosureConfig& config);

struct LidarOdometryConfig {
  std::array<double, 3> lidar_xyz_in_base_m{0.0, 0.0, 0.6};  ///< T_base_lidar translation [m]
  std::array<double, 3> lidar_rpy_in_base_rad{0.0, 0.0, 0.0};  ///< its roll, pitch, yaw [rad]
  double min_range_m = 0.5;    ///< nearer points (the robot itself) are dropped [m], >= 0
  double max_range_m = 80.0;   ///< farther points are dropped [m], > min_range_m
  /// The points are thinned to one per voxel of this size for the registration [m], >= 0 (0:
  /// all); the map takes them all.
  double registration_voxel_m = 0.25;
  int min_points = 100;  ///< fewer points left after the range cut: fall back to the seed, >= 1
  /// Keyframe points farther than this from the LiDAR stay out of the map [m], > 0. A tilt
  /// error of a milliradian puts the floor 2 cm off at 20 m, and the first points in a voxel
  /// keep it, so the map takes the near points and waits for the leader to come closer.
  double map_max_range_m = 20.0;
  /// Prior on the seeded pose, per axis: position [m] and yaw [rad], both > 0. Weak against a
  /// full scan; IcpConfig::degeneracy_min_constraints holds the directions a scan leaves free.
  double seed_sigma_m = 0.05;
  double seed_yaw_sigma_rad = 0.02;
  double imu_tilt_sigma_rad = 0.003;   ///< prior on roll and pitch from the IMU [rad], > 0
  /// Without an IMU reading roll and pitch are seeded from the last estimate and held by this
  /// [rad], > 0.
  double no_imu_tilt_sigma_rad = 0.05;
  /// Share of the mean IMU-minus-estimate roll and pitch since the last keyframe taken out of
  /// a new keyframe's tilt, in [0, 1]: keeps the map level where the scans alone let it tilt.
  double keyframe_gravity_gain = 0.5;
  double keyframe_distance_m = 1.0;   ///< a new keyframe after this much motion [m], > 0
  double keyframe_angle_rad = 0.26;   ///< ... or this much rotation [rad], > 0
  IcpConfig icp;
  LocalMapConfig local_map;
  LoopClosureConfig loop_closure;
  PoseGraph3dConfig pose_graph;
};

/// Reads the keys above and the sections icp, local_map, loop_closure, pose_graph (all
/// optional). Throws InputError on an unknown key or a value outside its range.
void loadLidarOdometryConfig(ConfigReader& reader, LidarOdometryConfig& config);

/// Roll and pitch of the base in a gravity-aligned frame, from the IMU [rad].
struct ImuTilt {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

/// Roll and pitch (as rollPitchYawOf) of an IMU orientation world <- base.
ImuTilt tiltOf(const Quaternion& q_world_base);

/// One scan and what the other sensors said at its stamp.
struct OdometryInput {
  double stamp_s = 0.0;      ///< [s], non-decreasing from scan to scan
  Points points_in_lidar;    ///< the turn, voxelised by the caller (about 0.1 m) [m]
  Pose2 T_wheel_base = Pose2::Identity();  ///< wheel odometry at the stamp
  std::optional<ImuTilt> imu_tilt;  ///< absent when the IMU has no reading near the stamp
};

enum class OdometryStatus : std::uint8_t {
  /// The scan starts the map at the seed: identity for the first scan, the dead-reckoned pose
  /// when earlier scans had too few points.
  kFirstScan,
  kRegistered,     ///< ICP converged (or ran out of iterations at an acceptable fit)
  kTooFewPoints,   ///< fallback: fewer than min_points after the range cut
  kTooFewMatches,  ///< fallback: the scan did not overlap the map well enough
  kDiverged,       ///< fallback: ICP wanted to move too far from the seed
};

/// "first_scan", "registered", "too_few_points", "too_few_matches", "diverged".
const char* odometryStatusName(OdometryStatus status);

struct OdometryResult {
  double stamp_s = 0.0;                    ///< of the scan [s]
  Pose3 T_odom_base = Pose3::Identity();   ///< the estimate; the seed on a fallback
  Pose3 T_odom_base_seed = Pose3::Identity();  ///< wheel odometry + IMU prediction
  OdometryStatus status = OdometryStatus::kFirstScan;
  int iterations = 0;              ///< ICP iterations
  bool converged = false;          ///< the ICP step fell below its tolerance (not the limit)
  std::size_t points = 0;          ///< points used for the registration
  double inlier_fraction = 0.0;    ///< see IcpResult, in [0, 1]
  double rms_m = 0.0;              ///< see IcpResult [m]
  bool degenerate = false;         ///< the scan left a direction to the priors
  bool keyframe = false;           ///< the scan became a keyframe (added to the map)
  bool loop_closed = false;        ///< a loop was accepted and T_odom_base includes its correction

  /// Whether T_odom_base is the odometry's own estimate rather than the dead-reckoned seed.
  bool registered() const {
    return status == OdometryStatus::kRegistered || status == OdometryStatus::kFirstScan;
  }
};

/// Per-scan LiDAR odometry. Not thread-safe.
class LidarOdometry {
 public:
  /// Config values are trusted (loadLidarOdometryConfig validates them).
  explicit LidarOdometry(const LidarOdometryConfig& config = {});

  /// Registers one scan (see OdometryStatus for what comes back on failure). A scan that
  /// becomes a keyframe is levelled towards the IMU's gravity and may close a loop; then the
  /// pose jumps by the loop's correction (loop_closed) and the local map is rebuilt on the
  /// optimised keyframes. Throws std::invalid_argument when the stamp is earlier than the
  /// previous scan's, std::runtime_error when Ceres fails on the pose graph.
  OdometryResult registerScan(const OdometryInput& input);

  const LocalMap& localMap() const { return map_; }
  const PoseGraph3d& poseGraph() const { return graph_; }
  std::size_t loopClosures() const { return loop_closures_; }
  const LidarOdometryConfig& config() const { return config_; }

  /// Everything the next scans depend on but the config (T_base_lidar comes from it): the local
  /// map, the pose graph, the keyframes' points, the loop closures' bookkeeping, the path
  /// driven, the last scan's stamp, wheel odometry and pose, and the IMU tilt residuals since
  /// the last keyframe. For a checkpoint: an odometry with the same config that loads it
  /// registers the next scans bit for bit as this one would.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the state is cut short, of
  /// another format or inconsistent (a pose graph that does not match the keyframes, keyframes
  /// out of order); the odometry is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  struct Keyframe {
    double stamp_s = 0.0;
    Points points_in_base;     ///< as inserted into the map (within map_max_range_m)
    double travel_m = 0.0;     ///< path length driven up to this keyframe [m]
  };

  void checkStamp(double stamp_s) const;
  Points preprocess(const Points& points_in_lidar) const;
  Pose3 predict(const OdometryInput& input) const;
  PriorInformation priorFor(const OdometryInput& input) const;
  /// Fills result's pose, status and fit from the ICP of `matched` (or the seed on a failure).
  void registerToMap(std::size_t points_in_range, const Points& matched,
                     const OdometryInput& input, OdometryResult& result);
  bool isKeyframe(const Pose3& T_odom_base) const;
  Pose3 levelled(const Pose3& T_odom_base);
  void addKeyframe(double stamp_s, const Points& points_in_base, const Pose3& T_odom_base);
  /// Tries a loop from the newest keyframe (`points_in_base`, at T_odom_base); on success moves
  /// T_odom_base by the optimised graph's correction and returns true.
  bool closeLoop(const Points& points_in_base, Pose3& T_odom_base);
  void rebuildMap();
  void remember(const OdometryInput& input, const Pose3& T_odom_base);
  /// Adds keyframe `keyframe`'s points to `map` at its pose in the graph.
  void insertKeyframe(LocalMap& map, int keyframe) const;

  LidarOdometryConfig config_;
  Pose3 T_base_lidar_ = Pose3::Identity();
  LocalMap map_;
  PoseGraph3d graph_;
  std::vector<Keyframe> keyframes_;
  std::size_t loop_closures_ = 0;
  double last_loop_travel_m_ = -std::numeric_limits<double>::infinity();  ///< at the last loop [m]
  bool started_ = false;
  double last_stamp_s_ = 0.0;
  double travel_m_ = 0.0;
  Pose2 last_T_wheel_base_ = Pose2::Identity();
  Pose3 last_T_odom_base_ = Pose3::Identity();
  Eigen::Vector2d tilt_residual_sum_ = Eigen::Vector2d::Zero();  ///< IMU - estimate [rad]
  int tilt_residual_count_ = 0;
};

}  // namespace mlm::leader
