#include "multilevel_mapping/follower/scan_filter.hpp"
#include "multilevel_mapping/sim/noise.hpp"
#include "multilevel_mapping/sim/simulator.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace mlm::follower {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// What the test put into a beam.
enum class Truth : std::uint8_t { kNoHit, kSurface, kIsolated, kMixedPixel, kCluster };

Scan toScan(const sim::Scan2d& simulated) {
  Scan scan;
  scan.stamp_s = simulated.stamp_s;
  scan.angle_min_rad = simulated.angle_min_rad;
  scan.angle_increment_rad = simulated.angle_increment_rad;
  scan.range_min_m = simulated.range_min_m;
  scan.range_max_m = simulated.range_max_m;
  scan.ranges_m = simulated.ranges_m;
  return scan;
}

// The follower's scans every `every` steps along its route (the leaders are left out: their
// 3D LiDAR and camera would take most of the time). Range noise as in config/sim.yaml, and a
// few dropouts.
std::vector<Scan> routeScans(const std::string& world_name, int every) {
  sim::World world = sim::loadWorld(MLM_SOURCE_DIR "/sim/worlds/" + world_name + ".yaml");
  world.robots.erase(std::remove_if(world.robots.begin(), world.robots.end(),
                                    [](const sim::RobotSpec& robot) {
                                      return robot.kind != sim::RobotKind::kFollower;
                                    }),
                     world.robots.end());
  sim::SimConfig config;
  config.seed = 7;
  config.lidar2d.dropout_probability = 0.01;
  sim::Simulator simulator(world, config);
  std::vector<Scan> scans;
  for (int step = 0; !simulator.done(); ++step) {
    const std::vector<sim::RobotFrame> frames = simulator.step();
    if (step % every == 0) scans.push_back(toScan(*frames.front().scan));
  }
  return scans;
}

bool isHit(const Scan& scan, float range) {
  return std::isfinite(range) && range >= scan.range_min_m && range <= scan.range_max_m;
}

double uniform(std::mt19937_64& rng, double low, double high) {
  return low + (high - low) * sim::sampleUniform(rng);
}

// A beam index in [0, n), from the generator's bits only (as std::shuffle is not).
std::size_t uniformIndex(std::mt19937_64& rng, std::size_t n) {
  return std::min(n - 1, static_cast<std::size_t>(uniform(rng, 0.0, static_cast<double>(n))));
}

// kSurface where the scan has a hit, kNoHit elsewhere.
std::vector<Truth> surfaceTruth(const Scan& scan) {
  std::vector<Truth> truth(scan.ranges_m.size(), Truth::kNoHit);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (isHit(scan, scan.ranges_m[i])) truth[i] = Truth::kSurface;
  }
  return truth;
}

// Injected outliers end at least this far short of the surface behind them: closer, they are
// indistinguishable from range noise (20 sigma of config/sim.yaml) and harmless to matching.
constexpr double kMinGapM = 0.2;

// A scan with outliers put in, and what each beam holds.
struct InjectedScan {
  Scan scan;
  std::vector<Truth> truth;
};

// Puts into `clean`: mixed pixels on the first beam past depth edges of at least 0.5 m (range
// between its two neighbours'), isolated returns short of the surface or in free space, and
// two clusters of 3-6 adjacent beams whose ranges scatter by +-0.3 m around a point in free
// space. Injected beams keep two beams away from each other.
InjectedScan injectOutliers(const Scan& clean, std::mt19937_64& rng) {
  InjectedScan out{clean, surfaceTruth(clean)};
  std::vector<float>& r = out.scan.ranges_m;
  const std::size_t n = r.size();
  // Whether beams [first, last] and two on either side are untouched.
  const auto untouched = [&](std::size_t first, std::size_t last) {
    if (first < 2 || last + 2 >= n) return false;
    for (std::size_t i = first - 2; i <= last + 2; ++i) {
      if (out.truth[i] != Truth::kSurface && out.truth[i] != Truth::kNoHit) return false;
    }
    return true;
  };
  const auto trueRange = [&](std::size_t i) {
    return out.truth[i] == Truth::kSurface ? double{r[i]} : clean.range_max_m;
  };

  std::vector<std::size_t> edges;  // beams right past a depth edge, their far side continuing
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (!isHit(clean, r[i - 1]) || !isHit(clean, r[i]) || !isHit(clean, r[i + 1])) continue;
    const double before = std::abs(r[i] - r[i - 1]);
    const double after = std::abs(r[i + 1] - r[i]);
    if ((before >= 0.5 && after < 0.1) || (after >= 0.5 && before < 0.1)) edges.push_back(i);
  }
  for (std::size_t k = edges.size(); k > 1; --k) {
    std::swap(edges[k - 1], edges[uniformIndex(rng, k)]);  // Fisher-Yates
  }
  int mixed = 0;
  for (const std::size_t i : edges) {
    if (mixed == 4 || !untouched(i, i)) continue;
    r[i] = static_cast<float>(r[i - 1] + uniform(rng, 0.2, 0.8) * (r[i + 1] - r[i - 1]));
    out.truth[i] = Truth::kMixedPixel;
    ++mixed;
  }
  for (int placed = 0, tries = 0; placed < 15 && tries < 1000; ++tries) {
    const std::size_t i = uniformIndex(rng, n);
    const double far = trueRange(i) - kMinGapM;
    if (!untouched(i, i) || far <= clean.range_min_m) continue;
    r[i] = static_cast<float>(uniform(rng, clean.range_min_m, far));
    out.truth[i] = Truth::kIsolated;
    ++placed;
  }
  for (int placed = 0, tries = 0; placed < 2 && tries < 1000; ++tries) {
    const auto size = static_cast<std::size_t>(uniform(rng, 3.0, 7.0));
    const std::size_t first = uniformIndex(rng, n);
    if (first + size > n || !untouched(first, first + size - 1)) continue;
    double nearest = clean.range_max_m;
    for (std::size_t i = first; i < first + size; ++i) nearest = std::min(nearest, trueRange(i));
    if (nearest - kMinGapM - 0.3 <= clean.range_min_m + 0.3) continue;
    const double centre = uniform(rng, clean.range_min_m + 0.3, nearest - kMinGapM - 0.3);
    for (std::size_t i = first; i < first + size; ++i) {
      r[i] = static_cast<float>(centre + uniform(rng, -0.3, 0.3));
      out.truth[i] = Truth::kCluster;
    }
    ++placed;
  }
  return out;
}

// Beams under any of the result's counts: every beam, once.
std::size_t counted(const ScanFilterResult& result) {
  return result.kept + result.invalid + result.isolated + result.cluster + result.mixed_pixel +
         result.thinned;
}

// Kept and total beams per kind of truth.
struct Tally {
  std::array<std::size_t, 5> total{};
  std::array<std::size_t, 5> kept{};

  void add(const std::vector<Truth>& truth, const ScanFilterResult& result) {
    for (std::size_t i = 0; i < truth.size(); ++i) {
      ++total[static_cast<std::size_t>(truth[i])];
      kept[static_cast<std::size_t>(truth[i])] += result.keep[i];
    }
  }
  std::size_t totalOf(Truth kind) const { return total[static_cast<std::size_t>(kind)]; }
  std::size_t keptOf(Truth kind) const { return kept[static_cast<std::size_t>(kind)]; }
  std::size_t spurious() const {
    return totalOf(Truth::kIsolated) + totalOf(Truth::kMixedPixel) + totalOf(Truth::kCluster);
  }
  std::size_t spuriousRemoved() const {
    return spurious() - keptOf(Truth::kIsolated) - keptOf(Truth::kMixedPixel) -
           keptOf(Truth::kCluster);
  }
  double keptPercent(Truth kind) const {
    return 100.0 * static_cast<double>(keptOf(kind)) / static_cast<double>(totalOf(kind));
  }
};

class ScanFilterOnWorld : public ::testing::TestWithParam<std::string> {};

TEST_P(ScanFilterOnWorld, RemovesInjectedOutliersAndKeepsTheSurfaces) {
  const std::vector<Scan> scans = routeScans(GetParam(), 20);
  ASSERT_GE(scans.size(), 50u);
  const ScanFilterConfig config;
  std::mt19937_64 rng(42);
  Tally injected;
  Tally clean;
  double seconds = 0.0;
  for (const Scan& scan : scans) {
    const InjectedScan input = injectOutliers(scan, rng);
    const auto start = std::chrono::steady_clock::now();
    const ScanFilterResult result = filterScan(input.scan, config);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(result.keep.size(), scan.ranges_m.size());
    EXPECT_EQ(counted(result), scan.ranges_m.size());
    injected.add(input.truth, result);
    clean.add(surfaceTruth(scan), filterScan(scan, config));
  }
  const double removed_percent = 100.0 * static_cast<double>(injected.spuriousRemoved()) /
                                 static_cast<double>(injected.spurious());
  std::cout << std::fixed << std::setprecision(2) << GetParam() << ", " << scans.size()
            << " scans: surface points kept " << injected.keptPercent(Truth::kSurface)
            << " % of " << injected.totalOf(Truth::kSurface) << " (without outliers "
            << clean.keptPercent(Truth::kSurface) << " %); spurious removed " << removed_percent
            << " % of " << injected.spurious() << " (isolated "
            << 100.0 - injected.keptPercent(Truth::kIsolated) << " %, mixed pixels "
            << 100.0 - injected.keptPercent(Truth::kMixedPixel) << " %, clusters "
            << 100.0 - injected.keptPercent(Truth::kCluster) << " %); "
            << 1e6 * seconds / static_cast<double>(scans.size()) << " us per scan\n";
  EXPECT_GE(injected.keptPercent(Truth::kSurface), 99.0);
  EXPECT_GE(removed_percent, 95.0);
  EXPECT_EQ(injected.keptOf(Truth::kNoHit), 0u);
}

INSTANTIATE_TEST_SUITE_P(Worlds, ScanFilterOnWorld,
                         ::testing::Values("two_level_ramp", "four_ramps", "mezzanine",
                                           "long_corridor"));

// A scan of `beams` beams from `angle_min_rad`, `increment_rad` apart, ranges from `range_at`
// (of the beam angle), between 0.1 m and 30 m.
Scan makeScan(double angle_min_rad, double increment_rad, int beams,
              const std::function<double(double)>& range_at) {
  Scan scan;
  scan.angle_min_rad = angle_min_rad;
  scan.angle_increment_rad = increment_rad;
  scan.range_min_m = 0.1;
  scan.range_max_m = 30.0;
  for (int i = 0; i < beams; ++i) {
    scan.ranges_m.push_back(static_cast<float>(range_at(angle_min_rad + i * increment_rad)));
  }
  return scan;
}

// Range to the walls of the square room [-4, 4]^2 from (0.5, 0.3).
double roomRange(double angle) {
  const Vector2 origin(0.5, 0.3);
  const Vector2 d(std::cos(angle), std::sin(angle));
  double t = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 2; ++axis) {
    if (std::abs(d[axis]) < 1e-12) continue;
    t = std::min(t, ((d[axis] > 0 ? 4.0 : -4.0) - origin[axis]) / d[axis]);
  }
  return t;
}

constexpr double kDeg = M_PI / 180.0;

TEST(ScanFilter, EmptyScanGivesAnEmptyMask) {
  const ScanFilterResult result = filterScan(Scan{}, ScanFilterConfig{});
  EXPECT_TRUE(result.keep.empty());
  EXPECT_EQ(counted(result), 0u);
}

TEST(ScanFilter, KeepsNothingOfAScanWithoutReturns) {
  const Scan scan = makeScan(-M_PI, 0.5 * kDeg, 720, [](double) { return kInf; });
  const ScanFilterResult result = filterScan(scan, ScanFilterConfig{});
  ASSERT_EQ(result.keep.size(), 720u);
  EXPECT_EQ(std::count(result.keep.begin(), result.keep.end(), 1), 0);
  EXPECT_EQ(result.invalid, 720u);
  EXPECT_EQ(result.kept, 0u);
}

TEST(ScanFilter, NeverKeepsBeamsWithoutAFiniteHitInRange) {
  Scan scan = makeScan(-M_PI, 0.5 * kDeg, 720, roomRange);
  const std::vector<std::size_t> bad = {0, 10, 100, 200, 300, 400, 719};
  scan.ranges_m[0] = kNaN;
  scan.ranges_m[10] = kNaN;
  scan.ranges_m[100] = kInf;
  scan.ranges_m[200] = -kInf;
  scan.ranges_m[300] = 0.05f;  // closer than range_min_m
  scan.ranges_m[400] = 40.0f;  // beyond range_max_m
  scan.ranges_m[719] = -kInf;
  const ScanFilterResult result = filterScan(scan, ScanFilterConfig{});
  for (const std::size_t i : bad) EXPECT_EQ(result.keep[i], 0) << "beam " << i;
  EXPECT_EQ(result.invalid, bad.size());
  EXPECT_EQ(result.kept, 720u - bad.size());  // the room's walls
  EXPECT_EQ(counted(result), 720u);
}

TEST(ScanFilter, HandlesScansOfOneToThreeBeams) {
  // A wall 3 m ahead, beams 10 deg apart: three points 0.5 m apart on one line.
  const auto wall = [](double angle) { return 3.0 / std::cos(angle); };
  const ScanFilterResult straight = filterScan(makeScan(-10 * kDeg, 10 * kDeg, 3, wall), {});
  EXPECT_EQ(straight.keep, (std::vector<std::uint8_t>{1, 1, 1}));
  // The middle one at half the range: it is not kept.
  Scan outlier = makeScan(-10 * kDeg, 10 * kDeg, 3, wall);
  outlier.ranges_m[1] = 1.5f;
  const ScanFilterResult with_outlier = filterScan(outlier, {});
  EXPECT_EQ(with_outlier.keep[1], 0);
  EXPECT_EQ(counted(with_outlier), 3u);
  // NaN in the middle, and a single beam: too little to tell a surface; no crash.
  Scan gap = makeScan(-10 * kDeg, 10 * kDeg, 3, wall);
  gap.ranges_m[1] = kNaN;
  const ScanFilterResult with_gap = filterScan(gap, {});
  EXPECT_EQ(with_gap.keep[1], 0);
  EXPECT_EQ(counted(with_gap), 3u);
  const ScanFilterResult single = filterScan(makeScan(0.0, 10 * kDeg, 1, wall), {});
  EXPECT_EQ(single.keep, (std::vector<std::uint8_t>{0}));
  EXPECT_EQ(single.isolated, 1u);
}

TEST(ScanFilter, SurvivesCoincidentPoints) {
  Scan scan = makeScan(-M_PI, 0.5 * kDeg, 720, [](double) { return 0.0; });
  scan.range_min_m = 0.0;  // every beam at the sensor itself
  ScanFilterConfig config;
  config.thin_spacing_m = 0.05;
  const ScanFilterResult result = filterScan(scan, config);
  EXPECT_EQ(counted(result), 720u);
  EXPECT_LE(result.kept, 1u);  // thinned down to one at most
}

// A wall 5 m ahead (x = 5), a box face at x = 3 over 10-20 deg, a mixed pixel on the first beam
// past the box, an isolated return and a scattered cluster.
TEST(ScanFilter, CountsEachRemovedPointUnderItsReason) {
  const double increment = 0.5 * kDeg;
  const auto scene = [](double angle) {
    const double x = angle >= 10 * kDeg - 1e-9 && angle <= 20 * kDeg + 1e-9 ? 3.0 : 5.0;
    return x / std::cos(angle);
  };
  Scan scan = makeScan(-60 * kDeg, increment, 241, scene);
  const auto beam = [&](double angle_deg) {
    return static_cast<std::size_t>(std::lround((angle_deg + 60.0) / 0.5));
  };
  scan.ranges_m[beam(20.5)] = 4.2f;  // between 3.19 m (box) and 5.36 m (wall)
  scan.ranges_m[beam(-40)] = 2.0f;
  const float cluster[] = {2.50f, 2.56f, 2.90f, 2.20f, 2.26f};  // two pairs and one alone
  for (int k = 0; k < 5; ++k) scan.ranges_m[beam(-20) + k] = cluster[k];
  const ScanFilterResult result = filterScan(scan, ScanFilterConfig{});
  EXPECT_EQ(result.mixed_pixel, 1u);
  EXPECT_EQ(result.isolated, 2u);
  EXPECT_EQ(result.cluster, 4u);
  EXPECT_EQ(result.kept, 241u - 7u);
  EXPECT_EQ(result.keep[beam(20.5)], 0);
  EXPECT_EQ(result.keep[beam(20.0)], 1);  // the box's edge
  EXPECT_EQ(result.keep[beam(21.0)], 1);  // the wall behind it
}

// A corridor wall 1 m to the side, seen from 2 deg to 60 deg off its direction: far out the
// returns lie metres apart and link to nothing, but they continue the line of their neighbours.
TEST(ScanFilter, KeepsAWallSeenAtAGrazingAngle) {
  std::mt19937_64 rng(5);
  const Scan scan = makeScan(2 * kDeg, 0.5 * kDeg, 117, [&](double angle) {
    return 1.0 / std::sin(angle) + 0.01 * sim::sampleStandardNormal(rng);
  });
  const ScanFilterResult result = filterScan(scan, ScanFilterConfig{});
  EXPECT_EQ(result.kept, 117u);
}

TEST(ScanFilter, ThinsOnlyWherePointsAreDenserThanTheTarget) {
  ScanFilterConfig config;
  // A wall 1 m ahead, beams 0.25 deg (4.4 mm) apart.
  const Scan near = makeScan(-30 * kDeg, 0.25 * kDeg, 241,
                             [](double angle) { return 1.0 / std::cos(angle); });
  EXPECT_EQ(filterScan(near, config).thinned, 0u);  // off by default
  config.thin_spacing_m = 0.05;
  const ScanFilterResult result = filterScan(near, config);
  EXPECT_GT(result.thinned, 200u);
  const auto point = [&](std::size_t i) -> Vector2 {
    const double angle = near.angle_min_rad + static_cast<double>(i) * near.angle_increment_rad;
    return Vector2(std::cos(angle), std::sin(angle)) * double{near.ranges_m[i]};
  };
  std::size_t previous = 0;
  ASSERT_EQ(result.keep[0], 1);
  for (std::size_t i = 1; i < result.keep.size(); ++i) {
    if (!result.keep[i]) continue;
    const double gap = (point(i) - point(previous)).norm();
    EXPECT_GE(gap, 0.05) << "beam " << i;
    EXPECT_LE(gap, 0.05 + 0.01) << "beam " << i;
    previous = i;
  }
  // 10 m away the beams are 87 mm apart: nothing to thin.
  const Scan far = makeScan(-30 * kDeg, 0.5 * kDeg, 121,
                            [](double angle) { return 10.0 / std::cos(angle); });
  EXPECT_EQ(filterScan(far, config).thinned, 0u);
}

TEST(ScanFilter, LoadsConfigAndRejectsUnknownKeysAndBadValues) {
  ConfigReader reader = ConfigReader::fromString(
      "min_spacing_m: 0.02\nlink_spacing_factor: 2.5\nlink_noise_m: 0.03\nmax_link_beams: 3\n"
      "min_cluster_points: 10\nmin_object_size_m: 0.4\nline_tolerance_m: 0.04\n"
      "line_run_beams: 5\nmixed_pixel_jump_factor: 3\nthin_spacing_m: 0.05\n",
      "filter.yaml");
  ScanFilterConfig config;
  loadScanFilterConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.min_spacing_m, 0.02);
  EXPECT_DOUBLE_EQ(config.link_spacing_factor, 2.5);
  EXPECT_DOUBLE_EQ(config.link_noise_m, 0.03);
  EXPECT_EQ(config.max_link_beams, 3);
  EXPECT_EQ(config.min_cluster_points, 10);
  EXPECT_DOUBLE_EQ(config.min_object_size_m, 0.4);
  EXPECT_DOUBLE_EQ(config.line_tolerance_m, 0.04);
  EXPECT_EQ(config.line_run_beams, 5);
  EXPECT_DOUBLE_EQ(config.mixed_pixel_jump_factor, 3.0);
  EXPECT_DOUBLE_EQ(config.thin_spacing_m, 0.05);

  const auto errorOf = [](const std::string& yaml) {
    return test::inputErrorOf([&] {
      ConfigReader r = ConfigReader::fromString(yaml, "filter.yaml");
      ScanFilterConfig c;
      loadScanFilterConfig(r, c);
    });
  };
  const std::string unknown = errorOf("thin_spacing: 0.05\n");
  EXPECT_TRUE(test::has(unknown, "filter.yaml") && test::has(unknown, "thin_spacing")) << unknown;
  for (const std::string bad :
       {"min_spacing_m: 0", "link_spacing_factor: -1", "link_noise_m: -0.1", "max_link_beams: 0",
        "min_cluster_points: 0", "min_object_size_m: -1", "line_tolerance_m: -0.01",
        "line_run_beams: 2", "line_run_beams: 17", "mixed_pixel_jump_factor: 0",
        "thin_spacing_m: -0.05"}) {
    const std::string key = bad.substr(0, bad.find(':'));
    EXPECT_TRUE(test::has(errorOf(bad + "\n"), key)) << bad << ": " << errorOf(bad + "\n");
  }
}

}  // namespace
}  // namespace mlm::follower
