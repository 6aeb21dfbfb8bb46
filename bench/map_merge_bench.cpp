// Unknown-start map merging (mlm_map_alignment). Families: GridMerge/ours (pairs of partial maps
// of random simulated office floors, 30-70 % overlap, both grids turned by random yaws, up to
// ~1000 x 1000 cells at 0.05 m, with noise) and GridMerge/ours/intel (the Intel-lab crops of
// shared/benchdata/mapmerge_intel_crops, with exact ground truth, also turned by random yaws).
// A trial succeeds when it is merged with a rotation error < 1 degree and a translation error
// (of the centroid of b's known cells) < 2 cells. GridMerge/ours/unrelated pairs a of one simulated
// trial with b of the next (different floors): every merge there is false. One iteration aligns
// one pair.
// MLM_BENCH_VERBOSE=1 prints every trial; MLM_BENCHDATA_DIR overrides <source>/../shared/benchdata.
#include "multilevel_mapping/base_station/map_alignment.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

using mlm::CellIndex;
using mlm::OccupancyGrid;
using mlm::Pose2;
using mlm::Vector2;
using mlm::base_station::alignMaps;
using mlm::base_station::MapAlignment;

constexpr double kRes = 0.05;

struct Trial {
  OccupancyGrid a, b;
  Pose2 T_a_b;  // ground truth
};

// Grid `dst` of w x h cells whose cells' frame lies at T_src_dst in src's cells' frame.
OccupancyGrid resample(const OccupancyGrid& src, const Pose2& T_src_dst, int w, int h) {
  OccupancyGrid dst(kRes, w, h, Pose2::Identity());
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const Vector2 p = T_src_dst * Vector2((col + 0.5) * kRes, (row + 0.5) * kRes);
      const CellIndex c((p / kRes).array().floor().cast<int>());
      if (src.contains(c)) dst.setLogOdds(CellIndex(col, row), src.logOdds(c));
    }
  }
  return dst;
}

// The cells of `src` turned by `yaw` about its middle into a grid that holds them all; returns
// the grid and T_src_dst.
std::pair<OccupancyGrid, Pose2> turned(const OccupancyGrid& src, double yaw) {
  const double w = src.width() * kRes, h = src.height() * kRes;
  const double c = std::abs(std::cos(yaw)), s = std::abs(std::sin(yaw));
  const double W = w * c + h * s, H = w * s + h * c;
  const Pose2 T = mlm::makePose2(w / 2, h / 2, yaw) * mlm::makePose2(-W / 2, -H / 2, 0.0);
  return {resample(src, T, static_cast<int>(W / kRes), static_cast<int>(H / kRes)), T};
}

void fillRect(OccupancyGrid& g, double x0, double y0, double x1, double y1, float value) {
  for (int row = std::max(0, static_cast<int>(y0 / kRes)); row < std::min(g.height(), static_cast<int>(y1 / kRes)); ++row) {
    for (int col = std::max(0, static_cast<int>(x0 / kRes)); col < std::min(g.width(), static_cast<int>(x1 / kRes)); ++col) {
      g.setLogOdds(CellIndex(col, row), value);
    }
  }
}

// A random office floor: bands of rooms between corridors, doors, boxes.
OccupancyGrid officeFloor(double width_m, double height_m, std::mt19937& rng) {
  OccupancyGrid world(kRes, static_cast<int>(width_m / kRes), static_cast<int>(height_m / kRes), Pose2::Identity());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double t = 0.15;  // wall thickness [m]
  fillRect(world, 0, 0, width_m, height_m, -2.0f);
  double y = 0.0;
  while (y < height_m - 4.0) {
    const double band = 6.0 + 6.0 * u(rng);
    const double top = std::min(height_m, y + band);
    fillRect(world, 0, y, width_m, y + t, 3.5f);  // wall below the band, with doors
    for (double x = 2.0 + 4.0 * u(rng); x < width_m - 2.0; x += 3.0 + 5.0 * u(rng)) fillRect(world, x, y, x + 1.0, y + t, -2.0f);
    for (double x = 3.0 + 5.0 * u(rng); x < width_m - 2.0; x += 3.0 + 6.0 * u(rng)) {  // room walls
      const double stop = top - 2.0;
      fillRect(world, x, y, x + t, stop, 3.5f);
      if (u(rng) < 0.6) { const double d = y + 0.5 + (stop - y - 1.5) * u(rng); fillRect(world, x, d, x + t, d + 1.0, -2.0f); }
      if (u(rng) < 0.5) { const double bx = x + 0.5 + 1.5 * u(rng), by = y + 0.5 + (stop - y - 2) * u(rng);
        fillRect(world, bx, by, bx + 0.4 + u(rng), by + 0.4 + u(rng), 3.5f); }
    }
    y = top;
  }
  fillRect(world, 0, 0, width_m, t, 3.5f); fillRect(world, 0, height_m - t, width_m, height_m, 3.5f);
  fillRect(world, 0, 0, t, height_m, 3.5f); fillRect(world, width_m - t, 0, width_m, height_m, 3.5f);
  return world;
}

// Sensor-like damage: gaps in walls, spurious hits, unseen blobs.
void addNoise(OccupancyGrid& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (float& l : g.cells()) {
    if (l > 0.0f && u(rng) < 0.1) l = -2.0f;
    else if (l < 0.0f && u(rng) < 0.002) l = 3.5f;
  }
  for (int i = 0; i < 25; ++i) {
    const double cx = u(rng) * g.width() * kRes, cy = u(rng) * g.height() * kRes, r = 0.5 + 1.5 * u(rng);
    fillRect(g, cx - r, cy - r, cx + r, cy + r, 0.0f);
  }
}

std::vector<Trial> simulatedTrials(int count) {
  std::vector<Trial> trials;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double window = 36.0;  // [m]; turned by any yaw, at most ~1020 cells wide
  for (int i = 0; i < count; ++i) {
    const double overlap = 0.3 + 0.4 * u(rng);
    const double world_w = window * (2.0 - overlap);
    const OccupancyGrid world = officeFloor(world_w, window, rng);
    OccupancyGrid a = resample(world, Pose2::Identity(), static_cast<int>(window / kRes), world.height());
    const Pose2 T_world_b0 = mlm::makePose2(world_w - window, 0.0, 0.0);
    OccupancyGrid b = resample(world, T_world_b0, static_cast<int>(window / kRes), world.height());
    addNoise(a, rng);
    addNoise(b, rng);
    auto [a_turned, T_a0_a] = turned(a, 2.0 * M_PI * u(rng));
    auto [b_turned, T_b0_b] = turned(b, 2.0 * M_PI * u(rng));
    trials.push_back({std::move(a_turned), std::move(b_turned), T_a0_a.inverse() * T_world_b0 * T_b0_b});
  }
  return trials;
}

// Intel crops: grid metres -> pixel of intel.original.png, as an affine map (ground truth file).
Eigen::Matrix3d cropToOriginal(int index, int height) {
  Eigen::Matrix3d grid_to_uv;  // u = x/r - 0.5, v = H - 0.5 - y/r
  grid_to_uv << 1 / kRes, 0, -0.5, 0, -1 / kRes, height - 0.5, 0, 0, 1;
  Eigen::Matrix3d uv_to_xy = Eigen::Matrix3d::Identity();
  if (index == 2) uv_to_xy(0, 2) = 174;
  if (index == 3) uv_to_xy << 0, 1, 0, -1, 0, 580, 0, 0, 1;
  return uv_to_xy * grid_to_uv;
}

std::vector<Trial> intelTrials(const std::string& dir, int rotations) {
  std::vector<OccupancyGrid> grids;
  std::vector<Eigen::Matrix3d> to_original;
  for (int k = 1; k <= 3; ++k) {
    const cv::Mat image = cv::imread(dir + "/intel." + std::to_string(k) + ".png", cv::IMREAD_GRAYSCALE);
    if (image.empty()) return {};
    OccupancyGrid g(kRes, image.cols, image.rows, Pose2::Identity());
    for (int v = 0; v < image.rows; ++v) {
      for (int col = 0; col < image.cols; ++col) {
        const int value = image.at<unsigned char>(v, col);
        g.setLogOdds(CellIndex(col, image.rows - 1 - v), value < 100 ? 3.5f : value > 230 ? -2.0f : 0.0f);
      }
    }
    grids.push_back(std::move(g));
    to_original.push_back(cropToOriginal(k, image.rows));
  }
  std::vector<Trial> trials;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 2.0 * M_PI);
  for (const auto& [i, j] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
    const Eigen::Matrix3d m = to_original[static_cast<std::size_t>(i)].inverse() * to_original[static_cast<std::size_t>(j)];
    Pose2 truth = Pose2::Identity();
    truth.linear() = m.topLeftCorner<2, 2>();
    truth.translation() = m.topRightCorner<2, 1>();
    trials.push_back({grids[static_cast<std::size_t>(i)], grids[static_cast<std::size_t>(j)], truth});
    for (int r = 0; r < rotations; ++r) {
      auto [b, T_b_turned] = turned(grids[static_cast<std::size_t>(j)], u(rng));
      trials.push_back({grids[static_cast<std::size_t>(i)], std::move(b), truth * T_b_turned});
    }
  }
  return trials;
}

struct Summary {
  int trials = 0, successes = 0, wrong_merges = 0;  // wrong_merges: merged, pose off
  double median_rot_deg = 0, median_trans_cells = 0, ms_per_pair = 0;
};
Summary g_sim, g_intel;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void runTrials(benchmark::State& state, const std::vector<Trial>& trials, Summary& summary) {
  if (trials.empty()) { state.SkipWithError("no trials"); return; }
  std::vector<double> rot, trans;
  int successes = 0, wrong_merges = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Trial& trial = trials[i % trials.size()];
    const MapAlignment result = alignMaps(trial.a, trial.b);
    state.PauseTiming();
    if (i < trials.size()) {
      Vector2 centroid = Vector2::Zero();
      double n = 0;
      for (int row = 0; row < trial.b.height(); row += 4) {
        for (int col = 0; col < trial.b.width(); col += 4) {
          if (trial.b.logOdds(CellIndex(col, row)) != 0.0f) { centroid += trial.b.cellCenter(CellIndex(col, row)); n += 1; }
        }
      }
      centroid /= std::max(1.0, n);
      const double r = std::abs(mlm::yawOf(trial.T_a_b.inverse() * result.T_a_b)) * 180.0 / M_PI;
      const double t = (result.T_a_b * centroid - trial.T_a_b * centroid).norm() / kRes;
      if (std::getenv("MLM_BENCH_VERBOSE")) {
        const auto truth = mlm::base_station::acceptanceIndex(trial.a, trial.b, trial.T_a_b);
        std::printf("trial %zu: merged %d w %.3f walls %.3f ov %zu share %.3f | truth w %.3f ov %zu share %.3f | "
                    "rot %.2f trans %.1f %s\n", i, result.merged, result.acceptance_index, result.wall_agreement,
                    result.overlap_cells, result.wall_share, truth.w, truth.overlap(), truth.wallShare(), r, t,
                    result.reason.c_str());
      }
      rot.push_back(r);
      trans.push_back(t);
      successes += result.merged && r < 1.0 && t < 2.0;
      wrong_merges += result.merged && !(r < 1.0 && t < 2.0);
    }
    ++i;
    state.ResumeTiming();
  }
  summary.trials = static_cast<int>(rot.size());
  summary.successes = successes;
  summary.wrong_merges = wrong_merges;
  summary.median_rot_deg = median(rot);
  summary.median_trans_cells = median(trans);
  state.counters["success_pct"] = 100.0 * successes / std::max<std::size_t>(1, rot.size());
  state.counters["rot_err_deg"] = summary.median_rot_deg;
  state.counters["trans_err_cells"] = summary.median_trans_cells;
  state.counters["cells_a"] = static_cast<double>(trials[0].a.cells().size());
  state.counters["cells_b"] = static_cast<double>(trials[0].b.cells().size());
}

const std::vector<Trial>& simulated() {
  static const std::vector<Trial> trials = simulatedTrials(20);
  return trials;
}

void GridMerge_ours(benchmark::State& state) {
  const std::vector<Trial>& trials = simulated();
  runTrials(state, trials, g_sim);
}

void GridMerge_ours_intel(benchmark::State& state) {
  static const std::vector<Trial> trials = [] {
    const char* env = std::getenv("MLM_BENCHDATA_DIR");
    const std::string root = env && *env ? env : MLM_SOURCE_DIR "/../shared/benchdata";
    return intelTrials(root + "/mapmerge_intel_crops", 4);
  }();
  if (trials.empty()) {
    state.SkipWithError("Intel crops absent: set MLM_BENCHDATA_DIR; Intel part skipped");
    return;
  }
  runTrials(state, trials, g_intel);
}

// Pairs of different simulated floors (a of trial i, b of trial i + 1): any merge is false.
int g_unrelated_trials = 0, g_false_merges = 0;
void GridMerge_ours_unrelated(benchmark::State& state) {
  const std::vector<Trial>& trials = simulated();
  std::size_t i = 0;
  int false_merges = 0;
  for (auto _ : state) {
    const Trial& first = trials[i % trials.size()];
    const Trial& second = trials[(i + 1) % trials.size()];
    const MapAlignment result = alignMaps(first.a, second.b);
    state.PauseTiming();
    if (std::getenv("MLM_BENCH_VERBOSE")) {
      std::printf("unrelated %zu: merged %d w %.3f walls %.3f ov %zu share %.3f %s\n", i, result.merged,
                  result.acceptance_index, result.wall_agreement, result.overlap_cells, result.wall_share,
                  result.reason.c_str());
    }
    false_merges += result.merged;
    ++i;
    state.ResumeTiming();
  }
  g_unrelated_trials = static_cast<int>(i);
  g_false_merges = false_merges;
  state.counters["false_merge_pct"] = 100.0 * false_merges / std::max<std::size_t>(1, i);
}

BENCHMARK(GridMerge_ours)->Name("GridMerge/ours")->Iterations(20)->Unit(benchmark::kMillisecond);
BENCHMARK(GridMerge_ours_intel)->Name("GridMerge/ours/intel")->Iterations(15)->Unit(benchmark::kMillisecond);
BENCHMARK(GridMerge_ours_unrelated)->Name("GridMerge/ours/unrelated")->Iterations(10)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& [name, s] : {std::pair{"GridMerge/ours", g_sim}, std::pair{"GridMerge/ours/intel", g_intel}}) {
    if (s.trials == 0) { std::printf("%s: skipped\n", name); continue; }
    std::printf("%s: success %d/%d (%.1f %%), median rotation error %.3f deg, median translation error %.2f cells, "
                "merged with a wrong pose %d\n",
                name, s.successes, s.trials, 100.0 * s.successes / s.trials, s.median_rot_deg, s.median_trans_cells,
                s.wrong_merges);
  }
  if (g_unrelated_trials > 0) {
    std::printf("GridMerge/ours/unrelated: false merges %d/%d\n", g_false_merges, g_unrelated_trials);
  }
  return 0;
}
