// FollowerIcp/{ours,ours_point_to_point,pcl_icp,pcl_gicp}: the follower's extended ICP against
// PCL's ICP and GICP on the same scan pairs, seeded with the same odometry guess. The pairs are
// simulated 720-beam scans of the follower on two_level_ramp, five scans (about 0.2 m) apart,
// with the simulator's default odometry noise on the guess; the counters give the error against
// the ground-truth relative pose (mean translation [mm] and rotation [mdeg]) so that speed and
// accuracy are read side by side. FollowerIcp/<implementation>/intel: consecutive 180-beam scans
// of the Intel lab log (about 0.67 m and 0.4 rad apart) from the raw-odometry guess, scored
// against GMapping's corrected poses; skipped when ../shared/benchdata is absent.
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/follower/scan_graph.hpp"
#include "multilevel_mapping/follower/scan_matcher.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <benchmark/benchmark.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <cstdlib>
#include <filesystem>
#include <random>

namespace {

using mlm::Pose2;

struct ScanPair {
  std::vector<mlm::follower::ScanPoint> target_points;  // in the frame of scan A
  mlm::follower::PointMap2d target_map;
  std::vector<mlm::follower::ScanPoint> source_points;  // scan B, in its own frame
  Pose2 guess;   // T_A_B from noisy odometry
  Pose2 truth;   // T_A_B from the ground truth
};

constexpr double kCorrespondenceM = 0.3;  // both PCL baselines and our coarse stage

const std::vector<ScanPair>& simPairs() {
  static const std::vector<ScanPair> all = [] {
    const mlm::sim::World world = mlm::sim::loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
    mlm::sim::Simulator simulator(world, mlm::sim::SimConfig{});
    std::vector<mlm::sim::RobotFrame> frames;
    while (!simulator.done() && frames.size() < 2000) {
      for (auto& frame : simulator.step()) {
        if (frame.scan && std::abs(mlm::rollPitchYawOf(frame.T_world_base).y()) < 0.01) {
          frames.push_back(std::move(frame));
        }
      }
    }
    // The world's odometry is very well calibrated; the guess gets the default noise instead.
    std::mt19937 rng(7);
    std::normal_distribution<double> unit(0.0, 1.0);
    mlm::follower::ScanPointsConfig points_config;
    std::vector<ScanPair> result;
    for (std::size_t i = 0; i + 5 < frames.size(); i += 40) {
      const auto& a = frames[i];
      const auto& b = frames[i + 5];
      const auto toScan = [](const mlm::sim::RobotFrame& frame) {
        mlm::follower::Scan scan;
        scan.angle_min_rad = frame.scan->angle_min_rad;
        scan.angle_increment_rad = frame.scan->angle_increment_rad;
        scan.range_min_m = frame.scan->range_min_m;
        scan.range_max_m = frame.scan->range_max_m;
        scan.ranges_m = frame.scan->ranges_m;
        return scan;
      };
      ScanPair pair;
      mlm::follower::ScanPointsConfig dense = points_config;
      dense.voxel_size_m = 0.0;
      pair.target_points = mlm::follower::scanToPoints(toScan(a), mlm::Pose3::Identity(), {}, dense);
      for (const auto& point : pair.target_points) pair.target_map.add({point.position, point.normal});
      pair.source_points = mlm::follower::scanToPoints(toScan(b), mlm::Pose3::Identity(), {}, points_config);
      pair.truth = mlm::toPose2(a.T_world_base).inverse() * mlm::toPose2(b.T_world_base);
      const double distance = pair.truth.translation().norm();
      const double turn = std::abs(mlm::yawOf(pair.truth));
      pair.guess = pair.truth * mlm::makePose2(0.045 * distance * unit(rng) + 0.02 * unit(rng),
                                               0.02 * unit(rng),
                                               0.045 * turn * unit(rng) + 0.015 * unit(rng));
      result.push_back(std::move(pair));
    }
    return result;
  }();
  return all;
}

// The Intel lab log's consecutive scans; empty without the benchmark data.
const std::vector<ScanPair>& intelPairs() {
  static const std::vector<ScanPair> all = [] {
    std::vector<ScanPair> result;
    const char* env = std::getenv("MLM_BENCHDATA");
    const std::string data = env && *env ? env : MLM_SOURCE_DIR "/../shared/benchdata";
    const std::string folder = data + "/carmen_json_xiaofeng419/";
    if (!std::filesystem::exists(folder + "intel_gfs.json")) return result;
    const mlm::LaserLog raw = mlm::readLaserLog(folder + "intel_gfs.json");
    const mlm::LaserLog corrected = mlm::readLaserLog(folder + "intel_corrected_log.json");
    // Sparse scans: a wider normal radius over fewer beams (as config/replay_log.yaml).
    mlm::follower::ScanPointsConfig config;
    config.max_range_m = 40.0;
    config.normal_radius_m = 0.5;
    config.normal_half_window = 3;
    config.voxel_size_m = 0.05;
    mlm::follower::ScanPointsConfig dense = config;
    dense.voxel_size_m = 0.0;
    const std::size_t n = std::min(raw.records.size(), corrected.records.size());
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const auto& a = raw.records[i];
      const auto& b = raw.records[i + 1];
      if (std::abs(corrected.records[i].stamp_s - a.stamp_s) > 1e-4 ||
          std::abs(corrected.records[i + 1].stamp_s - b.stamp_s) > 1e-4) {
        continue;  // not the same scans in both files
      }
      ScanPair pair;
      pair.target_points = mlm::follower::scanToPoints(mlm::follower::scanFromRecord(a),
                                                       mlm::Pose3::Identity(), {}, dense);
      for (const auto& point : pair.target_points) pair.target_map.add({point.position, point.normal});
      pair.source_points = mlm::follower::scanToPoints(mlm::follower::scanFromRecord(b),
                                                       mlm::Pose3::Identity(), {}, config);
      pair.guess = a.T_odom_base.inverse() * b.T_odom_base;
      pair.truth = corrected.records[i].T_odom_base.inverse() * corrected.records[i + 1].T_odom_base;
      result.push_back(std::move(pair));
    }
    return result;
  }();
  return all;
}

void recordError(benchmark::State& state, const std::vector<ScanPair>& pairs,
                 const std::vector<Pose2>& estimates) {
  // Mean errors over the pairs a method got right, and how many it got wrong (off by more than
  // 0.1 m or 2 degrees), so that one diverged pair does not hide the accuracy of the rest.
  double translation = 0.0;
  double rotation = 0.0;
  int failed = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const Pose2 error = pairs[i].truth.inverse() * estimates[i];
    const double angle = std::abs(mlm::yawOf(error));
    if (!(error.translation().norm() <= 0.1) || !(angle <= 2.0 * M_PI / 180.0)) {
      ++failed;
      continue;
    }
    translation += error.translation().norm();
    rotation += angle;
  }
  const double good = static_cast<double>(estimates.size()) - failed;
  state.counters["trans_err_mm"] = good > 0 ? 1000.0 * translation / good : NAN;
  state.counters["rot_err_mdeg"] = good > 0 ? 1000.0 * rotation / good * 180.0 / M_PI : NAN;
  state.counters["failed"] = failed;
  state.counters["pairs"] = static_cast<double>(estimates.size());
}

using PairSource = const std::vector<ScanPair>& (*)();

void ours(benchmark::State& state, PairSource source, bool point_to_line) {
  const std::vector<ScanPair>& pairs = source();
  if (pairs.empty()) {
    state.SkipWithError("benchmark data absent: set MLM_BENCHDATA or provide ../shared/benchdata");
    return;
  }
  mlm::follower::ScanMatcherConfig config;
  config.point_to_line = point_to_line;
  config.coarse_correspondence_m = kCorrespondenceM;
  const Eigen::Matrix3d weak_prior = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
  const auto match = [&](const ScanPair& pair) {
    return mlm::follower::matchScan(pair.source_points, pair.target_map, pair.guess, weak_prior,
                                    config).T_map_base;
  };
  std::vector<Pose2> estimates;  // every pair once, untimed, for the error counters
  for (const ScanPair& pair : pairs) estimates.push_back(match(pair));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(match(pairs[i++ % pairs.size()]));
  recordError(state, pairs, estimates);
}

// GICP models each point's neighbourhood as a plane; all points at z = 0 would make that the
// floor plane and leave the in-plane motion unconstrained. For GICP each return is extruded into
// a short vertical segment (z = -0.05 and +0.05 m), as the wall it came from.
pcl::PointCloud<pcl::PointXYZ>::Ptr cloudOf(const std::vector<mlm::follower::ScanPoint>& points,
                                            bool extrude) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& point : points) {
    const auto x = static_cast<float>(point.position.x());
    const auto y = static_cast<float>(point.position.y());
    if (extrude) {
      cloud->push_back(pcl::PointXYZ(x, y, -0.05f));
      cloud->push_back(pcl::PointXYZ(x, y, 0.05f));
    } else {
      cloud->push_back(pcl::PointXYZ(x, y, 0.0f));
    }
  }
  return cloud;
}

Eigen::Matrix4f matrixOf(const Pose2& pose) {
  Eigen::Matrix4f matrix = Eigen::Matrix4f::Identity();
  matrix.topLeftCorner<2, 2>() = pose.linear().cast<float>();
  matrix.block<2, 1>(0, 3) = pose.translation().cast<float>();
  return matrix;
}

Pose2 poseOf(const Eigen::Matrix4f& matrix) {
  return mlm::makePose2(matrix(0, 3), matrix(1, 3), std::atan2(matrix(1, 0), matrix(0, 0)));
}

template <class Registration>
void pclBaseline(benchmark::State& state, PairSource source, bool extrude) {
  const std::vector<ScanPair>& pairs = source();
  if (pairs.empty()) {
    state.SkipWithError("benchmark data absent: set MLM_BENCHDATA or provide ../shared/benchdata");
    return;
  }
  std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> sources, targets;
  for (const ScanPair& pair : pairs) {
    sources.push_back(cloudOf(pair.source_points, extrude));
    targets.push_back(cloudOf(pair.target_points, extrude));
  }
  Registration registration;
  registration.setMaxCorrespondenceDistance(kCorrespondenceM);
  registration.setMaximumIterations(50);
  registration.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  // Building the target's kd-tree is part of each registration, as for ours the map's buckets.
  const auto match = [&](std::size_t k) {
    registration.setInputSource(sources[k]);
    registration.setInputTarget(targets[k]);
    registration.align(aligned, matrixOf(pairs[k].guess));
    return poseOf(registration.getFinalTransformation());
  };
  std::vector<Pose2> estimates;  // every pair once, untimed, for the error counters
  for (std::size_t k = 0; k < pairs.size(); ++k) estimates.push_back(match(k));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(match(i++ % pairs.size()));
  recordError(state, pairs, estimates);
}

// PCL's ICP on the points in the plane; GICP on the points extruded (see cloudOf).
void pclIcp(benchmark::State& state, PairSource source) {
  pclBaseline<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(state, source, false);
}
void pclGicp(benchmark::State& state, PairSource source) {
  pclBaseline<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(state, source,
                                                                                   true);
}

}  // namespace

BENCHMARK_CAPTURE(ours, sim, &simPairs, true)->Name("FollowerIcp/ours")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(ours, sim_p2p, &simPairs, false)
    ->Name("FollowerIcp/ours_point_to_point")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclIcp, sim, &simPairs)->Name("FollowerIcp/pcl_icp")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclGicp, sim, &simPairs)->Name("FollowerIcp/pcl_gicp")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(ours, intel, &intelPairs, true)
    ->Name("FollowerIcp/ours/intel")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclIcp, intel, &intelPairs)
    ->Name("FollowerIcp/pcl_icp/intel")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(pclGicp, intel, &intelPairs)
    ->Name("FollowerIcp/pcl_gicp/intel")->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
