#include "multilevel_mapping/common/occupancy_grid.hpp"

#include <gtest/gtest.h>

namespace mlm {
namespace {

TEST(OccupancyGrid, CellLookupHonoursOriginYaw) {
  // Grid rotated by 90 degrees: its x axis points along the frame's y axis.
  const OccupancyGrid grid(0.1, 20, 10, makePose2(1.0, 2.0, M_PI / 2));
  const auto cell = grid.cellAt(Vector2(1.0 - 0.25, 2.0 + 0.55));
  ASSERT_TRUE(cell.has_value());
  EXPECT_EQ(cell->x(), 5);
  EXPECT_EQ(cell->y(), 2);
  const Vector2 center = grid.cellCenter(*cell);
  EXPECT_NEAR(center.x(), 1.0 - 0.25, 1e-9);
  EXPECT_NEAR(center.y(), 2.0 + 0.55, 1e-9);
  EXPECT_FALSE(grid.cellAt(Vector2(1.5, 2.5)).has_value());  // behind the grid's y axis
}

TEST(OccupancyGrid, RejectsBadGeometry) {
  EXPECT_THROW(OccupancyGrid(0.0, 10, 10, Pose2::Identity()), std::invalid_argument);
  EXPECT_THROW(OccupancyGrid(0.1, -1, 10, Pose2::Identity()), std::invalid_argument);
}

TEST(OccupancyGrid, BeamClearsCrossedCellsAndMarksEnd) {
  OccupancyGrid grid(0.1, 50, 50, Pose2::Identity());
  const LogOddsModel model;
  grid.insertBeam(Vector2(0.05, 0.05), Vector2(2.05, 0.05), true, model);
  for (int col = 0; col < 20; ++col) {
    EXPECT_EQ(grid.state(CellIndex(col, 0)), CellState::kUnknown) << col;  // one miss: p = 0.4
    EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(col, 0)), model.miss) << col;
  }
  EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(20, 0)), model.hit);
  EXPECT_EQ(grid.state(CellIndex(20, 0)), CellState::kOccupied);
  EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(21, 0)), 0.0f);
  EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(10, 1)), 0.0f);
}

TEST(OccupancyGrid, DiagonalBeamLeavesNoGap) {
  OccupancyGrid grid(1.0, 10, 10, Pose2::Identity());
  grid.insertBeam(Vector2(0.5, 0.5), Vector2(8.5, 6.5), false, LogOddsModel{});
  // The traversal is 4-connected: every step changes one index by one, so consecutive cells
  // share an edge. Count them: |dx| + |dy| + 1 cells from start to end.
  int touched = 0;
  for (float l : grid.cells()) touched += l != 0.0f;
  EXPECT_EQ(touched, 8 + 6 + 1);
}

TEST(OccupancyGrid, RepeatedUpdatesClamp) {
  OccupancyGrid grid(0.1, 10, 10, Pose2::Identity());
  const LogOddsModel model;
  for (int i = 0; i < 100; ++i) grid.insertBeam(Vector2(0.05, 0.05), Vector2(0.55, 0.05), true, model);
  EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(5, 0)), model.clamp_max);
  EXPECT_FLOAT_EQ(grid.logOdds(CellIndex(2, 0)), model.clamp_min);
  EXPECT_EQ(grid.state(CellIndex(2, 0)), CellState::kFree);
}

TEST(OccupancyGrid, BeamOutsideTheGridIsClipped) {
  OccupancyGrid grid(0.1, 10, 10, Pose2::Identity());
  grid.insertBeam(Vector2(-5.0, 0.55), Vector2(5.0, 0.55), true, LogOddsModel{});
  for (int col = 0; col < 10; ++col) EXPECT_LT(grid.logOdds(CellIndex(col, 5)), 0.0f);
}

TEST(OccupancyGrid, GrowKeepsCellsAtTheirPlace) {
  OccupancyGrid grid(0.5, 4, 4, makePose2(10.0, 0.0, 0.3), 2, 1.5);
  const Vector2 marked_in_frame = grid.cellCenter(CellIndex(1, 2));
  grid.setLogOdds(CellIndex(1, 2), 2.0f);
  grid.growToInclude(Vector2(-3.0, -1.0), Vector2(1.0, 4.0), 1, 4);
  EXPECT_EQ(grid.width() % 4, 0);
  EXPECT_GE(grid.width(), 4 + 8);
  const auto cell = grid.cellAt(marked_in_frame);
  ASSERT_TRUE(cell.has_value());
  EXPECT_FLOAT_EQ(grid.logOdds(*cell), 2.0f);
  EXPECT_NEAR(yawOf(grid.origin()), 0.3, 1e-12);
  EXPECT_EQ(grid.level(), 2);
  EXPECT_DOUBLE_EQ(grid.levelHeight(), 1.5);
  // Growing to a box already inside changes nothing.
  const int width = grid.width();
  grid.growToInclude(Vector2(0.0, 0.0), Vector2(0.5, 0.5), 0);
  EXPECT_EQ(grid.width(), width);
}

}  // namespace
}  // namespace mlm
