#include "multilevel_mapping/base_station/grid_merger.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

namespace mlm::base_station {
namespace {

TEST(GridMerger, EmptyInputGivesEmptyGrid) {
  EXPECT_EQ(mergeGrids({}, 0.1).width(), 0);
  const OccupancyGrid empty(0.1, 0, 0, Pose2::Identity());
  EXPECT_EQ(mergeGrids({{&empty, Pose2::Identity()}}, 0.1).width(), 0);
}

TEST(GridMerger, HonoursOriginYawAndPlacement) {
  // A 2 m x 1 m grid whose origin is rotated by 90 degrees, placed with another 90 degrees:
  // a cell at grid (x=1.55, y=0.25) ends up at map (-1.55, -0.25) + placement translation.
  OccupancyGrid grid(0.1, 20, 10, makePose2(0.0, 0.0, M_PI / 2));
  grid.setLogOdds(CellIndex(15, 2), 3.0f);
  const Pose2 T_map_frame = makePose2(5.0, 5.0, M_PI / 2);
  const OccupancyGrid merged = mergeGrids({{&grid, T_map_frame}}, 0.1);
  const Vector2 expected = T_map_frame * grid.cellCenter(CellIndex(15, 2));
  EXPECT_NEAR(expected.x(), 5.0 - 1.55, 1e-9);
  EXPECT_NEAR(expected.y(), 5.0 - 0.25, 1e-9);
  const auto cell = merged.cellAt(expected);
  ASSERT_TRUE(cell.has_value());
  EXPECT_FLOAT_EQ(merged.logOdds(*cell), 3.0f);
  EXPECT_NEAR(yawOf(merged.origin()), 0.0, 1e-12);
  int marked = 0;
  for (float l : merged.cells()) marked += l != 0.0f;
  EXPECT_EQ(marked, 1);
}

TEST(GridMerger, FusesLogOddsWhereGridsOverlap) {
  OccupancyGrid a(0.1, 10, 10, Pose2::Identity());
  OccupancyGrid b(0.1, 10, 10, makePose2(0.5, 0.0, 0.0));
  a.setLogOdds(CellIndex(7, 3), 1.0f);   // centre (0.75, 0.35)
  b.setLogOdds(CellIndex(2, 3), 1.5f);   // centre (0.75, 0.35) too
  a.setLogOdds(CellIndex(8, 3), -1.5f);
  b.setLogOdds(CellIndex(3, 3), -1.0f);
  const OccupancyGrid merged = mergeGrids({{&a, Pose2::Identity()}, {&b, Pose2::Identity()}}, 0.1);
  EXPECT_EQ(merged.width(), 15);
  EXPECT_FLOAT_EQ(merged.logOdds(*merged.cellAt(Vector2(0.75, 0.35))), 2.5f);
  EXPECT_FLOAT_EQ(merged.logOdds(*merged.cellAt(Vector2(0.85, 0.35))), -2.0f);  // clamped
}

TEST(GridMerger, AGridFarAwayIsAnInputErrorNotAnAllocation) {
  const OccupancyGrid near(0.05, 20, 20, Pose2::Identity());
  // 50 km away: the merged grid would hold 10^12 cells.
  const OccupancyGrid far(0.05, 20, 20, makePose2(50000.0, 50000.0, 0.0));
  EXPECT_THROW(mergeGrids({{&near, Pose2::Identity()}, {&far, Pose2::Identity()}}, 0.05,
                          LogOddsModel{}, 1000000),
               InputError);
  EXPECT_EQ(mergeGrids({{&near, Pose2::Identity()}}, 0.05, LogOddsModel{}, 1000000).width(), 20);
}

}  // namespace
}  // namespace mlm::base_station
