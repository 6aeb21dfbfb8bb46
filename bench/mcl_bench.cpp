// Benchmark of the level-aware Monte Carlo localizer. Mcl/ours/<particles>: one full update
// (motion, 60-beam likelihood-field weighting, resampling, which is forced every update) with a
// fixed particle count on the ground floor of sim/worlds/two_level_ramp.yaml rasterised at
// 0.05 m; the robot laps the hall. MclMapUpdate/ours/<cells>: setLevelMap (distance transform
// and log-likelihood table) on a 400 x 300 and a 1000 x 1000 grid. TraversedRamps/ours: one
// robot position against four floors, the robot driving a 7 m ramp up and down between 1 m
// landings (what the base station adds to each pose it takes, next to an MCL update).
#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "multilevel_mapping/base_station/traversed_ramps.hpp"
#include "wall_segments.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <limits>
#include <random>

namespace {

using namespace mlm;
using namespace mlm::base_station;
using namespace mlm::base_station::test;

// Level 0 of two_level_ramp.yaml as the 2D LiDAR sees it: walls, ramp side walls, the sides of
// the 1 m platform and the boxes.
std::vector<Segment> groundFloor() {
  const auto boxAround = [](double cx, double cy, double sx, double sy) {
    return box(cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2);
  };
  std::vector<Segment> walls = {
      {{0, 7}, {2.5, 7}}, {{3.7, 7}, {10, 7}}, {{11.2, 7}, {16, 7}}, {{17.4, 7}, {20, 7}},
      {{7, 0}, {7, 3}}, {{7, 4.2}, {7, 7}}, {{14, 0}, {14, 3}}, {{14, 4.2}, {14, 7}},
      {{7.3287, 10.65}, {13, 10.65}}, {{7.3287, 12.35}, {13, 12.35}},
      {{13, 12.35}, {13, 14}}, {{13, 14}, {19, 14}}, {{19, 14}, {19, 9}}, {{19, 9}, {13, 9}},
      {{13, 9}, {13, 10.65}}};
  walls = join(walls, box(0, 0, 20, 15));  // outer walls
  walls = join(walls, boxAround(3.5, 3.0, 0.8, 0.6));
  walls = join(walls, boxAround(10.5, 5.0, 1.0, 1.0));
  walls = join(walls, boxAround(17.2, 4.0, 0.6, 1.2));
  return join(walls, boxAround(3.8, 10.5, 0.8, 0.8));
}

struct Lap {
  OccupancyGrid grid;
  std::vector<Pose2> poses;
  std::vector<Observation> scans;
};

// A closed lap of the hall every 0.1 m: (1.5, 8) -> (6.5, 8) -> (6.5, 14) -> (1.5, 14) -> back.
const Lap& lap() {
  static const Lap data = [] {
    Lap lap;
    const std::vector<Segment> walls = groundFloor();
    lap.grid = rasterise(walls, 0, 0, 20, 15);
    const Vector2 corners[5] = {{1.5, 8}, {6.5, 8}, {6.5, 14}, {1.5, 14}, {1.5, 8}};
    std::mt19937_64 rng(1);
    for (int leg = 0; leg < 4; ++leg) {
      const Vector2 delta = corners[leg + 1] - corners[leg];
      const double yaw = std::atan2(delta.y(), delta.x());
      const int steps = static_cast<int>(std::round(delta.norm() / 0.1));
      for (int k = 0; k < steps; ++k) {
        const Vector2 p = corners[leg] + delta * (static_cast<double>(k) / steps);
        lap.poses.push_back(makePose2(p.x(), p.y(), yaw));
        lap.scans.push_back(scan(walls, lap.poses.back(), rng, 360));
      }
    }
    return lap;
  }();
  return data;
}

void Mcl(benchmark::State& state) {
  const Lap& data = lap();
  MonteCarloLocalizerConfig config;
  config.min_particles = config.max_particles = static_cast<int>(state.range(0));
  config.update_min_d_m = 0.0;
  config.update_min_a_rad = 0.0;
  config.resample_ratio = 1.0;  // resample every update: the worst case
  MonteCarloLocalizer filter(config);
  filter.setLevelMap(0, data.grid, 0.0);
  filter.setInitialPose(data.poses[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % data.poses.size();  // odometry = truth, in map
    benchmark::DoNotOptimize(filter.update(data.poses[k], data.scans[k]));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

// A building of 5 m rooms with 1.2 m doors, width x height cells at 0.05 m.
OccupancyGrid rooms(int width, int height) {
  OccupancyGrid grid(0.05, width, height, makePose2(-3.0, 2.0, 0.0));
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const bool wall = (c % 100 < 2 && r % 100 > 24) || (r % 100 < 2 && c % 100 > 24);
      grid.setLogOdds(CellIndex(c, r), wall ? 3.5f : (c > width - 20 ? 0.0f : -2.0f));
    }
  }
  return grid;
}

void MclMapUpdate(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  const OccupancyGrid grid = rooms(width, height);
  MonteCarloLocalizer filter;
  for (auto _ : state) {
    filter.setLevelMap(0, grid, 0.0);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * width * height);
}

void TraversedRampsPosition(benchmark::State& state) {
  const std::vector<LevelFloor> floors = {{0, 0.0}, {1, 0.8}, {2, 1.2}, {3, 2.0}};
  // Back and forth along y at 0.05 m per pose: 2 m on the floor, 7 m up to 1.2 m, 2 m on top.
  std::vector<Vector3> lap;
  for (int i = 0; i <= 220; ++i) {
    const double y = 0.05 * i;
    lap.emplace_back(0.0, y, 1.2 * std::clamp((y - 2.0) / 7.0, 0.0, 1.0));
  }
  for (int i = 219; i > 0; --i) lap.push_back(lap[static_cast<std::size_t>(i)]);
  TraversedRamps ramps;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ramps.addPosition("robot", lap[i], floors));
    i = (i + 1) % lap.size();
  }
  state.counters["ramps"] = static_cast<double>(ramps.ramps().size());
}

}  // namespace

BENCHMARK(TraversedRampsPosition)->Name("TraversedRamps/ours")->Unit(benchmark::kNanosecond);
BENCHMARK(Mcl)->Name("Mcl/ours")->Arg(500)->Arg(2000)->Arg(10000)->Unit(benchmark::kMicrosecond);
BENCHMARK(MclMapUpdate)->Name("MclMapUpdate/ours")->Args({400, 300})->Args({1000, 1000})
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
