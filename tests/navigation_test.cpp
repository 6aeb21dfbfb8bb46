#include "multilevel_mapping/follower/navigator.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace mlm::follower {
namespace {

constexpr float kFreeLogOdds = -2.0f;
constexpr float kOccupiedLogOdds = 3.5f;

// A grid with every cell free.
OccupancyGrid freeGrid(double resolution_m, int width, int height,
                       const Pose2& T_map_grid = Pose2::Identity()) {
  OccupancyGrid grid(resolution_m, width, height, T_map_grid);
  std::fill(grid.cells().begin(), grid.cells().end(), kFreeLogOdds);
  return grid;
}

// Sets the cells of columns [col0, col1] and rows [row0, row1].
void fill(OccupancyGrid& grid, int col0, int row0, int col1, int row1, float log_odds) {
  for (int row = row0; row <= row1; ++row) {
    for (int col = col0; col <= col1; ++col) grid.setLogOdds(CellIndex(col, row), log_odds);
  }
}

CostMapConfig costConfig(double radius_m, double clearance_weight) {
  CostMapConfig config;
  config.robot_radius_m = radius_m;
  config.clearance_weight = clearance_weight;
  return config;
}

double distanceToPolyline(const Vector2& point, const std::vector<Vector2>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Vector2 segment = line[i] - line[i - 1];
    const double along = (point - line[i - 1]).dot(segment) / segment.squaredNorm();
    const double t = std::clamp(along, 0.0, 1.0);
    best = std::min(best, (point - (line[i - 1] + t * segment)).norm());
  }
  return best;
}

// One step of a unicycle driven by `command` for dt [s].
Pose2 integrate(const Pose2& T_map_base, const VelocityCommand& command, double dt) {
  const double yaw = yawOf(T_map_base) + command.angular_radps * dt;
  const Vector2 position =
      T_map_base.translation() + command.linear_mps * dt * Vector2(std::cos(yaw), std::sin(yaw));
  return makePose2(position.x(), position.y(), yaw);
}

TEST(CostMap, InflatesObstaclesAndBlocksUnknownCells) {
  OccupancyGrid grid = freeGrid(0.1, 21, 21);
  grid.setLogOdds(CellIndex(10, 10), kOccupiedLogOdds);
  grid.setLogOdds(CellIndex(0, 0), 0.0f);  // unknown
  const CostMap map(grid, costConfig(0.25, 2.0));
  EXPECT_FALSE(map.traversable(CellIndex(10, 10)));
  EXPECT_TRUE(map.hardBlocked(CellIndex(10, 10)));
  EXPECT_FALSE(map.traversable(CellIndex(12, 11)));  // 0.224 m away: lethal
  EXPECT_FALSE(map.hardBlocked(CellIndex(12, 11)));
  EXPECT_TRUE(map.traversable(CellIndex(12, 12)));  // 0.283 m away
  EXPECT_NEAR(map.obstacleDistance(CellIndex(10, 13)), 0.3, 1e-6);
  EXPECT_GT(map.cost(CellIndex(12, 12)), map.cost(CellIndex(13, 13)));
  EXPECT_FLOAT_EQ(map.cost(CellIndex(18, 10)), 1.0f);  // beyond radius + clearance
  EXPECT_TRUE(map.hardBlocked(CellIndex(0, 0)));
  CostMapConfig through_unknown = costConfig(0.25, 2.0);
  through_unknown.unknown_traversable = true;
  EXPECT_TRUE(CostMap(grid, through_unknown).traversable(CellIndex(0, 0)));
}

// Free cells in columns 0-9 of a 20x10 grid, unknown beyond, a wall piece on column 10 rows
// 6-7, and one unknown cell (a hole) at (3, 5).
OccupancyGrid frontierGrid() {
  OccupancyGrid grid(0.1, 20, 10, Pose2::Identity());
  fill(grid, 0, 0, 9, 9, kFreeLogOdds);
  fill(grid, 10, 6, 10, 7, kOccupiedLogOdds);
  grid.setLogOdds(CellIndex(3, 5), 0.0f);
  return grid;
}

TEST(Frontiers, ClustersFrontierCellsWithSizesAndCentroids) {
  const CostMap map(frontierGrid(), costConfig(0.05, 0.0));
  const CostField field = computeCostField(map, Vector2(0.25, 0.25), PlannerConfig{});
  FrontierConfig config;
  config.min_length_m = 0.25;  // drops the 2-cell cluster on rows 8-9
  const std::vector<Frontier> frontiers = findFrontiers(map, field, config);
  ASSERT_EQ(frontiers.size(), 2u);
  EXPECT_EQ(frontiers[0].size_cells, 6);  // column 9, rows 0-5
  EXPECT_NEAR(frontiers[0].centroid_in_map.x(), 0.95, 1e-9);
  EXPECT_NEAR(frontiers[0].centroid_in_map.y(), 0.30, 1e-9);
  EXPECT_EQ(frontiers[0].goal_cell.x(), 9);
  EXPECT_LE((frontiers[0].goal_in_map - frontiers[0].centroid_in_map).norm(), 0.051);
  EXPECT_EQ(frontiers[1].size_cells, 4);  // around the hole
  EXPECT_NEAR(frontiers[1].centroid_in_map.x(), 0.35, 1e-9);
  EXPECT_NEAR(frontiers[1].centroid_in_map.y(), 0.55, 1e-9);
  EXPECT_GT(frontiers[1].path_cost_m, 0.0);
  config.min_length_m = 0.1;
  EXPECT_EQ(findFrontiers(map, field, config).size(), 3u);
}

TEST(Frontiers, DropsUnreachableClustersAndChoosesByCost) {
  // A wall on column 20 splits the grid; unknown: columns 0-1, a block at columns 12-19
  // rows 0-4 and columns 30-39 (behind the wall).
  OccupancyGrid grid = freeGrid(0.1, 40, 10);
  fill(grid, 20, 0, 20, 9, kOccupiedLogOdds);
  fill(grid, 0, 0, 1, 9, 0.0f);
  fill(grid, 12, 0, 19, 4, 0.0f);
  fill(grid, 30, 0, 39, 9, 0.0f);
  const CostMap map(grid, costConfig(0.05, 0.0));
  const CostField field = computeCostField(map, Vector2(0.45, 0.55), PlannerConfig{});
  FrontierConfig config;
  const std::vector<Frontier> frontiers = findFrontiers(map, field, config);
  ASSERT_EQ(frontiers.size(), 2u);
  EXPECT_EQ(frontiers[0].size_cells, 10);  // column 2
  EXPECT_EQ(frontiers[1].size_cells, 13);  // around the block
  config.size_gain = 0.0;                  // nearest first
  EXPECT_EQ(chooseFrontier(frontiers, {}, config)->size_cells, 10);
  config.size_gain = 10.0;  // long first
  EXPECT_EQ(chooseFrontier(frontiers, {}, config)->size_cells, 13);
  EXPECT_EQ(chooseFrontier(frontiers, {frontiers[1].goal_in_map}, config)->size_cells, 10);
  EXPECT_FALSE(chooseFrontier(frontiers, {frontiers[0].goal_in_map, frontiers[1].goal_in_map},
                              config).has_value());
}

// A 5 m x 5 m grid (0.05 m cells) with a wall on column 40, rows 0-59: from (1, 1) to (3, 1)
// the way leads over its top end.
OccupancyGrid wallGrid(const Pose2& T_map_grid = Pose2::Identity()) {
  OccupancyGrid grid = freeGrid(0.05, 100, 100, T_map_grid);
  fill(grid, 40, 0, 40, 59, kOccupiedLogOdds);
  return grid;
}

// Shortest way from a to b around a disc (centre c, radius r) that the segment ab crosses: the
// two tangents and the arc between them, on the side of the disc away from ab.
double aroundDisc(const Vector2& a, const Vector2& b, const Vector2& c, double r) {
  const double ca = (a - c).norm();
  const double cb = (b - c).norm();
  const double between = std::acos((a - c).dot(b - c) / (ca * cb));
  const double arc = 2.0 * M_PI - between - std::acos(r / ca) - std::acos(r / cb);
  return std::sqrt(ca * ca - r * r) + std::sqrt(cb * cb - r * r) + r * arc;
}

TEST(AStar, FindsTheShortestPathAroundAWall) {
  const OccupancyGrid grid = wallGrid();
  const CostMap map(grid, costConfig(0.25, 0.0));  // no soft cost: the length is the cost
  const Vector2 start = grid.cellCenter(CellIndex(20, 20));
  const Vector2 goal = grid.cellCenter(CellIndex(60, 20));
  const PlanResult plan = planPath(map, start, goal, PlannerConfig{});
  ASSERT_EQ(plan.status, PlanStatus::kOk) << toString(plan.status);
  const double shortest = aroundDisc(start, goal, grid.cellCenter(CellIndex(40, 59)), 0.25);
  EXPECT_NEAR(plan.path->lengthM() / shortest, 1.0, 0.03);
  EXPECT_TRUE(plan.path->points_in_map.front().isApprox(start));
  EXPECT_TRUE(plan.path->points_in_map.back().isApprox(goal));
  for (const Vector2& point : plan.path->points_in_map) {
    EXPECT_TRUE(map.traversable(*grid.cellAt(point)));
  }
  PlannerConfig raw;
  raw.shortcut = false;
  const PlanResult unsmoothed = planPath(map, start, goal, raw);
  ASSERT_TRUE(unsmoothed.path);
  EXPECT_GE(unsmoothed.path->lengthM(), plan.path->lengthM());
  EXPECT_LT(unsmoothed.path->lengthM(), 1.12 * shortest);  // 8-connected: up to 8 % per segment
  std::cout << "around the wall: " << plan.path->lengthM() << " m, unsmoothed "
            << unsmoothed.path->lengthM() << " m, shortest " << shortest << " m\n";
}

TEST(AStar, TellsWhyThereIsNoPath) {
  OccupancyGrid grid = wallGrid();
  fill(grid, 60, 60, 80, 60, kOccupiedLogOdds);  // a closed box around (3.5, 3.5)
  fill(grid, 60, 80, 80, 80, kOccupiedLogOdds);
  fill(grid, 60, 60, 60, 80, kOccupiedLogOdds);
  fill(grid, 80, 60, 80, 80, kOccupiedLogOdds);
  const CostMap map(grid, costConfig(0.25, 2.0));
  const Vector2 start(1.0, 1.0);
  const PlanResult enclosed = planPath(map, start, Vector2(3.5, 3.5), PlannerConfig{});
  EXPECT_EQ(enclosed.status, PlanStatus::kUnreachable);
  EXPECT_FALSE(enclosed.path.has_value());
  EXPECT_EQ(planPath(map, start, Vector2(2.02, 1.0), {}).status, PlanStatus::kGoalLethal);
  EXPECT_EQ(planPath(map, start, Vector2(6.0, 1.0), {}).status, PlanStatus::kGoalOutsideGrid);
  EXPECT_EQ(planPath(map, Vector2(-1.0, 1.0), start, {}).status, PlanStatus::kStartOutsideGrid);
}

TEST(AStar, HonoursARotatedGridOrigin) {
  const Pose2 T_map_grid = makePose2(5.0, -2.0, 0.7);
  const OccupancyGrid plain = wallGrid();
  const OccupancyGrid rotated = wallGrid(T_map_grid);
  const Vector2 start_in_grid(1.01, 1.01);  // off the cell borders, which rounding may move
  const Vector2 goal_in_grid(3.01, 1.21);
  const PlanResult a = planPath(CostMap(plain, {}), start_in_grid, goal_in_grid, {});
  const PlanResult b = planPath(CostMap(rotated, {}), T_map_grid * start_in_grid,
                                T_map_grid * goal_in_grid, {});
  ASSERT_TRUE(a.path && b.path);
  ASSERT_EQ(a.path->points_in_map.size(), b.path->points_in_map.size());
  for (std::size_t i = 0; i < a.path->points_in_map.size(); ++i) {
    const Vector2 b_in_grid = T_map_grid.inverse() * b.path->points_in_map[i];
    EXPECT_LT((b_in_grid - a.path->points_in_map[i]).norm(), 1e-9) << i;
  }
  EXPECT_NEAR(a.path->lengthM(), b.path->lengthM(), 1e-9);
  EXPECT_GT(a.path->lengthM(), 2.0 * 1.9);  // over the wall's end, not through it
}

TEST(AStar, EscapesFromAStartInsideTheInflation) {
  const OccupancyGrid grid = wallGrid();
  const CostMap map(grid, costConfig(0.25, 2.0));
  const Vector2 start(1.9, 1.0);  // 0.125 m from the wall's centre line
  ASSERT_FALSE(map.traversable(*grid.cellAt(start)));
  const PlanResult escaped = planPath(map, start, Vector2(1.0, 1.0), PlannerConfig{});
  ASSERT_EQ(escaped.status, PlanStatus::kOk) << toString(escaped.status);
  EXPECT_LT(escaped.path->lengthM(), 1.0);
  PlannerConfig strict;
  strict.escape_start = false;
  EXPECT_EQ(planPath(map, start, Vector2(1.0, 1.0), strict).status, PlanStatus::kStartLethal);
  EXPECT_EQ(computeCostField(map, start, strict).status, PlanStatus::kStartLethal);
  // Escaping never crosses the wall: the far side stays the long way round.
  const PlanResult across = planPath(map, start, Vector2(2.4, 1.0), PlannerConfig{});
  ASSERT_TRUE(across.path);
  EXPECT_GT(across.path->lengthM(), 4.0);
}

TEST(AStar, SoftCostKeepsThePathClearOfWalls) {
  OccupancyGrid grid = freeGrid(0.05, 100, 30);
  fill(grid, 0, 0, 99, 0, kOccupiedLogOdds);  // walls along rows 0 and 29
  fill(grid, 0, 29, 99, 29, kOccupiedLogOdds);
  const CostMap map(grid, costConfig(0.25, 2.0));
  const Vector2 start = grid.cellCenter(CellIndex(5, 7));  // 0.35 m from the lower wall
  const Vector2 goal = grid.cellCenter(CellIndex(94, 7));
  const PlanResult plan = planPath(map, start, goal, PlannerConfig{});
  ASSERT_TRUE(plan.path);
  double farthest = 0.0;
  for (const Vector2& point : plan.path->points_in_map) {
    farthest = std::max(farthest, static_cast<double>(map.obstacleDistance(*grid.cellAt(point))));
  }
  EXPECT_GE(farthest, 0.5);
}

TEST(PathFollower, DrivesAUnicycleAlongAnLShapedPath) {
  const Path path{{Vector2(0.0, 0.0), Vector2(3.0, 0.0), Vector2(3.0, 3.0)}};
  const PathFollowerConfig config;
  PathFollower follower(config);
  follower.setPath(path);
  Pose2 pose = makePose2(0.0, 0.0, 0.0);
  double worst_deviation = 0.0;
  FollowStatus status = FollowStatus::kFollowing;
  int steps = 0;
  for (; steps < 2000 && status == FollowStatus::kFollowing; ++steps) {
    const FollowResult result = follower.update(pose);
    status = result.status;
    EXPECT_LE(std::abs(result.command.linear_mps), config.max_linear_mps + 1e-9);
    EXPECT_LE(std::abs(result.command.angular_radps), config.max_angular_radps + 1e-9);
    pose = integrate(pose, result.command, 0.05);
    worst_deviation =
        std::max(worst_deviation, distanceToPolyline(pose.translation(), path.points_in_map));
  }
  EXPECT_EQ(status, FollowStatus::kReached);
  EXPECT_LE((pose.translation() - Vector2(3.0, 3.0)).norm(), config.goal_tolerance_m);
  EXPECT_LT(worst_deviation, 0.2);
  EXPECT_LT(steps * 0.05, 1.5 * 6.0 / config.max_linear_mps);  // no dawdling
}

TEST(PathFollower, TurnsOnTheSpotAndAlignsToTheGoalYaw) {
  PathFollower follower;
  follower.setPath(Path{{Vector2(0.0, 0.0), Vector2(1.0, 0.0)}}, M_PI / 2);
  Pose2 pose = makePose2(0.0, 0.0, M_PI);  // facing away from the path
  const FollowResult first = follower.update(pose);
  EXPECT_EQ(first.command.linear_mps, 0.0);
  EXPECT_GT(std::abs(first.command.angular_radps), 0.5);
  FollowResult result = first;
  for (int i = 0; i < 1000 && result.status == FollowStatus::kFollowing; ++i) {
    result = follower.update(pose);
    pose = integrate(pose, result.command, 0.05);
  }
  EXPECT_EQ(result.status, FollowStatus::kReached);
  EXPECT_LE(std::abs(wrapAngle(yawOf(pose) - M_PI / 2)), follower.config().yaw_tolerance_rad);
  EXPECT_LE((pose.translation() - Vector2(1.0, 0.0)).norm(), follower.config().goal_tolerance_m);
}

TEST(PathFollower, StopsWhenThePathAheadIsBlocked) {
  OccupancyGrid grid = freeGrid(0.05, 60, 20);
  const CostMap open(grid, costConfig(0.2, 0.0));
  fill(grid, 30, 0, 30, 19, kOccupiedLogOdds);  // a wall across the path at x = 1.5
  const CostMap walled(grid, costConfig(0.2, 0.0));
  PathFollower follower;
  follower.setPath(Path{{Vector2(0.5, 0.5), Vector2(2.5, 0.5)}});
  EXPECT_EQ(follower.update(makePose2(0.5, 0.5, 0.0), open).status, FollowStatus::kFollowing);
  const FollowResult blocked = follower.update(makePose2(0.5, 0.5, 0.0), walled);
  EXPECT_EQ(blocked.status, FollowStatus::kBlocked);
  EXPECT_EQ(blocked.command.linear_mps, 0.0);
}

// The exploration world: two 4 m x 4 m rooms side by side, [0, 4] and [4, 8] x [0, 4], walls
// 0.1 m thick, a 0.8 m doorway at y in [1.6, 2.4], a box in the second room.
struct World {
  OccupancyGrid truth;  // occupied on walls, free elsewhere (outside the walls too)
  CellIndex start;
};

World twoRooms(const Vector2& start_in_map) {
  World world{freeGrid(0.05, 170, 90, makePose2(-0.25, -0.25, 0.0)), CellIndex(0, 0)};
  const auto inside = [](const Vector2& p, double x0, double y0, double x1, double y1) {
    return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
  };
  for (int row = 0; row < world.truth.height(); ++row) {
    for (int col = 0; col < world.truth.width(); ++col) {
      const Vector2 p = world.truth.cellCenter(CellIndex(col, row));
      const bool outer = inside(p, -0.1, -0.1, 8.1, 4.1) && !inside(p, 0.0, 0.0, 8.0, 4.0);
      const bool middle = inside(p, 3.95, 0.0, 4.05, 4.0) && !inside(p, 3.95, 1.6, 4.05, 2.4);
      const bool box = inside(p, 5.5, 1.0, 6.0, 1.5);
      if (outer || middle || box) world.truth.setLogOdds(CellIndex(col, row), kOccupiedLogOdds);
    }
  }
  world.start = *world.truth.cellAt(start_in_map);
  return world;
}

// A 360-beam range sensor of 2 m at the robot: marches each beam through the ground truth and
// inserts it into `map`.
void senseInto(const World& world, const Pose2& T_map_base, OccupancyGrid& map) {
  const LogOddsModel model;
  const double range_m = 2.0;
  const double step_m = 0.025;
  const Pose2 T_grid_map = world.truth.origin().inverse();
  const Vector2 sensor = T_map_base.translation();
  for (int beam = 0; beam < 360; ++beam) {
    const double angle = yawOf(T_map_base) + beam * M_PI / 180.0;
    const Vector2 direction(std::cos(angle), std::sin(angle));
    Vector2 end = sensor + range_m * direction;
    bool hit = false;
    for (double s = step_m; s <= range_m && !hit; s += step_m) {
      const Vector2 p = T_grid_map * (sensor + s * direction) / world.truth.resolution();
      const CellIndex cell(static_cast<int>(std::floor(p.x())),
                           static_cast<int>(std::floor(p.y())));
      hit = !world.truth.contains(cell) || world.truth.state(cell) == CellState::kOccupied;
      if (hit) end = sensor + s * direction;
    }
    map.insertBeam(sensor, end, hit, model);
  }
}

// Free cells of the truth 4-connected to the start.
std::vector<CellIndex> reachableFree(const World& world) {
  const OccupancyGrid& truth = world.truth;
  std::vector<bool> seen(truth.cells().size(), false);
  std::vector<CellIndex> result;
  std::vector<CellIndex> stack{world.start};
  const auto index = [&](const CellIndex& c) {
    return static_cast<std::size_t>(c.y() * truth.width() + c.x());
  };
  seen[index(world.start)] = true;
  while (!stack.empty()) {
    const CellIndex cell = stack.back();
    stack.pop_back();
    result.push_back(cell);
    for (const CellIndex& side :
         {CellIndex(1, 0), CellIndex(-1, 0), CellIndex(0, 1), CellIndex(0, -1)}) {
      const CellIndex next = cell + side;
      if (!truth.contains(next) || seen[index(next)]) continue;
      if (truth.state(next) != CellState::kFree) continue;
      seen[index(next)] = true;
      stack.push_back(next);
    }
  }
  return result;
}

NavigationConfig worldConfig() {
  NavigationConfig config;
  config.cost_map.robot_radius_m = 0.2;
  config.cost_map.clearance_m = 0.2;
  return config;
}

TEST(Navigator, ExploresTwoRoomsThroughADoorway) {
  const World world = twoRooms(Vector2(1.0, 1.0));
  const CostMap truth_map(world.truth, costConfig(0.0, 0.0));  // distances to the walls
  // The map's grid is rotated against the truth's, as a grown follower grid may be.
  OccupancyGrid map(world.truth.resolution(), 250, 250, makePose2(1.5, -6.5, 0.5));
  Navigator navigator(worldConfig());
  Pose2 pose = makePose2(1.0, 1.0, 0.3);
  const double dt = 0.1;
  const int max_steps = 1500;  // 150 s; it takes about 50 s
  NavigationState state = NavigationState::kWaitingForMap;
  double closest_wall_m = std::numeric_limits<double>::infinity();
  double farthest_x_m = 0.0;
  int steps = 0;
  for (; steps < max_steps && state != NavigationState::kExplorationDone; ++steps) {
    senseInto(world, pose, map);
    const NavigationOutput out = navigator.update(map, pose, steps * dt);
    state = out.state;
    pose = integrate(pose, out.command, dt);
    farthest_x_m = std::max(farthest_x_m, pose.translation().x());
    const CellIndex cell = *world.truth.cellAt(pose.translation());
    closest_wall_m = std::min<double>(closest_wall_m, truth_map.obstacleDistance(cell));
  }
  EXPECT_EQ(state, NavigationState::kExplorationDone) << "after " << steps << " steps";
  const std::vector<CellIndex> reachable = reachableFree(world);
  int known = 0;
  for (const CellIndex& cell : reachable) {
    const std::optional<CellIndex> in_map = map.cellAt(world.truth.cellCenter(cell));
    known += in_map && map.state(*in_map) == CellState::kFree;
  }
  const double coverage = static_cast<double>(known) / static_cast<double>(reachable.size());
  EXPECT_GE(coverage, 0.95);
  EXPECT_GT(farthest_x_m, 5.0);  // went through the doorway
  EXPECT_GE(closest_wall_m, 0.15);  // never closer to a wall cell's centre
  std::cout << "explored " << 100.0 * coverage << " % of " << reachable.size() << " cells in "
            << steps * dt << " s, closest to a wall " << closest_wall_m << " m, "
            << navigator.blacklist().size() << " blacklisted\n";
}

TEST(Navigator, DrivesToAGoalTurnsAndDrivesThrough) {
  const World world = twoRooms(Vector2(1.0, 1.0));  // the truth as a known map
  Navigator navigator(worldConfig());
  const Pose2 goal = makePose2(6.5, 3.0, 0.0);
  navigator.setGoal(goal, 1.0);
  Pose2 pose = makePose2(1.0, 1.0, M_PI);
  std::vector<NavigationState> states;
  for (int step = 0; step < 3000; ++step) {
    const NavigationOutput out = navigator.update(world.truth, pose, step * 0.1);
    if (states.empty() || states.back() != out.state) states.push_back(out.state);
    if (out.state == NavigationState::kGoalReached) break;
    pose = integrate(pose, out.command, 0.1);
  }
  const std::vector<NavigationState> expected{NavigationState::kGoingToGoal,
                                              NavigationState::kDrivingThrough,
                                              NavigationState::kGoalReached};
  EXPECT_EQ(states, expected);
  EXPECT_LT((pose.translation() - Vector2(7.5, 3.0)).norm(), 0.2);
  EXPECT_FALSE(navigator.hasGoal());
  // Nothing unknown is left to explore on the known map.
  EXPECT_EQ(navigator.update(world.truth, pose, 400.0).state, NavigationState::kExplorationDone);
}

TEST(Navigator, ReportsAnUnreachableGoal) {
  OccupancyGrid grid = wallGrid();
  fill(grid, 60, 60, 80, 60, kOccupiedLogOdds);
  fill(grid, 60, 80, 80, 80, kOccupiedLogOdds);
  fill(grid, 60, 60, 60, 80, kOccupiedLogOdds);
  fill(grid, 80, 60, 80, 80, kOccupiedLogOdds);
  Navigator navigator;
  navigator.setGoal(makePose2(3.5, 3.5, 0.0));
  const NavigationOutput out = navigator.update(grid, makePose2(1.0, 1.0, 0.0), 0.0);
  EXPECT_EQ(out.state, NavigationState::kGoalUnreachable);
  EXPECT_EQ(out.plan_status, PlanStatus::kUnreachable);
  EXPECT_EQ(out.command.linear_mps, 0.0);
  navigator.clearGoal();
  EXPECT_EQ(navigator.update(grid, makePose2(1.0, 1.0, 0.0), 0.1).state,
            NavigationState::kExplorationDone);
}

TEST(Navigator, BlacklistsAFrontierItReachesWithoutClearing) {
  // A map that no sensor updates: the frontier along the unknown block stays after the robot
  // got there, so the navigator must not come back to it.
  OccupancyGrid grid = freeGrid(0.05, 100, 100);
  fill(grid, 70, 70, 99, 99, 0.0f);
  Navigator navigator;
  Pose2 pose = makePose2(1.0, 1.0, 0.0);
  NavigationState state = NavigationState::kWaitingForMap;
  for (int step = 0; step < 1000 && state != NavigationState::kExplorationDone; ++step) {
    const NavigationOutput out = navigator.update(grid, pose, step * 0.1);
    state = out.state;
    pose = integrate(pose, out.command, 0.1);
  }
  EXPECT_EQ(state, NavigationState::kExplorationDone);
  ASSERT_EQ(navigator.blacklist().size(), 1u);
  EXPECT_LT((pose.translation() - navigator.blacklist().front()).norm(), 0.15);
}

// Two navigators given the same grids and poses give the same commands, to the bit.
void expectSameDriving(Navigator& live, Navigator& restored, OccupancyGrid& map, const World& world,
                       Pose2 pose, int from_step, int steps, bool sense) {
  OccupancyGrid map_copy = map;
  for (int step = from_step; step < from_step + steps; ++step) {
    if (sense) senseInto(world, pose, map);
    const NavigationOutput a = live.update(map, pose, step * 0.1);
    const NavigationOutput b = restored.update(map, pose, step * 0.1);
    ASSERT_EQ(a.command.linear_mps, b.command.linear_mps) << step;
    ASSERT_EQ(a.command.angular_radps, b.command.angular_radps) << step;
    ASSERT_EQ(a.state, b.state) << step;
    ASSERT_EQ(live.path().points_in_map, restored.path().points_in_map) << step;
    pose = integrate(pose, a.command, 0.1);
  }
  EXPECT_EQ(live.blacklist(), restored.blacklist());
}

TEST(NavigatorState, ARestoredNavigatorExploresAsTheLiveOne) {
  // Saved while exploring the first room and again after the doorway: the same commands after.
  for (const int saved_at : {80, 260}) {
    const World world = twoRooms(Vector2(1.0, 1.0));
    OccupancyGrid map(world.truth.resolution(), 250, 250, makePose2(1.5, -6.5, 0.5));
    Navigator live(worldConfig());
    Pose2 pose = makePose2(1.0, 1.0, 0.3);
    for (int step = 0; step < saved_at; ++step) {
      senseInto(world, pose, map);
      pose = integrate(pose, live.update(map, pose, step * 0.1).command, 0.1);
    }
    bytes::Writer out;
    live.saveState(out);
    Navigator restored(worldConfig());
    bytes::Reader in(out.data(), "navigator state");
    restored.loadState(in);
    EXPECT_EQ(in.left(), 0u);
    expectSameDriving(live, restored, map, world, pose, saved_at, 300, true);
  }
}

TEST(NavigatorState, ARestoredNavigatorKeepsItsBlacklist) {
  // The map of BlacklistsAFrontierItReachesWithoutClearing: without its blacklist a restored
  // navigator would drive back to the frontier it gave up.
  OccupancyGrid grid = freeGrid(0.05, 100, 100);
  fill(grid, 70, 70, 99, 99, 0.0f);
  const World world{grid, CellIndex(20, 20)};
  Navigator live;
  Pose2 pose = makePose2(1.0, 1.0, 0.0);
  int step = 0;
  for (; step < 1000 && live.blacklist().empty(); ++step) {
    pose = integrate(pose, live.update(grid, pose, step * 0.1).command, 0.1);
  }
  ASSERT_EQ(live.blacklist().size(), 1u);
  bytes::Writer out;
  live.saveState(out);
  Navigator restored;
  bytes::Reader in(out.data(), "navigator state");
  restored.loadState(in);
  expectSameDriving(live, restored, grid, world, pose, step, 100, false);
}

TEST(NavigatorState, ARestoredNavigatorDrivesThroughAsTheLiveOneAndBadBytesChangeNothing) {
  const World world = twoRooms(Vector2(1.0, 1.0));
  Navigator live(worldConfig());
  live.setGoal(makePose2(6.5, 3.0, 0.0), 1.0);
  Pose2 pose = makePose2(1.0, 1.0, M_PI);
  int step = 0;
  for (; step < 3000; ++step) {  // until it drives through, past the goal
    const NavigationOutput out = live.update(world.truth, pose, step * 0.1);
    pose = integrate(pose, out.command, 0.1);
    if (out.state == NavigationState::kDrivingThrough) break;
  }
  ASSERT_LT(step, 3000);
  bytes::Writer out;
  live.saveState(out);
  Navigator restored(worldConfig());
  restored.setGoal(makePose2(1.0, 1.0, 0.0));  // what a bad state must leave as it is
  for (std::size_t cut = 0; cut < out.data().size(); cut += 11) {
    bytes::Reader part(out.data().data(), cut, "navigator state");
    EXPECT_TRUE(test::has(test::inputErrorOf([&] { restored.loadState(part); }), "navigator state: byte "))
        << cut;
  }
  std::vector<std::uint8_t> bad_state = out.data();
  bad_state[8 + 1 + 6 * 8 + 8] = 99;  // the navigation state: no such one
  bytes::Reader bad(bad_state, "navigator state");
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { restored.loadState(bad); }), "navigation state 99 is none"));
  EXPECT_TRUE(restored.hasGoal());
  EXPECT_TRUE(restored.path().points_in_map.empty());
  bytes::Reader in(out.data(), "navigator state");
  restored.loadState(in);
  OccupancyGrid map = world.truth;
  expectSameDriving(live, restored, map, world, pose, step + 1, 60, false);
  EXPECT_FALSE(restored.hasGoal());  // drove through and finished the goal
}

TEST(NavigationConfig, LoadsSectionsAndRejectsUnknownKeys) {
  NavigationConfig config;
  ConfigReader good = ConfigReader::fromString(
      "replan_period_s: 2.0\ncost_map: {robot_radius_m: 0.3}\npath_follower: {lookahead_m: 0.6}",
      "n.yaml");
  loadNavigationConfig(good, config);
  EXPECT_DOUBLE_EQ(config.replan_period_s, 2.0);
  EXPECT_DOUBLE_EQ(config.cost_map.robot_radius_m, 0.3);
  EXPECT_DOUBLE_EQ(config.follower.lookahead_m, 0.6);
  ConfigReader unknown = ConfigReader::fromString("frontiers: {min_lenght_m: 1}", "n.yaml");
  EXPECT_EQ(test::inputErrorOf([&] { loadNavigationConfig(unknown, config); }),
            "n.yaml: frontiers: min_lenght_m: unknown key");
  ConfigReader bad = ConfigReader::fromString("path_follower: {lookahead_m: -1}", "n.yaml");
  const std::string error = test::inputErrorOf([&] { loadNavigationConfig(bad, config); });
  EXPECT_TRUE(test::has(error, "n.yaml: path_follower: lookahead_m: must be positive")) << error;
}

}  // namespace
}  // namespace mlm::follower
