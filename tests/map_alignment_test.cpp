// Unknown-start alignment of two grids: synthetic buildings of wall segments, seen partly by two
// grids placed at known poses.
#include "multilevel_mapping/base_station/map_alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace mlm::base_station {
namespace {

struct Wall {
  Vector2 a, b;
};

// A floor plan: walls, the free inside of the building, and the box that a robot saw.
struct Building {
  std::vector<Wall> walls;
  Vector2 inside_min, inside_max;  // [m] in the world frame
};

double distanceToSegment(const Vector2& p, const Wall& w) {
  const Vector2 e = w.b - w.a;
  const double t = std::clamp((p - w.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (w.a + t * e - p).norm();
}

// Rooms off a corridor, doors in every room wall, and a few boxes, so that no rotation but the
// identity maps the plan onto itself.
Building officeBuilding() {
  Building plan;
  const auto add = [&](double x0, double y0, double x1, double y1) {
    plan.walls.push_back({Vector2(x0, y0), Vector2(x1, y1)});
  };
  add(0, 0, 16, 0); add(16, 0, 16, 10); add(16, 10, 0, 10); add(0, 10, 0, 0);
  add(0, 4, 1.5, 4); add(2.5, 4, 5.5, 4); add(6.5, 4, 9, 4); add(10, 4, 16, 4);      // corridor S
  add(0, 6, 3, 6); add(4, 6, 11, 6); add(12, 6, 14.5, 6); add(15.5, 6, 16, 6);      // corridor N
  add(3, 0, 3, 4); add(7, 0, 7, 4); add(12, 0, 12, 2.5);                              // rooms S
  add(5, 6, 5, 10); add(8.5, 6, 8.5, 8); add(8.5, 9, 8.5, 10); add(13, 6, 13, 10);    // rooms N
  add(1, 1, 2, 1); add(2, 1, 2, 2);                                                    // an L box
  add(9.5, 8, 10.5, 8); add(10.5, 8, 10.5, 8.6);
  add(14, 1, 15, 1.5);
  plan.inside_min = Vector2(0, 0);
  plan.inside_max = Vector2(16, 10);
  return plan;
}

// Another plan: a hall with slanted walls and small cells, nothing like the office.
Building otherBuilding() {
  Building plan;
  const auto add = [&](double x0, double y0, double x1, double y1) {
    plan.walls.push_back({Vector2(x0, y0), Vector2(x1, y1)});
  };
  add(0, 0, 12, 0); add(12, 0, 12, 12); add(12, 12, 0, 12); add(0, 12, 0, 0);
  add(2, 2, 6, 5); add(7, 9, 10, 3); add(1, 8, 4, 11); add(8, 1, 11, 1.5);
  for (int i = 0; i < 5; ++i) add(1 + 2 * i, 6.5, 1.6 + 2 * i, 6.5);
  plan.inside_min = Vector2(0, 0);
  plan.inside_max = Vector2(12, 12);
  return plan;
}

// A grid at T_world_grid (its cells' frame) with `origin`, that sees the plan inside `seen_min`,
// `seen_max` (world frame): walls occupied, the inside free, everything else unknown.
OccupancyGrid sampleGrid(const Building& plan, const Pose2& T_world_grid, int width, int height,
                         const Vector2& seen_min, const Vector2& seen_max,
                         const Pose2& origin = Pose2::Identity(), double resolution = 0.05) {
  OccupancyGrid grid(resolution, width, height, origin);
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const Vector2 p = T_world_grid * Vector2((col + 0.5) * resolution, (row + 0.5) * resolution);
      if ((p.array() < seen_min.array()).any() || (p.array() > seen_max.array()).any()) continue;
      double nearest = INFINITY;
      for (const Wall& wall : plan.walls) nearest = std::min(nearest, distanceToSegment(p, wall));
      const bool inside = (p.array() > plan.inside_min.array()).all() &&
                          (p.array() < plan.inside_max.array()).all();
      if (nearest < 0.6 * resolution) {
        grid.setLogOdds(CellIndex(col, row), 3.5f);
      } else if (inside) {
        grid.setLogOdds(CellIndex(col, row), -2.0f);
      }
    }
  }
  return grid;
}

double yawErrorDeg(const Pose2& estimate, const Pose2& truth) {
  return std::abs(yawOf(truth.inverse() * estimate)) * 180.0 / M_PI;
}

// Where the two transforms put a point of b, apart [cells of 0.05 m].
double shiftErrorCells(const Pose2& estimate, const Pose2& truth, const Vector2& point_in_b) {
  return (estimate * point_in_b - truth * point_in_b).norm() / 0.05;
}

class RecoversPose : public ::testing::TestWithParam<double> {};

TEST_P(RecoversPose, RotationWithinOneDegreeAndShiftWithinTwoCells) {
  const Building plan = officeBuilding();
  // a sees x in [-0.5, 11], b sees x in [5, 16.5]: about half of each is common.
  const Pose2 T_world_a = makePose2(-0.5, -0.5, 0.0);
  const OccupancyGrid a = sampleGrid(plan, T_world_a, 240, 220, Vector2(-1, -1), Vector2(11, 11));
  const double yaw = GetParam() * M_PI / 180.0;
  // b's grid turned by `yaw` about the middle of what it sees, 300 x 300 cells (15 m).
  const Vector2 middle(10.75, 5.0);
  const Pose2 T_world_b = makePose2(middle.x(), middle.y(), yaw) * makePose2(-7.5, -7.5, 0.0);
  const OccupancyGrid b = sampleGrid(plan, T_world_b, 300, 300, Vector2(5, -1), Vector2(17, 11));
  const Pose2 truth = T_world_a.inverse() * T_world_b;

  const MapAlignment result = alignMaps(a, b);
  EXPECT_TRUE(result.merged) << result.reason;
  EXPECT_TRUE(result.reason.empty());
  EXPECT_GT(result.hypotheses, 0);
  EXPECT_GE(result.acceptance_index, 0.9);
  EXPECT_GT(result.wall_agreement, 0.9);
  EXPECT_LT(yawErrorDeg(result.T_a_b, truth), 1.0);
  EXPECT_LT(shiftErrorCells(result.T_a_b, truth, Vector2(7.5, 7.5)), 2.0);
}

INSTANTIATE_TEST_SUITE_P(Angles, RecoversPose, ::testing::Values(0.0, 37.0, 90.0, 180.0, 300.0, 211.5));

// The geometry of the Intel-lab pair 1-3: b is a crop turned by 90 degrees that shares only a
// strip of 2.5 m (of a's 8 m and b's 6.5 m across) with a, where a few walls cross the corridor.
TEST(MapAlignment, RecoversPoseFromThinStripOfTurnedCrop) {
  const Building plan = officeBuilding();
  const Pose2 T_world_a = makePose2(-1.0, -1.0, 0.0);
  const OccupancyGrid a = sampleGrid(plan, T_world_a, 360, 160, Vector2(-1, -1), Vector2(17, 7));
  // b's grid x runs along world y: it covers world y in [4.5, 11] and x in [-1, 17].
  const Pose2 T_world_b = makePose2(17.0, 4.5, M_PI / 2.0);
  const OccupancyGrid b = sampleGrid(plan, T_world_b, 130, 360, Vector2(-1, 4.5), Vector2(17, 11));
  const Pose2 truth = T_world_a.inverse() * T_world_b;
  ASSERT_GT(acceptanceIndex(a, b, truth).overlap(), 10000u);
  ASSERT_LT(acceptanceIndex(a, b, truth).overlap(), 20000u);

  const MapAlignment result = alignMaps(a, b);
  ASSERT_TRUE(result.merged) << result.reason;
  EXPECT_LT(yawErrorDeg(result.T_a_b, truth), 1.0);
  EXPECT_LT(shiftErrorCells(result.T_a_b, truth, Vector2(3.25, 9.0)), 2.0);
}

TEST(MapAlignment, HonoursGridOriginsWithYaw) {
  const Building plan = officeBuilding();
  const Pose2 T_world_a = makePose2(-0.5, -0.5, 0.0);
  const Pose2 origin_a = makePose2(3.0, -2.0, 0.4);  // a's grid in a's frame
  const OccupancyGrid a =
      sampleGrid(plan, T_world_a, 240, 220, Vector2(-1, -1), Vector2(11, 11), origin_a);
  const Pose2 T_world_b = makePose2(10.75, 5.0, 1.1) * makePose2(-7.5, -7.5, 0.0);
  const Pose2 origin_b = makePose2(-4.0, 1.5, -2.0);
  const OccupancyGrid b =
      sampleGrid(plan, T_world_b, 300, 300, Vector2(5, -1), Vector2(17, 11), origin_b);
  // Frames: T_world_frame = T_world_grid * origin^-1.
  const Pose2 truth = (T_world_a * origin_a.inverse()).inverse() * (T_world_b * origin_b.inverse());

  const MapAlignment result = alignMaps(a, b);
  ASSERT_TRUE(result.merged) << result.reason;
  EXPECT_LT(yawErrorDeg(result.T_a_b, truth), 1.0);
  EXPECT_LT(shiftErrorCells(result.T_a_b, truth, origin_b * Vector2(7.5, 7.5)), 2.0);
  EXPECT_GE(acceptanceIndex(a, b, truth).w, 0.9);
}

TEST(MapAlignment, UnrelatedMapsAreNotMerged) {
  const Building office = officeBuilding();
  const Building other = otherBuilding();
  const OccupancyGrid a =
      sampleGrid(office, makePose2(-0.5, -0.5, 0.0), 340, 220, Vector2(-1, -1), Vector2(17, 11));
  const OccupancyGrid b =
      sampleGrid(other, makePose2(-0.5, -0.5, 0.0), 260, 260, Vector2(-1, -1), Vector2(13, 13));
  const MapAlignment result = alignMaps(a, b);
  EXPECT_FALSE(result.merged) << result.wall_agreement << " " << result.acceptance_index;
  // Free space agrees nearly everywhere, so w stays high; the walls do not agree.
  EXPECT_LT(result.wall_agreement, 0.8);
  EXPECT_NE(result.reason.find("walls"), std::string::npos) << result.reason;
}

// A grid of 0.05 m cells, unknown but for the rectangles [m, grid frame], filled in order.
struct Rect {
  double x0, y0, x1, y1;
  float log_odds;
};
OccupancyGrid rectangleGrid(int width, int height, const std::vector<Rect>& rects) {
  OccupancyGrid grid(0.05, width, height, Pose2::Identity());
  for (const Rect& r : rects) {
    for (int row = 0; row < height; ++row) {
      for (int col = 0; col < width; ++col) {
        const Vector2 p((col + 0.5) * 0.05, (row + 0.5) * 0.05);
        if (p.x() > r.x0 && p.x() < r.x1 && p.y() > r.y0 && p.y() < r.y1) grid.setLogOdds(CellIndex(col, row), r.log_odds);
      }
    }
  }
  return grid;
}

// Two rooms back to back behind the same L of 0.5 m thick walls: a sees the inside of the L, b
// the outside, so the grids share walls only. Overlap, w and wall agreement all pass; the wall
// share does not.
TEST(MapAlignment, WallOnWallOverlayIsNotMerged) {
  constexpr float kWall = 3.5f, kFree = -2.0f;
  const std::vector<Rect> l_walls = {{6.0, 0.0, 6.5, 8.5, kWall}, {0.0, 8.0, 6.5, 8.5, kWall}};
  std::vector<Rect> rects_a = {{0.0, 0.0, 6.0, 8.0, kFree}};
  std::vector<Rect> rects_b = {{6.5, 0.0, 10.0, 12.5, kFree}, {0.0, 8.5, 10.0, 12.5, kFree}};
  rects_a.insert(rects_a.end(), l_walls.begin(), l_walls.end());
  rects_b.insert(rects_b.end(), l_walls.begin(), l_walls.end());
  const OccupancyGrid a = rectangleGrid(200, 250, rects_a);
  const OccupancyGrid b = rectangleGrid(200, 250, rects_b);
  const AcceptanceIndex truth = acceptanceIndex(a, b, Pose2::Identity());
  ASSERT_GT(truth.overlap(), 2000u);
  ASSERT_EQ(truth.walls, truth.overlap());

  const MapAlignment result = alignMaps(a, b);
  EXPECT_FALSE(result.merged);
  EXPECT_GT(result.wall_share, 0.9);
  EXPECT_NE(result.reason.find("max_wall_share"), std::string::npos) << result.reason;
  // Without the wall-share rule the overlay would be merged.
  MapAlignmentConfig no_wall_share;
  no_wall_share.max_wall_share = 1.0;
  const MapAlignment unguarded = alignMaps(a, b, no_wall_share);
  EXPECT_TRUE(unguarded.merged) << unguarded.reason;
  EXPECT_GE(unguarded.overlap_cells, 2000u);
}

TEST(MapAlignment, EmptyGridsAreNotMerged) {
  const Building plan = officeBuilding();
  const OccupancyGrid a =
      sampleGrid(plan, makePose2(-0.5, -0.5, 0.0), 340, 220, Vector2(-1, -1), Vector2(17, 11));
  const OccupancyGrid empty(0.05, 0, 0, Pose2::Identity());
  for (const MapAlignment& result : {alignMaps(a, empty), alignMaps(empty, a)}) {
    EXPECT_FALSE(result.merged);
    EXPECT_NE(result.reason.find("empty"), std::string::npos) << result.reason;
  }
  OccupancyGrid only_free(0.05, 100, 100, Pose2::Identity());
  std::fill(only_free.cells().begin(), only_free.cells().end(), -2.0f);
  const OccupancyGrid unknown(0.05, 100, 100, Pose2::Identity());
  for (const MapAlignment& result : {alignMaps(a, only_free), alignMaps(unknown, a)}) {
    EXPECT_FALSE(result.merged);
    EXPECT_NE(result.reason.find("occupied"), std::string::npos) << result.reason;
  }
}

TEST(MapAlignment, DifferentResolutionsAreNotMerged) {
  const Building plan = officeBuilding();
  const OccupancyGrid a =
      sampleGrid(plan, makePose2(-0.5, -0.5, 0.0), 340, 220, Vector2(-1, -1), Vector2(17, 11));
  const OccupancyGrid b = sampleGrid(plan, makePose2(-0.5, -0.5, 0.0), 170, 110, Vector2(-1, -1),
                                     Vector2(17, 11), Pose2::Identity(), 0.1);
  const MapAlignment result = alignMaps(a, b);
  EXPECT_FALSE(result.merged);
  EXPECT_NE(result.reason.find("resolution"), std::string::npos) << result.reason;
}

TEST(MapAlignment, AcceptanceIndexOfIdentityOnIdenticalMapsIsOne) {
  const Building plan = officeBuilding();
  const OccupancyGrid a = sampleGrid(plan, makePose2(-0.5, -0.5, 0.0), 340, 220, Vector2(-1, -1),
                                     Vector2(17, 11), makePose2(1.0, 2.0, 0.3));
  const AcceptanceIndex index = acceptanceIndex(a, a, Pose2::Identity());
  EXPECT_DOUBLE_EQ(index.w, 1.0);
  EXPECT_EQ(index.disagree, 0u);
  EXPECT_GT(index.agree, 50000u);
  // Shifted by half a metre, walls land on free cells.
  EXPECT_LT(acceptanceIndex(a, a, makePose2(0.5, 0.0, 0.0)).w, 0.95);
}

TEST(MapAlignment, LoadsConfigAndRejectsBadValues) {
  ConfigReader reader = ConfigReader::fromString(
      "angle_bins: 720\nmin_acceptance: 0.85\nmin_overlap_cells: 500\nshift_peaks: 6\nfree_penalty: 2.0\n"
      "max_wall_share: 0.25\n",
      "test");
  MapAlignmentConfig config;
  loadMapAlignmentConfig(reader, config);
  EXPECT_EQ(config.angle_bins, 720);
  EXPECT_DOUBLE_EQ(config.min_acceptance, 0.85);
  EXPECT_EQ(config.min_overlap_cells, 500u);
  EXPECT_EQ(config.shift_peaks, 6);
  EXPECT_DOUBLE_EQ(config.free_penalty, 2.0);
  EXPECT_DOUBLE_EQ(config.max_wall_share, 0.25);
  for (const char* bad : {"min_acceptance: 1.5\n", "angle_bins: 2\n", "unknown_key: 1\n", "shift_peaks: 0\n",
                          "free_penalty: -1\n", "vote_peaks: 20\n", "max_wall_share: 0\n", "max_wall_share: 1.5\n"}) {
    ConfigReader bad_reader = ConfigReader::fromString(bad, "test");
    MapAlignmentConfig ignored;
    EXPECT_THROW(loadMapAlignmentConfig(bad_reader, ignored), InputError) << bad;
  }
}

}  // namespace
}  // namespace mlm::base_station
