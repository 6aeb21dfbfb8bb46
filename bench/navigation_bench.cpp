// Benchmarks of the follower's navigation core on 400 x 400 grids (0.05 m cells: 20 m x 20 m,
// a building of 4 m rooms with 1 m doorways). Families: Frontiers/ours (frontier cells,
// clustering and goal cells given the cost field, and the choice), AStar/ours (A* and
// shortcuts from one corner to the opposite one), CostMap/ours (cell states, exact distance
// transform, costs), CostField/ours (Dijkstra from the robot over every reachable cell).
#include "multilevel_mapping/follower/frontiers.hpp"

#include <benchmark/benchmark.h>

namespace {

namespace nav = mlm::follower;

constexpr int kCells = 400;
constexpr double kResolution = 0.05;

// Walls 2 cells thick every 80 cells (4 m) both ways, each with a 20-cell (1 m) doorway in the
// middle of every room side. With `half_explored`, the right half and two rooms of the left
// half are unknown: frontiers along the boundary, split by the walls.
mlm::OccupancyGrid building(bool half_explored) {
  mlm::OccupancyGrid grid(kResolution, kCells, kCells, mlm::Pose2::Identity());
  for (int row = 0; row < kCells; ++row) {
    for (int col = 0; col < kCells; ++col) {
      const bool wall_col = col % 80 < 2;
      const bool wall_row = row % 80 < 2;
      const bool door_row = row % 80 >= 30 && row % 80 < 50;
      const bool door_col = col % 80 >= 30 && col % 80 < 50;
      const bool wall = (wall_col && !door_row) || (wall_row && !door_col);
      const bool unknown = half_explored && (col >= 200 || (col < 80 && row >= 240 && row < 400));
      grid.setLogOdds(mlm::CellIndex(col, row), unknown ? 0.0f : (wall ? 3.5f : -2.0f));
    }
  }
  return grid;
}

void CostMapOurs(benchmark::State& state) {
  const mlm::OccupancyGrid grid = building(true);
  nav::CostMap map(nav::CostMapConfig{});
  for (auto _ : state) {
    map.update(grid);  // as the navigator does each step: the buffers are reused
    benchmark::DoNotOptimize(map.cost(0));
  }
  state.SetItemsProcessed(state.iterations() * kCells * kCells);
}

void CostFieldOurs(benchmark::State& state) {
  const nav::CostMap map(building(true), nav::CostMapConfig{});
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::computeCostField(map, mlm::Vector2(2.0, 2.0), {}));
  }
}

void FrontiersOurs(benchmark::State& state) {
  const nav::CostMap map(building(true), nav::CostMapConfig{});
  const nav::CostField field = nav::computeCostField(map, mlm::Vector2(2.0, 2.0), {});
  const nav::FrontierConfig config;
  std::size_t found = 0;
  for (auto _ : state) {
    const std::vector<nav::Frontier> frontiers = nav::findFrontiers(map, field, config);
    benchmark::DoNotOptimize(nav::chooseFrontier(frontiers, {}, config));
    found = frontiers.size();
  }
  state.counters["frontiers"] = static_cast<double>(found);
}

void AStarOurs(benchmark::State& state) {
  const nav::CostMap map(building(false), nav::CostMapConfig{});
  const mlm::Vector2 start(1.0, 1.0);
  const mlm::Vector2 goal(kCells * kResolution - 1.0, kCells * kResolution - 1.0);
  double length = 0.0;
  for (auto _ : state) {
    const nav::PlanResult plan = nav::planPath(map, start, goal, {});
    if (!plan.path) state.SkipWithError("no path");
    length = plan.path ? plan.path->lengthM() : 0.0;
  }
  state.counters["length_m"] = length;
}

}  // namespace

BENCHMARK(CostMapOurs)->Name("CostMap/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(CostFieldOurs)->Name("CostField/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(FrontiersOurs)->Name("Frontiers/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(AStarOurs)->Name("AStar/ours")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
