// mlm_replay_log end to end on a small CARMEN log: a robot driving down a corridor 2 m wide, in
// both modes (the graph SLAM, --mapper).
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace mlm {
namespace {

namespace fs = std::filesystem;

constexpr int kScans = 20;
constexpr double kLaserAheadM = 0.1;

class ReplayLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("mlm_replay_log_test_" + std::string(info->name()) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
    writeCorridorLog();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Exit status of the tool run with `arguments`; its output goes to dir_/tool.txt.
  int runTool(const std::string& arguments) const {
    const std::string command = std::string(MLM_REPLAY_LOG_EXE) + " " + arguments + " > " +
                                path("tool.txt") + " 2>&1";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string toolOutput() const {
    std::ifstream file(path("tool.txt"));
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
  }

  // FLASER scans (180 beams) of a corridor's walls while the robot drives along x and turns
  // slightly; the laser 0.1 m ahead. A relations file holds the exact laser-to-laser poses.
  void writeCorridorLog() const {
    std::ofstream log(path("corridor.log"));
    std::ofstream relations(path("corridor.relations"));
    log << "# message formats defined: PARAM ODOM FLASER\n"
        << "PARAM robot_frontlaser_offset 0.1 nohost 0\n";
    const auto stampOf = [](int i) { return format("%.6f", 976052890.0 + 0.2 * i); };
    const auto poseText = [](const Pose2& pose) {
      return format("%.17g", pose.translation().x()) + " " +
             format("%.17g", pose.translation().y()) + " " + format("%.17g", yawOf(pose));
    };
    std::vector<Pose2> lasers;
    for (int i = 0; i < kScans; ++i) {
      const Pose2 T_odom_base = makePose2(0.05 * i, 0.0, 0.01 * std::sin(0.5 * i));
      const Pose2 T_odom_laser = T_odom_base * makePose2(kLaserAheadM, 0, 0);
      lasers.push_back(T_odom_laser);
      log << "ODOM " << poseText(T_odom_base) << " 0 0 0 " << stampOf(i) << " host 0\n";
      log << "FLASER 180";
      for (int b = 0; b < 180; ++b) {
        const double bearing = yawOf(T_odom_laser) - M_PI / 2 + b * M_PI / 180;
        log << ' ' << format("%.3f", rangeToWalls(T_odom_laser.translation(), bearing));
      }
      log << ' ' << poseText(T_odom_laser) << ' ' << poseText(T_odom_base) << ' ' << stampOf(i)
          << " host 0\n";
      if (i >= 3) {
        const Pose2 d = lasers[i - 3].inverse() * T_odom_laser;
        relations << stampOf(i - 3) << ' ' << stampOf(i) << ' '
                  << format("%.17g", d.translation().x()) << ' '
                  << format("%.17g", d.translation().y()) << " 0 0 0 "
                  << format("%.17g", yawOf(d)) << '\n';
      }
    }
    // One relation to a scan the log does not have.
    relations << "976052890.100000 976052890.200000 0.05 0 0 0 0 0\n";
  }

  // Walls at y = +-1 and an end wall at x = 3 (so that a scan matcher sees every direction);
  // 81.83 m is the SICK's "no return".
  static double rangeToWalls(const Vector2& origin, double bearing) {
    const double c = std::cos(bearing);
    const double s = std::sin(bearing);
    double range = 81.83;
    if (std::abs(s) > 1e-9) range = std::min(range, ((s > 0 ? 1.0 : -1.0) - origin.y()) / s);
    if (c > 1e-9) range = std::min(range, (3.0 - origin.x()) / c);
    return range;
  }

  static std::string format(const char* spec, double value) {
    char text[64];
    std::snprintf(text, sizeof(text), spec, value);
    return text;
  }

  fs::path dir_;
};

// The mode's option ("" or "--mapper") and what report.json calls it.
using Mode = std::pair<std::string, std::string>;
class ReplayLogModeTest : public ReplayLogTest, public ::testing::WithParamInterface<Mode> {};

TEST_P(ReplayLogModeTest, WritesTrajectoryMapAndReportThatLoadBack) {
  const auto& [option, mode] = GetParam();
  const std::string out = path("out");
  ASSERT_EQ(runTool(option + " --log " + path("corridor.log") + " --relations " +
                    path("corridor.relations") + " --output " + out),
            0)
      << toolOutput();

  const Trajectory trajectory = readTum(out + "/trajectory.tum");
  ASSERT_EQ(trajectory.size(), static_cast<std::size_t>(kScans));
  EXPECT_NEAR(trajectory.front().stamp_s, 976052890.0, 1e-6);
  // The map frame is the first pose; odometry and scans agree on the rest.
  EXPECT_NEAR(trajectory.back().pose.translation().norm(), 0.05 * (kScans - 1), 0.02);

  const LoadedMap map = readMap(out + "/map.yaml");
  int occupied = 0;
  for (int row = 0; row < map.grid.height(); ++row) {
    for (int col = 0; col < map.grid.width(); ++col) {
      occupied += map.grid.state(CellIndex(col, row)) == CellState::kOccupied;
    }
  }
  EXPECT_GT(occupied, 40);  // walls seen over about 1 m travelled
  EXPECT_TRUE(fs::exists(out + "/map.pgm"));

  std::ifstream report_file(out + "/report.json");
  const nlohmann::json report = nlohmann::json::parse(report_file);
  EXPECT_EQ(report["mode"], mode);
  EXPECT_EQ(report["scans"], kScans);
  EXPECT_NEAR(report["T_base_lidar"]["x_m"].get<double>(), kLaserAheadM, 1e-9);
  EXPECT_TRUE(report["T_base_lidar"]["from_log"].get<bool>());
  EXPECT_EQ(report["relations"]["scored"], kScans - 3);
  EXPECT_EQ(report["relations"]["skipped"], 1);
  // Odometry and scans are exact up to the ranges' 1 mm: whether the core follows the odometry
  // or matches the scans, the error stays small.
  EXPECT_LT(report["relations"]["translation_m"]["mean"].get<double>(), 0.01);
  EXPECT_LT(report["relations"]["rotation_deg"]["mean"].get<double>(), 0.2);
  EXPECT_GT(report["timings_ms"]["process_scan"]["p99"].get<double>(), 0.0);
  EXPECT_EQ(report["grid"]["occupied_cells"], occupied);
  EXPECT_EQ(report.contains("scan_graph"), mode == "scan_graph");
}

INSTANTIATE_TEST_SUITE_P(Modes, ReplayLogModeTest,
                         ::testing::Values(Mode{"", "scan_graph"}, Mode{"--mapper", "mapper"}));

TEST_F(ReplayLogTest, MaxScansAndTheShippedConfigsAreHonoured) {
  const std::string source = MLM_SOURCE_DIR;
  for (const std::string& arguments :
       {" --config " + source + "/config/replay_log.yaml",
        " --mapper --config " + source + "/config/follower.yaml"}) {
    const std::string out = path("out5");
    ASSERT_EQ(runTool("--log " + path("corridor.log") + " --max-scans 5" + arguments +
                      " --output " + out),
              0)
        << arguments << "\n" << toolOutput();
    EXPECT_EQ(readTum(out + "/trajectory.tum").size(), 5u) << arguments;
  }
}

TEST_F(ReplayLogTest, BadArgumentsGiveUsageAndExitCode2) {
  const std::string log = "--log " + path("corridor.log");
  for (const std::string& arguments : std::vector<std::string>{
           "", "--relations x.relations", log + " --bogus 1", log + " --max-scans 0",
           log + " --max-scans ten", log + " --stamp-tolerance -1", "--log", "--mapper"}) {
    EXPECT_EQ(runTool(arguments), 2) << arguments;
    EXPECT_NE(toolOutput().find("usage: mlm_replay_log"), std::string::npos) << toolOutput();
  }
}

TEST_F(ReplayLogTest, BadInputGivesExitCode1AndNamesTheFile) {
  EXPECT_EQ(runTool("--log " + path("none.log") + " --output " + path("o")), 1);
  EXPECT_NE(toolOutput().find(path("none.log")), std::string::npos) << toolOutput();
  // Each mode reads its own config: a key of the other's is unknown.
  std::ofstream(path("bad.yaml")) << "mapper: {resolution: 0.1}\n";
  EXPECT_EQ(runTool("--mapper --log " + path("corridor.log") + " --config " + path("bad.yaml") +
                    " --output " + path("o")),
            1);
  EXPECT_NE(toolOutput().find("resolution: unknown key"), std::string::npos) << toolOutput();
  EXPECT_EQ(runTool("--log " + path("corridor.log") + " --config " + path("bad.yaml") +
                    " --output " + path("o")),
            1);
  EXPECT_NE(toolOutput().find("mapper: unknown key"), std::string::npos) << toolOutput();
  std::ofstream(path("bad_graph.yaml")) << "scan_graph: {target_scan: 3}\n";
  EXPECT_EQ(runTool("--log " + path("corridor.log") + " --config " + path("bad_graph.yaml") +
                    " --output " + path("o")),
            1);
  EXPECT_NE(toolOutput().find("bad_graph.yaml: scan_graph: target_scan: unknown key"),
            std::string::npos)
      << toolOutput();
}

}  // namespace
}  // namespace mlm
