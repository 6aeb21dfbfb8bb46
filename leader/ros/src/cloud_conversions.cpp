#include "multilevel_mapping/leader/cloud_conversions.hpp"

#include <cstring>

namespace mlm::leader {
namespace {

const sensor_msgs::PointField* findField(const sensor_msgs::PointCloud2& msg, const char* name) {
  for (const sensor_msgs::PointField& field : msg.fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

std::size_t fieldSize(std::uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8:
    case sensor_msgs::PointField::UINT8: return 1;
    case sensor_msgs::PointField::INT16:
    case sensor_msgs::PointField::UINT16: return 2;
    case sensor_msgs::PointField::FLOAT64: return 8;
    default: return 4;
  }
}

}  // namespace

std::optional<std::string> cloudProblem(const sensor_msgs::PointCloud2& msg) {
  for (const char* name : {"x", "y", "z"}) {
    const sensor_msgs::PointField* field = findField(msg, name);
    if (!field) return std::string("no '") + name + "' field";
    if (field->datatype != sensor_msgs::PointField::FLOAT32) {
      return std::string("field '") + name + "' is not FLOAT32";
    }
  }
  for (const sensor_msgs::PointField& field : msg.fields) {
    if (field.offset + fieldSize(field.datatype) * std::max<std::uint32_t>(field.count, 1) >
        msg.point_step) {
      return "field '" + field.name + "' does not fit in point_step " + std::to_string(msg.point_step);
    }
  }
  const std::size_t expected = static_cast<std::size_t>(msg.width) * msg.height * msg.point_step;
  if (msg.data.size() != expected) {
    return std::to_string(msg.data.size()) + " data bytes, but width * height * point_step = " +
           std::to_string(expected);
  }
  return std::nullopt;
}

Cloud fromPointCloud2(const sensor_msgs::PointCloud2& msg) {
  Cloud cloud;
  cloud.stamp_s = msg.header.stamp.toSec();
  const std::uint32_t ox = findField(msg, "x")->offset;
  const std::uint32_t oy = findField(msg, "y")->offset;
  const std::uint32_t oz = findField(msg, "z")->offset;
  const sensor_msgs::PointField* surface = findField(msg, "surface");
  if (surface && surface->datatype != sensor_msgs::PointField::UINT8) surface = nullptr;
  const std::size_t n = static_cast<std::size_t>(msg.width) * msg.height;
  cloud.points_in_lidar.resize(n);
  if (surface) cloud.surface.resize(n);
  const auto read = [&](std::size_t i, std::uint32_t offset) {
    float value;
    std::memcpy(&value, &msg.data[i * msg.point_step + offset], sizeof(value));
    return value;
  };
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points_in_lidar[i] = Eigen::Vector3f(read(i, ox), read(i, oy), read(i, oz));
    if (surface) cloud.surface[i] = msg.data[i * msg.point_step + surface->offset];
  }
  return cloud;
}

sensor_msgs::LaserScan toLaserScanMsg(const follower::Scan& scan, const std::string& frame_id) {
  sensor_msgs::LaserScan msg;
  msg.header.stamp = ros::Time(scan.stamp_s);
  msg.header.frame_id = frame_id;
  msg.angle_min = static_cast<float>(scan.angle_min_rad);
  msg.angle_increment = static_cast<float>(scan.angle_increment_rad);
  msg.angle_max = static_cast<float>(scan.angle_min_rad + scan.angle_increment_rad *
                                                              (static_cast<double>(scan.ranges_m.size()) - 1.0));
  msg.range_min = static_cast<float>(scan.range_min_m);
  msg.range_max = static_cast<float>(scan.range_max_m);
  msg.ranges = scan.ranges_m;
  return msg;
}

multilevel_mapping::EdgeFeatures toEdgeFeaturesMsg(const EdgeFeatures& features, double stamp_s,
                                                   const std::string& frame_id) {
  multilevel_mapping::EdgeFeatures msg;
  msg.header.stamp = ros::Time(stamp_s);
  msg.header.frame_id = frame_id;
  msg.segments = features.segments;
  msg.lines.reserve(features.lines.size());
  for (const LineFeature& line : features.lines) {
    multilevel_mapping::LineFeature out;
    out.start_x = line.start.x();
    out.start_y = line.start.y();
    out.end_x = line.end.x();
    out.end_y = line.end.y();
    out.orientation = line.orientation_rad;
    out.points = line.points;
    out.rms_m = line.rms_m;
    out.segment = line.segment;
    msg.lines.push_back(out);
  }
  return msg;
}

multilevel_mapping::SurfaceRamps toSurfaceRampsMsg(const SurfaceMap& map, double stamp_s,
                                                   const std::string& frame_id,
                                                   const std::string& robot_id) {
  multilevel_mapping::SurfaceRamps msg;
  msg.header.stamp = ros::Time(stamp_s);
  msg.header.frame_id = frame_id;
  msg.robot_id = robot_id;
  for (const SurfaceRamp& ramp : map.ramps()) {
    const SurfaceLevel* lower = map.findLevel(ramp.levels[0]);
    const SurfaceLevel* upper = map.findLevel(ramp.levels[1]);
    if (!ramp.hasRectangle() || lower == nullptr || upper == nullptr) continue;
    multilevel_mapping::SurfaceRamp out;
    out.lower_level = lower->id;
    out.upper_level = upper->id;
    out.start.x = ramp.start_xy.x();
    out.start.y = ramp.start_xy.y();
    out.start.z = lower->height_m;
    out.end.x = ramp.end_xy.x();
    out.end.y = ramp.end_xy.y();
    out.end.z = upper->height_m;
    out.width_m = ramp.width_m;
    out.slope_rad = ramp.slope_rad;
    out.cells = static_cast<std::uint32_t>(ramp.cells);
    msg.ramps.push_back(out);
  }
  return msg;
}

}  // namespace mlm::leader
