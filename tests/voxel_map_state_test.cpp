// The voxel map's and the surface map's checkpoint states: a loaded map goes on exactly as the
// saved one, and a state cut short or corrupt throws InputError and changes nothing.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include "state_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <tuple>
#include <vector>

namespace mlm::leader {
namespace {

using test::expectCutsFail;
using test::load;
using test::stateOf;

std::uint32_t bitsOf(float v) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, 4);
  return bits;
}

// --- VoxelMap ---------------------------------------------------------------------------------

// Points on two walls and a floor seen from `origin`, with noise: a few thousand voxels.
Points roomCloud(const Eigen::Vector3f& origin, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, 0.02f);
  Points points;
  for (int i = 0; i < 1200; ++i) {
    const float a = 8.f * u(rng), b = 3.f * u(rng);
    switch (i % 3) {
      case 0: points.emplace_back(4.f + noise(rng), a - 4.f, b); break;
      case 1: points.emplace_back(a - 4.f, -4.f + noise(rng), b); break;
      default: points.emplace_back(a - 4.f, 2.f * b - 3.f, noise(rng)); break;
    }
  }
  points.emplace_back(NAN, 0.f, 0.f);  // counted as rejected, as in any real cloud
  for (Eigen::Vector3f& p : points) p += origin.cwiseProduct(Eigen::Vector3f(0.2f, 0.2f, 0.f));
  return points;
}

std::vector<std::tuple<int, int, int, std::uint32_t>> sortedVoxels(const VoxelMap& map) {
  std::vector<std::tuple<int, int, int, std::uint32_t>> all;
  for (const Voxel& v : map.voxels()) {
    all.emplace_back(v.index.x(), v.index.y(), v.index.z(), bitsOf(v.log_odds));
  }
  std::sort(all.begin(), all.end());
  return all;
}

// The slots a state holds: after the magic and format.
std::uint64_t capacityOf(const std::vector<std::uint8_t>& state) {
  bytes::Reader in(state.data() + 8, 8, "capacity");
  return in.u64();
}

Eigen::Vector3f originOf(int scan) {
  return Eigen::Vector3f(0.3f * static_cast<float>(scan % 4), -0.2f * static_cast<float>(scan % 3),
                         0.5f);
}

TEST(VoxelMapState, ALoadedMapHoldsTheSameSlotsAndGoesOnAlike) {
  VoxelMap map;
  for (int scan = 0; scan < 3; ++scan) map.insert(roomCloud(originOf(scan), scan), originOf(scan));
  const std::vector<std::uint8_t> state = stateOf(map);

  VoxelMap loaded;
  loaded.insert(roomCloud(originOf(7), 7), originOf(7));  // overwritten whole by the load
  load(loaded, state);
  EXPECT_EQ(stateOf(loaded), state);
  EXPECT_EQ(loaded.size(), map.size());
  EXPECT_EQ(loaded.insertCount(), map.insertCount());
  EXPECT_EQ(sortedVoxels(loaded), sortedVoxels(map));

  // The same further clouds, enough to grow the table: the same slots, log-odds bit for bit.
  for (int scan = 3; scan < 8; ++scan) {
    const Points cloud = roomCloud(originOf(scan), scan);
    const VoxelInsertStats a = map.insert(cloud, originOf(scan));
    const VoxelInsertStats b = loaded.insert(cloud, originOf(scan));
    EXPECT_EQ(a.voxels_created, b.voxels_created);
    EXPECT_EQ(a.voxels_cleared, b.voxels_cleared);
    EXPECT_EQ(a.points_rejected, b.points_rejected);
  }
  EXPECT_GT(capacityOf(stateOf(map)), capacityOf(state));  // the table grew after the load
  EXPECT_EQ(stateOf(loaded), stateOf(map));
  EXPECT_EQ(sortedVoxels(loaded), sortedVoxels(map));
  EXPECT_EQ(loaded.occupiedCount(), map.occupiedCount());
  for (const Voxel& v : map.voxels()) {
    ASSERT_EQ(loaded.isOccupied(v.index), map.isOccupied(v.index));
  }
  EXPECT_FALSE(loaded.logOdds(VoxelIndex(500, 500, 500)).has_value());
}

TEST(VoxelMapState, ACutOrCorruptStateThrowsAndChangesNothing) {
  VoxelMap map;
  for (int scan = 0; scan < 2; ++scan) map.insert(roomCloud(originOf(scan), scan), originOf(scan));
  const std::vector<std::uint8_t> state = stateOf(map);
  VoxelMap target;
  target.insert(roomCloud(originOf(5), 5), originOf(5));
  expectCutsFail(target, state);

  const std::vector<std::uint8_t> before = stateOf(target);
  const auto expectRejected = [&](std::vector<std::uint8_t> bad, const char* why) {
    bytes::Reader in(bad, "corrupt state");
    EXPECT_THROW(target.loadState(in), InputError) << why;
    EXPECT_EQ(stateOf(target), before) << why;
  };
  // Layout: magic and format (8), capacity (8), size (8), stamp (4), then 16 bytes a slot.
  constexpr std::size_t kCapacity = 8, kSize = 16, kSlots = 28;
  std::vector<std::uint8_t> bad = state;
  bad[kCapacity] = 3;  // a power of two >= 4096 plus 3
  expectRejected(bad, "capacity");
  bad = state;
  bad[kSize] ^= 1;
  expectRejected(bad, "size");
  // The first two held slots: the first's log-odds NaN; the second given the first's key.
  std::vector<std::size_t> held;
  for (std::size_t at = kSlots; at < state.size() && held.size() < 2; at += 16) {
    if (!std::all_of(state.begin() + static_cast<std::ptrdiff_t>(at),
                     state.begin() + static_cast<std::ptrdiff_t>(at + 8),
                     [](std::uint8_t b) { return b == 0xff; })) {
      held.push_back(at);
    }
  }
  ASSERT_EQ(held.size(), 2u);
  bad = state;
  const float nan = NAN;
  std::memcpy(&bad[held[0] + 8], &nan, 4);
  expectRejected(bad, "a NaN log-odds");
  bad = state;
  std::copy_n(state.begin() + static_cast<std::ptrdiff_t>(held[0]), 8,
              bad.begin() + static_cast<std::ptrdiff_t>(held[1]));
  expectRejected(bad, "a key held twice");
  bad = state;
  bad[0] = 'X';
  expectRejected(bad, "magic");
}

// --- SurfaceMap -------------------------------------------------------------------------------

// Ground points every 4 cm over [x0, x1) x [y0, y1) at the height of the ramp world: floor at 0
// for x < 6, a 10 deg ramp up to 1 m, a platform at 1 m beyond.
Points rampWorldPoints(double x0, double x1, double y0, double y1, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  const double run = 1.0 / std::tan(10.0 * M_PI / 180.0);
  Points points;
  for (double x = x0 + 0.02; x < x1; x += 0.04) {
    for (double y = y0 + 0.02; y < y1; y += 0.04) {
      const double z = std::clamp((x - 6.0) / run, 0.0, 1.0) + noise(rng);
      points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  }
  return points;
}

Pose3 poseAt(double x, double y, double z) { return makePose3(Vector3(x, y, z), 0, 0, 0); }

// The bucket count a state holds: after the magic and format.
std::uint64_t bucketCount(const std::vector<std::uint8_t>& state) {
  bytes::Reader in(state.data() + 8, 8, "bucket count");
  return in.u64();
}

std::vector<std::uint64_t> cellOrder(const SurfaceMap& map) {
  std::vector<std::uint64_t> order;
  map.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>&) {
    order.push_back(SurfaceMap::packCell(cell));
  });
  return order;
}

void expectPatchesBitEqual(const SurfaceMap& a, const SurfaceMap& b) {
  std::vector<const std::vector<SurfacePatch>*> of_b;
  b.forEachCell([&](const CellIndex&, const std::vector<SurfacePatch>& p) { of_b.push_back(&p); });
  std::size_t i = 0;
  a.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>& pa) {
    ASSERT_LT(i, of_b.size());
    const std::vector<SurfacePatch>& pb = *of_b[i++];
    ASSERT_EQ(pa.size(), pb.size()) << cell.transpose();
    for (std::size_t k = 0; k < pa.size(); ++k) {
      EXPECT_EQ(bitsOf(pa[k].height_m), bitsOf(pb[k].height_m));
      EXPECT_EQ(bitsOf(pa[k].variance_m2), bitsOf(pb[k].variance_m2));
      EXPECT_EQ(bitsOf(pa[k].min_z_m), bitsOf(pb[k].min_z_m));
      EXPECT_EQ(bitsOf(pa[k].max_z_m), bitsOf(pb[k].max_z_m));
      EXPECT_EQ(pa[k].points, pb[k].points);
      EXPECT_EQ(bitsOf(pa[k].mean_xy.x()), bitsOf(pb[k].mean_xy.x()));
      EXPECT_EQ(bitsOf(pa[k].mean_xy.y()), bitsOf(pb[k].mean_xy.y()));
      EXPECT_EQ(pa[k].first_scan, pb[k].first_scan);
      EXPECT_EQ(pa[k].level, pb[k].level);
      EXPECT_EQ(pa[k].ramp, pb[k].ramp);
      EXPECT_EQ(bitsOf(pa[k].slope_rad), bitsOf(pb[k].slope_rad));
    }
  });
  EXPECT_EQ(i, of_b.size());
}

void expectSameLevelsAndRamps(const SurfaceMap& a, const SurfaceMap& b) {
  ASSERT_EQ(a.levels().size(), b.levels().size());
  for (std::size_t i = 0; i < a.levels().size(); ++i) {
    EXPECT_EQ(a.levels()[i].id, b.levels()[i].id);
    EXPECT_EQ(a.levels()[i].height_m, b.levels()[i].height_m);
    EXPECT_EQ(a.levels()[i].cells, b.levels()[i].cells);
    EXPECT_EQ(a.levels()[i].first_scan, b.levels()[i].first_scan);
  }
  ASSERT_EQ(a.ramps().size(), b.ramps().size());
  for (std::size_t i = 0; i < a.ramps().size(); ++i) {
    EXPECT_EQ(a.ramps()[i].levels, b.ramps()[i].levels);
    EXPECT_EQ(a.ramps()[i].cells, b.ramps()[i].cells);
    EXPECT_EQ(a.ramps()[i].slope_rad, b.ramps()[i].slope_rad);
    EXPECT_EQ(a.ramps()[i].start_xy, b.ramps()[i].start_xy);
    EXPECT_EQ(a.ramps()[i].end_xy, b.ramps()[i].end_xy);
    EXPECT_EQ(a.ramps()[i].width_m, b.ramps()[i].width_m);
  }
}

// The robot drives up the ramp world: scans of 3 m stretches ahead of it, overlapping.
struct SurfaceDrive {
  static Points scan(int k) { return rampWorldPoints(1.5 * k, 1.5 * k + 3.0, 0.0, 3.0, k); }
  static Pose3 pose(int k) { return poseAt(1.5 * k, 1.5, k < 4 ? 0.0 : 1.0); }
};

TEST(SurfaceMapState, ALoadedMapIteratesAlikeAndDerivesTheSameLevels) {
  SurfaceMap map;
  for (int k = 0; k < 6; ++k) map.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
  map.deriveLevels();
  ASSERT_GE(map.levels().size(), 1u);
  const std::vector<std::uint8_t> state = stateOf(map);

  SurfaceMap loaded;
  loaded.insert(rampWorldPoints(20, 22, 0, 1, 9), poseAt(21, 0.5, 1));  // overwritten whole
  load(loaded, state);
  EXPECT_EQ(cellOrder(loaded), cellOrder(map));
  expectPatchesBitEqual(map, loaded);
  expectSameLevelsAndRamps(map, loaded);
  EXPECT_EQ(loaded.insertCount(), map.insertCount());
  ASSERT_TRUE(loaded.firstPose());
  EXPECT_TRUE(loaded.firstPose()->isApprox(*map.firstPose(), 0.0));
  EXPECT_EQ(stateOf(loaded), state);

  // Further scans onto the platform and beyond (the table grows its buckets): the same
  // order, patches, levels and ramps.
  for (int k = 6; k < 12; ++k) {
    const SurfaceInsertStats a = map.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
    const SurfaceInsertStats b = loaded.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
    EXPECT_EQ(a.patches_created, b.patches_created);
    EXPECT_EQ(a.patches_merged, b.patches_merged);
  }
  EXPECT_NE(bucketCount(stateOf(map)), bucketCount(state));  // the cells were rehashed
  map.deriveLevels();
  loaded.deriveLevels();
  ASSERT_EQ(map.levels().size(), 2u);
  ASSERT_EQ(map.ramps().size(), 1u);
  EXPECT_EQ(cellOrder(loaded), cellOrder(map));
  expectPatchesBitEqual(map, loaded);
  expectSameLevelsAndRamps(map, loaded);
  EXPECT_EQ(stateOf(loaded), stateOf(map));
}

TEST(SurfaceMapState, AnEmptyMapRoundTrips) {
  SurfaceMap map;
  SurfaceMap loaded;
  load(loaded, stateOf(map));
  EXPECT_EQ(loaded.cellCount(), 0u);
  EXPECT_FALSE(loaded.firstPose());
  for (int k = 0; k < 3; ++k) {
    map.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
    loaded.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
  }
  EXPECT_EQ(cellOrder(loaded), cellOrder(map));
  EXPECT_EQ(stateOf(loaded), stateOf(map));
}

TEST(SurfaceMapState, ACutOrCorruptStateThrowsAndChangesNothing) {
  SurfaceMap map;
  for (int k = 0; k < 5; ++k) map.insert(SurfaceDrive::scan(k), SurfaceDrive::pose(k));
  map.deriveLevels();
  const std::vector<std::uint8_t> state = stateOf(map);
  SurfaceMap target;
  target.insert(SurfaceDrive::scan(8), SurfaceDrive::pose(8));
  target.deriveLevels();
  expectCutsFail(target, state);

  const std::vector<std::uint8_t> before = stateOf(target);
  const auto expectRejected = [&](const std::vector<std::uint8_t>& bad, const char* why) {
    bytes::Reader in(bad, "corrupt state");
    EXPECT_THROW(target.loadState(in), InputError) << why;
    EXPECT_EQ(stateOf(target), before) << why;
  };
  // Layout: magic and format (8), bucket count (8), cells (8), then per cell its key (8), its
  // patch count (8) and 44 bytes a patch.
  std::vector<std::uint8_t> bad = state;
  bad[8] += 1;  // a bucket count that is no prime of the table's policy
  expectRejected(bad, "bucket count");
  bad = state;
  const std::size_t first_patch = 8 + 8 + 8 + 8 + 8;
  const float inf = INFINITY;
  std::memcpy(&bad[first_patch], &inf, 4);
  expectRejected(bad, "an infinite height");
  bad = state;
  std::memset(&bad[first_patch + 16], 0, 4);
  expectRejected(bad, "a patch of no points");
  bad = state;
  bad[4] = 9;
  expectRejected(bad, "format");
}

}  // namespace
}  // namespace mlm::leader
