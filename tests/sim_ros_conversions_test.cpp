#include "ros_conversions.hpp"

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

namespace mlm::sim::conversions {
namespace {

TEST(SimRosConversions, PointCloudHasTheVelodyneFieldsAlignedAndTheValues) {
  Scan3d scan;
  scan.stamp_s = 2.5;
  scan.points_in_lidar = {Eigen::Vector3f(1.0f, 2.0f, 3.0f), Eigen::Vector3f(-4.0f, 5.5f, 0.25f)};
  scan.intensity = {10.0f, 200.0f};
  scan.ring = {0, 15};
  scan.surface = {SurfaceClass::kWall, SurfaceClass::kRamp};
  const sensor_msgs::PointCloud2 msg = toPointCloud2(scan, "leader/lidar3d");
  EXPECT_EQ(msg.header.frame_id, "leader/lidar3d");
  EXPECT_DOUBLE_EQ(msg.header.stamp.toSec(), 2.5);
  EXPECT_EQ(msg.width, 2u);
  EXPECT_EQ(msg.height, 1u);
  EXPECT_EQ(msg.point_step % 4, 0u) << "floats must stay 4-byte aligned";
  for (const auto& field : msg.fields) {
    if (field.datatype == sensor_msgs::PointField::FLOAT32) {
      EXPECT_EQ(field.offset % 4, 0u) << field.name;
    }
  }
  sensor_msgs::PointCloud2ConstIterator<float> x(msg, "x");
  sensor_msgs::PointCloud2ConstIterator<float> intensity(msg, "intensity");
  sensor_msgs::PointCloud2ConstIterator<std::uint16_t> ring(msg, "ring");
  sensor_msgs::PointCloud2ConstIterator<std::uint8_t> surface(msg, "surface");
  ++x, ++intensity, ++ring, ++surface;  // the second point
  EXPECT_FLOAT_EQ(x[0], -4.0f);
  EXPECT_FLOAT_EQ(x[1], 5.5f);
  EXPECT_FLOAT_EQ(x[2], 0.25f);
  EXPECT_FLOAT_EQ(*intensity, 200.0f);
  EXPECT_EQ(*ring, 15);
  EXPECT_EQ(*surface, static_cast<std::uint8_t>(SurfaceClass::kRamp));
}

TEST(SimRosConversions, CameraInfoAndImage) {
  CameraConfig config;
  const sensor_msgs::CameraInfo info = toCameraInfo(config, "leader/camera_optical", 1.0);
  const CameraIntrinsics k = intrinsics(config);
  EXPECT_EQ(info.width, 320u);
  EXPECT_DOUBLE_EQ(info.K[0], k.fx);
  EXPECT_DOUBLE_EQ(info.K[2], k.cx);
  EXPECT_DOUBLE_EQ(info.P[5], k.fy);
  CameraFrame frame;
  frame.width = 2;
  frame.height = 1;
  frame.rgb = {1, 2, 3, 4, 5, 6};
  frame.ramp_boxes.push_back(RampBox{3, 1, 2, 30, 40, 77});
  const sensor_msgs::Image image = toImage(frame, "leader/camera_optical");
  EXPECT_EQ(image.encoding, "rgb8");
  EXPECT_EQ(image.step, 6u);
  EXPECT_EQ(image.data, frame.rgb);
  const auto boxes = toImageBoxes(frame, "leader/camera_optical");
  ASSERT_EQ(boxes.boxes.size(), 1u);
  EXPECT_EQ(boxes.boxes[0].ramp, 3);
  EXPECT_EQ(boxes.boxes[0].y_max, 40);
  EXPECT_EQ(boxes.boxes[0].visible_pixels, 77);
}

TEST(SimRosConversions, LaserScanKeepsInfinitiesAndItsAngles) {
  Scan2d scan;
  scan.angle_min_rad = -M_PI;
  scan.angle_increment_rad = M_PI / 2;
  scan.range_max_m = 30.0;
  scan.ranges_m = {1.0f, std::numeric_limits<float>::infinity(), 2.0f, 3.0f};
  const sensor_msgs::LaserScan msg = toLaserScan(scan, "follower/lidar", 0.1);
  EXPECT_FLOAT_EQ(msg.angle_max, static_cast<float>(-M_PI + 3 * M_PI / 2));
  EXPECT_TRUE(std::isinf(msg.ranges[1]));
  EXPECT_FLOAT_EQ(msg.scan_time, 0.1f);
}

}  // namespace
}  // namespace mlm::sim::conversions
