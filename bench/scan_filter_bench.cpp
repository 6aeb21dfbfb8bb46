// Benchmark of the follower's scan filter on 720-beam scans along the follower's route in the
// default world, each with 20 isolated returns put in. Family: ScanFilter/ours (Delaunay
// triangulation, linking, line runs and mixed pixels of one scan); ScanFilter/ours_thinning
// adds the density thinning at 5 cm.
#include "multilevel_mapping/follower/scan_filter.hpp"
#include "multilevel_mapping/sim/noise.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <benchmark/benchmark.h>

namespace {

using mlm::follower::Scan;

const std::vector<Scan>& routeScans() {
  static const std::vector<Scan> scans = [] {
    const mlm::sim::World world =
        mlm::sim::loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
    mlm::sim::Simulator simulator(world, mlm::sim::SimConfig{});
    std::mt19937_64 rng(3);
    std::vector<Scan> all;
    for (int step = 0; !simulator.done(); ++step) {
      const mlm::sim::RobotFrame frame = simulator.step().front();
      if (step % 20 != 0) continue;
      const mlm::sim::Scan2d& simulated = *frame.scan;
      Scan scan{simulated.stamp_s, simulated.angle_min_rad, simulated.angle_increment_rad,
                simulated.range_min_m, simulated.range_max_m, simulated.ranges_m};
      for (int k = 0; k < 20; ++k) {
        const auto beam = static_cast<std::size_t>(mlm::sim::sampleUniform(rng) *
                                                   static_cast<double>(scan.ranges_m.size()));
        scan.ranges_m[beam] = static_cast<float>(0.2 + 5.0 * mlm::sim::sampleUniform(rng));
      }
      all.push_back(std::move(scan));
    }
    return all;
  }();
  return scans;
}

void ScanFilter(benchmark::State& state, double thin_spacing_m) {
  mlm::follower::ScanFilterConfig config;
  config.thin_spacing_m = thin_spacing_m;
  const std::vector<Scan>& scans = routeScans();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(mlm::follower::filterScan(scans[i++ % scans.size()], config));
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(scans.front().ranges_m.size()));
}

}  // namespace

BENCHMARK_CAPTURE(ScanFilter, ours, 0.0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(ScanFilter, ours_thinning, 0.05)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
