// Checkpoint round trips of the LiDAR odometry: the local map, the pose graph and the odometry,
// which after a load must register the next scans bit for bit as the one that saved it.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/lidar_odometry.hpp"

#include "box_room.hpp"
#include "state_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

namespace mlm::leader {
namespace {

// ---- A 12 x 8 x 3 m room with a crate, a pillar and a low box, seen by a VLP-16. ----

const test::BoxWorld kRoom = test::boxRoom();

// One noise-free turn from T_world_base: 16 rings over +-15 deg, 0.8 deg columns, the LiDAR
// 0.6 m above base_link (the config's default mounting).
Points scanOf(const Pose3& T_world_base) { return test::ringScan(kRoom, T_world_base, 450, 0.8); }

// Counter-clockwise 0.1 m a scan on a circle of 1.5 m around (-0.5, -0.5), with wheels that
// overstate the distance by 5 % and the turns by 20 %, and an IMU that misses every seventh
// scan: a keyframe about every fourth scan (the turn), back near the start after 3 m.
std::vector<OdometryInput> circleDrive(int scans) {
  std::vector<OdometryInput> inputs;
  Pose2 T_wheel_base = Pose2::Identity();
  Pose3 T_world_last = Pose3::Identity();
  for (int i = 0; i < scans; ++i) {
    const double angle = -M_PI / 2.0 + i * 0.1 / 1.5;
    const Pose3 T_world_base = makePose3(
        Vector3(-0.5 + 1.5 * std::cos(angle), -0.5 + 1.5 * std::sin(angle), 0.0), 0.0, 0.0,
        angle + M_PI / 2.0);
    if (i > 0) {
      const Pose2 step = toPose2(T_world_last).inverse() * toPose2(T_world_base);
      T_wheel_base = T_wheel_base * makePose2(1.05 * step.translation().x(),
                                              1.05 * step.translation().y(), 1.2 * yawOf(step));
    }
    OdometryInput input;
    input.stamp_s = 0.1 * i;
    input.points_in_lidar = scanOf(T_world_base);
    input.T_wheel_base = T_wheel_base;
    if (i % 7 != 3) input.imu_tilt = ImuTilt{};
    inputs.push_back(std::move(input));
    T_world_last = T_world_base;
  }
  return inputs;
}

// Loops after 3 m instead of 15, so that a short drive round the room closes some, and each
// loop rebuilds the map (its corrections are a fraction of a millimetre here).
LidarOdometryConfig loopingConfig() {
  LidarOdometryConfig config;
  config.loop_closure.min_travel_m = 3.0;
  config.loop_closure.min_travel_between_loops_m = 2.0;
  config.loop_closure.rebuild_map_m = 0.0;
  return config;
}

using test::load;
using test::stateOf;

// `bytes` cut at about 50 evenly spaced offsets (and one byte short) throws InputError each time
// and leaves `state` as it was.
template <typename State>
void expectCutsFail(State& state, const std::vector<std::uint8_t>& bytes) {
  const std::vector<std::uint8_t> before = stateOf(state);
  const std::size_t step = std::max<std::size_t>(1, bytes.size() / 50);
  std::vector<std::size_t> cuts;
  for (std::size_t cut = 0; cut < bytes.size(); cut += step) cuts.push_back(cut);
  cuts.push_back(bytes.size() - 1);
  for (const std::size_t cut : cuts) {
    bytes::Reader in(bytes.data(), cut, "cut state");
    EXPECT_THROW(state.loadState(in), InputError) << "cut at " << cut << " of " << bytes.size();
  }
  EXPECT_TRUE(stateOf(state) == before) << "the failed loads changed the state";
}

bool sameBits(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::memcmp(a.data(), b.data(), sizeof(Eigen::Vector3f)) == 0;
}

void expectSamePlanes(const LocalMap& expected, const LocalMap& actual) {
  const std::vector<MapPlane> a = expected.planes();
  const std::vector<MapPlane> b = actual.planes();
  ASSERT_EQ(a.size(), b.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    differing += !sameBits(a[i].point_in_odom, b[i].point_in_odom) ||
                 !sameBits(a[i].normal_in_odom, b[i].normal_in_odom);
  }
  EXPECT_EQ(differing, 0u) << "of " << a.size() << " planes";
}

void expectSameResult(const OdometryResult& expected, const OdometryResult& actual,
                      std::size_t scan) {
  EXPECT_TRUE(actual.T_odom_base.matrix() == expected.T_odom_base.matrix()) << "scan " << scan;
  EXPECT_TRUE(actual.T_odom_base_seed.matrix() == expected.T_odom_base_seed.matrix())
      << "scan " << scan;
  EXPECT_EQ(actual.status, expected.status) << "scan " << scan;
  EXPECT_EQ(actual.keyframe, expected.keyframe) << "scan " << scan;
  EXPECT_EQ(actual.loop_closed, expected.loop_closed) << "scan " << scan;
  EXPECT_EQ(actual.iterations, expected.iterations) << "scan " << scan;
  EXPECT_EQ(actual.converged, expected.converged) << "scan " << scan;
  EXPECT_EQ(actual.inlier_fraction, expected.inlier_fraction) << "scan " << scan;
  EXPECT_EQ(actual.rms_m, expected.rms_m) << "scan " << scan;
}

// The points of `T_world_base`'s turn in the world frame, with the LiDAR they were seen from.
void insertScan(LocalMap& map, const Pose3& T_world_base) {
  const Pose3 T_world_lidar = T_world_base * Eigen::Translation3d(0.0, 0.0, 0.6);
  map.insert(transformPoints(scanOf(T_world_base), T_world_lidar),
             T_world_lidar.translation().cast<float>());
}

TEST(LocalMapState, ALoadedMapIteratesAndGrowsInTheSameOrder) {
  LocalMapConfig config;
  config.radius_m = 4.0;
  config.voxel_size_m = 0.25;
  LocalMap map(config);
  insertScan(map, makePose3(Vector3(-3.0, -0.5, 0.0), 0.0, 0.0, 0.0));
  insertScan(map, makePose3(Vector3(-2.0, 0.5, 0.0), 0.0, 0.0, 0.5));
  map.removeFarFrom(Vector3(-2.0, 0.5, 0.0));  // erasures leave the hash as it grew
  const std::vector<std::uint8_t> state = stateOf(map);
  LocalMap loaded(config);
  load(loaded, state);
  EXPECT_EQ(loaded.size(), map.size());
  expectSamePlanes(map, loaded);
  EXPECT_TRUE(stateOf(loaded) == state) << "saved again, the state differs";
  // Growing both the same way, to four times the cells (the hash rehashes), keeps them equal.
  for (const Pose3& pose : {makePose3(Vector3(2.0, -2.0, 0.0), 0.0, 0.0, 2.0),
                            makePose3(Vector3(4.0, 2.5, 0.0), 0.0, 0.0, -2.0)}) {
    insertScan(map, pose);
    insertScan(loaded, pose);
  }
  expectSamePlanes(map, loaded);
  EXPECT_TRUE(stateOf(loaded) == stateOf(map)) << "the states differ";
  // Another voxel size or a cut state: InputError, and the map is left as it was.
  LocalMapConfig coarse_config;
  coarse_config.voxel_size_m = 1.0;
  LocalMap coarse(coarse_config);
  bytes::Reader in(state, "state");
  EXPECT_THROW(coarse.loadState(in), InputError);
  EXPECT_TRUE(coarse.empty());
  expectCutsFail(loaded, state);
}

TEST(PoseGraph3dState, ALoadedGraphOptimisesBitForBit) {
  PoseGraph3d graph;
  const std::vector<Pose3> truth{makePose3(Vector3(0, 0, 0), 0, 0, 0),
                                 makePose3(Vector3(2, 0, 0), 0, 0, M_PI / 2),
                                 makePose3(Vector3(2, 2, 0.1), 0.01, 0, M_PI),
                                 makePose3(Vector3(0, 2, 0), 0, -0.02, -M_PI / 2)};
  for (std::size_t k = 0; k < truth.size(); ++k) {
    graph.addNode(truth[k] * makePose3(Vector3(0.05 * k, -0.03 * k, 0.0), 0.0, 0.0, 0.02 * k));
  }
  for (int k = 0; k < 4; ++k) {
    PoseGraph3dEdge edge;
    edge.from = k;
    edge.to = (k + 1) % 4;
    edge.T_from_to = truth[static_cast<std::size_t>(edge.from)].inverse() *
                     truth[static_cast<std::size_t>(edge.to)];
    edge.information = diagonalInformation(0.01 * (k + 1), 0.003);
    edge.kind = k == 3 ? PoseEdgeKind::kLoop : PoseEdgeKind::kOdometry;
    graph.addEdge(edge);
  }
  const std::vector<std::uint8_t> state = stateOf(graph);
  PoseGraph3d loaded;
  load(loaded, state);
  ASSERT_EQ(loaded.size(), graph.size());
  ASSERT_EQ(loaded.edges().size(), graph.edges().size());
  for (std::size_t i = 0; i < graph.edges().size(); ++i) {
    const PoseGraph3dEdge& a = graph.edges()[i];
    const PoseGraph3dEdge& b = loaded.edges()[i];
    EXPECT_EQ(b.from, a.from);
    EXPECT_EQ(b.to, a.to);
    EXPECT_TRUE(b.T_from_to.matrix() == a.T_from_to.matrix());
    EXPECT_TRUE(b.information == a.information);
    EXPECT_EQ(b.kind, a.kind);
  }
  const PoseGraph3dConfig config;
  EXPECT_EQ(loaded.optimize(config).iterations, graph.optimize(config).iterations);
  for (std::size_t k = 0; k < graph.size(); ++k) {
    EXPECT_TRUE(loaded.poses()[k].matrix() == graph.poses()[k].matrix()) << "node " << k;
  }
  // An edge that joins a node to itself (edge 0's `to` set to its `from`) fails as addEdge does.
  std::vector<std::uint8_t> self_loop = state;
  const std::size_t edge0 = 8 + 4 * 96 + 8;
  std::memcpy(&self_loop[edge0 + 4], &self_loop[edge0], 4);
  bytes::Reader in(self_loop, "state");
  EXPECT_THROW(loaded.loadState(in), InputError);
  expectCutsFail(loaded, state);
  EXPECT_TRUE(stateOf(loaded) == stateOf(graph)) << "the states differ";
}

TEST(LidarOdometryState, ALoadedOdometryRegistersTheNextScansBitForBit) {
  const std::vector<OdometryInput> inputs = circleDrive(76);
  const std::size_t saved_after = 46;  // between keyframes: tilt residuals are pending
  const LidarOdometryConfig config = loopingConfig();
  LidarOdometry odometry(config);
  for (std::size_t i = 0; i < saved_after; ++i) odometry.registerScan(inputs[i]);
  ASSERT_GE(odometry.poseGraph().size(), 5u);
  EXPECT_GE(odometry.loopClosures(), 1u);
  const std::vector<std::uint8_t> state = stateOf(odometry);
  std::printf("odometry state after %zu scans: %zu bytes, %zu keyframes, %zu loops, %zu map "
              "points\n", saved_after, state.size(), odometry.poseGraph().size(),
              odometry.loopClosures(), odometry.localMap().size());

  LidarOdometry restored(config);
  load(restored, state);
  EXPECT_TRUE(stateOf(restored) == state) << "saved again, the state differs";
  expectSamePlanes(odometry.localMap(), restored.localMap());

  // Cut short or of another format: InputError, and the odometry is left as it was.
  LidarOdometry damaged(config);
  load(damaged, state);
  expectCutsFail(damaged, state);
  std::vector<std::uint8_t> other_format = state;
  ++other_format[4];
  bytes::Reader in(other_format, "state");
  EXPECT_THROW(damaged.loadState(in), InputError);

  std::size_t loops_after = 0;
  for (std::size_t i = saved_after; i < inputs.size(); ++i) {
    const OdometryResult expected = odometry.registerScan(inputs[i]);
    expectSameResult(expected, restored.registerScan(inputs[i]), i);
    if (i == saved_after) expectSameResult(expected, damaged.registerScan(inputs[i]), i);
    loops_after += expected.loop_closed;
  }
  EXPECT_GE(loops_after, 1u);
  expectSamePlanes(odometry.localMap(), restored.localMap());
  EXPECT_TRUE(stateOf(restored) == stateOf(odometry)) << "the states differ";

  // A fresh odometry's state (no scan, no loop, an empty hash) round-trips too.
  const LidarOdometry fresh(config);
  LidarOdometry fresh_loaded(config);
  load(fresh_loaded, stateOf(fresh));
  EXPECT_TRUE(stateOf(fresh_loaded) == stateOf(fresh)) << "the states differ";
  expectSameResult(LidarOdometry(config).registerScan(inputs[0]),
                   fresh_loaded.registerScan(inputs[0]), 0);
}

}  // namespace
}  // namespace mlm::leader
