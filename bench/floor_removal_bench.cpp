// The leader's preprocessing and floor removal against plain PCL, on one core:
// - `sim`: the 28,800-beam simulated VLP-16 turn of the leader on two_level_ramp (follower's
//   route) with the most ramp points while the floor is in view too, in the gravity frame
//   from the noisy IMU;
// - `kitti`: the 6 KITTI HDL-64E scans of shared/benchdata (about 120,000 points each, sensor
//   1.73 m above the road, taken as level), one per iteration in turn; skipped when absent.
// Families:
// - Preprocess/ours: range, ROI, 0.1 m voxel centroids (PreprocessConfig defaults);
// - Preprocess/pcl_voxel_grid: the same range and ROI loop into a pcl::PointCloud, then
//   pcl::VoxelGrid at 0.1 m;
// - FloorRemoval/ours: removeFloor on the voxelised cloud (all planes, labels of the voxels);
// - FloorRemoval/ours_full_turn: preprocess, removeFloor and the labels of every raw point;
// - FloorRemoval/pcl_sac: one SACSegmentation SACMODEL_PERPENDICULAR_PLANE (axis z, 25 deg,
//   1000 iterations, 5 cm) on the same voxelised cloud, already a pcl::PointCloud.
// Counter points: the clouds' sizes (raw for Preprocess, voxels for FloorRemoval).
#include "../tests/benchdata.hpp"
#include "../tests/leader_sim.hpp"
#include "multilevel_mapping/leader/floor_removal.hpp"
#include "multilevel_mapping/leader/preprocess.hpp"

#include <benchmark/benchmark.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace {

using mlm::leader::Points;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

struct Scan {
  Points raw_in_lidar;
  Eigen::Matrix3f R_gravity_lidar = Eigen::Matrix3f::Identity();
  Points voxels_in_gravity;
  Cloud::Ptr voxels_cloud{new Cloud};
};

struct Set {
  std::vector<Scan> scans;
  mlm::leader::FloorRemovalConfig floor;
};

void finish(Scan& scan, const mlm::leader::PreprocessConfig& config) {
  const Points voxels = mlm::leader::preprocess(scan.raw_in_lidar, config).points_in_lidar;
  scan.voxels_in_gravity = mlm::leader::toGravity(voxels, scan.R_gravity_lidar);
  for (const Eigen::Vector3f& p : scan.voxels_in_gravity)
    scan.voxels_cloud->push_back({p.x(), p.y(), p.z()});
}

const Set& simSet() {
  static const Set set = [] {
    Set result;
    using mlm::sim::SurfaceClass;
    std::size_t best_ramp = 0;
    for (const mlm::sim::RobotFrame& frame :
         mlm::test::leaderFrames("two_level_ramp", mlm::test::LeaderRoute::kFollower, 5)) {
      const auto& surface = frame.scan3d->surface;
      const auto ramp =
          static_cast<std::size_t>(std::count(surface.begin(), surface.end(), SurfaceClass::kRamp));
      const auto floor = static_cast<std::size_t>(
          std::count(surface.begin(), surface.end(), SurfaceClass::kFloor));
      if (ramp <= best_ramp || floor < 2 * ramp) continue;
      best_ramp = ramp;
      mlm::Pose3 T_imu = mlm::Pose3::Identity();
      T_imu.linear() = frame.imu.orientation.toRotationMatrix();
      const mlm::Vector3 rpy = mlm::rollPitchYawOf(T_imu);
      Scan scan;
      scan.raw_in_lidar = frame.scan3d->points_in_lidar;
      scan.R_gravity_lidar = mlm::leader::gravityAlignment(rpy.x(), rpy.y());
      result.scans.assign(1, scan);
    }
    finish(result.scans.front(), {});
    return result;
  }();
  return set;
}

// KITTI: float32 x, y, z, intensity per point; the sensor stands 1.73 m above the road, and the
// road is rougher than a simulated floor.
const Set& kittiSet() {
  static const Set set = [] {
    Set result;
    result.floor.mount_height_m = 1.73;
    result.floor.fit_distance_m = 0.1;
    result.floor.ground_distance_m = 0.15;
    const auto data = mlm::test::benchdataDir();
    if (!data) return result;
    std::vector<std::string> files;
    for (const auto& entry :
         std::filesystem::directory_iterator(*data + "/kitti_velodyne_patchwork")) {
      if (entry.path().extension() == ".bin") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    for (const std::string& file : files) {
      std::ifstream in(file, std::ios::binary);
      Scan scan;
      for (float xyzi[4]; in.read(reinterpret_cast<char*>(xyzi), sizeof(xyzi));) {
        scan.raw_in_lidar.emplace_back(xyzi[0], xyzi[1], xyzi[2]);
      }
      finish(scan, {});
      result.scans.push_back(std::move(scan));
    }
    return result;
  }();
  return set;
}

using Body = std::function<void(const Scan&, const mlm::leader::FloorRemovalConfig&)>;

void run(benchmark::State& state, const Set& set, bool raw_points, const Body& body) {
  if (set.scans.empty()) {
    state.SkipWithError("benchmark data absent: set MLM_BENCHDATA or provide ../shared/benchdata");
    return;
  }
  std::size_t i = 0;
  std::size_t points = 0;
  for (auto _ : state) {
    const Scan& scan = set.scans[i++ % set.scans.size()];
    body(scan, set.floor);
    points += raw_points ? scan.raw_in_lidar.size() : scan.voxels_in_gravity.size();
  }
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}

void preprocessOurs(const Scan& scan, const mlm::leader::FloorRemovalConfig&) {
  benchmark::DoNotOptimize(mlm::leader::preprocess(scan.raw_in_lidar, {}));
}

void preprocessPcl(const Scan& scan, const mlm::leader::FloorRemovalConfig&) {
  const mlm::leader::PreprocessConfig config;
  Cloud::Ptr cropped(new Cloud);
  cropped->reserve(scan.raw_in_lidar.size());
  for (const Eigen::Vector3f& p : scan.raw_in_lidar) {
    const double range = p.norm();
    if (!p.allFinite() || range < config.range_min_m || range > config.range_max_m) continue;
    bool inside = true;
    for (std::size_t a = 0; a < 3; ++a) {
      inside = inside && p[static_cast<int>(a)] >= config.roi_min_m[a] &&
               p[static_cast<int>(a)] <= config.roi_max_m[a];
    }
    if (inside) cropped->push_back({p.x(), p.y(), p.z()});
  }
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setLeafSize(0.1f, 0.1f, 0.1f);
  grid.setInputCloud(cropped);
  Cloud voxels;
  grid.filter(voxels);
  benchmark::DoNotOptimize(voxels.size());
}

void floorOurs(const Scan& scan, const mlm::leader::FloorRemovalConfig& config) {
  benchmark::DoNotOptimize(mlm::leader::removeFloor(scan.voxels_in_gravity, config));
}

void floorOursFullTurn(const Scan& scan, const mlm::leader::FloorRemovalConfig& config) {
  const Points voxels = mlm::leader::preprocess(scan.raw_in_lidar, {}).points_in_lidar;
  const auto result =
      mlm::leader::removeFloor(mlm::leader::toGravity(voxels, scan.R_gravity_lidar), config);
  const Points raw_in_gravity = mlm::leader::toGravity(scan.raw_in_lidar, scan.R_gravity_lidar);
  benchmark::DoNotOptimize(mlm::leader::classify(raw_in_gravity, result.planes, config));
}

void floorPcl(const Scan& scan, const mlm::leader::FloorRemovalConfig&) {
  pcl::SACSegmentation<pcl::PointXYZ> segmentation;
  segmentation.setOptimizeCoefficients(true);
  segmentation.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  segmentation.setMethodType(pcl::SAC_RANSAC);
  segmentation.setAxis(Eigen::Vector3f::UnitZ());
  segmentation.setEpsAngle(25.0 * M_PI / 180.0);
  segmentation.setDistanceThreshold(0.05);
  segmentation.setMaxIterations(1000);
  segmentation.setInputCloud(scan.voxels_cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  segmentation.segment(inliers, coefficients);
  benchmark::DoNotOptimize(inliers.indices.size());
}

}  // namespace

int main(int argc, char** argv) {
  const struct {
    const char* name;
    bool raw;
    Body body;
  } families[] = {{"Preprocess/ours", true, preprocessOurs},
                  {"Preprocess/pcl_voxel_grid", true, preprocessPcl},
                  {"FloorRemoval/ours", false, floorOurs},
                  {"FloorRemoval/ours_full_turn", true, floorOursFullTurn},
                  {"FloorRemoval/pcl_sac", false, floorPcl}};
  for (const auto& family : families) {
    const struct {
      const char* name;
      const Set& (*set)();
    } sets[] = {{"sim", simSet}, {"kitti", kittiSet}};
    for (const auto& set : sets) {
      const Body body = family.body;
      const bool raw = family.raw;
      const auto make = set.set;
      benchmark::RegisterBenchmark((std::string(family.name) + "/" + set.name).c_str(),
                                   [=](benchmark::State& state) { run(state, make(), raw, body); })
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
