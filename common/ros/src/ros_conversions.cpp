#include "multilevel_mapping/ros/ros_conversions.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <multilevel_mapping/Timing.h>
#include <ros/param.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mlm::ros_conversions {

geometry_msgs::Pose toPoseMsg(const Pose3& pose) {
  geometry_msgs::Pose msg;
  msg.position.x = pose.translation().x();
  msg.position.y = pose.translation().y();
  msg.position.z = pose.translation().z();
  const Quaternion q(pose.linear());
  msg.orientation.x = q.x();
  msg.orientation.y = q.y();
  msg.orientation.z = q.z();
  msg.orientation.w = q.w();
  return msg;
}

Pose3 fromPoseMsg(const geometry_msgs::Pose& msg) {
  Pose3 pose = Pose3::Identity();
  pose.translation() = Vector3(msg.position.x, msg.position.y, msg.position.z);
  Quaternion q(msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z);
  // An all-zero quaternion (an unset message) is taken as no rotation rather than NaN.
  pose.linear() = q.norm() > 1e-9 ? q.normalized().toRotationMatrix() : Eigen::Matrix3d::Identity();
  return pose;
}

geometry_msgs::Transform toTransformMsg(const Pose3& pose) {
  const geometry_msgs::Pose p = toPoseMsg(pose);
  geometry_msgs::Transform msg;
  msg.translation.x = p.position.x;
  msg.translation.y = p.position.y;
  msg.translation.z = p.position.z;
  msg.rotation = p.orientation;
  return msg;
}

nav_msgs::OccupancyGrid toOccupancyGridMsg(const OccupancyGrid& grid, const std::string& frame_id,
                                           const ros::Time& stamp, double origin_z_m) {
  nav_msgs::OccupancyGrid msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = stamp;
  msg.info.map_load_time = stamp;
  msg.info.resolution = static_cast<float>(grid.resolution());
  msg.info.width = static_cast<std::uint32_t>(grid.width());
  msg.info.height = static_cast<std::uint32_t>(grid.height());
  const Pose2& origin = grid.origin();
  msg.info.origin = toPoseMsg(makePose3(Vector3(origin.translation().x(), origin.translation().y(),
                                                origin_z_m),
                                        0.0, 0.0, yawOf(origin)));
  msg.data.resize(grid.cells().size());
  for (std::size_t i = 0; i < grid.cells().size(); ++i) {
    const float l = grid.cells()[i];
    msg.data[i] = l == 0.0f ? -1
                            : static_cast<std::int8_t>(std::lround(100.0 * probabilityFromLogOdds(l)));
  }
  return msg;
}

OccupancyGrid fromOccupancyGridMsg(const nav_msgs::OccupancyGrid& msg, const LogOddsModel& model,
                                   const std::string& where) {
  const std::size_t expected = static_cast<std::size_t>(msg.info.width) * msg.info.height;
  if (msg.data.size() != expected) {
    throw InputError(where + ": grid data has " + std::to_string(msg.data.size()) +
                     " cells, info says " + std::to_string(msg.info.width) + "x" +
                     std::to_string(msg.info.height));
  }
  if (!(msg.info.resolution > 0.0f)) {
    throw InputError(where + ": grid resolution must be positive");
  }
  const Pose3 origin = fromPoseMsg(msg.info.origin);
  OccupancyGrid grid(msg.info.resolution, static_cast<int>(msg.info.width),
                     static_cast<int>(msg.info.height), toPose2(origin));
  for (std::size_t i = 0; i < expected; ++i) {
    const int value = msg.data[i];
    if (value < 0 || value > 100) continue;  // unknown
    const double p = std::clamp(value / 100.0, 0.001, 0.999);
    grid.cells()[i] = value == 50 ? 0.0f
                                  : std::clamp(logOddsFromProbability(p), model.clamp_min,
                                               model.clamp_max);
  }
  return grid;
}

namespace {

void appendYaml(const XmlRpc::XmlRpcValue& value, std::ostringstream& out) {
  switch (value.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      out << (static_cast<bool>(value) ? "true" : "false");
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      out << static_cast<int>(value);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble: {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "%.17g", static_cast<double>(value));
      std::string text = buffer;
      // Keep a double a double: "1" would read back as an integer, which is fine for a double
      // field but loses nothing either way; add ".0" for clarity.
      if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
      out << text;
      break;
    }
    case XmlRpc::XmlRpcValue::TypeString: {
      out << '"';
      for (const char c : static_cast<std::string>(value)) {
        if (c == '"' || c == '\\') out << '\\';
        out << c;
      }
      out << '"';
      break;
    }
    case XmlRpc::XmlRpcValue::TypeArray: {
      out << '[';
      for (int i = 0; i < value.size(); ++i) {
        if (i) out << ", ";
        appendYaml(value[i], out);
      }
      out << ']';
      break;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      out << '{';
      bool first = true;
      for (auto it = value.begin(); it != value.end(); ++it) {
        if (!first) out << ", ";
        first = false;
        out << '"' << it->first << "\": ";
        appendYaml(it->second, out);
      }
      out << '}';
      break;
    }
    default:
      out << "null";
  }
}

}  // namespace

std::string toYamlText(const XmlRpc::XmlRpcValue& value) {
  std::ostringstream out;
  appendYaml(value, out);
  return out.str();
}

ConfigReader privateParams(const ros::NodeHandle& private_nh) {
  XmlRpc::XmlRpcValue params;
  const std::string where = "parameters of " + private_nh.getNamespace();
  if (!ros::param::get(private_nh.getNamespace(), params) ||
      params.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    return ConfigReader::fromString("{}", where);
  }
  return ConfigReader::fromString(toYamlText(params), where);
}

void publishTimings(const ros::Publisher& pub, const std::string& robot_id, const char* module,
                    const ros::Time& stamp, std::vector<double>& samples_ms) {
  if (samples_ms.empty()) return;
  multilevel_mapping::Timing timing;
  timing.header.stamp = stamp;
  timing.robot_id = robot_id;
  timing.module = module;
  timing.samples_ms.assign(samples_ms.begin(), samples_ms.end());
  pub.publish(timing);
  samples_ms.clear();
}

}  // namespace mlm::ros_conversions
