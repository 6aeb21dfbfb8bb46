#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/segment_distance.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>

namespace mlm::sim {
namespace {

// A 10 m x 10 m floor at z = 0 with a 2 x 2 x 1 m box at (5, 5), a 3 m high mezzanine over
// x 0-3, y 0-10, and a ramp rising 1 m from (4, 8) to (9.6713, 8) onto nothing in particular.
World smallWorld() {
  World world;
  world.levels.push_back({0, 0.0, {{0, 0}, {10, 0}, {10, 10}, {0, 10}}, 0.2});
  world.levels.push_back({1, 3.0, {{0, 0}, {3, 0}, {3, 10}, {0, 10}}, 0.2});
  world.levels.push_back({2, 1.0, {{9.6713, 7}, {10, 7}, {10, 9}, {9.6713, 9}}, 1.0});
  world.ramps.push_back({"r", 0, 2, {4, 8}, {9.6713, 8}, 1.6});
  world.boxes.push_back({0, {5, 5}, {2, 2, 1}, 0.0});
  return world;
}

Vector3 randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Vector3 v(normal(rng), normal(rng), normal(rng));
  return v.normalized();
}

// Each backend, for every test of the RayCaster interface.
class RayCasterTest : public ::testing::TestWithParam<RayCasterBackend> {
 protected:
  std::unique_ptr<RayCaster> make(std::vector<Triangle> triangles) const {
    return makeRayCaster(std::move(triangles), GetParam());
  }
};

std::string backendName(const ::testing::TestParamInfo<RayCasterBackend>& info) {
  return info.param == RayCasterBackend::kEmbree ? "embree" : "bvh";
}

INSTANTIATE_TEST_SUITE_P(Backends, RayCasterTest,
                         ::testing::Values(RayCasterBackend::kEmbree, RayCasterBackend::kBvh),
                         backendName);

// Equal to brute force, up to ties: where the two report different triangles, the caster's
// triangle must be hit at the same range (a shared edge or coincident faces).
TEST_P(RayCasterTest, MatchesBruteForceOnRandomRays) {
  const World world = loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
  const auto caster = make(buildWorldMesh(world));
  const BvhRayCaster reference(buildWorldMesh(world));
  ASSERT_GT(caster->triangles().size(), 100u);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> x(-1.0, 21.0), y(-1.0, 16.0), z(-0.5, 3.0);
  int hits = 0;
  int ties = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vector3 origin(x(rng), y(rng), z(rng));
    const Vector3 direction = randomUnit(rng);
    const auto hit = caster->cast(origin, direction, 30.0);
    const auto brute = reference.castBruteForce(origin, direction, 30.0);
    ASSERT_EQ(hit.has_value(), brute.has_value()) << "ray " << i;
    if (!hit) continue;
    ++hits;
    EXPECT_NEAR(hit->range_m, brute->range_m, 1e-6) << "ray " << i;
    EXPECT_TRUE(hit->point.isApprox(origin + brute->range_m * direction, 1e-6)) << "ray " << i;
    if (hit->triangle != brute->triangle) {
      ++ties;
      const BvhRayCaster alone({caster->triangles()[hit->triangle]});
      const auto own = alone.cast(origin, direction, 30.0);
      ASSERT_TRUE(own.has_value()) << "ray " << i;
      EXPECT_NEAR(own->range_m, brute->range_m, 1e-6) << "ray " << i;
      continue;
    }
    EXPECT_EQ(hit->surface, brute->surface) << "ray " << i;
    EXPECT_EQ(hit->level, brute->level) << "ray " << i;
    EXPECT_TRUE(hit->normal.isApprox(brute->normal)) << "ray " << i;
  }
  EXPECT_GT(hits, 2000);
  EXPECT_LT(ties, hits / 50);  // walls overlap at joints and stand on the floor
}

TEST_P(RayCasterTest, CastManyEqualsCast) {
  const World world = loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
  const auto caster = make(buildWorldMesh(world));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> x(0.5, 19.5), y(0.5, 14.5), z(0.1, 2.0);
  // 101 rays: six packets of 16 and a partial one.
  std::vector<Vector3> origins, directions;
  for (int i = 0; i < 101; ++i) {
    origins.emplace_back(x(rng), y(rng), z(rng));
    directions.push_back(randomUnit(rng));
  }
  std::vector<std::optional<RayHit>> hits(origins.size());
  int ties = 0;
  caster->castMany(origins.data(), directions.data(), origins.size(), 8.0, hits.data());
  for (std::size_t i = 0; i < origins.size(); ++i) {
    const auto one = caster->cast(origins[i], directions[i], 8.0);
    ASSERT_EQ(hits[i].has_value(), one.has_value()) << "ray " << i;
    if (!one) continue;
    // A packet may settle a tie (see MatchesBruteForceOnRandomRays) the other way.
    ties += hits[i]->triangle != one->triangle ? 1 : 0;
    EXPECT_NEAR(hits[i]->range_m, one->range_m, 1e-9) << "ray " << i;
  }
  EXPECT_LT(ties, 5);
}

TEST_P(RayCasterTest, HitsABoxExactly) {
  const auto caster = make(buildWorldMesh(smallWorld()));
  const auto side = caster->cast(Vector3(3.5, 5.0, 0.5), Vector3::UnitX(), 10.0);
  ASSERT_TRUE(side.has_value());
  EXPECT_NEAR(side->range_m, 0.5, 1e-12);
  EXPECT_TRUE(side->point.isApprox(Vector3(4.0, 5.0, 0.5)));
  EXPECT_TRUE(side->normal.isApprox(-Vector3::UnitX()));
  EXPECT_EQ(side->surface, SurfaceClass::kObject);
  EXPECT_EQ(caster->triangles()[side->triangle].surface, SurfaceClass::kObject);
  const auto top = caster->cast(Vector3(5.3, 4.6, 2.5), -Vector3::UnitZ(), 10.0);
  ASSERT_TRUE(top.has_value());
  EXPECT_NEAR(top->range_m, 1.5, 1e-12);
  EXPECT_TRUE(top->normal.isApprox(Vector3::UnitZ()));
  const Vector3 diagonal = Vector3(1.0, 1.0, 0.0).normalized();
  const auto corner = caster->cast(Vector3(3.0, 3.5, 0.5), diagonal, 10.0);
  ASSERT_TRUE(corner.has_value());
  EXPECT_NEAR(corner->range_m, std::sqrt(2.0), 1e-12);  // enters at (4, 4.5)
  EXPECT_FALSE(caster->cast(Vector3(3.5, 5.0, 0.5), Vector3::UnitX(), 0.49).has_value());
  // Up from the floor there is nothing over the open part of the room.
  EXPECT_FALSE(caster->cast(Vector3(7.0, 2.0, 0.5), Vector3::UnitZ(), 100.0).has_value());
  const auto floor = caster->cast(Vector3(7.0, 2.0, 0.5), -Vector3::UnitZ(), 100.0);
  ASSERT_TRUE(floor.has_value());
  EXPECT_EQ(floor->surface, SurfaceClass::kFloor);
  EXPECT_EQ(floor->level, 0);
}

TEST_P(RayCasterTest, RangesToTheFloorAndTheRampMatchTheGeometry) {
  const auto caster = make(buildWorldMesh(smallWorld()));
  // Slanted rays onto the floor at z = 0 from 1.7 m up, and onto the 1 m over 5.6713 m ramp.
  const double slope = std::atan2(1.0, 5.6713);
  for (int k = 1; k < 40; ++k) {
    const double down = k * M_PI / 90.0;  // 2 to 78 deg below the horizon
    const Vector3 direction(std::cos(down), 0.0, -std::sin(down));
    const auto floor = caster->cast(Vector3(5.0, 2.0, 1.7), direction, 50.0);
    if (1.7 / std::tan(down) < 4.0) {  // lands before the wall side of the slab at x = 10
      ASSERT_TRUE(floor.has_value()) << k;
      EXPECT_NEAR(floor->range_m, 1.7 / std::sin(down), 1e-3) << k;
    }
    // From above the ramp's foot at (4, 8): the ramp surface is z = (x - 4) tan(slope).
    const double on_ramp_m = 1.7 * std::cos(slope) / std::sin(down + slope);
    if (on_ramp_m * std::cos(down) > 5.6) continue;  // lands beyond the ramp's top edge
    const auto ramp = caster->cast(Vector3(4.0, 8.0, 1.7), direction, 50.0);
    ASSERT_TRUE(ramp.has_value()) << k;
    EXPECT_NEAR(ramp->range_m, on_ramp_m, 1e-3) << k;
    EXPECT_EQ(ramp->surface, SurfaceClass::kRamp) << k;
    EXPECT_GE(caster->triangles()[ramp->triangle].ramp, 0) << k;
  }
}

TEST_P(RayCasterTest, SurfaceHeightOnFloorRampAndUnderASlab) {
  const auto caster = make(buildWorldMesh(smallWorld()));
  EXPECT_NEAR(caster->surfaceHeight(Vector2(7.0, 2.0), 0.0).value(), 0.0, 1e-12);
  // Ramp mid-point: half the rise; the ramp belongs to its lower level.
  const auto mid = caster->surfaceHit(Vector2(0.5 * (4.0 + 9.6713), 8.0), 0.4);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->point.z(), 0.5, 1e-9);
  EXPECT_EQ(mid->surface, SurfaceClass::kRamp);
  EXPECT_EQ(mid->level, 0);
  // Under the mezzanine the robot stays on the ground floor; on it, it stays on it.
  EXPECT_NEAR(caster->surfaceHeight(Vector2(1.5, 5.0), 0.0).value(), 0.0, 1e-12);
  const auto upper = caster->surfaceHit(Vector2(1.5, 5.0), 3.0);
  ASSERT_TRUE(upper.has_value());
  EXPECT_NEAR(upper->point.z(), 3.0, 1e-12);
  EXPECT_EQ(upper->level, 1);
  // Inside a box's footprint the floor is found, not the box.
  EXPECT_NEAR(caster->surfaceHeight(Vector2(5.0, 5.0), 0.0).value(), 0.0, 1e-12);
  EXPECT_FALSE(caster->surfaceHeight(Vector2(12.0, 5.0), 0.0).has_value());
}

TEST_P(RayCasterTest, ConcaveClockwiseOutlineIsTriangulatedFacingUp) {
  World world;
  // An L, clockwise: the notch x 4-10, y 4-10 has no floor.
  world.levels.push_back({0, 0.0, {{0, 0}, {0, 10}, {4, 10}, {4, 4}, {10, 4}, {10, 0}}, 0.2});
  const std::vector<Triangle> mesh = buildWorldMesh(world);
  double top_area = 0.0;
  for (const Triangle& t : mesh) {
    const Vector3 normal = (t.b - t.a).cross(t.c - t.a);
    if (t.surface == SurfaceClass::kFloor) {
      EXPECT_GT(normal.z(), 0.0);
      top_area += 0.5 * normal.norm();
    }
  }
  EXPECT_NEAR(top_area, 64.0, 1e-9);
  const auto caster = make(mesh);
  EXPECT_TRUE(caster->surfaceHeight(Vector2(2.0, 8.0), 0.0).has_value());
  EXPECT_TRUE(caster->surfaceHeight(Vector2(8.0, 2.0), 0.0).has_value());
  EXPECT_FALSE(caster->surfaceHeight(Vector2(8.0, 8.0), 0.0).has_value());
  // The side faces point outwards: from inside the notch the side at x = 4 faces +x.
  const auto side = caster->cast(Vector3(6.0, 6.0, -0.1), -Vector3::UnitX(), 10.0);
  ASSERT_TRUE(side.has_value());
  EXPECT_NEAR(side->range_m, 2.0, 1e-12);
  EXPECT_TRUE(side->normal.isApprox(Vector3::UnitX()));
}

TEST_P(RayCasterTest, EmptyMeshHitsNothing) {
  const auto caster = make({});
  EXPECT_FALSE(caster->cast(Vector3::Zero(), Vector3::UnitX(), 10.0).has_value());
  EXPECT_FALSE(caster->surfaceHeight(Vector2::Zero(), 0.0).has_value());
}

double bruteDistance(const std::vector<Segment2>& segments, const Vector2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& s : segments) best = std::min(best, distanceToSegment(p, s.a, s.b));
  return best;
}

TEST(MeshSliceTest, SliceOfABoxAndDistances) {
  World world;
  world.levels.push_back({0, 0.0, {{0, 0}, {10, 0}, {10, 10}, {0, 10}}, 0.2});
  world.boxes.push_back({0, {5, 5}, {2, 2, 1}, 0.0});
  const std::vector<Segment2> cut = sliceMesh(buildWorldMesh(world), 0.5);
  // The floor slab lies below the plane; each of the box's 4 sides gives 2 segments.
  ASSERT_EQ(cut.size(), 8u);
  for (const Segment2& s : cut) {
    for (const Vector2& p : {s.a, s.b}) {
      const bool on_x_side = std::abs(std::abs(p.x() - 5.0) - 1.0) < 1e-12;
      const bool on_y_side = std::abs(std::abs(p.y() - 5.0) - 1.0) < 1e-12;
      EXPECT_TRUE(on_x_side || on_y_side) << p.transpose();
    }
  }
  const SegmentDistance distance(cut);
  EXPECT_NEAR(distance.distanceM(Vector2(5.0, 5.0)), 1.0, 1e-12);
  EXPECT_NEAR(distance.distanceM(Vector2(8.0, 5.0)), 2.0, 1e-12);
  EXPECT_NEAR(distance.distanceM(Vector2(4.0, 5.3)), 0.0, 1e-12);
  EXPECT_NEAR(distance.distanceM(Vector2(3.0, 3.0)), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(distance.distanceM(Vector2(-20.0, 5.0)), 24.0, 1e-12);
  EXPECT_EQ(SegmentDistance({}).distanceM(Vector2(1, 1)), std::numeric_limits<double>::infinity());
}

TEST(MeshSliceTest, SegmentDistanceMatchesBruteForce) {
  const World world = loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
  const std::vector<Segment2> cut = sliceMesh(buildWorldMesh(world), 0.3);
  ASSERT_GT(cut.size(), 50u);
  const SegmentDistance distance(cut);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> x(-5.0, 25.0), y(-5.0, 20.0);
  for (int i = 0; i < 3000; ++i) {
    const Vector2 p(x(rng), y(rng));
    EXPECT_NEAR(distance.distanceM(p), bruteDistance(cut, p), 1e-12) << p.transpose();
  }
}

}  // namespace
}  // namespace mlm::sim
