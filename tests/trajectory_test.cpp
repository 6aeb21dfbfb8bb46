#include "multilevel_mapping/common/trajectory.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

namespace mlm {
namespace {

namespace fs = std::filesystem;

class TrajectoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("mlm_trajectory_test_" + std::string(info->name()) +
                                        "_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string writeFile(const std::string& name, const std::string& content) const {
    std::ofstream(path(name)) << content;
    return path(name);
  }

  fs::path dir_;
};

using test::has;
using test::inputErrorOf;

TEST_F(TrajectoryTest, RoundTripIsExactTo1e9) {
  Trajectory trajectory;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.1 * i;
    StampedPose stamped;
    stamped.stamp_s = 1000.0 + t + 1e-9 * i;
    // Angles over the whole circle, so that qw < 0 before writing is covered too.
    stamped.pose = makePose3(Vector3(3.0 * std::sin(t), -2.0 + 0.123456789 * i, 0.01 * i),
                             0.02 * std::sin(3 * t), -0.1 * std::cos(t), -3.0 + 0.13 * i);
    trajectory.push_back(stamped);
  }
  writeTum(trajectory, path("a.tum"));
  const Trajectory read = readTum(path("a.tum"));
  ASSERT_EQ(read.size(), trajectory.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_NEAR(read[i].stamp_s, trajectory[i].stamp_s, 1e-9);
    EXPECT_LT((read[i].pose.translation() - trajectory[i].pose.translation()).norm(), 1e-9);
    EXPECT_LT((read[i].pose.linear() - trajectory[i].pose.linear()).norm(), 1e-12);
  }
}

TEST_F(TrajectoryTest, CommentsBlankLinesAndCrlfAreSkipped) {
  const std::string file = writeFile("c.tum",
                                     "# timestamp tx ty tz qx qy qz qw\n"
                                     "\n"
                                     "   # indented comment\n"
                                     "1.0 1 2 3 0 0 0 1\r\n"
                                     "  \t \n"
                                     "2.5\t4 5 6 0 0 0.7071067811865476 0.7071067811865476\n");
  const Trajectory read = readTum(file);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].stamp_s, 1.0);
  EXPECT_EQ(read[0].pose.translation(), Vector3(1, 2, 3));
  EXPECT_EQ(read[1].stamp_s, 2.5);
  EXPECT_NEAR(rollPitchYawOf(read[1].pose).z(), M_PI / 2, 1e-12);
}

TEST_F(TrajectoryTest, SlightlyOffUnitQuaternionIsNormalised) {
  const Trajectory read = readTum(writeFile("n.tum", "0 0 0 0 0 0 0 1.0005\n"));
  ASSERT_EQ(read.size(), 1u);
  EXPECT_LT((read[0].pose.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

TEST_F(TrajectoryTest, BadLinesNameFileAndLine) {
  const struct {
    std::string content;
    std::string expected;
  } cases[] = {
      {"# header\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n", ": line 3: expected 8 fields"},
      {"1 0 0 0 0 0 0 1 9\n", ": line 1: expected 8 fields"},
      {"\n1 0 0 abc 0 0 0 1\n", ": line 2: tz 'abc' is not a number"},
      {"1 0 0 0 0 0 0 1x\n", ": line 1: qw '1x' is not a number"},
      {"1 0 0 0 0 0 0 nan\n", ": line 1: qw"},
      {"1 0 0 0 0 0 0 0.9\n", ": line 1: quaternion norm"},
      {"1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n1.5 0 0 0 0 0 0 1\n", ": line 3: timestamp 1.5"},
  };
  int index = 0;
  for (const auto& c : cases) {
    const std::string file = writeFile("bad" + std::to_string(index++) + ".tum", c.content);
    const std::string message = inputErrorOf([&] { readTum(file); });
    EXPECT_TRUE(has(message, file + c.expected)) << message;
  }
}

TEST_F(TrajectoryTest, EqualStampsAreAccepted) {
  const std::string file = writeFile("e.tum", "1 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n");
  EXPECT_EQ(readTum(file).size(), 2u);
}

TEST_F(TrajectoryTest, MissingFileIsNamed) {
  const std::string message = inputErrorOf([&] { readTum(path("none.tum")); });
  EXPECT_TRUE(has(message, path("none.tum"))) << message;
}

TEST_F(TrajectoryTest, WritingDecreasingStampsThrows) {
  Trajectory trajectory(2);
  trajectory[0].stamp_s = 2.0;
  trajectory[1].stamp_s = 1.0;
  EXPECT_THROW(writeTum(trajectory, path("d.tum")), std::invalid_argument);
}

TEST_F(TrajectoryTest, EmptyTrajectoryRoundTrips) {
  writeTum({}, path("empty.tum"));
  EXPECT_TRUE(readTum(path("empty.tum")).empty());
}

}  // namespace
}  // namespace mlm
