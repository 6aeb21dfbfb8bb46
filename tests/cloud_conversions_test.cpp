#include "multilevel_mapping/leader/cloud_conversions.hpp"

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mlm::leader {
namespace {

sensor_msgs::PointCloud2 cloudMsg(std::size_t n, bool with_surface) {
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = ros::Time(12.5);
  msg.header.frame_id = "leader/lidar";
  sensor_msgs::PointCloud2Modifier modifier(msg);
  if (with_surface) {
    modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1,
                                  sensor_msgs::PointField::FLOAT32, "z", 1,
                                  sensor_msgs::PointField::FLOAT32, "surface", 1,
                                  sensor_msgs::PointField::UINT8);
  } else {
    modifier.setPointCloud2FieldsByString(1, "xyz");
  }
  modifier.resize(n);
  // By memcpy: with the 1-byte surface field a point is 13 bytes, and PointCloud2Iterator<float>
  // would bind float references to unaligned addresses (undefined behaviour; UBSan says so).
  for (std::size_t i = 0; i < n; ++i) {
    const float xyz[3] = {static_cast<float>(i), 2.0f * static_cast<float>(i),
                          i == 1 ? std::nanf("") : -1.0f};
    std::memcpy(&msg.data[i * msg.point_step], xyz, sizeof(xyz));
  }
  if (with_surface) {
    sensor_msgs::PointCloud2Iterator<std::uint8_t> surface(msg, "surface");
    for (std::size_t i = 0; i < n; ++i, ++surface) *surface = static_cast<std::uint8_t>(i % 4);
  }
  return msg;
}

TEST(CloudConversions, ReadsXyzAndTheSimulatorsSurfaceClassWithNanPointsKept) {
  const sensor_msgs::PointCloud2 msg = cloudMsg(5, true);
  ASSERT_FALSE(cloudProblem(msg));
  const Cloud cloud = fromPointCloud2(msg);
  EXPECT_DOUBLE_EQ(cloud.stamp_s, 12.5);
  ASSERT_EQ(cloud.points_in_lidar.size(), 5u);
  EXPECT_FLOAT_EQ(cloud.points_in_lidar[3].y(), 6.0f);
  EXPECT_TRUE(std::isnan(cloud.points_in_lidar[1].z()));
  ASSERT_EQ(cloud.surface.size(), 5u);
  EXPECT_EQ(cloud.surface[3], 3);
  EXPECT_TRUE(fromPointCloud2(cloudMsg(3, false)).surface.empty());
}

TEST(CloudConversions, UnreadableCloudsAreNamed) {
  sensor_msgs::PointCloud2 no_z = cloudMsg(3, false);
  no_z.fields.pop_back();
  EXPECT_EQ(*cloudProblem(no_z), "no 'z' field");
  sensor_msgs::PointCloud2 doubles = cloudMsg(3, false);
  doubles.fields[0].datatype = sensor_msgs::PointField::FLOAT64;
  EXPECT_EQ(*cloudProblem(doubles), "field 'x' is not FLOAT32");
  sensor_msgs::PointCloud2 short_data = cloudMsg(3, false);
  short_data.data.resize(short_data.data.size() - 1);
  EXPECT_TRUE(cloudProblem(short_data));
  sensor_msgs::PointCloud2 empty = cloudMsg(0, false);
  EXPECT_FALSE(cloudProblem(empty));
  EXPECT_TRUE(fromPointCloud2(empty).points_in_lidar.empty());
}

TEST(CloudConversions, PseudoScanAndFeaturesBecomeMessages) {
  follower::Scan scan;
  scan.stamp_s = 3.0;
  scan.angle_min_rad = -1.0;
  scan.angle_increment_rad = 0.5;
  scan.range_min_m = 0.4;
  scan.range_max_m = 30.0;
  scan.ranges_m = {1.0f, std::numeric_limits<float>::infinity(), 2.0f, 3.0f, 4.0f};
  const sensor_msgs::LaserScan msg = toLaserScanMsg(scan, "leader/lidar");
  EXPECT_FLOAT_EQ(msg.angle_max, 1.0f);
  EXPECT_EQ(msg.ranges.size(), 5u);
  EXPECT_TRUE(std::isinf(msg.ranges[1]));
  EXPECT_EQ(msg.header.frame_id, "leader/lidar");
  EXPECT_FALSE(follower::scanShapeProblem(msg.angle_min, msg.angle_max, msg.angle_increment,
                                          msg.ranges.size()));
  EdgeFeatures features;
  features.segments = 1;
  LineFeature line;
  line.start = Eigen::Vector2f(1, 2);
  line.end = Eigen::Vector2f(3, 2);
  line.points = 10;
  features.lines.push_back(line);
  const multilevel_mapping::EdgeFeatures out = toEdgeFeaturesMsg(features, 3.0, "leader/lidar");
  ASSERT_EQ(out.lines.size(), 1u);
  EXPECT_FLOAT_EQ(out.lines[0].end_x, 3.0f);
  EXPECT_EQ(out.lines[0].points, 10);
}

TEST(CloudConversions, SurfaceRampsCarryTheRectangleAndTheTwoFloorHeights) {
  // Floor at 0 for x < 6, a 10 deg ramp up to 1 m, a platform beyond; y in [0, 3]; no noise.
  const double run = 1.0 / std::tan(10.0 * M_PI / 180.0);
  Points points;
  for (double x = 0.015; x < 17.0; x += 0.03) {
    for (double y = 0.015; y < 3.0; y += 0.03) {
      points.emplace_back(x, y, std::clamp((x - 6.0) / run, 0.0, 1.0));
    }
  }
  SurfaceMap map;
  map.insert(points, makePose3(Vector3(2.0, 1.5, 0.0), 0, 0, 0));
  EXPECT_TRUE(toSurfaceRampsMsg(map, 4.0, "leader/map", "leader").ramps.empty());  // not derived
  map.deriveLevels();
  const multilevel_mapping::SurfaceRamps msg = toSurfaceRampsMsg(map, 4.0, "leader/map", "leader");
  EXPECT_EQ(msg.header.frame_id, "leader/map");
  EXPECT_EQ(msg.robot_id, "leader");
  ASSERT_EQ(msg.ramps.size(), 1u);
  const multilevel_mapping::SurfaceRamp& ramp = msg.ramps[0];
  EXPECT_EQ(ramp.lower_level, 0);
  EXPECT_EQ(ramp.upper_level, 1);
  EXPECT_NEAR(ramp.start.x, 6.0, 0.05);
  EXPECT_NEAR(ramp.start.z, 0.0, 0.01);
  EXPECT_NEAR(ramp.end.x, 6.0 + run, 0.05);
  EXPECT_NEAR(ramp.end.z, 1.0, 0.01);
  EXPECT_NEAR(ramp.width_m, 3.0, 0.1);
  EXPECT_GT(ramp.cells, 0u);
}

}  // namespace
}  // namespace mlm::leader
