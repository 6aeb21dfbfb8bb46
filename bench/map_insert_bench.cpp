// The leader's voxel map against OctoMap's OcTree::insertPointCloud at the same 0.1 m
// resolution, on the same registered clouds, one cloud per iteration into one growing map:
// - `sim`: raw simulated leader scans (every beam with a return of the 28,800-beam VLP-16
//   turn, about 25,000 points, not voxelised), every 100th frame of the leader driving the
//   follower's route through four_ramps, in the world frame with ground-truth poses;
// - `kitti`: the 6 KITTI HDL-64E scans of shared/benchdata (about 120,000 points each), each in
//   its own sensor frame with the origin at 0 (no poses come with them: the clouds overlap
//   roughly, which changes neither implementation's work per point).
// Every implementation runs exactly once over each cloud of its set per repetition
// (Iterations = number of clouds), so all see the same points. Counter points_per_s is the
// rate. The implementations:
// - MapInsert/octomap: insertPointCloud(cloud, origin) with defaults: a free-space ray for
//   every point to its full length, free voxels stored;
// - MapInsert/ours: VoxelMap defaults: hits for every point, a clearing ray for every 8th
//   point that only lowers voxels already in the map, free space not stored;
// - MapInsert/ours_all_rays: as ours with a clearing ray for every point;
// - MapInsert/ours_hits_only: as ours without clearing rays.
// MapMemory/four_ramps inserts the whole four_ramps run (every frame, ground points into the
// surface map, all points into the voxel map) once and reports the bytes the 2.5D map holds.
#include "leader_sim.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

namespace {

using mlm::leader::Points;

struct Cloud {
  Points points_in_map;
  Eigen::Vector3f origin_in_map;
  octomap::Pointcloud octomap_points;  ///< the same points, converted before timing
};

Cloud makeCloud(Points points, const Eigen::Vector3f& origin) {
  Cloud cloud{std::move(points), origin, {}};
  cloud.octomap_points.reserve(cloud.points_in_map.size());
  for (const Eigen::Vector3f& p : cloud.points_in_map) cloud.octomap_points.push_back(p.x(), p.y(), p.z());
  return cloud;
}

mlm::Pose3 lidarPose(const mlm::sim::RobotFrame& frame, double mount_height_m) {
  return frame.T_world_base * Eigen::Translation3d(0.0, 0.0, mount_height_m);
}

Points toWorld(const mlm::sim::Scan3d& scan, const mlm::Pose3& T_world_lidar) {
  Points points;
  points.reserve(scan.points_in_lidar.size());
  for (const Eigen::Vector3f& p : scan.points_in_lidar) {
    points.push_back((T_world_lidar * p.cast<double>()).cast<float>());
  }
  return points;
}

std::vector<Cloud> simulatedClouds() {
  const mlm::sim::SimConfig config;
  std::vector<Cloud> clouds;
  for (const mlm::sim::RobotFrame& frame :
       mlm::test::leaderFrames("four_ramps", mlm::test::LeaderRoute::kFollower, 100, config)) {
    const mlm::Pose3 T_world_lidar = lidarPose(frame, config.lidar3d.mount_height_m);
    clouds.push_back(makeCloud(toWorld(*frame.scan3d, T_world_lidar),
                               T_world_lidar.translation().cast<float>()));
  }
  return clouds;
}

std::optional<std::string> benchdataDir() {
  const char* env = std::getenv("MLM_BENCHDATA");
  const std::string dir = env && *env ? std::string(env) : MLM_SOURCE_DIR "/../shared/benchdata";
  if (!std::filesystem::is_directory(dir + "/kitti_velodyne_patchwork")) return std::nullopt;
  return dir + "/kitti_velodyne_patchwork";
}

// The .bin scans: float32 x, y, z, intensity per point, in the sensor frame.
std::vector<Cloud> kittiClouds() {
  std::vector<Cloud> clouds;
  const std::optional<std::string> dir = benchdataDir();
  if (!dir) return clouds;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(*dir)) {
    if (entry.path().extension() == ".bin") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const std::filesystem::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::vector<float> values(std::filesystem::file_size(file) / sizeof(float));
    in.read(reinterpret_cast<char*>(values.data()),
            static_cast<std::streamsize>(values.size() * sizeof(float)));
    Points points;
    for (std::size_t i = 0; i + 3 < values.size(); i += 4) {
      points.emplace_back(values[i], values[i + 1], values[i + 2]);
    }
    clouds.push_back(makeCloud(std::move(points), Eigen::Vector3f::Zero()));
  }
  return clouds;
}

std::size_t pointCount(const std::vector<Cloud>& clouds) {
  std::size_t count = 0;
  for (const Cloud& cloud : clouds) count += cloud.points_in_map.size();
  return count;
}

void reportRate(benchmark::State& state, std::size_t points) {
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
}

void insertOurs(benchmark::State& state, const std::vector<Cloud>* clouds, int clearing_stride) {
  if (clouds->empty()) {
    state.SkipWithError("benchmark data absent");
    return;
  }
  mlm::leader::VoxelMapConfig config;
  config.clearing_ray_stride = clearing_stride;
  mlm::leader::VoxelMap map(config);
  std::size_t next = 0, points = 0;
  for (auto _ : state) {
    const Cloud& cloud = (*clouds)[next++ % clouds->size()];
    benchmark::DoNotOptimize(map.insert(cloud.points_in_map, cloud.origin_in_map));
    points += cloud.points_in_map.size();
  }
  reportRate(state, points);
  state.counters["voxels"] = static_cast<double>(map.size());
  state.counters["MiB"] = static_cast<double>(map.memoryBytes()) / (1 << 20);
}

void insertOctomap(benchmark::State& state, const std::vector<Cloud>* clouds) {
  if (clouds->empty()) {
    state.SkipWithError("benchmark data absent");
    return;
  }
  octomap::OcTree tree(0.1);
  std::size_t next = 0, points = 0;
  for (auto _ : state) {
    const Cloud& cloud = (*clouds)[next++ % clouds->size()];
    const Eigen::Vector3f& o = cloud.origin_in_map;
    tree.insertPointCloud(cloud.octomap_points, octomap::point3d(o.x(), o.y(), o.z()));
    points += cloud.points_in_map.size();
  }
  reportRate(state, points);
  state.counters["voxels"] = static_cast<double>(tree.getNumLeafNodes());
  state.counters["MiB"] = static_cast<double>(tree.memoryUsage()) / (1 << 20);
}

// The whole four_ramps run into both maps, once; the maps only grow, so the end is the peak.
void mapMemory(benchmark::State& state) {
  static const std::array<double, 4> bytes = [] {
    const mlm::sim::SimConfig config;
    mlm::sim::Simulator simulator(
        mlm::test::leaderWorld("four_ramps", mlm::test::LeaderRoute::kFollower), config);
    mlm::leader::VoxelMap voxels;
    mlm::leader::SurfaceMap surface;
    while (!simulator.done()) {
      const mlm::sim::RobotFrame frame = simulator.step().front();
      const mlm::Pose3 T_world_lidar = lidarPose(frame, config.lidar3d.mount_height_m);
      const Points points = toWorld(*frame.scan3d, T_world_lidar);
      Points ground;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const mlm::sim::SurfaceClass surface_class = frame.scan3d->surface[i];
        if (surface_class == mlm::sim::SurfaceClass::kFloor ||
            surface_class == mlm::sim::SurfaceClass::kRamp) {
          ground.push_back(points[i]);
        }
      }
      voxels.insert(points, T_world_lidar.translation().cast<float>());
      surface.insert(ground, frame.T_world_base);
    }
    surface.deriveLevels();
    std::printf("MapMemory/four_ramps: %u scans; voxel map %zu voxels, %.1f MiB; surface map "
                "%zu cells, %zu patches, %.1f MiB; 2.5D map in all %.1f MiB\n",
                voxels.insertCount(), voxels.size(),
                static_cast<double>(voxels.memoryBytes()) / (1 << 20), surface.cellCount(),
                surface.patchCount(), static_cast<double>(surface.memoryBytes()) / (1 << 20),
                static_cast<double>(voxels.memoryBytes() + surface.memoryBytes()) / (1 << 20));
    return std::array<double, 4>{static_cast<double>(voxels.memoryBytes()),
                                 static_cast<double>(surface.memoryBytes()),
                                 static_cast<double>(voxels.size()),
                                 static_cast<double>(surface.patchCount())};
  }();
  for (auto _ : state) benchmark::DoNotOptimize(bytes);
  state.counters["voxel_MiB"] = bytes[0] / (1 << 20);
  state.counters["surface_MiB"] = bytes[1] / (1 << 20);
  state.counters["total_MiB"] = (bytes[0] + bytes[1]) / (1 << 20);
  state.counters["voxels"] = bytes[2];
  state.counters["patches"] = bytes[3];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  static const std::vector<Cloud> sim = simulatedClouds();
  static const std::vector<Cloud> kitti = kittiClouds();
  std::printf("clouds: sim %zu (%zu points), kitti %zu (%zu points)\n", sim.size(),
              pointCount(sim), kitti.size(), pointCount(kitti));
  for (const auto& [data, clouds] : {std::make_pair("sim", &sim), std::make_pair("kitti", &kitti)}) {
    const auto iterations = static_cast<benchmark::IterationCount>(std::max<std::size_t>(clouds->size(), 1));
    const std::string suffix = std::string("/") + data;
    benchmark::RegisterBenchmark(("MapInsert/ours" + suffix).c_str(), insertOurs, clouds, 8)
        ->Iterations(iterations)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("MapInsert/ours_all_rays" + suffix).c_str(), insertOurs, clouds, 1)
        ->Iterations(iterations)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("MapInsert/ours_hits_only" + suffix).c_str(), insertOurs, clouds, 0)
        ->Iterations(iterations)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("MapInsert/octomap" + suffix).c_str(), insertOctomap, clouds)
        ->Iterations(iterations)->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("MapMemory/four_ramps", mapMemory)->Iterations(1);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
