#include "multilevel_mapping/common/relations.hpp"

#include "multilevel_mapping/common/laser_log.hpp"
#include "benchdata.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

namespace mlm {
namespace {

namespace fs = std::filesystem;
using test::has;
using test::inputErrorOf;

constexpr double kDeg = M_PI / 180.0;

Pose3 planar(double x, double y, double yaw) { return makePose3(Vector3(x, y, 0), 0, 0, yaw); }

// A planar trajectory with one pose per second from t0.
Trajectory squareWalk(double t0) {
  Trajectory trajectory;
  const double poses[][3] = {
      {0, 0, 0}, {1, 0, 0}, {1, 0, M_PI / 2}, {1, 1, M_PI / 2}, {0, 1, M_PI}};
  for (std::size_t i = 0; i < 5; ++i) {
    const Pose3 pose = planar(poses[i][0], poses[i][1], poses[i][2]);
    trajectory.push_back({t0 + static_cast<double>(i), pose});
  }
  return trajectory;
}

// The exact relation between poses i and j of `trajectory`, stamped with its stamps.
Relation relationOf(const Trajectory& trajectory, std::size_t i, std::size_t j) {
  return {trajectory[i].stamp_s, trajectory[j].stamp_s,
          trajectory[i].pose.inverse() * trajectory[j].pose};
}

class RelationsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("mlm_relations_test_" + std::string(info->name()) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string writeFile(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << content;
    return path;
  }

  fs::path dir_;
};

TEST_F(RelationsTest, ReadsStampsAndPoses) {
  const std::vector<Relation> relations = readRelations(writeFile(
      "a.relations",
      "# t1 t2 x y z roll pitch yaw\n"
      "976052905.167303 976052911.885496 -0.056990 -0.128430 0.000000 0.000000 0.000000 -1.682210\n"
      "\n"
      "1 2 0.5 0 0.1 0 0 0.25\r\n"));
  ASSERT_EQ(relations.size(), 2u);
  EXPECT_EQ(relations[0].stamp1_s, 976052905.167303);
  EXPECT_EQ(relations[0].stamp2_s, 976052911.885496);
  EXPECT_TRUE(relations[0].T_scan1_scan2.isApprox(planar(-0.05699, -0.12843, -1.68221)));
  EXPECT_TRUE(relations[1].T_scan1_scan2.isApprox(makePose3(Vector3(0.5, 0, 0.1), 0, 0, 0.25)));
}

TEST_F(RelationsTest, BadLinesNameFileAndLine) {
  const struct {
    std::string content;
    std::string expected;
  } cases[] = {
      {"1 2 0 0 0 0 0\n", ": line 1: expected 8 fields"},
      {"# c\n1 2 0 0 0 0 0 0 0\n", ": line 2: expected 8 fields"},
      {"1 2 0 y 0 0 0 0\n", ": line 1: y 'y' is not a number"},
      {"1 2 0 0 0 0 0 inf\n", ": line 1: yaw 'inf' is not a number"},
  };
  int index = 0;
  for (const auto& c : cases) {
    const std::string file = writeFile("bad" + std::to_string(index++) + ".relations", c.content);
    const std::string message = inputErrorOf([&] { readRelations(file); });
    EXPECT_TRUE(has(message, file + c.expected)) << message;
  }
  const std::string missing = (dir_ / "none.relations").string();
  EXPECT_TRUE(has(inputErrorOf([&] { readRelations(missing); }), missing));
}

TEST_F(RelationsTest, ExactRelationsScoreZero) {
  const Trajectory trajectory = squareWalk(100.0);
  const std::vector<Relation> relations = {relationOf(trajectory, 0, 1),
                                           relationOf(trajectory, 1, 4),
                                           relationOf(trajectory, 3, 2)};
  const RelationScore score = scoreRelations(relations, trajectory);
  EXPECT_EQ(score.scored, 3u);
  EXPECT_EQ(score.skipped, 0u);
  ASSERT_TRUE(score.translation_m && score.rotation_deg);
  EXPECT_NEAR(score.translation_m->mean, 0.0, 1e-12);
  EXPECT_NEAR(score.rotation_deg->mean, 0.0, 1e-9);
}

TEST_F(RelationsTest, ErrorIsEstimateTimesInverseRelationWithSampleStd) {
  const Trajectory trajectory = squareWalk(0.0);
  Relation a = relationOf(trajectory, 0, 1);  // estimate: 1 m ahead
  a.T_scan1_scan2 = planar(0.9, 0, 2 * kDeg);
  Relation b = relationOf(trajectory, 1, 2);  // estimate: a turn on the spot by 90 deg
  b.T_scan1_scan2 = planar(0.3, 0, M_PI / 2);
  const RelationScore score = scoreRelations({a, b}, trajectory);
  ASSERT_EQ(score.scored, 2u);
  // E = (x1^-1 x2) d^-1: for a, (1, 0, 0) * (0.9, 0, 2 deg)^-1.
  const Pose3 expected_a = planar(1, 0, 0) * planar(0.9, 0, 2 * kDeg).inverse();
  EXPECT_NEAR(score.translation_errors_m[0], expected_a.translation().norm(), 1e-12);
  EXPECT_NEAR(score.rotation_errors_deg[0], 2.0, 1e-9);
  // For b: (0, 0, 90 deg) * (0, 0.3, -90 deg) = (-0.3, 0, 0).
  EXPECT_NEAR(score.translation_errors_m[1], 0.3, 1e-12);
  EXPECT_NEAR(score.rotation_errors_deg[1], 0.0, 1e-9);
  const double ta = score.translation_errors_m[0];
  const double tb = score.translation_errors_m[1];
  EXPECT_NEAR(score.translation_m->mean, 0.5 * (ta + tb), 1e-12);
  EXPECT_NEAR(score.translation_m->std, std::abs(ta - tb) / std::sqrt(2.0), 1e-12);  // n - 1
  EXPECT_NEAR(score.rotation_deg->std, std::sqrt(2.0), 1e-9);
}

TEST_F(RelationsTest, ErrorOrderMattersWhenTheRotationIsWrong) {
  // x2 is (1, 0, 90 deg), d says (1, 0, 0): E = x2 d^-1 = (1, -1, 90 deg), |t| = sqrt(2); the
  // other order, d^-1 x2, would give 0.
  const Trajectory trajectory = {{0.0, planar(0, 0, 0)}, {1.0, planar(1, 0, M_PI / 2)}};
  const RelationScore score = scoreRelations({{0.0, 1.0, planar(1, 0, 0)}}, trajectory);
  ASSERT_EQ(score.scored, 1u);
  EXPECT_NEAR(score.translation_errors_m[0], std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(score.rotation_errors_deg[0], 90.0, 1e-9);
  EXPECT_DOUBLE_EQ(score.translation_m->std, 0.0);
}

TEST_F(RelationsTest, StampsMatchWithinTheToleranceAfterTheOffset) {
  const Trajectory trajectory = squareWalk(10.0);  // relative time; the relations are absolute
  const double start = 976052857.3373;
  const std::vector<Relation> relations = {
      {start + 10.0, start + 11.0, planar(1, 0, 0)},           // exact
      {start + 11.000004, start + 12.0, planar(0, 0, M_PI / 2)},  // 4 us off
      {start + 12.002, start + 13.0, planar(1, 0, 0)},          // 2 ms off: another scan
      {start + 13.0, start + 20.0, planar(1, 0, 0)}};           // not on the trajectory
  RelationMatching matching;
  matching.stamp_offset_s = start;
  const RelationScore exact = scoreRelations(relations, trajectory, matching);
  EXPECT_EQ(exact.scored, 2u);
  EXPECT_EQ(exact.skipped, 2u);
  EXPECT_NEAR(exact.translation_m->mean, 0.0, 1e-9);
  matching.max_dt_s = 0.005;
  const RelationScore loose = scoreRelations(relations, trajectory, matching);
  EXPECT_EQ(loose.scored, 3u);
  EXPECT_EQ(loose.skipped, 1u);
}

TEST_F(RelationsTest, NothingScoredHasNoStatistics) {
  const RelationScore score =
      scoreRelations({{5.0, 6.0, planar(1, 0, 0)}}, squareWalk(0.0));
  EXPECT_EQ(score.scored, 0u);
  EXPECT_EQ(score.skipped, 1u);
  EXPECT_FALSE(score.translation_m);
  EXPECT_FALSE(score.rotation_deg);
}

TEST_F(RelationsTest, BadTrajectoryOrToleranceThrows) {
  Trajectory backwards = squareWalk(0.0);
  std::swap(backwards[1].stamp_s, backwards[2].stamp_s);
  EXPECT_THROW(scoreRelations({}, backwards), std::invalid_argument);
  RelationMatching matching;
  matching.max_dt_s = -1.0;
  EXPECT_THROW(scoreRelations({}, squareWalk(0.0), matching), std::invalid_argument);
}

// --- On the shared benchmark data, when it is there. ---

Trajectory odometryOf(const LaserLog& log) {
  Trajectory trajectory;
  for (const LaserRecord& record : log.records) {
    const Pose2& pose = record.T_odom_base;
    trajectory.push_back({record.stamp_s, planar(pose.translation().x(), pose.translation().y(),
                                                 yawOf(pose))});
  }
  return trajectory;
}

TEST(RelationsBenchdata, RelationFilesHaveTheirCounts) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  EXPECT_EQ(readRelations(*data + "/kuemmerle_relations/intel.relations").size(), 2984u);
  EXPECT_EQ(readRelations(*data + "/kuemmerle_relations/fr079.relations").size(), 1685u);
  EXPECT_EQ(readRelations(*data + "/kuemmerle_relations/mit-killian.relations").size(), 4677u);
}

// The figures of benchdata/README.md: GMapping-corrected 0.037 +- 0.027 m, 0.42 +- 0.46 deg.
TEST(RelationsBenchdata, GmappingCorrectedIntelScoresAsPublished) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const std::vector<Relation> relations =
      readRelations(*data + "/kuemmerle_relations/intel.relations");
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_corrected_log.json");
  const RelationScore score = scoreRelations(relations, odometryOf(log));
  EXPECT_EQ(score.scored, 90u);
  EXPECT_EQ(score.skipped, 2984u - 90u);
  ASSERT_TRUE(score.translation_m && score.rotation_deg);
  EXPECT_NEAR(score.translation_m->mean, 0.036783, 1e-5);
  EXPECT_NEAR(score.translation_m->std, 0.027305, 1e-5);
  EXPECT_NEAR(score.rotation_deg->mean, 0.41664, 1e-4);
  EXPECT_NEAR(score.rotation_deg->std, 0.45936, 1e-4);
}

// Raw odometry: 3.2 +- 7.3 m.
TEST(RelationsBenchdata, RawIntelOdometryScoresAsPublished) {
  const auto data = test::benchdataDir();
  if (!data) GTEST_SKIP() << test::kBenchdataAbsent;
  const std::vector<Relation> relations =
      readRelations(*data + "/kuemmerle_relations/intel.relations");
  const LaserLog log = readLaserLog(*data + "/carmen_json_xiaofeng419/intel_gfs.json");
  const RelationScore score = scoreRelations(relations, odometryOf(log));
  EXPECT_EQ(score.scored, 90u);
  ASSERT_TRUE(score.translation_m && score.rotation_deg);
  EXPECT_NEAR(score.translation_m->mean, 3.183375, 1e-4);
  EXPECT_NEAR(score.translation_m->std, 7.262296, 1e-4);
  EXPECT_NEAR(score.rotation_deg->mean, 17.1538, 1e-3);
}

}  // namespace
}  // namespace mlm
