// mlm_evaluate_maps: compares a run's exported level maps with the world it simulated.
//   mlm_evaluate_maps <world.yaml> <run folder> [scan_height_m=0.3]
// For each map_level_<k>.yaml it finds the world level at the map's floor height (from the
// run's report.json: levels.<k>.height_m), cuts the world mesh at that height plus the 2D
// LiDAR's mount height, and prints as JSON, per level, the share of occupied cells within
// 0.1 m and 0.15 m of a surface of that cut. Exit 1 with a message on bad input.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/segment_distance.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

namespace {

struct LevelFigures {
  std::size_t occupied = 0;
  std::size_t within_0_1m = 0;
  std::size_t within_0_15m = 0;
};

LevelFigures evaluateLevel(const mlm::OccupancyGrid& grid, const mlm::sim::SegmentDistance& cut) {
  LevelFigures figures;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      const mlm::CellIndex cell(col, row);
      if (grid.state(cell) != mlm::CellState::kOccupied) continue;
      const double d = cut.distanceM(grid.cellCenter(cell));
      ++figures.occupied;
      figures.within_0_1m += d <= 0.1;
      figures.within_0_15m += d <= 0.15;
    }
  }
  return figures;
}

int run(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::cerr << "usage: mlm_evaluate_maps <world.yaml> <run folder> [scan_height_m]\n";
    return 2;
  }
  namespace fs = std::filesystem;
  const mlm::sim::World world = mlm::sim::loadWorld(argv[1]);
  const fs::path run_dir = argv[2];
  const double scan_height_m = argc == 4 ? std::stod(argv[3]) : 0.3;
  const fs::path report_path = run_dir / "report.json";
  if (!fs::exists(report_path)) throw mlm::InputError(report_path.string() + ": no such file");
  const YAML::Node levels = YAML::LoadFile(report_path.string())["levels"];
  const std::vector<mlm::sim::Triangle> mesh = mlm::sim::buildWorldMesh(world);

  std::printf("{\n");
  bool first = true;
  for (std::size_t k = 0; fs::exists(run_dir / ("map_level_" + std::to_string(k) + ".yaml")); ++k) {
    const std::string key = std::to_string(k);
    if (!levels || !levels[key]) {
      throw mlm::InputError(report_path.string() + ": levels: " + key + ": missing");
    }
    const double height_m = levels[key]["height_m"].as<double>();
    // The world level whose floor the map's height names.
    const mlm::sim::LevelSpec* match = nullptr;
    for (const auto& level : world.levels) {
      if (!match || std::abs(level.height_m - height_m) < std::abs(match->height_m - height_m)) {
        match = &level;
      }
    }
    const mlm::LoadedMap map =
        mlm::readMap((run_dir / ("map_level_" + key + ".yaml")).string());
    const mlm::sim::SegmentDistance cut(mlm::sim::sliceMesh(mesh, match->height_m + scan_height_m));
    const LevelFigures f = evaluateLevel(map.grid, cut);
    const auto share = [&](std::size_t n) { return f.occupied ? double(n) / double(f.occupied) : 0.0; };
    std::printf("%s  \"%s\": {\"world_level\": %d, \"occupied_cells\": %zu, "
                "\"occupied_within_0_1m_of_wall\": %.4f, \"occupied_within_0_15m_of_wall\": %.4f}",
                first ? "" : ",\n", key.c_str(), match->id, f.occupied, share(f.within_0_1m),
                share(f.within_0_15m));
    first = false;
  }
  std::printf("\n}\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "mlm_evaluate_maps: " << e.what() << "\n";
    return 1;
  }
}
