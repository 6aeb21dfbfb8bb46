// LeaderScan/ours: the leader's per-turn pipeline without the LiDAR odometry (preprocess, floor
// removal, edge features and pseudo-scan, voxel and surface map insertion, OM_A), the issue's
// "steps 1-3 and the map insert", on 28,800-beam simulated turns at ground-truth poses.
// LeaderPipeline/ours adds the LiDAR odometry: the whole LeaderMapper::processCloud.
// Run with taskset -c 1 for one core.
#include "multilevel_mapping/leader/leader_mapper.hpp"

#include "leader_sim.hpp"
#include "leader_input.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace mlm;


// The first 60 s of the four_ramps leader (600 turns, 28,800 beams each, about 25k returns).
const std::vector<sim::RobotFrame>& frames() {
  static const std::vector<sim::RobotFrame> all = [] {
    sim::Simulator simulator(test::leaderWorld("four_ramps", test::LeaderRoute::kLeader), {});
    std::vector<sim::RobotFrame> out;
    while (out.size() < 600) out.push_back(simulator.step().front());
    return out;
  }();
  return all;
}

void LeaderScanOurs(benchmark::State& state) {
  const auto& run = frames();
  leader::LeaderMapper mapper({});
  const Pose3 T_world_start = run.front().T_world_base;
  std::size_t k = 0, points = 0;
  for (auto _ : state) {
    const sim::RobotFrame& frame = run[k++ % run.size()];
    const leader::LeaderScanResult result =
        mapper.mapAtPose(test::syncedCloudOf(frame), T_world_start.inverse() * frame.T_world_base);
    benchmark::DoNotOptimize(result.features.lines.size());
    points += frame.scan3d->points_in_lidar.size();
  }
  state.counters["points_per_turn"] = static_cast<double>(points) / static_cast<double>(state.iterations());
}
BENCHMARK(LeaderScanOurs)->Name("LeaderScan/ours")->Unit(benchmark::kMillisecond)->Iterations(600);

void LeaderPipelineOurs(benchmark::State& state) {
  const auto& run = frames();
  leader::LeaderMapper mapper({});
  std::size_t k = 0;
  for (auto _ : state) {
    const leader::LeaderScanResult result = mapper.processCloud(test::syncedCloudOf(run[k++ % run.size()]));
    benchmark::DoNotOptimize(result.T_map_base);
  }
}
BENCHMARK(LeaderPipelineOurs)->Name("LeaderPipeline/ours")->Unit(benchmark::kMillisecond)->Iterations(600);

}  // namespace

BENCHMARK_MAIN();
