// rostest node: waits for the demo's export and checks it against the world it simulated.
// - the run reached its end: report.json with every key, a map for each expected level;
// - occupied cells of the ground-floor map lie on the world's surfaces at the 2D LiDAR height
//   (within `wall_tolerance_m`) for at least `min_on_wall_fraction` of them (`check_map`);
// - report.json holds the ATE that an independent computation gets from the exported TUM files.
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/segment_distance.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Params {
  std::string output_dir;
  std::string world_file;
  double timeout_s = 600.0;
  double scan_height_m = 0.3;
  double wall_tolerance_m = 0.15;
  double min_on_wall_fraction = 0.9;
  bool check_map = true;                 ///< check the level-0 map against the world's walls
  double max_ate_xy_m = 0.0;             ///< the follower's ATE RMSE in x and in y (0: unchecked)
  /// The base station's Monte Carlo localization of the follower (and of the leader, in runs
  /// with one): ATE RMSE in x and in y (0: unchecked).
  double max_localization_ate_xy_m = 0.0;
  /// report.json's localization.kidnap_recover_s and global_converge_s, the longest time the
  /// base station took to find a kidnapped robot and a globally localized one (0: unchecked;
  /// when checked, the run must have had such an event).
  double max_kidnap_recover_s = 0.0;
  double max_global_converge_s = 0.0;
  /// report.json's localization.tracking: the localization's ATE RMSE in x and y outside the
  /// times it was finding a robot, per robot (0: unchecked).
  double max_tracking_ate_xy_m = 0.0;
  /// The leader (worlds with one): its LiDAR odometry's ATE RMSE in x, y and z, and its 2.5D
  /// map's exports (0: no leader in this run).
  double max_leader_ate_m = 0.0;
};
Params g_params;

// Per-axis RMSE after nearest-stamp association within 20 ms, written out here on purpose
// instead of calling mlm::computeAte: the check must not share the code it checks.
std::array<double, 4> independentAte(const mlm::Trajectory& estimate, const mlm::Trajectory& truth,
                                     std::size_t* samples) {
  std::array<double, 4> sum{0, 0, 0, 0};
  *samples = 0;
  std::size_t j = 0;
  for (const auto& e : estimate) {
    while (j + 1 < truth.size() &&
           std::abs(truth[j + 1].stamp_s - e.stamp_s) <= std::abs(truth[j].stamp_s - e.stamp_s)) {
      ++j;
    }
    if (truth.empty() || std::abs(truth[j].stamp_s - e.stamp_s) > 0.02) continue;
    const mlm::Vector3 d = e.pose.translation() - truth[j].pose.translation();
    for (int axis = 0; axis < 3; ++axis) sum[axis] += d[axis] * d[axis];
    sum[3] += d.squaredNorm();
    ++*samples;
  }
  for (double& s : sum) s = *samples ? std::sqrt(s / *samples) : 0.0;
  return sum;
}

class DemoOutputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path report = fs::path(g_params.output_dir) / "report.json";
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(g_params.timeout_s);
    while (!fs::exists(report) && ros::WallTime::now() < deadline && ros::ok()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  fs::path out(const std::string& name) const { return fs::path(g_params.output_dir) / name; }
};

TEST_F(DemoOutputs, ReportWasWritten) {
  ASSERT_TRUE(fs::exists(out("report.json")))
      << "no report.json in " << g_params.output_dir << " after " << g_params.timeout_s << " s";
  const YAML::Node report = YAML::LoadFile(out("report.json").string());
  for (const char* key : {"world", "seed", "sim_time_s", "wall_time_s", "robots", "bytes_sent",
                          "timings_ms"}) {
    EXPECT_TRUE(report[key].IsDefined()) << "report.json lacks " << key;
  }
  const YAML::Node follower = report["robots"]["follower"];
  ASSERT_TRUE(follower.IsDefined());
  // Every built-in world's follower route visits every level; the base station numbers them
  // 0..n-1 in the order they were found.
  std::vector<int> every_level(mlm::sim::loadWorld(g_params.world_file).levels.size());
  std::iota(every_level.begin(), every_level.end(), 0);
  const auto levels = follower["levels_visited"].as<std::vector<int>>();
  EXPECT_EQ(levels, every_level) << "the follower should have mapped every level";
  EXPECT_GT(report["bytes_sent"]["follower"].as<long long>(), 0);
  for (const int level : every_level) {
    EXPECT_TRUE(fs::exists(out("map_level_" + std::to_string(level) + ".pgm"))) << level;
    EXPECT_TRUE(fs::exists(out("map_level_" + std::to_string(level) + ".yaml"))) << level;
  }
}

TEST_F(DemoOutputs, GroundFloorMapLiesOnTheWorldsWalls) {
  if (!g_params.check_map) GTEST_SKIP() << "map check off for this world";
  ASSERT_TRUE(fs::exists(out("map_level_0.yaml")));
  const mlm::sim::World world = mlm::sim::loadWorld(g_params.world_file);
  const double level0_height = world.levels.front().height_m;
  const mlm::sim::SegmentDistance walls(
      mlm::sim::sliceMesh(mlm::sim::buildWorldMesh(world), level0_height + g_params.scan_height_m));
  const mlm::LoadedMap map = mlm::readMap(out("map_level_0.yaml").string());
  std::size_t occupied = 0;
  std::size_t on_wall = 0;
  for (int row = 0; row < map.grid.height(); ++row) {
    for (int col = 0; col < map.grid.width(); ++col) {
      const mlm::CellIndex cell(col, row);
      if (map.grid.state(cell) != mlm::CellState::kOccupied) continue;
      ++occupied;
      on_wall += walls.distanceM(map.grid.cellCenter(cell)) <= g_params.wall_tolerance_m;
    }
  }
  ASSERT_GT(occupied, 100u);
  const double fraction = static_cast<double>(on_wall) / static_cast<double>(occupied);
  std::printf("[ demo ] level 0: %zu occupied cells, %.1f %% within %.2f m of a wall\n", occupied,
              100.0 * fraction, g_params.wall_tolerance_m);
  EXPECT_GE(fraction, g_params.min_on_wall_fraction);
}

TEST_F(DemoOutputs, ReportAteMatchesTheExportedTrajectories) {
  ASSERT_TRUE(fs::exists(out("report.json")));
  const YAML::Node ate = YAML::LoadFile(out("report.json").string())["robots"]["follower"];
  const mlm::Trajectory estimate = mlm::readTum(out("trajectories/follower_estimate.tum").string());
  const mlm::Trajectory truth = mlm::readTum(out("trajectories/follower_ground_truth.tum").string());
  std::size_t samples = 0;
  const auto rmse = independentAte(estimate, truth, &samples);
  ASSERT_GT(samples, 100u);
  EXPECT_EQ(ate["samples"].as<std::size_t>(), samples);
  const char* axes[] = {"x", "y", "z", "xyz"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(ate["ate_rmse_m"][axes[i]].as<double>(), rmse[i], 1e-6) << axes[i];
  }
  std::printf("[ demo ] follower ATE RMSE x %.3f y %.3f z %.3f xyz %.3f m over %zu poses\n",
              rmse[0], rmse[1], rmse[2], rmse[3], samples);
  if (g_params.max_ate_xy_m > 0.0) {
    EXPECT_LE(rmse[0], g_params.max_ate_xy_m) << "follower ATE RMSE in x";
    EXPECT_LE(rmse[1], g_params.max_ate_xy_m) << "follower ATE RMSE in y";
  }
}

TEST_F(DemoOutputs, LocalizationInTheMergedMapIsAccurate) {
  if (!(g_params.max_localization_ate_xy_m > 0.0)) GTEST_SKIP() << "not checked in this test";
  ASSERT_TRUE(fs::exists(out("report.json")));
  std::vector<std::string> robots{"follower"};
  if (g_params.max_leader_ate_m > 0.0) robots.push_back("leader");
  for (const std::string& robot : robots) {
    const YAML::Node report =
        YAML::LoadFile(out("report.json").string())["robots"][robot]["localization"];
    ASSERT_TRUE(report.IsDefined()) << "report.json has no localization of the " << robot;
    const mlm::Trajectory localized =
        mlm::readTum(out("trajectories/" + robot + "_localization.tum").string());
    const mlm::Trajectory truth =
        mlm::readTum(out("trajectories/" + robot + "_ground_truth.tum").string());
    std::size_t samples = 0;
    const auto rmse = independentAte(localized, truth, &samples);
    ASSERT_GT(samples, 100u) << robot;
    EXPECT_EQ(report["samples"].as<std::size_t>(), samples) << robot;
    EXPECT_NEAR(report["ate_rmse_m"]["x"].as<double>(), rmse[0], 1e-6) << robot;
    std::printf("[ demo ] %s localization ATE RMSE x %.3f y %.3f z %.3f m over %zu poses\n",
                robot.c_str(), rmse[0], rmse[1], rmse[2], samples);
    EXPECT_LE(rmse[0], g_params.max_localization_ate_xy_m) << robot << " localization ATE RMSE in x";
    EXPECT_LE(rmse[1], g_params.max_localization_ate_xy_m) << robot << " localization ATE RMSE in y";
  }
}

TEST_F(DemoOutputs, KidnappedAndGloballyLocalizedRobotsAreFoundInTime) {
  const std::pair<const char*, double> checks[] = {
      {"kidnap_recover_s", g_params.max_kidnap_recover_s},
      {"global_converge_s", g_params.max_global_converge_s}};
  if (!(checks[0].second > 0.0) && !(checks[1].second > 0.0)) GTEST_SKIP() << "no such event here";
  ASSERT_TRUE(fs::exists(out("report.json")));
  const YAML::Node localization = YAML::LoadFile(out("report.json").string())["localization"];
  ASSERT_TRUE(localization.IsDefined()) << "report.json has no localization events";
  for (const YAML::Node& event : localization["events"]) {
    std::printf("[ demo ] %s %s at %.1f s: found after %s s\n",
                event["robot"].as<std::string>().c_str(), event["kind"].as<std::string>().c_str(),
                event["at_s"].as<double>(),
                event["found_after_s"].IsNull() ? "never"
                                                : event["found_after_s"].as<std::string>().c_str());
  }
  for (const auto& [key, limit] : checks) {
    if (!(limit > 0.0)) continue;
    ASSERT_TRUE(localization[key].IsDefined()) << "the run had no event for " << key;
    ASSERT_FALSE(localization[key].IsNull()) << key << ": a robot was never found";
    EXPECT_LE(localization[key].as<double>(), limit) << key;
  }
  if (!(g_params.max_tracking_ate_xy_m > 0.0)) return;
  ASSERT_TRUE(localization["tracking"]["follower"].IsDefined());
  for (const auto& entry : localization["tracking"]) {
    const std::string robot = entry.first.as<std::string>();
    const YAML::Node ate = entry.second["ate_rmse_m"];
    std::printf("[ demo ] %s tracking ATE RMSE outside the events x %.3f y %.3f m over %d poses\n",
                robot.c_str(), ate["x"].as<double>(), ate["y"].as<double>(),
                entry.second["samples"].as<int>());
    EXPECT_LE(ate["x"].as<double>(), g_params.max_tracking_ate_xy_m) << robot << " tracking x";
    EXPECT_LE(ate["y"].as<double>(), g_params.max_tracking_ate_xy_m) << robot << " tracking y";
  }
}

TEST_F(DemoOutputs, LeaderTrajectoryIsAccurateAndIts25dMapWasExported) {
  if (!(g_params.max_leader_ate_m > 0.0)) GTEST_SKIP() << "no leader in this run";
  ASSERT_TRUE(fs::exists(out("report.json")));
  const YAML::Node leader = YAML::LoadFile(out("report.json").string())["robots"]["leader"];
  ASSERT_TRUE(leader.IsDefined()) << "report.json has no leader";
  const mlm::Trajectory estimate = mlm::readTum(out("trajectories/leader_estimate.tum").string());
  const mlm::Trajectory truth = mlm::readTum(out("trajectories/leader_ground_truth.tum").string());
  std::size_t samples = 0;
  const auto rmse = independentAte(estimate, truth, &samples);
  ASSERT_GT(samples, 100u);
  EXPECT_NEAR(leader["ate_rmse_m"]["xyz"].as<double>(), rmse[3], 1e-6);
  std::printf("[ demo ] leader ATE RMSE x %.3f y %.3f z %.3f xyz %.3f m over %zu poses\n",
              rmse[0], rmse[1], rmse[2], rmse[3], samples);
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(rmse[i], g_params.max_leader_ate_m) << "leader ATE RMSE in " << axes[i];
  }
  // The leader exports its map when the simulation is done, as the base station exports the
  // run: its files may come a moment after report.json.
  const std::vector<const char*> files{"map_25d.bt", "map_25d.ply", "map_25d.pcd",
                                       "elevation_level_0.png"};
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
  while (!std::all_of(files.begin(), files.end(), [&](const char* f) { return fs::exists(out(f)); }) &&
         ros::WallTime::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last one being written
  for (const char* file : files) {
    ASSERT_TRUE(fs::exists(out(file))) << file;
    EXPECT_GT(fs::file_size(out(file)), 1000u) << file;
  }
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "demo_outputs_test");
  ros::NodeHandle private_nh("~");
  private_nh.getParam("output_dir", g_params.output_dir);
  private_nh.getParam("world_file", g_params.world_file);
  private_nh.param("timeout_s", g_params.timeout_s, g_params.timeout_s);
  private_nh.param("scan_height_m", g_params.scan_height_m, g_params.scan_height_m);
  private_nh.param("wall_tolerance_m", g_params.wall_tolerance_m, g_params.wall_tolerance_m);
  private_nh.param("min_on_wall_fraction", g_params.min_on_wall_fraction,
                   g_params.min_on_wall_fraction);
  private_nh.param("check_map", g_params.check_map, g_params.check_map);
  private_nh.param("max_ate_xy_m", g_params.max_ate_xy_m, g_params.max_ate_xy_m);
  private_nh.param("max_localization_ate_xy_m", g_params.max_localization_ate_xy_m,
                   g_params.max_localization_ate_xy_m);
  private_nh.param("max_leader_ate_m", g_params.max_leader_ate_m, g_params.max_leader_ate_m);
  private_nh.param("max_kidnap_recover_s", g_params.max_kidnap_recover_s,
                   g_params.max_kidnap_recover_s);
  private_nh.param("max_global_converge_s", g_params.max_global_converge_s,
                   g_params.max_global_converge_s);
  private_nh.param("max_tracking_ate_xy_m", g_params.max_tracking_ate_xy_m,
                   g_params.max_tracking_ate_xy_m);
  // A report left by an earlier run would pass for this one's: start from an empty folder. The
  // nodes write nothing there before the run ends but their checkpoint folders, which they
  // made already (and which the run's own /run_id keeps from being resumed by another run).
  std::error_code ignored;
  for (const auto& entry : fs::directory_iterator(g_params.output_dir, ignored)) {
    if (entry.path().filename().string().rfind("checkpoint", 0) != 0) fs::remove_all(entry.path(), ignored);
  }
  return RUN_ALL_TESTS();
}
