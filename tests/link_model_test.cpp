// The link model: signal falls with distance, walls and floor slabs; packets are lost as the
// margin runs out and always inside an outage; the world file's `link` key is checked.
#include "multilevel_mapping/sim/link_model.hpp"

#include "multilevel_mapping/sim/mesh.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

namespace mlm::sim {
namespace {

// Two floors of 20 m x 10 m; on the ground floor a wall across x = 10 and two rooms.
const std::string kWorld = R"(
name: link_world
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [20, 0], [20, 10], [0, 10]]}
  - {id: 1, height_m: 3.0, outline: [[0, 0], [20, 0], [20, 10], [0, 10]], thickness_m: 0.2}
walls:
  - {level: 0, height_m: 2.8, points: [[10, 0], [10, 10]]}
  - {level: 0, height_m: 2.8, points: [[15, 0], [15, 10]]}
robots:
  - {name: f, kind: follower, start: [1, 5, 0], route: [[4, 5]]}
)";

const std::string kLink = R"(
link:
  base_station: [1, 5, 1.0]
  path_loss_exponent: 3.0
  wall_loss_db: 5
  floor_loss_db: 15
  drop_probability: 0.1
  fade_margin_db: 6
  latency_s: 0.05
  latency_jitter_s: 0.01
  outages: [{robot: f, from_s: 60, to_s: 120}]
)";

struct Fixture {
  World world = parseWorld(kWorld + kLink, "link.yaml");
  std::unique_ptr<RayCaster> caster = makeRayCaster(buildWorldMesh(world), RayCasterBackend::kBvh);
  LinkModel model{*world.link, *caster};
};

TEST(LinkModel, CountsTheWallsAndFloorsOnTheLine) {
  Fixture f;
  const LinkQuality same_room = f.model.quality("f", Vector3(5, 5, 0), 0.0);
  EXPECT_EQ(same_room.walls, 0);
  EXPECT_EQ(same_room.floors, 0);
  EXPECT_NEAR(same_room.distance_m, std::hypot(4.0, 0.7), 1e-9);
  const LinkQuality one_wall = f.model.quality("f", Vector3(12, 5, 0), 0.0);
  EXPECT_EQ(one_wall.walls, 1);
  const LinkQuality two_walls = f.model.quality("f", Vector3(18, 5, 0), 0.0);
  EXPECT_EQ(two_walls.walls, 2);
  const LinkQuality upstairs = f.model.quality("f", Vector3(5, 5, 3.0), 0.0);
  EXPECT_EQ(upstairs.floors, 1);
  EXPECT_EQ(upstairs.walls, 0);
  // Each crossing costs its loss on top of the distance.
  const double d = one_wall.distance_m;
  EXPECT_NEAR(one_wall.received_dbm, 20.0 - 40.0 - 30.0 * std::log10(d) - 5.0, 1e-9);
  EXPECT_GT(same_room.margin_db, one_wall.margin_db);
  EXPECT_GT(one_wall.margin_db, two_walls.margin_db);
}

TEST(LinkModel, LosesPacketsAsTheMarginRunsOutAndInOutages) {
  Fixture f;
  const LinkQuality near = f.model.quality("f", Vector3(3, 5, 0), 10.0);
  EXPECT_NEAR(near.delivery_probability, 0.9, 1e-12);
  EXPECT_TRUE(f.model.quality("f", Vector3(3, 5, 0), 60.0).outage);
  EXPECT_FALSE(f.model.quality("f", Vector3(3, 5, 0), 60.0).up());
  EXPECT_TRUE(f.model.quality("f", Vector3(3, 5, 0), 120.0).up());
  EXPECT_FALSE(f.model.quality("other", Vector3(3, 5, 0), 90.0).outage);
  // With a -60 dBm receiver the far room (two walls, 17 m) is out of reach and the middle one
  // (one wall, 11 m) inside the fade margin.
  LinkSpec weak = *f.world.link;
  weak.sensitivity_dbm = -60.0;
  const LinkModel weak_model(weak, *f.caster);
  const LinkQuality far = weak_model.quality("f", Vector3(18, 5, 0), 0.0);
  EXPECT_LT(far.margin_db, 0.0);
  EXPECT_EQ(far.delivery_probability, 0.0);
  // Inside the fade margin the probability falls linearly.
  const LinkQuality mid = weak_model.quality("f", Vector3(12, 5, 0), 0.0);
  ASSERT_GT(mid.margin_db, 0.0);
  ASSERT_LT(mid.margin_db, 6.0);
  EXPECT_NEAR(mid.delivery_probability, 0.9 * mid.margin_db / 6.0, 1e-12);
}

TEST(LinkModel, TransmitDrawsTheSetLossAndLatency) {
  Fixture f;
  const LinkQuality near = f.model.quality("f", Vector3(3, 5, 0), 10.0);
  std::mt19937_64 rng(5);
  int delivered = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const std::optional<double> delay = f.model.transmit(near, rng);
    if (!delay) continue;
    ++delivered;
    EXPECT_GE(*delay, 0.05);
    EXPECT_LT(*delay, 0.06);
  }
  EXPECT_NEAR(static_cast<double>(delivered) / n, 0.9, 0.01);
  const LinkQuality down = f.model.quality("f", Vector3(3, 5, 0), 90.0);
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(f.model.transmit(down, rng));
}

TEST(LinkModel, WorldFileErrorsNameTheKey) {
  const auto error = [](const std::string& link) {
    return test::inputErrorOf([&] { parseWorld(kWorld + link, "link.yaml"); });
  };
  EXPECT_TRUE(test::has(error("link: {}\n"), "link.yaml: link: base_station: required key is missing"));
  EXPECT_TRUE(test::has(error("link: {base_station: [0, 0, 1], drop_probability: 1.0}\n"),
                        "drop_probability: must be in [0, 1)"));
  EXPECT_TRUE(test::has(error("link: {base_station: [0, 0, 1], latency_s: -1}\n"),
                        "latency_s: must be a finite number >= 0"));
  EXPECT_TRUE(test::has(error("link: {base_station: [0, 0], latency_s: 1}\n"),
                        "base_station: expected a list of 3 numbers"));
  EXPECT_TRUE(test::has(error("link: {base_station: [0, 0, 1], range_m: 5}\n"), "range_m"));
  EXPECT_TRUE(test::has(error("link: 5\n"), "link: expected a mapping"));
  EXPECT_TRUE(test::has(
      error("link: {base_station: [0, 0, 1], outages: [{robot: g, from_s: 1, to_s: 2}]}\n"),
      "no robot is named \"g\""));
  EXPECT_TRUE(test::has(
      error("link: {base_station: [0, 0, 1], outages: [{robot: f, from_s: 5, to_s: 2}]}\n"),
      "to_s: must be a finite time after from_s"));
  EXPECT_FALSE(parseWorld(kWorld, "link.yaml").link.has_value());
}

}  // namespace
}  // namespace mlm::sim
