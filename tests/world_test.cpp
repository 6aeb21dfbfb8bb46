#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mlm::sim
