#include "multilevel_mapping/leader/floor_removal.hpp"
#include "leader_sim.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/preprocess.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <thread>

namespace mlm::leader {
namespace {

using sim::SurfaceClass;
constexpr double kDeg = M_PI / 180.0;

// Shares of the simulator's surface classes that a ground mask removes or keeps.
struct Shares {
  std::size_t ground = 0, removed = 0, other = 0, kept = 0;
  void add(const std::vector<SurfaceClass>& surface, const std::vector<std::uint8_t>& mask) {
    for (std::size_t i = 0; i < mask.size(); ++i) {
      const bool is_ground =
          surface[i] == SurfaceClass::kFloor || surface[i] == SurfaceClass::kRamp;
      (is_ground ? ground : other) += 1;
      (is_ground ? removed : kept) += is_ground == (mask[i] != 0);
    }
  }
  double removedShare() const {
    return static_cast<double>(removed) / static_cast<double>(std::max<std::size_t>(ground, 1));
  }
  double keptShare() const {
    return static_cast<double>(kept) / static_cast<double>(std::max<std::size_t>(other, 1));
  }
};

// The leader's steps: voxels in the LiDAR frame, gravity from roll and pitch, the fit on the
// voxels, the labels of every raw point.
std::vector<std::uint8_t> groundOfTurn(const Points& raw_in_lidar,
                                       const Eigen::Matrix3f& R_gravity_lidar,
                                       std::vector<GroundPlane>* planes = nullptr) {
  const FloorRemovalConfig config;
  const Points voxels = preprocess(raw_in_lidar, PreprocessConfig{}).points_in_lidar;
  const FloorRemovalResult result = removeFloor(toGravity(voxels, R_gravity_lidar), config);
  if (planes) *planes = result.planes;
  return classify(toGravity(raw_in_lidar, R_gravity_lidar), result.planes, config);
}

// A 30 m x 30 m hall with 2.5 m walls and a 1 x 1 x 0.8 m box; with_ramp adds a 10 deg, 2 m
// wide ramp along +x from (4, 0) up to a 1 m platform that fills x 9.67-14.
sim::World hall(bool with_ramp) {
  sim::World world;
  world.levels.push_back({0, 0.0, {{-15, -15}, {15, -15}, {15, 15}, {-15, 15}}, 0.2, 0});
  world.walls.push_back({0, 2.5, 0.1, {{-14, -14}, {14, -14}, {14, 14}, {-14, 14}, {-14, -14}}, 0});
  world.boxes.push_back({0, {3.0, 4.0}, {1.0, 1.0, 0.8}, 0.3, 0});
  if (with_ramp) {
    const double run_m = 1.0 / std::tan(10.0 * kDeg);
    world.levels.push_back({1, 1.0, {{4 + run_m, -3}, {14, -3}, {14, 3}, {4 + run_m, 3}}, 1.0, 0});
    world.ramps.push_back({"ramp", 0, 1, {4.0, 0.0}, {4.0 + run_m, 0.0}, 2.0, 0});
  }
  return world;
}

// One simulated turn (default VLP-16 noise), with the true attitude's gravity alignment.
struct Turn {
  Points raw_in_lidar;
  Eigen::Matrix3f R_gravity_lidar;
  std::vector<SurfaceClass> surface;
};

Turn turnIn(const sim::World& world, const Pose3& T_world_base) {
  const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  std::mt19937_64 rng(7);
  sim::Scan3d scan = sim::simulateScan3d(*caster, T_world_base, {}, world.materials, 0.0, rng);
  const Vector3 rpy = rollPitchYawOf(T_world_base);
  return {std::move(scan.points_in_lidar), gravityAlignment(rpy.x(), rpy.y()),
          std::move(scan.surface)};
}

TEST(FloorRemoval, FindsTheLevelFloorAndKeepsWallsAndBox) {
  const Turn turn = turnIn(hall(false), makePose3(Vector3::Zero(), 0.0, 0.0, 0.3));
  std::vector<GroundPlane> planes;
  Shares shares;
  shares.add(turn.surface, groundOfTurn(turn.raw_in_lidar, turn.R_gravity_lidar, &planes));
  ASSERT_FALSE(planes.empty());
  EXPECT_LT(planes.front().tilt_deg, 0.3f);
  EXPECT_NEAR(planes.front().offset_m, 0.6f, 0.01f);
  EXPECT_GE(shares.removedShare(), 0.99);
  EXPECT_GE(shares.keptShare(), 0.99);
}

TEST(FloorRemoval, FindsFloorAndRampInOneView) {
  const Turn turn = turnIn(hall(true), makePose3(Vector3::Zero(), 0.0, 0.0, 0.0));
  std::vector<GroundPlane> planes;
  Shares shares;
  shares.add(turn.surface, groundOfTurn(turn.raw_in_lidar, turn.R_gravity_lidar, &planes));
  ASSERT_GE(planes.size(), 2u);
  EXPECT_NEAR(planes[0].tilt_deg, 0.0f, 0.3f);
  EXPECT_TRUE(std::any_of(planes.begin(), planes.end(), [](const GroundPlane& p) {
    return std::abs(p.tilt_deg - 10.0f) < 0.5f;
  }));
  EXPECT_GE(shares.removedShare(), 0.99);
  EXPECT_GE(shares.keptShare(), 0.99);
}

TEST(FloorRemoval, FindsItsOwnRampAndTheFloorsWhenStandingOnTheRamp) {
  const double x = 6.5;  // 2.5 m up the ramp, nose up
  const Turn turn = turnIn(hall(true), makePose3(Vector3(x, 0.0, (x - 4.0) * std::tan(10.0 * kDeg)),
                                                 0.0, -10.0 * kDeg, 0.0));
  std::vector<GroundPlane> planes;
  Shares shares;
  shares.add(turn.surface, groundOfTurn(turn.raw_in_lidar, turn.R_gravity_lidar, &planes));
  const auto own = std::find_if(planes.begin(), planes.end(), [](const GroundPlane& p) {
    return std::abs(p.tilt_deg - 10.0f) < 0.5f && std::abs(p.offset_m - 0.6f) < 0.03f;
  });
  EXPECT_NE(own, planes.end()) << "the ramp under the robot";
  EXPECT_TRUE(std::any_of(planes.begin(), planes.end(),
                          [](const GroundPlane& p) { return p.tilt_deg < 0.5f; }));
  EXPECT_GE(shares.removedShare(), 0.99);
  EXPECT_GE(shares.keptShare(), 0.99);
}

TEST(FloorRemoval, EmptyAndNanOnlyCloudsGiveNoPlanes) {
  const FloorRemovalConfig config;
  const FloorRemovalResult empty = removeFloor({}, config);
  EXPECT_TRUE(empty.planes.empty());
  EXPECT_TRUE(empty.ground.empty());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const FloorRemovalResult nans =
      removeFloor(Points(5000, Eigen::Vector3f(nan, 0.0f, nan)), config);
  EXPECT_TRUE(nans.planes.empty());
  EXPECT_EQ(nans.ground, std::vector<std::uint8_t>(5000, 0));
  EXPECT_EQ(nans.ground_points, 0u);
}

TEST(FloorRemoval, FindsTheFloorInASingleRing) {
  sim::World world = hall(false);
  const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  sim::Lidar3dConfig lidar;
  lidar.rings = 1;
  lidar.vertical_max_deg = -15.0;  // the VLP-16's lowest ring only
  std::mt19937_64 rng(3);
  const sim::Scan3d scan =
      sim::simulateScan3d(*caster, Pose3::Identity(), lidar, world.materials, 0.0, rng);
  const FloorRemovalResult result = removeFloor(scan.points_in_lidar, {});
  ASSERT_EQ(result.planes.size(), 1u);
  EXPECT_NEAR(result.planes[0].offset_m, 0.6f, 0.01f);
  EXPECT_GE(static_cast<double>(result.ground_points),
            0.99 * static_cast<double>(scan.points_in_lidar.size()));
}

TEST(FloorRemoval, IgnoresOutOfRangeAndNonFinitePoints) {
  const Turn turn = turnIn(hall(true), makePose3(Vector3::Zero(), 0.0, 0.0, 0.0));
  Points points =
      toGravity(preprocess(turn.raw_in_lidar, {}).points_in_lidar, turn.R_gravity_lidar);
  const FloorRemovalResult clean = removeFloor(points, {});
  const float inf = std::numeric_limits<float>::infinity();
  const Points junk = {{1e9f, 0.0f, -0.6f},  {-1e12f, 1e12f, -0.6f},       {0.0f, inf, -0.6f},
                       {3.0f, 0.0f, -50.0f}, {3.0f, std::nanf(""), -0.6f}, {1e7f, 1e7f, 1e7f}};
  points.insert(points.end(), junk.begin(), junk.end());
  const FloorRemovalResult result = removeFloor(points, {});
  ASSERT_EQ(result.planes.size(), clean.planes.size());
  EXPECT_NEAR(result.planes[0].offset_m, clean.planes[0].offset_m, 1e-3f);
  for (std::size_t i = points.size() - junk.size(); i < points.size(); ++i)
    EXPECT_EQ(result.ground[i], 0) << i;
}

TEST(FloorRemoval, HandlesATenfoldCloudAndClassifiesLikeTheFit) {
  Points ten_turns;
  Eigen::Matrix3f R_gravity_lidar;
  for (int k = 0; k < 10; ++k) {  // ten turns taken 3 cm apart, stacked as if one
    const Turn turn = turnIn(hall(true), makePose3(Vector3(0.03 * k, 0.0, 0.0), 0.0, 0.0, 0.0));
    ten_turns.insert(ten_turns.end(), turn.raw_in_lidar.begin(), turn.raw_in_lidar.end());
    R_gravity_lidar = turn.R_gravity_lidar;
  }
  ASSERT_GT(ten_turns.size(), 200000u);
  const Points in_gravity = toGravity(ten_turns, R_gravity_lidar);
  const FloorRemovalResult result = removeFloor(in_gravity, {});
  ASSERT_GE(result.planes.size(), 2u);
  EXPECT_NEAR(result.planes[0].offset_m, 0.6f, 0.01f);
  EXPECT_EQ(classify(in_gravity, result.planes, {}), result.ground);
  EXPECT_EQ(removeFloor(in_gravity, {}).ground, result.ground);  // deterministic
}

TEST(FloorRemoval, GroundUnderStructureIsAWallsFaceOrFootNotTheOpenFloor) {
  // Ground-labelled points: one on the open floor, one with a wall 0.5 m above it, one with a
  // point only 5 cm above it (below structure_rise_m), and one not labelled at all.
  const Points points{{0.f, 0.f, -0.6f},  {2.f, 0.f, -0.6f}, {2.f, 0.02f, -0.1f},
                      {4.f, 0.f, -0.6f},  {4.f, 0.f, -0.55f}, {6.f, 0.f, -0.6f},
                      {6.f, 0.f, 0.0f}};
  const std::vector<std::uint8_t> ground{1, 1, 0, 1, 1, 0, 0};
  const FloorRemovalConfig config;
  const std::vector<std::uint8_t> under = groundUnderStructure(points, ground, config);
  EXPECT_EQ(under, (std::vector<std::uint8_t>{0, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(groundUnderStructure(points, std::vector<std::uint8_t>(points.size(), 0), config),
            std::vector<std::uint8_t>(points.size(), 0));
}

TEST(FloorRemovalConfig, LoadsKeysAndRejectsUnknownAndBadOnes) {
  ConfigReader reader =
      ConfigReader::fromString("{max_planes: 3, cell_m: 0.25, link_m: 2.0}", "test");
  FloorRemovalConfig config;
  loadFloorRemovalConfig(reader, config);
  EXPECT_EQ(config.max_planes, 3);
  EXPECT_DOUBLE_EQ(config.cell_m, 0.25);
  EXPECT_DOUBLE_EQ(config.link_m, 2.0);
  for (const auto& [yaml, key] : std::vector<std::pair<std::string, std::string>>{
           {"{plane_count: 2}", "plane_count"},
           {"{max_planes: 0}", "max_planes"},
           {"{max_planes: 9}", "max_planes"},
           {"{cell_m: 0}", "cell_m"},
           {"{max_slope_deg: 70}", "max_slope_deg"},
           {"{fit_distance_m: -0.1}", "fit_distance_m"},
           {"{min_plane_cells: 2}", "min_plane_cells"},
           {"{noise_sigmas: .nan}", "noise_sigmas"}}) {
    ConfigReader bad = ConfigReader::fromString(yaml, "test");
    FloorRemovalConfig fresh;
    try {
      loadFloorRemovalConfig(bad, fresh);
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
    }
  }
}

// Acceptance on every built-in world with a route: every 10th frame of the leader's run, the
// raw points of each turn labelled as the leader does, with the IMU's noisy roll and pitch.
// Frames where the robot stands on a ramp (pitch above 3 deg) are also scored on their own.
struct WorldRun {
  std::string world;
  test::LeaderRoute route;
  Shares all, on_ramp;
  std::size_t frames = 0, ramp_frames = 0;
};

void measure(WorldRun& run) {
  for (const sim::RobotFrame& frame : test::leaderFrames(run.world, run.route, 10)) {
    Pose3 T_world_imu = Pose3::Identity();
    T_world_imu.linear() = frame.imu.orientation.toRotationMatrix();
    const Vector3 rpy = rollPitchYawOf(T_world_imu);
    const std::vector<std::uint8_t> ground =
        groundOfTurn(frame.scan3d->points_in_lidar, gravityAlignment(rpy.x(), rpy.y()));
    run.all.add(frame.scan3d->surface, ground);
    ++run.frames;
    if (std::abs(rollPitchYawOf(frame.T_world_base).y()) > 3.0 * kDeg) {
      run.on_ramp.add(frame.scan3d->surface, ground);
      ++run.ramp_frames;
    }
  }
}

TEST(FloorRemovalAcceptance, RemovesFloorAndRampsAndKeepsWallsAndObjectsInEveryWorld) {
  using test::LeaderRoute;
  const std::pair<const char*, LeaderRoute> cases[] = {
      {"two_level_ramp", LeaderRoute::kFollower}, {"four_ramps", LeaderRoute::kFollower},
      {"four_ramps", LeaderRoute::kLeader},       {"mezzanine", LeaderRoute::kFollower},
      {"mezzanine", LeaderRoute::kLeader},        {"long_corridor", LeaderRoute::kFollower}};
  std::vector<WorldRun> runs;
  for (const auto& [world, route] : cases)
    runs.emplace_back().world = world, runs.back().route = route;
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 2; ++w) {  // the simulator dominates; two runs at a time
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < runs.size(); i = next++) measure(runs[i]);
    });
  }
  for (std::thread& worker : workers) worker.join();
  std::cout << std::fixed << std::setprecision(2);
  for (const WorldRun& run : runs) {
    const std::string name =
        run.world + (run.route == LeaderRoute::kLeader ? " (leader)" : " (follower)");
    const auto print = [&](const char* what, const Shares& s, std::size_t frames) {
      std::cout << std::setw(26) << name << " " << what << ": " << frames
                << " frames, floor+ramp removed " << 100.0 * s.removedShare() << " % of "
                << s.ground << ", wall+object kept " << 100.0 * s.keptShare() << " % of " << s.other
                << "\n";
    };
    print("all    ", run.all, run.frames);
    EXPECT_GE(run.all.removedShare(), 0.99) << name;
    EXPECT_GE(run.all.keptShare(), 0.99) << name;
    if (run.ramp_frames == 0) continue;
    print("on ramp", run.on_ramp, run.ramp_frames);
    EXPECT_GE(run.on_ramp.removedShare(), 0.99) << name << " on a ramp";
    EXPECT_GE(run.on_ramp.keptShare(), 0.99) << name << " on a ramp";
  }
}

}  // namespace
}  // namespace mlm::leader
