// LeaderOdometry/{ours,pcl_gicp,pcl_icp}: the leader's point-to-plane ICP against PCL's GICP and
// ICP on the same scan pairs from the same seed.
// - sim: simulated VLP-16 turns (28,800 beams, 0.1 m voxel centroids) of the leader on
//   four_ramps, pairs 5 scans (0.5 s) apart every 5 s, seeded with the wheel odometry lifted by
//   the IMU's roll and pitch (the odometry's own seed); counters give the error against the
//   ground-truth relative pose: mean translation [mm] and rotation [mdeg] over the pairs within
//   0.1 m and 2 deg, and how many were not.
// - kitti: the 6 consecutive KITTI HDL-64E scans of shared/benchdata (0.1 m voxel centroids,
//   the car's own returns within 2.5 m dropped), consecutive pairs from the identity (the car
//   moves about 0.7 m a scan); PCL with 1.5 m correspondences, ours reaching 1.5 m while its
//   kernel anneals from 1 m, then 0.4 m. There is no ground truth here: the counters give the
//   estimated motion [m] and, for PCL, its distance to ours [mm].
// Ours builds its local map (normals) from the target scan inside the timing, as PCL builds its
// kd-tree and covariances. LeaderOdometry/ours_per_scan: LidarOdometry::registerScan over the
// leader's whole mezzanine run (the densest scans, about 11,000 points), map updates, keyframes
// and loop closures included: the per-scan cost.
#include "multilevel_mapping/leader/lidar_odometry.hpp"
#include "leader_sim.hpp"

#include <benchmark/benchmark.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <unordered_map>

namespace {

using mlm::Pose3;
using mlm::leader::Points;

// 0.1 m voxel centroids, as the leader's preprocessing hands the scans over.
Points voxelCentroids(const Points& points, float voxel_m) {
  std::unordered_map<std::int64_t, std::size_t> slot;
  std::vector<std::pair<Eigen::Vector3f, int>> sums;
  for (const Eigen::Vector3f& point : points) {
    const auto cell = [&](float c) {
      return static_cast<std::int64_t>(std::floor(c / voxel_m)) & 0x1FFFFF;
    };
    const std::int64_t key = (cell(point.x()) << 42) | (cell(point.y()) << 21) | cell(point.z());
    const auto [it, fresh] = slot.emplace(key, sums.size());
    if (fresh) sums.emplace_back(Eigen::Vector3f::Zero(), 0);
    sums[it->second].first += point;
    ++sums[it->second].second;
  }
  Points centroids;
  for (const auto& [sum, count] : sums) centroids.push_back(sum / static_cast<float>(count));
  return centroids;
}

// One point per voxel (the first), as the odometry thins its matching set.
Points thinned(const Points& points, float voxel_m) {
  std::unordered_map<std::int64_t, bool> taken;
  Points result;
  for (const Eigen::Vector3f& point : points) {
    const auto cell = [&](float c) {
      return static_cast<std::int64_t>(std::floor(c / voxel_m)) & 0x1FFFFF;
    };
    const std::int64_t key = (cell(point.x()) << 42) | (cell(point.y()) << 21) | cell(point.z());
    if (taken.emplace(key, true).second) result.push_back(point);
  }
  return result;
}

struct ScanPair {
  Points target;  // scan A, 0.1 m centroids, in A's sensor frame
  Points source;  // scan B, thinned to 0.25 m, in B's sensor frame
  Pose3 guess = Pose3::Identity();                // T_A_B from the seed
  std::optional<Pose3> truth;                     // T_A_B from the ground truth
};

struct PairSet {
  std::vector<ScanPair> pairs;
  double max_correspondence_m = 0.5;  // PCL's, and ours via the ICP config below
  mlm::leader::IcpConfig icp;
};

// The wheel odometry lifted with the IMU's roll and pitch, frame by frame, as the odometry seeds.
std::vector<Pose3> deadReckoning(const std::vector<mlm::sim::RobotFrame>& frames) {
  std::vector<Pose3> poses{Pose3::Identity()};
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const mlm::Pose2 step = frames[i - 1].T_odom_base.inverse() * frames[i].T_odom_base;
    const mlm::leader::ImuTilt tilt = mlm::leader::tiltOf(frames[i].imu.orientation);
    poses.push_back(mlm::makePose3(
        poses.back() * mlm::Vector3(step.translation().x(), step.translation().y(), 0.0),
        tilt.roll_rad, tilt.pitch_rad, mlm::rollPitchYawOf(poses.back()).z() + mlm::yawOf(step)));
  }
  return poses;
}

const PairSet& simPairs() {
  static const PairSet set = [] {
    PairSet result;
    const auto frames = mlm::test::leaderFrames("four_ramps", mlm::test::LeaderRoute::kLeader);
    const std::vector<Pose3> seed = deadReckoning(frames);
    const Pose3 T_base_lidar = mlm::makePose3(mlm::Vector3(0.0, 0.0, 0.6), 0.0, 0.0, 0.0);
    for (std::size_t a = 0; a + 5 < frames.size(); a += 50) {
      const std::size_t b = a + 5;
      ScanPair pair;
      pair.target = voxelCentroids(frames[a].scan3d->points_in_lidar, 0.1f);
      pair.source = thinned(voxelCentroids(frames[b].scan3d->points_in_lidar, 0.1f), 0.25f);
      pair.guess = T_base_lidar.inverse() * seed[a].inverse() * seed[b] * T_base_lidar;
      pair.truth = T_base_lidar.inverse() * frames[a].T_world_base.inverse() *
                   frames[b].T_world_base * T_base_lidar;
      result.pairs.push_back(std::move(pair));
    }
    return result;
  }();
  return set;
}

const PairSet& kittiPairs() {
  static const PairSet set = [] {
    PairSet result;
    result.max_correspondence_m = 1.5;
    result.icp.max_correspondence_m = 1.5;
    result.icp.coarse_kernel_scale_m = 1.0;
    result.icp.max_correction_m = 2.0;
    result.icp.max_iterations = 30;
    result.icp.min_inlier_fraction = 0.1;  // vegetation: most of the scene is no plane
    const char* env = std::getenv("MLM_BENCHDATA");
    const std::string data = env && *env ? env : MLM_SOURCE_DIR "/../shared/benchdata";
    const std::string folder = data + "/kitti_velodyne_patchwork";
    if (!std::filesystem::is_directory(folder)) return result;
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      if (entry.path().extension() == ".bin") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    std::vector<Points> scans;
    for (const std::string& file : files) {
      std::ifstream in(file, std::ios::binary);
      Points points;
      for (float xyzi[4]; in.read(reinterpret_cast<char*>(xyzi), sizeof(xyzi));) {
        if (std::hypot(xyzi[0], xyzi[1]) > 2.5f) points.emplace_back(xyzi[0], xyzi[1], xyzi[2]);
      }
      scans.push_back(voxelCentroids(points, 0.1f));
    }
    for (std::size_t i = 0; i + 1 < scans.size(); ++i) {
      result.pairs.push_back({scans[i], thinned(scans[i + 1], 0.25f), Pose3::Identity(), {}});
    }
    return result;
  }();
  return set;
}

// Mean errors over the pairs within 0.1 m and 2 deg of the truth, and how many were not (one
// diverged pair would hide the accuracy of the rest); without a truth, the mean estimated motion.
void recordErrors(benchmark::State& state, const PairSet& set,
                  const std::vector<Pose3>& estimates) {
  double translation = 0.0;
  double rotation = 0.0;
  double motion = 0.0;
  int failed = 0;
  int scored = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    motion += estimates[i].translation().norm();
    if (!set.pairs[i].truth) continue;
    const Pose3 error = set.pairs[i].truth->inverse() * estimates[i];
    const double angle = Eigen::AngleAxisd(error.linear()).angle();
    if (!(error.translation().norm() <= 0.1) || !(angle <= 2.0 * M_PI / 180.0)) {
      ++failed;
      continue;
    }
    translation += error.translation().norm();
    rotation += angle;
    ++scored;
  }
  if (set.pairs.front().truth) {
    state.counters["trans_err_mm"] = scored > 0 ? 1000.0 * translation / scored : NAN;
    state.counters["rot_err_mdeg"] = scored > 0 ? 1000.0 * rotation / scored * 180.0 / M_PI : NAN;
    state.counters["failed"] = failed;
  } else {
    state.counters["motion_m"] = motion / static_cast<double>(estimates.size());
  }
  state.counters["pairs"] = static_cast<double>(estimates.size());
}

std::vector<Pose3>& oursOnKitti() {
  static std::vector<Pose3> estimates;
  return estimates;
}

using PairSource = const PairSet& (*)();

void ours(benchmark::State& state, PairSource source) {
  const PairSet& set = source();
  if (set.pairs.empty()) {
    state.SkipWithError("benchmark data absent: set MLM_BENCHDATA or provide ../shared/benchdata");
    return;
  }
  const auto match = [&](const ScanPair& pair) {
    mlm::leader::LocalMap map;
    map.insert(pair.target, Eigen::Vector3f::Zero());
    // A negligible prior: plain registration, as PCL's.
    return mlm::leader::alignPointToPlane(pair.source, mlm::Vector3::Zero(), map, pair.guess,
                                          mlm::leader::PriorInformation::Constant(1e-3), set.icp)
        .T_odom_base;
  };
  std::vector<Pose3> estimates;  // every pair once, untimed, for the counters
  for (const ScanPair& pair : set.pairs) estimates.push_back(match(pair));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(match(set.pairs[i++ % set.pairs.size()]));
  recordErrors(state, set, estimates);
  if (source == &kittiPairs) oursOnKitti() = estimates;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr cloudOf(const Points& points) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const Eigen::Vector3f& point : points) cloud->push_back({point.x(), point.y(), point.z()});
  return cloud;
}

template <class Registration>
void pclBaseline(benchmark::State& state, PairSource source) {
  const PairSet& set = source();
  if (set.pairs.empty()) {
    state.SkipWithError("benchmark data absent: set MLM_BENCHDATA or provide ../shared/benchdata");
    return;
  }
  std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> sources, targets;
  for (const ScanPair& pair : set.pairs) {
    sources.push_back(cloudOf(pair.source));
    targets.push_back(cloudOf(pair.target));
  }
  Registration registration;
  registration.setMaxCorrespondenceDistance(set.max_correspondence_m);
  registration.setMaximumIterations(50);
  registration.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  // The target's kd-tree (and GICP's covariances) are built in each registration, as our map.
  const auto match = [&](std::size_t k) {
    registration.setInputSource(sources[k]);
    registration.setInputTarget(targets[k]);
    registration.align(aligned, set.pairs[k].guess.matrix().cast<float>());
    Pose3 estimate = Pose3::Identity();
    estimate.matrix() = registration.getFinalTransformation().template cast<double>();
    return estimate;
  };
  std::vector<Pose3> estimates;  // every pair once, untimed, for the counters
  for (std::size_t k = 0; k < set.pairs.size(); ++k) estimates.push_back(match(k));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(match(i++ % set.pairs.size()));
  recordErrors(state, set, estimates);
  if (source == &kittiPairs && oursOnKitti().size() == estimates.size()) {
    double distance = 0.0;
    for (std::size_t k = 0; k < estimates.size(); ++k) {
      distance += (estimates[k].translation() - oursOnKitti()[k].translation()).norm();
    }
    state.counters["vs_ours_mm"] = 1000.0 * distance / static_cast<double>(estimates.size());
  }
}

void pclIcp(benchmark::State& state, PairSource source) {
  pclBaseline<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(state, source);
}
void pclGicp(benchmark::State& state, PairSource source) {
  pclBaseline<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(state, source);
}

// The whole odometry, scan after scan; a fresh one (untimed) when the run is over.
void oursPerScan(benchmark::State& state) {
  static const std::vector<mlm::leader::OdometryInput> inputs = [] {
    std::vector<mlm::leader::OdometryInput> result;
    const auto frames = mlm::test::leaderFrames("mezzanine", mlm::test::LeaderRoute::kLeader);
    for (const auto& frame : frames) {
      mlm::leader::OdometryInput input;
      input.stamp_s = frame.stamp_s;
      input.points_in_lidar = voxelCentroids(frame.scan3d->points_in_lidar, 0.1f);
      input.T_wheel_base = frame.T_odom_base;
      input.imu_tilt = mlm::leader::tiltOf(frame.imu.orientation);
      result.push_back(std::move(input));
    }
    return result;
  }();
  auto odometry = std::make_unique<mlm::leader::LidarOdometry>();
  std::size_t i = 0;
  std::size_t points = 0;
  for (auto _ : state) {
    if (i == inputs.size()) {
      state.PauseTiming();
      odometry = std::make_unique<mlm::leader::LidarOdometry>();
      i = 0;
      state.ResumeTiming();
    }
    points += inputs[i].points_in_lidar.size();
    benchmark::DoNotOptimize(odometry->registerScan(inputs[i++]));
  }
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(ours, sim, &simPairs)->Name("LeaderOdometry/ours")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclGicp, sim, &simPairs)
    ->Name("LeaderOdometry/pcl_gicp")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclIcp, sim, &simPairs)
    ->Name("LeaderOdometry/pcl_icp")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(ours, kitti, &kittiPairs)
    ->Name("LeaderOdometry/ours/kitti")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclGicp, kitti, &kittiPairs)
    ->Name("LeaderOdometry/pcl_gicp/kitti")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclIcp, kitti, &kittiPairs)
    ->Name("LeaderOdometry/pcl_icp/kitti")->Unit(benchmark::kMillisecond);
BENCHMARK(oursPerScan)->Name("LeaderOdometry/ours_per_scan")->Unit(benchmark::kMillisecond)
    ->Iterations(929);
BENCHMARK_MAIN();
