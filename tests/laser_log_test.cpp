#include "multilevel_mapping/common/laser_log.hpp"

#include "benchdata.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace mlm {
namespace {

namespace fs = std::filesystem;
using test::has;
using test::inputErrorOf;

class LaserLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("mlm_laser_log_test_" + std::string(info->name()) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string writeFile(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << content;
    return path;
  }

  std::string writeGzip(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    gzFile file = gzopen(path.c_str(), "wb");
    gzwrite(file, content.data(), static_cast<unsigned>(content.size()));
    gzclose(file);
    return path;
  }

  fs::path dir_;
};

// A CARMEN log of the Intel kind: comments, PARAMs, ODOM lines, NEFF (skipped), two FLASERs with
// a laser 0.1 m ahead of the robot, the second one rotated.
const std::string kCarmenLog =
    "# message formats defined: PARAM SYNC ODOM FLASER RLASER TRUEPOS\n"
    "PARAM robot_frontlaser_offset 0.1 nohost 0\n"
    "ODOM 0 0 0 0 0 0 976052890.0 pippo 32.0\n"
    "FLASER 4 1.0 2.5 81.83 0.5 0.1 0 0 0 0 0 976052890.244111 pippo 32.9068\n"
    "NEFF 15\n"
    "ODOM 1 2 1.5707963267948966 0 0 0 976052891.0 pippo 33.0\n"
    "SYNC x\n"
    "FLASER 4 1 2 3 4 1 2.1 1.5707963267948966 1 2 1.5707963267948966 976052892.4424 pippo 35.1\n";

TEST_F(LaserLogTest, FlaserKeepsStampsRangesOdometryAndMount) {
  const LaserLog log = readCarmenLog(writeFile("a.log", kCarmenLog));
  ASSERT_EQ(log.records.size(), 2u);
  const LaserRecord& first = log.records[0];
  EXPECT_EQ(first.stamp_s, 976052890.244111);  // the nearest double, not a sum of parts
  EXPECT_EQ(first.ranges_m, (std::vector<float>{1.0f, 2.5f, 81.83f, 0.5f}));
  EXPECT_DOUBLE_EQ(first.angle_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(first.angle_increment_rad, M_PI / 3);  // 180 deg / (n - 1) for n = 4
  EXPECT_DOUBLE_EQ(first.range_max_m, 80.0);
  EXPECT_TRUE(first.T_odom_base.isApprox(Pose2::Identity()));
  ASSERT_TRUE(first.T_base_laser);
  EXPECT_TRUE(first.T_base_laser->isApprox(makePose2(0.1, 0, 0)));
  const LaserRecord& second = log.records[1];
  EXPECT_EQ(second.stamp_s, 976052892.4424);
  EXPECT_TRUE(second.T_odom_base.isApprox(makePose2(1, 2, M_PI / 2)));
  ASSERT_TRUE(second.T_base_laser);
  EXPECT_TRUE(second.T_base_laser->isApprox(makePose2(0.1, 0, 0), 1e-12));
  EXPECT_EQ(log.odometry_messages, 2u);
  EXPECT_EQ(log.reordered_records, 0u);
  EXPECT_EQ(log.skipped_messages, (std::map<std::string, std::size_t>{{"NEFF", 1}, {"SYNC", 1}}));
  EXPECT_EQ(log.params.at("robot_frontlaser_offset"), "0.1");
}

TEST_F(LaserLogTest, FlaserBearingsFollowCarmensGuessFromTheCount) {
  const auto bearings = [&](int n) {
    std::string line = "FLASER " + std::to_string(n);
    for (int i = 0; i < n; ++i) line += " 1";
    const LaserLog log = readCarmenLog(writeFile("b.log", line + " 0 0 0 0 0 0 5.0 host 5.0\n"));
    return std::make_pair(log.records.at(0).angle_min_rad, log.records.at(0).angle_increment_rad);
  };
  for (const int n : {180, 181}) EXPECT_DOUBLE_EQ(bearings(n).second, M_PI / 180) << n;
  for (const int n : {360, 361}) EXPECT_DOUBLE_EQ(bearings(n).second, M_PI / 360) << n;
  EXPECT_DOUBLE_EQ(bearings(401).second, M_PI / 720);
  EXPECT_DOUBLE_EQ(bearings(180).first, -M_PI / 2);
}

TEST_F(LaserLogTest, GzipIsReadWhateverTheName) {
  const LaserLog plain = readCarmenLog(writeFile("a.log", kCarmenLog));
  for (const std::string name : {"a.log.gz", "a.clf"}) {
    const LaserLog zipped = readCarmenLog(writeGzip(name, kCarmenLog));
    ASSERT_EQ(zipped.records.size(), plain.records.size()) << name;
    for (std::size_t i = 0; i < plain.records.size(); ++i) {
      EXPECT_EQ(zipped.records[i].stamp_s, plain.records[i].stamp_s);
      EXPECT_EQ(zipped.records[i].ranges_m, plain.records[i].ranges_m);
    }
    EXPECT_EQ(zipped.odometry_messages, 2u);
  }
}

TEST_F(LaserLogTest, TruncatedGzipIsAnError) {
  std::string long_log;
  for (int i = 0; i < 2000; ++i) long_log += kCarmenLog;
  const std::string path = writeGzip("t.log.gz", long_log);
  fs::resize_file(path, fs::file_size(path) / 2);
  const std::string message = inputErrorOf([&] { readCarmenLog(path); });
  EXPECT_TRUE(has(message, path + ": cannot read the file")) << message;
}

TEST_F(LaserLogTest, CrlfAndLinesWithoutHostAreRead) {
  const LaserLog log = readCarmenLog(writeFile(
      "c.log", "FLASER 2 1 2 0 0 0 0 0 0 7.5\r\nFLASER 2 1 2 0 0 0 0 0 0 8.5 host\r\n"));
  ASSERT_EQ(log.records.size(), 2u);
  EXPECT_EQ(log.records[1].stamp_s, 8.5);
}

TEST_F(LaserLogTest, RobotLaserGivesBearingsMaxRangeAndMount) {
  // type start fov res max accuracy remission_mode n r.. m e.. laser(3) robot(3) tv rv fs ss ta
  // ipc host logger
  const std::string line =
      "ROBOTLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 3 1.5 2.5 3.5 2 0.7 0.8 "
      "2 3.2 1.5707963267948966 2 3 1.5707963267948966 0 0 0.1 0.2 0.3 100.25 host 100.26\n";
  const LaserLog log = readCarmenLog(writeFile("r.log", line));
  ASSERT_EQ(log.records.size(), 1u);
  const LaserRecord& record = log.records[0];
  EXPECT_DOUBLE_EQ(record.angle_min_rad, -1.5);
  EXPECT_DOUBLE_EQ(record.angle_increment_rad, 0.01);
  EXPECT_DOUBLE_EQ(record.range_max_m, 30.0);
  EXPECT_EQ(record.ranges_m, (std::vector<float>{1.5f, 2.5f, 3.5f}));
  EXPECT_TRUE(record.T_odom_base.isApprox(makePose2(2, 3, M_PI / 2)));
  ASSERT_TRUE(record.T_base_laser);
  EXPECT_TRUE(record.T_base_laser->isApprox(makePose2(0.2, 0, 0), 1e-9));
  EXPECT_EQ(record.stamp_s, 100.25);
}

TEST_F(LaserLogTest, RawLaserTakesInterpolatedOdometry) {
  const std::string log_text =
      "RAWLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 2 1 2 0 0.5 host 0.5\n"  // before any ODOM: dropped
      "ODOM 0 0 3.1 0 0 0 1.0 host 1.0\n"
      "RAWLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 2 1 2 1 9 1.5 host 1.5\n"
      "ODOM 1 2 -3.1 0 0 0 2.0 host 2.0\n"
      "RAWLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 2 1 2 0 2.0 host 2.0\n"
      "RAWLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 2 1 2 0 2.5 host 2.5\n";  // after: dropped
  const LaserLog log = readCarmenLog(writeFile("raw.log", log_text));
  ASSERT_EQ(log.records.size(), 2u);
  EXPECT_EQ(log.scans_without_odometry, 2u);
  EXPECT_EQ(log.records[0].stamp_s, 1.5);
  EXPECT_NEAR(log.records[0].T_odom_base.translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(log.records[0].T_odom_base.translation().y(), 1.0, 1e-12);
  // Across +-pi the short way: 3.1 -> -3.1 passes pi.
  EXPECT_NEAR(std::abs(yawOf(log.records[0].T_odom_base)), M_PI, 1e-9);
  EXPECT_FALSE(log.records[0].T_base_laser);
  EXPECT_TRUE(log.records[1].T_odom_base.isApprox(makePose2(1, 2, -3.1)));
}

TEST_F(LaserLogTest, RecordsOutOfTimeOrderAreSortedAndCounted) {
  const LaserLog log = readCarmenLog(writeFile("o.log",
                                               "FLASER 1 1 0 0 0 0 0 0 940.654 h 1\n"
                                               "FLASER 1 2 0 0 0 0 0 0 940.54 h 2\n"
                                               "FLASER 1 3 0 0 0 0 0 0 954.436 h 3\n"));
  ASSERT_EQ(log.records.size(), 3u);
  EXPECT_EQ(log.reordered_records, 1u);
  EXPECT_EQ(log.records[0].ranges_m[0], 2.0f);
  EXPECT_EQ(log.records[1].ranges_m[0], 1.0f);
}

TEST_F(LaserLogTest, MalformedLinesNameFileLineAndProblem) {
  const struct {
    std::string content;
    std::string expected;
  } cases[] = {
      {"# c\nFLASER 3 1 2\n", ": line 2: FLASER: range 3 is missing"},
      {"FLASER 3 1 x 3 0 0 0 0 0 0 1.0 h 1.0\n", ": line 1: FLASER: range 2 'x' is not a number"},
      {"FLASER 2 1 2 3 0 0 0 0 0 0 1.0 h 1.0\n", ": line 1: FLASER: 3 fields after the timestamp"},
      {"FLASER 0 0 0 0 0 0 0 1.0 h 1.0\n", ": line 1: FLASER: num_readings"},
      {"FLASER 2.5 1 2 0 0 0 0 0 0 1.0\n", ": line 1: FLASER: num_readings"},
      {"FLASER 1 nan 0 0 0 0 0 0 1.0\n", ": line 1: FLASER: range 1 'nan' is not a number"},
      {"ODOM 0 0 0 0 0 0\n", ": line 1: ODOM: ipc_timestamp is missing"},
      {"ROBOTLASER1 0 -1.5 3.0 0.01 30.0 0.01 0 2 1 2 5 1 1\n",
       ": line 1: ROBOTLASER1: remissions are missing"},
      {"PARAM lonely\n", ": line 1: PARAM: expected a name and a value"},
  };
  int index = 0;
  for (const auto& c : cases) {
    const std::string file = writeFile("bad" + std::to_string(index++) + ".log", c.content);
    const std::string message = inputErrorOf([&] { readCarmenLog(file); });
    EXPECT_TRUE(has(message, file + c.expected)) << message;
  }
}

TEST_F(LaserLogTest, MissingFileIsNamed) {
  const std::string path = (dir_ / "none.log").string();
  EXPECT_TRUE(has(inputErrorOf([&] { readCarmenLog(path); }), path));
  EXPECT_TRUE(has(inputErrorOf([&] { readJsonLaserLog(path + ".json"); }), path));
}

TEST_F(LaserLogTest, JsonLogIsReadInTimeOrder) {
  const std::string path = writeFile("a_gfs.json", R"({"map": {
      "976052892.4424": {"range": [2.0, 81.83], "x": 1.0, "y": 2.0, "theta": 0.5},
      "976052890.244111": {"range": [1.0, 1.5], "theta": -0.463373, "x": 0.698, "y": -0.015}}})");
  const LaserLog log = readLaserLog(path);
  ASSERT_EQ(log.records.size(), 2u);
  EXPECT_EQ(log.reordered_records, 1u);
  EXPECT_EQ(log.records[0].stamp_s, 976052890.244111);
  EXPECT_EQ(log.records[0].ranges_m, (std::vector<float>{1.0f, 1.5f}));
  EXPECT_TRUE(log.records[0].T_odom_base.isApprox(makePose2(0.698, -0.015, -0.463373)));
  EXPECT_FALSE(log.records[0].T_base_laser);
  EXPECT_EQ(log.records[1].stamp_s, 976052892.4424);
  EXPECT_DOUBLE_EQ(log.records[1].angle_min_rad, -M_PI / 2);
}

TEST_F(LaserLogTest, BadJsonNamesFileAndEntry) {
  const struct {
    std::string content;
    std::string expected;
  } cases[] = {
      {"{\"map\": {", ": not valid JSON"},
      {"{\"scans\": {}}", ": expected an object with a \"map\""},
      {R"({"map": {"12.5x": {"range": [1], "x": 0, "y": 0, "theta": 0}}})",
       ": map: \"12.5x\": the key is not a stamp"},
      {R"({"map": {"12.5": {"x": 0, "y": 0, "theta": 0}}})", ": map: \"12.5\": range: expected"},
      {R"({"map": {"12.5": {"range": [1, "a"], "x": 0, "y": 0, "theta": 0}}})",
       ": map: \"12.5\": range: expected"},
      {R"({"map": {"12.5": {"range": [1], "x": 0, "theta": 0}}})", ": map: \"12.5\": y: expected"},
  };
  int index = 0;
  for (const auto& c : cases) {
    const std::string file = writeFile("bad" + std::to_string(index++) + ".json", c.content);
    const std::string message = inputErrorOf([&] { readLaserLog(file); });
    EXPECT_TRUE(has(message, file + c.expected)) << message;
  }
}

// --- On the shared benchmark data, when it is there. ---

TEST(LaserLogBenchdata, IntelJsonHas910ScansOf180Readings) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_gfs.json");
  ASSERT_EQ(log.records.size(), 910u);
  EXPECT_EQ(log.reordered_records, 0u);
  for (const LaserRecord& record : log.records) ASSERT_EQ(record.ranges_m.size(), 180u);
  EXPECT_EQ(log.records.front().stamp_s, 976052890.244111);
  EXPECT_TRUE(log.records.front().T_odom_base.isApprox(makePose2(0.698, -0.015, -0.463373)));
}

// The radish Intel log is the JSON's corrected log in relative time: same scans, same poses.
TEST(LaserLogBenchdata, IntelCarmenLogMatchesTheCorrectedJson) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const LaserLog carmen = readLaserLog(*data + "/carmen_corrected_radish/intel-corrected.log.gz");
  const LaserLog json = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_corrected_log.json");
  ASSERT_EQ(carmen.records.size(), 910u);
  ASSERT_EQ(json.records.size(), 910u);
  EXPECT_EQ(carmen.odometry_messages, 14541u);
  EXPECT_EQ(carmen.reordered_records, 4u);  // 4 swapped pairs in GMapping's output
  EXPECT_EQ(carmen.skipped_messages.at("NEFF"), 910u);
  constexpr double kStartS = 976052857.3373;  // kuemmerle_relations/NOTES.txt
  for (std::size_t i = 0; i < carmen.records.size(); ++i) {
    const LaserRecord& a = carmen.records[i];
    const LaserRecord& b = json.records[i];
    // Relative stamps are printed with 6 significant digits: within half the last one.
    ASSERT_NEAR(a.stamp_s + kStartS, b.stamp_s, 0.005 + 1e-4) << i;
    ASSERT_EQ(a.ranges_m, b.ranges_m) << i;
    ASSERT_TRUE(a.T_odom_base.isApprox(b.T_odom_base, 1e-6)) << i;
    ASSERT_TRUE(a.T_base_laser && a.T_base_laser->isApprox(Pose2::Identity())) << i;
  }
}

TEST(LaserLogBenchdata, EveryRadishLogParses) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const std::pair<const char*, std::size_t> logs[] = {
      {"acapulco", 861},        {"aces", 440},           {"belgioioso", 395},
      {"csail", 406},           {"edmonton", 340},       {"fhw", 488},
      {"freiburg-079", 4791},   {"freiburg-101", 292},   {"freiburg-campus", 2008},
      {"infinite-corridor", 1941}, {"intel", 910},       {"orebro", 237},
      {"seattle", 241}};
  for (const auto& [name, scans] : logs) {
    const LaserLog log =
        readLaserLog(*data + "/carmen_corrected_radish/" + name + "-corrected.log.gz");
    EXPECT_EQ(log.records.size(), scans) << name;
  }
}

}  // namespace
}  // namespace mlm
