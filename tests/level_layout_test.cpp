#include "multilevel_mapping/base_station/level_layout.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace mlm::base_station {
namespace {

std::string errorOf(const std::string& yaml_text) {
  const std::string path = ::testing::TempDir() + "/level_layout_bad.yaml";
  std::ofstream(path) << yaml_text;
  try {
    loadLevelLayout(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}

TEST(LoadLevelLayout, ReadsTwoLevelRamp) {
  const LevelLayout layout =
      loadLevelLayout(std::string(MLM_SOURCE_DIR) + "/sim/worlds/two_level_ramp.yaml");
  ASSERT_EQ(layout.levels.size(), 2u);
  EXPECT_EQ(layout.levels[1].id, 1);
  EXPECT_DOUBLE_EQ(layout.levels[1].height_m, 1.0);
  ASSERT_EQ(layout.levels[1].outline.size(), 4u);
  EXPECT_EQ(layout.levels[1].outline[2], Vector2(19, 14));
  ASSERT_EQ(layout.ramps.size(), 1u);
  const Ramp& ramp = layout.ramps[0];
  EXPECT_EQ(ramp.from_level, 0);
  EXPECT_EQ(ramp.to_level, 1);
  EXPECT_NEAR(ramp.start.x(), 7.3287, 1e-9);
  EXPECT_EQ(ramp.end, Vector2(13.0, 11.5));
  EXPECT_DOUBLE_EQ(ramp.width_m, 1.6);
  ASSERT_NE(layout.find(1), nullptr);
  EXPECT_EQ(layout.find(7), nullptr);
}

TEST(LoadLevelLayout, ReadsMezzanine) {
  const LevelLayout layout =
      loadLevelLayout(std::string(MLM_SOURCE_DIR) + "/sim/worlds/mezzanine.yaml");
  ASSERT_EQ(layout.levels.size(), 2u);
  EXPECT_DOUBLE_EQ(layout.find(1)->height_m, 3.0);
  ASSERT_EQ(layout.ramps.size(), 1u);
  EXPECT_EQ(layout.ramps[0].start, Vector2(27, 15));
  EXPECT_EQ(layout.ramps[0].end, Vector2(12, 15));
  // Both levels cover (3, 12): the mezzanine's footprint over the ground floor.
  EXPECT_TRUE(pointInPolygon(layout.find(0)->outline, Vector2(3, 12)));
  EXPECT_TRUE(pointInPolygon(layout.find(1)->outline, Vector2(3, 12)));
  EXPECT_FALSE(pointInPolygon(layout.find(1)->outline, Vector2(20, 4)));
  // The level by height: the nearest floor.
  EXPECT_EQ(nearestLevel(layout, 0.2), 0);
  EXPECT_EQ(nearestLevel(layout, 2.1), 1);
  EXPECT_FALSE(nearestLevel(LevelLayout{}, 0.0).has_value());
}

TEST(LoadLevelLayout, NamesFileAndKeyOnBadInput) {
  EXPECT_NE(errorOf("name: x\nlevels: [{height_m: 0, outline: [[0,0],[1,0],[1,1]]}]\n")
                .find("levels[0]: id"), std::string::npos);
  const std::string level = "{id: 0, height_m: 0, outline: [[0,0],[4,0],[4,4]]}";
  EXPECT_NE(errorOf("levels: [" + level + "]\nramps: [{from_level: 0, to_level: 3, start: [0,0], "
                    "end: [1,0], width_m: 1}]\n").find("ramps[0]: to_level: level 3 does not exist"),
            std::string::npos);
  EXPECT_NE(errorOf("levels: [{id: 0, height_m: 0, outline: [[0,0],[1,0]]}]").find("outline"),
            std::string::npos);
  EXPECT_NE(errorOf("levels: [" + level + ", " + level + "]").find("levels[1]: id"),
            std::string::npos);
  EXPECT_NE(errorOf("levels: [{id: 0, height_m: 0, outline: [[0,0],[4,0],[4,4]]\n").find(
                "level_layout_bad.yaml"), std::string::npos);
  EXPECT_NE(errorOf("walls: []\n").find("levels"), std::string::npos);
  EXPECT_THROW(loadLevelLayout("/nonexistent/world.yaml"), InputError);
}

TEST(RampGeometry, CoordinatesInsideAndExits) {
  const Ramp ramp{0, 1, Vector2(0, 0), Vector2(4, 0), 2.0};
  const RampCoordinates c = rampCoordinates(ramp, Vector2(1, 0.5));
  EXPECT_DOUBLE_EQ(c.along_m, 1.0);
  EXPECT_DOUBLE_EQ(c.across_m, 0.5);
  EXPECT_TRUE(insideRamp(ramp, Vector2(3.9, -0.9)));
  EXPECT_FALSE(insideRamp(ramp, Vector2(3.9, -1.1)));
  EXPECT_FALSE(insideRamp(ramp, Vector2(-0.1, 0.0)));
  EXPECT_EQ(rampExit(ramp, Vector2(3.8, 0), Vector2(4.2, 0.1)), RampExit::kTop);
  EXPECT_EQ(rampExit(ramp, Vector2(0.2, 0), Vector2(-0.2, 0.3)), RampExit::kFoot);
  EXPECT_EQ(rampExit(ramp, Vector2(2, 0.8), Vector2(2.1, 1.3)), RampExit::kSide);
  // Near a corner: the edge crossed first wins.
  EXPECT_EQ(rampExit(ramp, Vector2(3.9, 0.5), Vector2(4.5, 1.2)), RampExit::kTop);
  EXPECT_EQ(rampEntry(ramp, Vector2(-0.3, 0), Vector2(0.3, 0)), RampExit::kFoot);
}

}  // namespace
}  // namespace mlm::base_station
