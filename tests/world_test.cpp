#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/geometry2d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/simulator.hpp"
#include "multilevel_mapping/sim/world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace mlm::sim {
namespace {

const std::string kSource = "inline.yaml";

// A small valid world; each test breaks one part of it.
const std::string kLevels = R"(
name: small
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [10, 0], [10, 10], [0, 10]]}
  - {id: 1, height_m: 1.0, outline: [[6, 0], [10, 0], [10, 4], [6, 4]], thickness_m: 1.0}
)";
const std::string kRamp = R"(
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [0.5, 2], end: [6, 2], width_m: 1.2}
)";
const std::string kWalls = R"(
walls:
  - {level: 0, points: [[0, 9], [5, 9]]}
boxes:
  - {level: 0, center: [2, 6], size: [1, 1, 1]}
)";
const std::string kRobot = R"(
robots:
  - {name: f, kind: follower, start: [1, 5, 0], route: [[4, 5], [4, 7.5]]}
)";

std::string errorOf(const std::string& yaml) {
  return test::inputErrorOf([&] { parseWorld(yaml, kSource); });
}

// The message names the file, the entry and the problem.
void expectError(const std::string& yaml, const std::string& entry, const std::string& problem) {
  const std::string message = errorOf(yaml);
  EXPECT_NE(message.find(kSource + ": " + entry), std::string::npos) << message;
  EXPECT_NE(message.find(problem), std::string::npos) << message;
}

TEST(WorldTest, LoadsTheDefaultWorld) {
  const World world = loadWorld(MLM_SOURCE_DIR "/sim/worlds/two_level_ramp.yaml");
  EXPECT_EQ(world.name, "two_level_ramp");
  ASSERT_EQ(world.levels.size(), 2u);
  EXPECT_DOUBLE_EQ(world.levels[1].height_m, 1.0);
  ASSERT_EQ(world.ramps.size(), 1u);
  const RampSpec& ramp = world.ramps[0];
  EXPECT_NEAR(ramp.slopeRad(0.0, 1.0) * 180.0 / M_PI, 10.0, 0.01);
  EXPECT_NEAR(ramp.width_m, 1.6, 1e-12);
  ASSERT_EQ(world.robots.size(), 1u);
  EXPECT_EQ(world.robots[0].name, "follower");
  EXPECT_EQ(world.robots[0].kind, RobotKind::kFollower);
  EXPECT_GE(world.boxes.size(), 3u);
}

TEST(WorldTest, ParsesTheSmallWorldWithDefaults) {
  const World world = parseWorld(kLevels + kRamp + kWalls + kRobot, kSource);
  EXPECT_EQ(world.source, kSource);
  EXPECT_DOUBLE_EQ(world.levels[0].thickness_m, 0.2);
  EXPECT_DOUBLE_EQ(world.walls[0].height_m, 2.5);
  EXPECT_DOUBLE_EQ(world.walls[0].thickness_m, 0.1);
  EXPECT_DOUBLE_EQ(world.robots[0].speed_mps, 0.4);
  EXPECT_DOUBLE_EQ(world.robots[0].turn_rate_radps, 0.6);
  EXPECT_EQ(world.robots[0].start_level, 0);
  const OdometryNoise& noise = world.robots[0].odometry_noise;
  EXPECT_DOUBLE_EQ(noise.alpha1, 0.002);
  EXPECT_DOUBLE_EQ(noise.alpha2, 0.0002);
  EXPECT_DOUBLE_EQ(noise.alpha3, 0.002);
  EXPECT_DOUBLE_EQ(noise.alpha4, 0.0002);
  ASSERT_NE(world.findLevel(1), nullptr);
  EXPECT_EQ(world.findLevel(7), nullptr);
}

TEST(WorldTest, MissingFileAndUnknownKeys) {
  EXPECT_THROW(loadWorld("/nonexistent/world.yaml"), InputError);
  expectError(kLevels + kRobot + "colour: red\n", "colour", "unknown key");
  expectError("name: x\n" + kRobot, "levels", "required section is missing");
  expectError(kLevels, "robots", "required section is missing");
  expectError("levels: []\n" + kRobot, "name", "required key is missing");
  expectError(R"(
name: x
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [1, 0], [1, 1]], colour: 3}
)" + kRobot, "levels[0]: colour", "unknown key");
  expectError(R"(
name: x
levels:
  - {id: 0, outline: [[0, 0], [1, 0], [1, 1]]}
)" + kRobot, "levels[0]: height_m", "required key is missing");
}

TEST(WorldTest, RejectsBadLevels) {
  const std::string head = "name: x\nlevels:\n";
  expectError(kLevels + "  - {id: 1, height_m: 2.0, outline: [[0, 0], [1, 0], [1, 1]]}\n" +
                  kRobot,
              "levels[2]: id", "duplicate level id 1");
  expectError(head + "  - {id: 0, height_m: 0, outline: [[0, 0], [1, 0]]}\n" + kRobot,
              "levels[0]: outline", "at least 3 points");
  expectError(head + "  - {id: 0, height_m: 0, outline: [[0, 0], [2, 2], [2, 0], [0, 2]]}\n" +
                  kRobot,
              "levels[0]: outline", "self-intersecting");
  expectError(head + "  - {id: 0, height_m: 0, outline: [[0, 0], [1, 0], [1, 0], [0, 1]]}\n" +
                  kRobot,
              "levels[0]: outline", "repeats point");
  expectError(head + "  - {id: 0, height_m: 0, outline: [[0, 0], [1, 0], [1, 1]], "
                     "thickness_m: -1}\n" + kRobot,
              "levels[0]: thickness_m", "must be positive");
}

TEST(WorldTest, RejectsBadRamps) {
  const auto ramp = [](const std::string& fields) {
    return "ramps:\n  - {name: r, " + fields + "}\n";
  };
  const std::string ok_ends = "start: [0.5, 2], end: [6, 2], width_m: 1.2";
  expectError(kLevels + ramp("from_level: 0, to_level: 3, " + ok_ends) + kRobot,
              "ramps[0]: to_level", "level 3 does not exist");
  expectError(kLevels + ramp("from_level: 4, to_level: 1, " + ok_ends) + kRobot,
              "ramps[0]: from_level", "level 4 does not exist");
  expectError(kLevels + ramp("from_level: 0, to_level: 0, " + ok_ends) + kRobot,
              "ramps[0]: to_level", "equals from_level");
  expectError(kLevels + ramp("from_level: 0, to_level: 1, start: [0.5, 2], end: [6, 2], "
                             "width_m: 0") + kRobot,
              "ramps[0]: width_m", "must be positive");
  expectError(kLevels + ramp("from_level: 0, to_level: 1, start: [6, 2], end: [6, 2], "
                             "width_m: 1") + kRobot,
              "ramps[0]: end", "zero length");
  expectError(kLevels + ramp("from_level: 0, to_level: 1, start: [4, 2], end: [6, 2], "
                             "width_m: 1") + kRobot,
              "ramps[0]: end", "exceeds 20 deg");
  expectError(kLevels + ramp("from_level: 0, to_level: 1, start: [-1, 2], end: [6, 2], "
                             "width_m: 1") + kRobot,
              "ramps[0]: start", "is not on level 0");
  expectError(kLevels + ramp("from_level: 0, to_level: 1, start: [0.5, 6], end: [6, 6], "
                             "width_m: 1") + kRobot,
              "ramps[0]: end", "is not on level 1");
  expectError(kLevels + "ramps:\n  - {name: r, from_level: 0, to_level: 1, end: [6, 2], "
                        "width_m: 1}\n" + kRobot,
              "ramps[0]: start", "required key is missing");
  // Within 0.05 m of the outline counts as on it.
  EXPECT_NO_THROW(parseWorld(kLevels + ramp("from_level: 0, to_level: 1, start: [0.5, 2], "
                                            "end: [5.96, 2], width_m: 1") + kRobot, kSource));
}

TEST(WorldTest, RejectsBadWallsAndBoxes) {
  expectError(kLevels + "walls:\n  - {level: 0, points: [[1, 1]]}\n" + kRobot,
              "walls[0]: points", "at least 2 points");
  expectError(kLevels + "walls:\n  - {level: 5, points: [[1, 1], [2, 2]]}\n" + kRobot,
              "walls[0]: level", "level 5 does not exist");
  expectError(kLevels + "walls:\n  - {level: 0, height_m: -2, points: [[1, 1], [2, 2]]}\n" +
                  kRobot,
              "walls[0]: height_m", "must be positive");
  expectError(kLevels + "walls:\n  - {level: 0, thickness_m: 0, points: [[1, 1], [2, 2]]}\n" +
                  kRobot,
              "walls[0]: thickness_m", "must be positive");
  expectError(kLevels + "boxes:\n  - {level: 0, center: [1, 1], size: [1, -1, 1]}\n" + kRobot,
              "boxes[0]: size", "must be positive");
  expectError(kLevels + "boxes:\n  - {level: 2, center: [1, 1], size: [1, 1, 1]}\n" + kRobot,
              "boxes[0]: level", "level 2 does not exist");
  expectError(kLevels + "boxes:\n  - {level: 0, center: [1, 1], size: [1, 1]}\n" + kRobot,
              "boxes[0]: size", "expected a list of 3 numbers");
}

TEST(WorldTest, RejectsBadRobots) {
  const auto robot = [](const std::string& fields) {
    return kLevels + kRamp + kWalls + "robots:\n  - {" + fields + "}\n";
  };
  expectError(robot("name: f, kind: drone, start: [1, 5, 0], route: [[4, 5]]"),
              "robots[0]: kind", "unknown kind \"drone\"");
  expectError(kLevels + kRobot + "  - {name: f, kind: leader, start: [1, 5, 0], route: [[4, 5]]}\n",
              "robots[1]: name", "duplicate robot name \"f\"");
  expectError(robot("name: f, kind: follower, start: [12, 5, 0], route: [[4, 5]]"),
              "robots[0]: start", "not over a floor or ramp");
  expectError(robot("name: f, kind: follower, start: [8, 2, 0], route: [[4, 5]]"),
              "robots[0]: start", "(8, 2) lies inside the slab of level 1");
  expectError(robot("name: f, kind: follower, start: [2, 8.8, 0], route: [[4, 5]]"),
              "robots[0]: start", "within 0.25 m of walls[0]");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0], route: [[4, 5], [2.6, 6]]"),
              "robots[0]: route", "waypoint 1 (2.6, 6) is within 0.25 m of boxes[0]");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0], route: [[1, 6.7], [3, 6.7]]"),
              "robots[0]: route", "leg to waypoint 1 (3, 6.7) passes within 0.25 m of boxes[0]");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0], route: []"),
              "robots[0]: route", "at least one waypoint");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0]"),
              "robots[0]: route", "required key is missing");
  expectError(robot("name: f, kind: follower, start: [1, 5], route: [[4, 5]]"),
              "robots[0]: start", "expected a list of 3 numbers");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0], route: [[4, 5]], "
                    "odometry_noise: {alpha1: 0.1, alpha9: 1}"),
              "robots[0]: odometry_noise: alpha9", "unknown key");
  expectError(robot("name: f, kind: follower, start: [1, 5, 0], route: [[4, 5]], speed_mps: 0"),
              "robots[0]: speed_mps", "must be positive");
  // A start off the level's outline but on a ramp to it counts as over the ground.
  EXPECT_NO_THROW(parseWorld(robot("name: f, kind: follower, start_level: 1, "
                                   "start: [5.0, 2.0, 0], route: [[8, 2]]"), kSource));
  expectError(robot("name: f, kind: follower, start_level: 1, start: [5.0, 5.0, 0], "
                    "route: [[8, 2]]"),
              "robots[0]: start", "not over a floor or ramp of level 1");
}

const std::string kMaterials = R"(
materials:
  - {name: floor, color: [0.2, 0.3, 0.4], texture: checker, texture_scale_m: 1.5,
     reflectivity: 0.3}
  - {name: ramp, color: [1, 0.5, 0], texture: stripes}
)";

TEST(WorldTest, ReadsMaterialsAndTagsTheMeshWithThem) {
  const World world = parseWorld(kMaterials + R"(
name: small
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [10, 0], [10, 10], [0, 10]], material: floor}
  - {id: 1, height_m: 1.0, outline: [[6, 0], [10, 0], [10, 4], [6, 4]], thickness_m: 1.0}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [0.5, 2], end: [6, 2], width_m: 1.2,
     material: ramp}
walls:
  - {level: 0, points: [[0, 9], [5, 9]], material: floor}
boxes:
  - {level: 0, center: [2, 6], size: [1, 1, 1], material: ramp}
)" + kRobot, kSource);
  ASSERT_EQ(world.materials.size(), 3u);
  EXPECT_EQ(world.materials[0].name, "default");
  const Material& floor = world.materials[1];
  EXPECT_EQ(floor.name, "floor");
  EXPECT_TRUE(floor.color.isApprox(Vector3(0.2, 0.3, 0.4)));
  EXPECT_EQ(floor.texture, Texture::kChecker);
  EXPECT_DOUBLE_EQ(floor.texture_scale_m, 1.5);
  EXPECT_DOUBLE_EQ(floor.reflectivity, 0.3);
  const Material& ramp = world.materials[2];
  EXPECT_EQ(ramp.texture, Texture::kStripes);
  EXPECT_DOUBLE_EQ(ramp.texture_scale_m, Material{}.texture_scale_m);
  EXPECT_DOUBLE_EQ(ramp.reflectivity, Material{}.reflectivity);
  EXPECT_EQ(world.levels[0].material, 1);
  EXPECT_EQ(world.levels[1].material, 0);
  EXPECT_EQ(world.ramps[0].material, 2);
  EXPECT_EQ(world.walls[0].material, 1);
  EXPECT_EQ(world.boxes[0].material, 2);

  // Every face of the ramp (top and sides) carries its index and material; nothing else does.
  int ramp_faces = 0;
  for (const Triangle& triangle : buildWorldMesh(world)) {
    if (triangle.ramp == 0) {
      ++ramp_faces;
      EXPECT_EQ(triangle.material, 2);
      EXPECT_EQ(triangle.level, 0);
    } else {
      EXPECT_EQ(triangle.ramp, -1);
      EXPECT_NE(triangle.surface, SurfaceClass::kRamp);
    }
    if (triangle.surface == SurfaceClass::kObject) {
      EXPECT_EQ(triangle.material, 2);
    }
    if (triangle.surface == SurfaceClass::kFloor) {
      EXPECT_EQ(triangle.material, triangle.level == 0 ? 1 : 0);
    }
  }
  EXPECT_EQ(ramp_faces, 2 + 2 + 2);  // top quad, two side triangles, the face under the top
}

TEST(WorldTest, AMaterialNamedDefaultReplacesTheDefault) {
  const World world = parseWorld(
      "materials:\n  - {name: default, color: [0, 0, 1], reflectivity: 0.9}\n" + kLevels +
          kRobot,
      kSource);
  ASSERT_EQ(world.materials.size(), 1u);
  EXPECT_TRUE(world.materials[0].color.isApprox(Vector3(0, 0, 1)));
  EXPECT_EQ(world.levels[0].material, 0);
}

TEST(WorldTest, RejectsBadMaterials) {
  const auto material = [](const std::string& fields) {
    return "materials:\n  - {" + fields + "}\n" + kLevels + kRobot;
  };
  expectError(material("name: m, color: [0.5, 1.2, 0]"), "materials[0]: color",
              "each of r, g, b must be in [0, 1], got [0.5, 1.2, 0]");
  expectError(material("name: m, color: [0.5, 0.5]"), "materials[0]: color",
              "expected a list of 3 numbers");
  expectError(material("name: m, texture: marble"), "materials[0]: texture",
              "unknown texture \"marble\" (expected plain, checker, stripes or noise)");
  expectError(material("name: m, texture_scale_m: 0"), "materials[0]: texture_scale_m",
              "must be positive");
  expectError(material("name: m, reflectivity: 1.5"), "materials[0]: reflectivity",
              "must be in [0, 1], got 1.5");
  expectError(material("name: m, shininess: 3"), "materials[0]: shininess", "unknown key");
  expectError(material("color: [0, 0, 0]"), "materials[0]: name", "required key is missing");
  expectError("materials:\n  - {name: m}\n  - {name: m}\n" + kLevels + kRobot,
              "materials[1]: name", "duplicate material name \"m\"");
  // An unknown material name is an error that names the entry using it.
  const std::string unknown = "unknown material \"steel\" (declared: default, floor, ramp)";
  expectError(kMaterials + R"(
name: x
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [10, 0], [10, 10], [0, 10]], material: steel}
)" + kRobot, "levels[0]: material", unknown);
  expectError(kMaterials + kLevels + "ramps:\n  - {name: r, from_level: 0, to_level: 1, "
                                     "start: [0.5, 2], end: [6, 2], width_m: 1.2, "
                                     "material: steel}\n" + kRobot,
              "ramps[0]: material", unknown);
  expectError(kMaterials + kLevels + "walls:\n  - {level: 0, points: [[0, 9], [5, 9]], "
                                     "material: steel}\n" + kRobot,
              "walls[0]: material", unknown);
  expectError(kMaterials + kLevels + "boxes:\n  - {level: 0, center: [2, 6], size: [1, 1, 1], "
                                     "material: steel}\n" + kRobot,
              "boxes[0]: material", unknown);
  expectError(kMaterials + kLevels + "pillars:\n  - {level: 0, center: [2, 6], radius_m: 0.2, "
                                     "material: steel}\n" + kRobot,
              "pillars[0]: material", unknown);
}

TEST(WorldTest, ReadsPillarsAsPrismsOfObjects) {
  const World world = parseWorld(kLevels + R"(
pillars:
  - {level: 0, center: [7, 7], radius_m: 0.3}
  - {level: 1, center: [8, 2], radius_m: 0.2, height_m: 1.5, sides: 6}
)" + kRobot, kSource);
  ASSERT_EQ(world.pillars.size(), 2u);
  EXPECT_DOUBLE_EQ(world.pillars[0].height_m, 2.5);
  EXPECT_EQ(world.pillars[0].sides, 12);
  EXPECT_EQ(world.pillars[1].sides, 6);
  int objects = 0;
  double top_m = 0.0;
  for (const Triangle& triangle : buildWorldMesh(world)) {
    if (triangle.surface != SurfaceClass::kObject) continue;
    ++objects;
    for (const Vector3* corner : {&triangle.a, &triangle.b, &triangle.c}) {
      const bool first = (corner->head<2>() - Vector2(7, 7)).norm() < 0.3 + 1e-9;
      const bool second = (corner->head<2>() - Vector2(8, 2)).norm() < 0.2 + 1e-9;
      EXPECT_TRUE(first || second);
      top_m = std::max(top_m, corner->z());
    }
  }
  // Each n-sided prism: n - 2 triangles on top and on the bottom, two per side.
  EXPECT_EQ(objects, (10 + 10 + 24) + (4 + 4 + 12));
  EXPECT_DOUBLE_EQ(top_m, 2.5);  // the 1.5 m pillar stands on the 1.0 m platform
}

TEST(WorldTest, RejectsBadPillarsAndRoutesTooCloseToThem) {
  const auto pillar = [](const std::string& fields) {
    return kLevels + "pillars:\n  - {" + fields + "}\n" + kRobot;
  };
  expectError(pillar("level: 3, center: [7, 7], radius_m: 0.3"), "pillars[0]: level",
              "level 3 does not exist");
  expectError(pillar("level: 0, center: [7, 7], radius_m: 0"), "pillars[0]: radius_m",
              "must be positive");
  expectError(pillar("level: 0, center: [7, 7], radius_m: 0.3, height_m: -1"),
              "pillars[0]: height_m", "must be positive");
  expectError(pillar("level: 0, center: [7, 7], radius_m: 0.3, sides: 2"), "pillars[0]: sides",
              "must be in [3, 256], got 2");
  expectError(pillar("level: 0, center: [7, 7]"), "pillars[0]: radius_m",
              "required key is missing");
  expectError(pillar("level: 0, center: [7, 7], radius: 0.3"), "pillars[0]: radius_m",
              "required key is missing");
  // The route [1, 5] -> [4, 5] -> [4, 7.5]: 0.2 m from a 0.3 m pillar's circle.
  expectError(pillar("level: 0, center: [4.5, 6.5], radius_m: 0.3"), "robots[0]: route",
              "the leg to waypoint 1 (4, 7.5) passes within 0.25 m of pillars[0] (0.2 m)");
  expectError(pillar("level: 0, center: [4, 5], radius_m: 0.3"), "robots[0]: route",
              "waypoint 0 (4, 5) is within 0.25 m of pillars[0] (0 m)");
  EXPECT_NO_THROW(parseWorld(pillar("level: 0, center: [4.6, 6.5], radius_m: 0.3"), kSource));
}

TEST(WorldTest, ReadsSensorSetsWithDefaultsPerKind) {
  const World world = parseWorld(kLevels + R"(
robots:
  - {name: f, kind: follower, start: [1, 5, 0], route: [[4, 5]]}
  - {name: l, kind: leader, start: [1, 6, 0], route: [[4, 6]]}
  - {name: c, kind: follower, start: [1, 7, 0], route: [[4, 7]], sensors: [camera, imu]}
  - {name: n, kind: leader, start: [1, 8, 0], route: [[4, 8]], sensors: []}
)", kSource);
  const SensorSet& f = world.robots[0].sensors;
  EXPECT_TRUE(f.lidar2d && !f.lidar3d && !f.camera && f.imu && f.odometry);
  const SensorSet& l = world.robots[1].sensors;
  EXPECT_TRUE(!l.lidar2d && l.lidar3d && l.camera && l.imu && l.odometry);
  const SensorSet& c = world.robots[2].sensors;
  EXPECT_TRUE(!c.lidar2d && !c.lidar3d && c.camera && c.imu && !c.odometry);
  const SensorSet& n = world.robots[3].sensors;
  EXPECT_FALSE(n.lidar2d || n.lidar3d || n.camera || n.imu || n.odometry);

  const auto robot = [](const std::string& sensors) {
    return kLevels + "robots:\n  - {name: f, kind: follower, start: [1, 5, 0], route: [[4, 5]], "
                     "sensors: " + sensors + "}\n";
  };
  expectError(robot("[lidar2d, sonar]"), "robots[0]: sensors",
              "unknown sensor \"sonar\" (expected lidar2d, lidar3d, camera, imu or odometry)");
  expectError(robot("[imu, imu]"), "robots[0]: sensors", "lists \"imu\" twice");
  expectError(robot("lidar2d"), "robots[0]: sensors", "expected a list of strings");
}

TEST(WorldTest, ReadsCommandDrivenRobots) {
  const World world = parseWorld(kLevels + R"(
robots:
  - {name: a, kind: leader, start: [1, 5, 0], route: cmd_vel}
  - {name: b, kind: follower, start: [1, 7, 0], route: cmd_vel, max_speed_mps: 1.2,
     max_turn_rate_radps: 0.8}
)", kSource);
  const RobotSpec& a = world.robots[0];
  EXPECT_TRUE(a.command_driven);
  EXPECT_TRUE(a.route.empty());
  EXPECT_DOUBLE_EQ(a.max_speed_mps, 0.5);
  EXPECT_DOUBLE_EQ(a.max_turn_rate_radps, 1.0);
  const RobotSpec& b = world.robots[1];
  EXPECT_TRUE(b.command_driven);
  EXPECT_DOUBLE_EQ(b.max_speed_mps, 1.2);
  EXPECT_DOUBLE_EQ(b.max_turn_rate_radps, 0.8);
  EXPECT_FALSE(parseWorld(kLevels + kRobot, kSource).robots[0].command_driven);

  const auto robot = [](const std::string& fields) {
    return kLevels + kWalls + "robots:\n  - {name: f, kind: follower, " + fields + "}\n";
  };
  expectError(robot("start: [1, 5, 0], route: cmd_vel, max_speed_mps: 0"),
              "robots[0]: max_speed_mps", "must be positive");
  expectError(robot("start: [1, 5, 0], route: cmd_vel, max_turn_rate_radps: -1"),
              "robots[0]: max_turn_rate_radps", "must be positive");
  expectError(robot("start: [1, 5, 0], route: joystick"), "robots[0]: route",
              "expected a list of waypoints or cmd_vel, got \"joystick\"");
  expectError(robot("start: [1, 5, 0], route: cmd_vel, speed_mps: 0.3"), "robots[0]: speed_mps",
              "only for a waypoint route, not route: cmd_vel");
  expectError(robot("start: [1, 5, 0], route: [[4, 5]], max_speed_mps: 0.3"),
              "robots[0]: max_speed_mps", "only with route: cmd_vel");
  // The start is still checked.
  expectError(robot("start: [2, 8.8, 0], route: cmd_vel"), "robots[0]: start",
              "within 0.25 m of walls[0]");
}

// kRobot's planned route: 3 m east to waypoint 0 (reached at 7.5 s), a quarter turn (2.618 s)
// and 2.5 m north to waypoint 1: it ends at 16.37 s.
TEST(WorldTest, ReadsAKidnapAndRejectsOneThatCannotHappen) {
  const auto robot = [](const std::string& fields) {
    return kLevels + kWalls + "robots:\n  - {name: f, kind: follower, start: [1, 5, 0], " +
           fields + "}\n";
  };
  const std::string route = "route: [[4, 5], [4, 7.5]], ";
  const World world = parseWorld(robot(route + "kidnap: {at_s: 12.5, to_waypoint: 0}"), kSource);
  ASSERT_TRUE(world.robots[0].kidnap.has_value());
  EXPECT_DOUBLE_EQ(world.robots[0].kidnap->at_s, 12.5);
  EXPECT_EQ(world.robots[0].kidnap->to_waypoint, 0u);
  EXPECT_FALSE(parseWorld(kLevels + kRobot, kSource).robots[0].kidnap.has_value());
  EXPECT_FALSE(parseWorld(robot(route + "kidnap: null"), kSource).robots[0].kidnap.has_value());
  // Reached exactly at at_s still counts.
  EXPECT_NO_THROW(parseWorld(robot(route + "kidnap: {at_s: 7.5, to_waypoint: 0}"), kSource));

  expectError(robot("route: cmd_vel, kidnap: {at_s: 12.5, to_waypoint: 0}"), "robots[0]: kidnap",
              "only for a waypoint route, not route: cmd_vel");
  expectError(robot(route + "kidnap: [12.5, 0]"), "robots[0]: kidnap", "expected a mapping");
  expectError(robot(route + "kidnap: {at_s: 12.5, to_waypoint: 0, again: true}"),
              "robots[0]: kidnap: again", "unknown key");
  expectError(robot(route + "kidnap: {at_s: 12.5}"), "robots[0]: kidnap: to_waypoint",
              "required key is missing");
  expectError(robot(route + "kidnap: {to_waypoint: 0}"), "robots[0]: kidnap: at_s",
              "required key is missing");
  expectError(robot(route + "kidnap: {at_s: 0, to_waypoint: 0}"), "robots[0]: kidnap: at_s",
              "must be positive and finite, got 0");
  expectError(robot(route + "kidnap: {at_s: -3, to_waypoint: 0}"), "robots[0]: kidnap: at_s",
              "must be positive and finite, got -3");
  expectError(robot(route + "kidnap: {at_s: .inf, to_waypoint: 0}"), "robots[0]: kidnap: at_s",
              "must be positive and finite, got inf");
  expectError(robot(route + "kidnap: {at_s: 12.5, to_waypoint: 2}"),
              "robots[0]: kidnap: to_waypoint", "must be a waypoint index in [0, 1], got 2");
  expectError(robot(route + "kidnap: {at_s: 12.5, to_waypoint: -1}"),
              "robots[0]: kidnap: to_waypoint", "must be a waypoint index in [0, 1], got -1");
  expectError(robot(route + "kidnap: {at_s: 12.5, to_waypoint: 0.5}"),
              "robots[0]: kidnap: to_waypoint", "expected an integer");
  expectError(robot(route + "kidnap: {at_s: 5, to_waypoint: 0}"),
              "robots[0]: kidnap: to_waypoint",
              "waypoint 0 (4, 5) is reached only at 7.5 s on the planned route, after at_s 5 s");
  expectError(robot(route + "kidnap: {at_s: 12.5, to_waypoint: 1}"),
              "robots[0]: kidnap: to_waypoint",
              "waypoint 1 (4, 7.5) is reached only at 16.37 s on the planned route, after at_s "
              "12.5 s");
  expectError(robot(route + "kidnap: {at_s: 16.5, to_waypoint: 1}"), "robots[0]: kidnap: at_s",
              "16.5 s is not before the planned route's end at 16.37 s (the kidnap would never "
              "happen)");
}

// Command-driven robots never finish a route: a world can bound its run instead.
TEST(WorldTest, ReadsTheRunTimeLimit) {
  EXPECT_DOUBLE_EQ(parseWorld(kLevels + kRobot, kSource).max_sim_time_s, 0.0);
  EXPECT_DOUBLE_EQ(parseWorld("max_sim_time_s: 120\n" + kLevels + kRobot, kSource).max_sim_time_s,
                   120.0);
  expectError("max_sim_time_s: -1\n" + kLevels + kRobot, "max_sim_time_s", "must not be negative");
}

const char* const kMezzanine = MLM_SOURCE_DIR "/sim/worlds/mezzanine.yaml";

TEST(WorldTest, TheMezzanineHasTwoFloorsOverOnePoint) {
  const World world = loadWorld(kMezzanine);
  ASSERT_EQ(world.levels.size(), 2u);
  const LevelSpec& upper = *world.findLevel(1);
  EXPECT_NEAR(upper.height_m, 3.0, 1e-12);
  EXPECT_NEAR(upper.thickness_m, 0.2, 1e-12);
  const double slope_deg = world.ramps[0].slopeRad(0.0, 3.0) * 180.0 / M_PI;
  EXPECT_LE(slope_deg, 12.0);
  const Simulator sim(world, SimConfig{});
  const Vector2 under(3.0, 13.0);  // in the storage room below and the office above
  EXPECT_NEAR(sim.rayCaster().surfaceHeight(under, 0.0).value_or(-1.0), 0.0, 1e-9);
  EXPECT_NEAR(sim.rayCaster().surfaceHeight(under, 3.0).value_or(-1.0), 3.0, 1e-9);
}

// The rules the built-in worlds keep beyond what the loader checks (sim/worlds/README.md).
class BuiltInWorldTest : public ::testing::TestWithParam<std::string> {
 protected:
  World world_ = loadWorld(MLM_SOURCE_DIR "/sim/worlds/" + GetParam());
};

TEST_P(BuiltInWorldTest, RoutesKeep40CmFromWallsBoxesAndPillars) {
  constexpr double kClearanceM = 0.4;
  for (const RobotSpec& robot : world_.robots) {
    Vector2 from = robot.start_xy;
    for (const Vector2& to : robot.route) {
      double closest = std::numeric_limits<double>::infinity();
      for (const WallSpec& wall : world_.walls) {
        for (std::size_t k = 0; k + 1 < wall.points.size(); ++k) {
          closest = std::min(closest, segmentDistance(from, to, wall.points[k],
                                                      wall.points[k + 1]) - 0.5 * wall.thickness_m);
        }
      }
      for (const BoxSpec& box : world_.boxes) {
        const auto corners = rectangleCorners(box.center, box.size.head<2>(), box.yaw_rad);
        closest = std::min(closest, segmentDistanceToRectangle(from, to, corners));
      }
      for (const PillarSpec& pillar : world_.pillars) {
        closest = std::min(closest, distanceToSegment(pillar.center, from, to) - pillar.radius_m);
      }
      EXPECT_GE(closest, kClearanceM) << robot.name << " on the leg to " << to.transpose();
      from = to;
    }
  }
}

TEST_P(BuiltInWorldTest, RoutesStayOverFloorsOrRamps) {
  const auto over_ground = [this](const Vector2& p) {
    for (const LevelSpec& level : world_.levels) {
      if (pointInPolygon(p, level.outline) || distanceToOutline(p, level.outline) < 1e-9) {
        return true;
      }
    }
    for (const RampSpec& ramp : world_.ramps) {
      const Vector2 along = ramp.end - ramp.start;
      const auto corners = rectangleCorners(0.5 * (ramp.start + ramp.end),
                                            Vector2(along.norm(), ramp.width_m),
                                            std::atan2(along.y(), along.x()));
      if (distanceToRectangle(p, corners) == 0.0) return true;
    }
    return false;
  };
  for (const RobotSpec& robot : world_.robots) {
    Vector2 from = robot.start_xy;
    for (const Vector2& to : robot.route) {
      const int samples = static_cast<int>(std::ceil((to - from).norm() / 0.05));
      for (int i = 0; i <= samples; ++i) {
        const Vector2 p = from + (to - from) * (samples > 0 ? double(i) / samples : 0.0);
        EXPECT_TRUE(over_ground(p)) << robot.name << " at " << p.transpose();
      }
      from = to;
    }
  }
}

// Walls of one level that do not touch leave at least a 1 m doorway between them.
TEST_P(BuiltInWorldTest, GapsBetweenWallsAreAtLeastOneMetre) {
  struct Piece {
    std::size_t wall;
    std::size_t index;
    Segment2 segment;
    double half_thickness_m;
  };
  std::vector<Piece> pieces;
  for (std::size_t w = 0; w < world_.walls.size(); ++w) {
    const WallSpec& wall = world_.walls[w];
    for (std::size_t k = 0; k + 1 < wall.points.size(); ++k) {
      pieces.push_back({w, k, {wall.points[k], wall.points[k + 1]}, 0.5 * wall.thickness_m});
    }
  }
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    for (std::size_t j = i + 1; j < pieces.size(); ++j) {
      const Piece& p = pieces[i];
      const Piece& q = pieces[j];
      if (world_.walls[p.wall].level != world_.walls[q.wall].level) continue;
      const double centres_m = segmentDistance(p.segment.a, p.segment.b, q.segment.a, q.segment.b);
      const double gap_m = centres_m - p.half_thickness_m - q.half_thickness_m;
      if (gap_m <= 0.0) continue;  // joined
      EXPECT_GE(gap_m, 1.0) << "walls[" << p.wall << "] and walls[" << q.wall << "]";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Worlds, BuiltInWorldTest,
                         ::testing::Values("two_level_ramp.yaml", "four_ramps.yaml",
                                           "mezzanine.yaml", "long_corridor.yaml",
                                           "explore_rooms.yaml", "kidnap_rooms.yaml",
                                           "four_robots.yaml", "eight_robots.yaml"));

TEST(WorldTest, EveryBuiltInWorldIsTestedAndHasMaterials) {
  int worlds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(MLM_SOURCE_DIR "/sim/worlds")) {
    if (entry.path().extension() != ".yaml") continue;
    ++worlds;
    const World world = loadWorld(entry.path().string());
    EXPECT_GE(world.materials.size(), 3u) << entry.path();
    for (const RampSpec& ramp : world.ramps) {
      // Ramps stand out from the floors they join, for the camera.
      const Material& ramp_look = world.materials[ramp.material];
      const Material& floor_look = world.materials[world.findLevel(ramp.from_level)->material];
      EXPECT_GT((ramp_look.color - floor_look.color).norm(), 0.3) << entry.path();
    }
  }
  // SimulatorTest drives the waypoint routes to their end; explore_rooms (route: cmd_vel) has
  // none: tests/follower_explore.test drives it.
  EXPECT_EQ(worlds, 8) << "add the new world to BuiltInWorldTest and SimulatorTest";
}

}  // namespace
}  // namespace mlm::sim
