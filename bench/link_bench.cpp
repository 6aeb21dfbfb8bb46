// What a robot sends the base station: its grid as increments (mlm::link::encodeGrid against the
// grid sent before) against the whole grid each time, zlib-compressed (GridLink/whole) or as a
// plain nav_msgs/OccupancyGrid (the bytes counted, no time), and against sending every raw
// scan. The data: the Intel lab's corrected CARMEN log (shared/benchdata), mapped into a growing
// log-odds grid at 0.05 m with the corrected poses and published every 10 scans, as the
// follower publishes once per second of 10 Hz scans. One iteration encodes one publication
// (GridLink/increment, GridLink/whole) or decodes one (GridLink/increment_decode).
// Counters, over every publication of the log (computed once, outside the timing): total_MB,
// bytes_per_publication and ratio_to_raw_scans.
// Raw scans are counted as sensor_msgs/LaserScan with frame id "laser" and no intensities:
// 57 + 4 x beams bytes each (header 16 + 5, seven float32 28, ranges 4 + 4 n, intensities 4).
// MLM_BENCHDATA_DIR overrides <source>/../shared/benchdata; without it the suite says it skipped.
#include "multilevel_mapping/common/grid_delta.hpp"
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using mlm::link::GridImage;

constexpr int kScansPerPublication = 10;

struct Publications {
  std::vector<GridImage> grids;
  double raw_scan_bytes = 0.0;
  std::size_t scans = 0;
  double increment_bytes = 0.0, whole_bytes = 0.0, msg_bytes = 0.0;  // summed over grids
};

// nav_msgs/OccupancyGrid: header (16 + frame id "map" 3), MapMetaData 76, data 4 + cells.
double occupancyGridMsgBytes(const GridImage& grid) {
  return 19.0 + 76.0 + 4.0 + static_cast<double>(grid.cells.size());
}

GridImage imageOf(const mlm::OccupancyGrid& grid) {
  GridImage image;
  image.resolution_m = grid.resolution();
  image.width = grid.width();
  image.height = grid.height();
  image.origin = grid.origin();
  image.cells.resize(grid.cells().size());
  for (std::size_t i = 0; i < grid.cells().size(); ++i) {
    const float l = grid.cells()[i];
    image.cells[i] = l == 0.0f ? std::int8_t{-1}
                               : static_cast<std::int8_t>(std::lround(100.0 * mlm::probabilityFromLogOdds(l)));
  }
  return image;
}

const Publications& intel() {
  static const Publications publications = [] {
    Publications out;
    const char* env = std::getenv("MLM_BENCHDATA_DIR");
    const std::string root = env && *env ? env : MLM_SOURCE_DIR "/../shared/benchdata";
    const std::string path = root + "/carmen_corrected_radish/intel-corrected.log.gz";
    if (!std::filesystem::exists(path)) return out;
    const mlm::LaserLog log = mlm::readCarmenLog(path);
    mlm::OccupancyGrid grid(0.05, 0, 0, mlm::Pose2::Identity());
    const mlm::LogOddsModel model;
    for (const mlm::LaserRecord& record : log.records) {
      const mlm::Pose2 T_map_laser = record.T_odom_base * record.T_base_laser.value_or(mlm::Pose2::Identity());
      std::vector<mlm::Vector2> ends;
      std::vector<bool> hits;
      mlm::Vector2 lo = T_map_laser.translation(), hi = lo;
      for (std::size_t i = 0; i < record.ranges_m.size(); ++i) {
        const double r = record.ranges_m[i];
        if (!(r > 0.0) || !std::isfinite(r)) continue;
        const bool hit = r < record.range_max_m && r < 20.0;
        const double range = std::min(r, 20.0);
        const double bearing = record.angle_min_rad + record.angle_increment_rad * static_cast<double>(i);
        ends.push_back(T_map_laser * mlm::Vector2(range * std::cos(bearing), range * std::sin(bearing)));
        hits.push_back(hit);
        lo = lo.cwiseMin(ends.back());
        hi = hi.cwiseMax(ends.back());
      }
      // growToInclude takes the box in the grid's own frame (its origin moves as it grows).
      const mlm::Pose2 T_grid_map = grid.origin().inverse();
      grid.growToInclude(T_grid_map * lo, T_grid_map * hi, 2);
      for (std::size_t i = 0; i < ends.size(); ++i) {
        grid.insertBeam(T_map_laser.translation(), ends[i], hits[i], model);
      }
      out.raw_scan_bytes += 57.0 + 4.0 * static_cast<double>(record.ranges_m.size());
      if (++out.scans % kScansPerPublication == 0) out.grids.push_back(imageOf(grid));
    }
    for (std::size_t i = 0; i < out.grids.size(); ++i) {
      out.increment_bytes += static_cast<double>(
          mlm::link::encodeGrid(i == 0 ? nullptr : &out.grids[i - 1], out.grids[i]).size());
      out.whole_bytes += static_cast<double>(mlm::link::encodeGrid(nullptr, out.grids[i]).size());
      out.msg_bytes += occupancyGridMsgBytes(out.grids[i]);
    }
    return out;
  }();
  return publications;
}

bool skipWithoutData(benchmark::State& state) {
  if (!intel().grids.empty()) return false;
  state.SkipWithError("intel-corrected.log.gz absent: set MLM_BENCHDATA_DIR; skipped");
  return true;
}

void reportTotals(benchmark::State& state, double log_bytes) {
  const Publications& data = intel();
  state.counters["publications"] = static_cast<double>(data.grids.size());
  state.counters["bytes_per_publication"] = log_bytes / static_cast<double>(data.grids.size());
  state.counters["total_MB"] = log_bytes / 1e6;
  state.counters["raw_scans_MB"] = data.raw_scan_bytes / 1e6;
  state.counters["ratio_to_raw_scans"] = log_bytes / data.raw_scan_bytes;
}

// One publication per iteration, round the log: `send(i)` makes what would go on the wire.
template <typename Send>
void everyPublication(benchmark::State& state, double log_bytes, Send&& send) {
  if (skipWithoutData(state)) return;
  std::size_t i = 0;
  for (auto _ : state) {
    auto bytes = send(i);
    benchmark::DoNotOptimize(bytes.data());
    i = (i + 1) % intel().grids.size();
  }
  reportTotals(state, log_bytes);
}

void GridLink_increment(benchmark::State& state) {
  const std::vector<GridImage>& grids = intel().grids;
  everyPublication(state, intel().increment_bytes, [&](std::size_t i) {
    return mlm::link::encodeGrid(i == 0 ? nullptr : &grids[i - 1], grids[i]);
  });
}

void GridLink_whole(benchmark::State& state) {
  const std::vector<GridImage>& grids = intel().grids;
  everyPublication(state, intel().whole_bytes,
                   [&](std::size_t i) { return mlm::link::encodeGrid(nullptr, grids[i]); });
}

// The whole grid as the plain level_grid topic carries it: nothing is encoded, so its time is
// only the copy of the cells into a message.
void GridLink_occupancy_grid_msg(benchmark::State& state) {
  const std::vector<GridImage>& grids = intel().grids;
  everyPublication(state, intel().msg_bytes, [&](std::size_t i) { return grids[i].cells; });
}

void GridLink_increment_decode(benchmark::State& state) {
  if (skipWithoutData(state)) return;
  const std::vector<GridImage>& grids = intel().grids;
  static const std::vector<std::vector<std::uint8_t>> packets = [&] {
    std::vector<std::vector<std::uint8_t>> out;
    for (std::size_t i = 0; i < grids.size(); ++i) {
      out.push_back(mlm::link::encodeGrid(i == 0 ? nullptr : &grids[i - 1], grids[i]));
    }
    return out;
  }();
  std::size_t i = 0;
  for (auto _ : state) {
    GridImage decoded = mlm::link::decodeGrid(i == 0 ? nullptr : &grids[i - 1], packets[i], "bench");
    benchmark::DoNotOptimize(decoded.cells.data());
    i = (i + 1) % grids.size();
  }
}

}  // namespace

BENCHMARK(GridLink_increment)->Name("GridLink/increment")->Unit(benchmark::kMicrosecond);
BENCHMARK(GridLink_whole)->Name("GridLink/whole")->Unit(benchmark::kMicrosecond);
BENCHMARK(GridLink_occupancy_grid_msg)->Name("GridLink/occupancy_grid_msg")->Unit(benchmark::kMicrosecond);
BENCHMARK(GridLink_increment_decode)->Name("GridLink/increment_decode")->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
