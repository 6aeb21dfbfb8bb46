// Benchmarks of the simulator's LiDARs and of the follower's per-scan mapping, on the default
// world, from poses along the follower's route. Families: SimLidar2d/{embree, bvh, brute_force
// (every triangle per beam)}, SimLidar3d/{embree, bvh} (one 28,800-beam VLP-16 turn),
// SimCamera/{embree, bvh} (one 320x240 frame), SimStep/four_ramps (a step of the whole
// simulation: a leader with 3D LiDAR and camera, a follower with 2D LiDAR), FollowerScan/ours
// (dead reckoning + level gating + log-odds ray casting of one scan).
#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <benchmark/benchmark.h>

#include <optional>

namespace {

const mlm::sim::World& defaultWorld() {
  static const mlm::sim::World world =
      mlm::sim::loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
  return world;
}

// Robot poses along the first part of the follower's route, with a frame each.
const std::vector<mlm::sim::RobotFrame>& routeFrames() {
  static const std::vector<mlm::sim::RobotFrame> frames = [] {
    mlm::sim::Simulator simulator(defaultWorld(), mlm::sim::SimConfig{});
    std::vector<mlm::sim::RobotFrame> all;
    for (int i = 0; i < 300 && !simulator.done(); ++i) all.push_back(simulator.step().front());
    return all;
  }();
  return frames;
}

const mlm::sim::RayCaster& caster(mlm::sim::RayCasterBackend backend) {
  static const auto embree = mlm::sim::makeRayCaster(mlm::sim::buildWorldMesh(defaultWorld()),
                                                     mlm::sim::RayCasterBackend::kEmbree);
  static const auto bvh = mlm::sim::makeRayCaster(mlm::sim::buildWorldMesh(defaultWorld()),
                                                  mlm::sim::RayCasterBackend::kBvh);
  return backend == mlm::sim::RayCasterBackend::kEmbree ? *embree : *bvh;
}

void SimLidar2d(benchmark::State& state, mlm::sim::RayCasterBackend backend) {
  const mlm::sim::Lidar2dConfig config;
  const mlm::sim::RayCaster& chosen = caster(backend);
  std::mt19937_64 rng(1);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& frame = routeFrames()[i++ % routeFrames().size()];
    benchmark::DoNotOptimize(mlm::sim::simulateScan(chosen, frame.T_world_base, config, 0.0, rng));
  }
  state.SetItemsProcessed(state.iterations() * config.beams);
}

void SimLidar3d(benchmark::State& state, mlm::sim::RayCasterBackend backend) {
  const mlm::sim::Lidar3dConfig config;
  const mlm::sim::RayCaster& chosen = caster(backend);
  std::mt19937_64 rng(1);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& frame = routeFrames()[i++ % routeFrames().size()];
    benchmark::DoNotOptimize(mlm::sim::simulateScan3d(chosen, frame.T_world_base, config,
                                                      defaultWorld().materials, 0.0, rng));
  }
  state.SetItemsProcessed(state.iterations() * config.rings * mlm::sim::lidar3dColumns(config));
}

void SimLidar2d_brute_force(benchmark::State& state) {
  static const mlm::sim::BvhRayCaster brute(mlm::sim::buildWorldMesh(defaultWorld()));
  const mlm::sim::Lidar2dConfig config;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& frame = routeFrames()[i++ % routeFrames().size()];
    const mlm::Vector3 origin = frame.T_world_base * mlm::Vector3(0, 0, config.mount_height_m);
    for (int beam = 0; beam < config.beams; ++beam) {
      const double angle = config.angle_min_rad + beam * config.angle_increment_rad;
      const mlm::Vector3 direction =
          frame.T_world_base.linear() * mlm::Vector3(std::cos(angle), std::sin(angle), 0.0);
      benchmark::DoNotOptimize(brute.castBruteForce(origin, direction, config.range_max_m));
    }
  }
  state.SetItemsProcessed(state.iterations() * config.beams);
}

// The route frames that carry a 2D scan.
const std::vector<mlm::sim::RobotFrame>& scanFrames() {
  static const std::vector<mlm::sim::RobotFrame> frames = [] {
    std::vector<mlm::sim::RobotFrame> with_scan;
    for (const auto& frame : routeFrames()) {
      if (frame.scan) with_scan.push_back(frame);
    }
    return with_scan;
  }();
  return frames;
}

void FollowerScan_ours(benchmark::State& state) {
  const auto& frames = scanFrames();
  if (frames.empty()) {
    state.SkipWithError("the default world's follower has no 2D LiDAR");
    return;
  }
  std::optional<mlm::follower::FollowerMapper> mapper;
  std::size_t i = 0;
  for (auto _ : state) {
    if (i % frames.size() == 0) {
      state.PauseTiming();
      mapper.emplace(mlm::follower::FollowerMapperConfig{});
      state.ResumeTiming();
    }
    const auto& frame = frames[i++ % frames.size()];
    mlm::follower::SyncedScan input;
    input.scan.stamp_s = frame.stamp_s;
    input.scan.angle_min_rad = frame.scan->angle_min_rad;
    input.scan.angle_increment_rad = frame.scan->angle_increment_rad;
    input.scan.range_min_m = frame.scan->range_min_m;
    input.scan.range_max_m = frame.scan->range_max_m;
    input.scan.ranges_m = frame.scan->ranges_m;
    input.T_odom_base = frame.T_odom_base;
    const mlm::Vector3 rpy = mlm::rollPitchYawOf(frame.T_world_base);
    input.attitude = {rpy.x(), rpy.y(), std::nullopt};  // wheels turn: no gyro in this bench
    benchmark::DoNotOptimize(mapper->processScan(input));
  }
  state.SetItemsProcessed(state.iterations());
}

void SimCamera(benchmark::State& state, mlm::sim::RayCasterBackend backend) {
  const mlm::sim::CameraConfig config;  // 320x240
  const mlm::sim::RayCaster& chosen = caster(backend);
  std::mt19937_64 rng(1);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& frame = routeFrames()[i++ % routeFrames().size()];
    benchmark::DoNotOptimize(
        mlm::sim::renderCamera(chosen, defaultWorld(), frame.T_world_base, config, 0.0, rng));
  }
  state.SetItemsProcessed(state.iterations() * config.width * config.height);
}

// One step of the whole simulation (every robot, every sensor it carries, no pipeline) on the
// paper-like world with a leader (3D LiDAR, camera) and a follower (2D LiDAR). The counter
// real_time_factor is simulated seconds per wall second.
void SimStep(benchmark::State& state) {
  const mlm::sim::World world = mlm::sim::loadWorld(MLM_SOURCE_DIR "/sim/worlds/four_ramps.yaml");
  std::optional<mlm::sim::Simulator> simulator;
  for (auto _ : state) {
    if (!simulator || simulator->done()) {
      state.PauseTiming();
      simulator.emplace(world, mlm::sim::SimConfig{});
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(simulator->step());
  }
  state.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * mlm::sim::SimConfig{}.dt_s,
      benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(SimLidar2d, embree, mlm::sim::RayCasterBackend::kEmbree)
    ->Name("SimLidar2d/embree")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(SimLidar2d, bvh, mlm::sim::RayCasterBackend::kBvh)
    ->Name("SimLidar2d/bvh")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(SimLidar2d_brute_force)->Name("SimLidar2d/brute_force")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(SimLidar3d, embree, mlm::sim::RayCasterBackend::kEmbree)
    ->Name("SimLidar3d/embree")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SimLidar3d, bvh, mlm::sim::RayCasterBackend::kBvh)
    ->Name("SimLidar3d/bvh")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SimCamera, embree, mlm::sim::RayCasterBackend::kEmbree)
    ->Name("SimCamera/embree")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SimCamera, bvh, mlm::sim::RayCasterBackend::kBvh)
    ->Name("SimCamera/bvh")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SimStep)->Name("SimStep/four_ramps")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(FollowerScan_ours)->Name("FollowerScan/ours")->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
