#include "multilevel_mapping/ros/ros_conversions.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

namespace mlm::ros_conversions {
namespace {

TEST(RosConversions, PoseRoundTrip) {
  const Pose3 pose = makePose3(Vector3(1.0, -2.0, 0.5), 0.1, -0.2, 2.5);
  const Pose3 back = fromPoseMsg(toPoseMsg(pose));
  EXPECT_TRUE(back.isApprox(pose, 1e-12));
  geometry_msgs::Pose unset;  // all-zero quaternion
  unset.orientation.w = 0.0;
  EXPECT_TRUE(fromPoseMsg(unset).linear().isApprox(Eigen::Matrix3d::Identity()));
}

TEST(RosConversions, GridRoundTripKeepsStatesAndYaw) {
  OccupancyGrid grid(0.05, 4, 3, makePose2(1.0, 2.0, 0.4), 1, 1.0);
  const LogOddsModel model;
  grid.setLogOdds(CellIndex(0, 0), model.clamp_max);
  grid.setLogOdds(CellIndex(1, 0), model.clamp_min);
  grid.setLogOdds(CellIndex(2, 2), 0.01f);  // p = 0.5025, rounds to 50: unknown
  const nav_msgs::OccupancyGrid msg = toOccupancyGridMsg(grid, "follower/map", ros::Time(3.0), 1.0);
  EXPECT_EQ(msg.data[0], 97);
  EXPECT_EQ(msg.data[1], 12);
  EXPECT_EQ(msg.data[3], -1);
  EXPECT_DOUBLE_EQ(msg.info.origin.position.z, 1.0);
  const OccupancyGrid back = fromOccupancyGridMsg(msg, model, "test");
  EXPECT_NEAR(yawOf(back.origin()), 0.4, 1e-9);
  EXPECT_NEAR(back.origin().translation().x(), 1.0, 1e-9);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col) {
      EXPECT_EQ(back.state(CellIndex(col, row)), grid.state(CellIndex(col, row))) << col << "," << row;
    }
  }
  EXPECT_NEAR(back.logOdds(CellIndex(0, 0)), model.clamp_max, 0.05);
}

TEST(RosConversions, GridWithWrongDataSizeIsAnInputError) {
  nav_msgs::OccupancyGrid msg;
  msg.info.width = 3;
  msg.info.height = 3;
  msg.info.resolution = 0.05f;
  msg.data.resize(8);
  const std::string error =
      test::inputErrorOf([&] { fromOccupancyGridMsg(msg, LogOddsModel{}, "/follower/level_grid"); });
  EXPECT_EQ(error, "/follower/level_grid: grid data has 8 cells, info says 3x3");
}

TEST(RosConversions, ParametersBecomeAConfigReader) {
  XmlRpc::XmlRpcValue params;
  params["publish_period_s"] = 2.0;
  params["robots"][0] = std::string("leader");
  params["robots"][1] = std::string("follower \"2\"");
  params["mapper"]["level_settle_scans"] = 4;
  params["mapper"]["on"] = true;
  ConfigReader reader = ConfigReader::fromString(toYamlText(params), "params");
  double period = 0.0;
  std::vector<std::string> robots;
  reader.get("publish_period_s", period);
  reader.get("robots", robots);
  EXPECT_DOUBLE_EQ(period, 2.0);
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots[1], "follower \"2\"");
  ConfigReader mapper = reader.child("mapper");
  int settle = 0;
  bool on = false;
  mapper.get("level_settle_scans", settle);
  mapper.get("on", on);
  EXPECT_EQ(settle, 4);
  EXPECT_TRUE(on);
  reader.rejectUnknownKeys();
}

}  // namespace
}  // namespace mlm::ros_conversions
