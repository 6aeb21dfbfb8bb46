// sensor_msgs <-> the leader core: PointCloud2 to a Cloud, the pseudo-scan to a LaserScan, the
// edge features and the 2.5D map's ramps to their messages. Free functions, tested without
// roscore.
#pragma once

#include "multilevel_mapping/leader/cloud_sync.hpp"
#include "multilevel_mapping/leader/edge_features.hpp"
#include "multilevel_mapping/leader/surface_map.hpp"

#include <multilevel_mapping/EdgeFeatures.h>
#include <multilevel_mapping/SurfaceRamps.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>

#include <optional>
#include <string>

namespace mlm::leader {

/// What makes a cloud unreadable, if anything: no FLOAT32 x, y or z field, a field that does
/// not fit in point_step, or a data size other than width * height * point_step.
std::optional<std::string> cloudProblem(const sensor_msgs::PointCloud2& msg);

/// The cloud's x, y, z (NaN points kept: the preprocessing counts and drops them) and, when the
/// cloud has a UINT8 `surface` field (the simulator's evaluation-only class), that too.
/// Precondition: cloudProblem(msg) is empty.
Cloud fromPointCloud2(const sensor_msgs::PointCloud2& msg);

/// The pseudo-scan as a LaserScan in `frame_id` (REP 117: +inf where the band was empty).
sensor_msgs::LaserScan toLaserScanMsg(const follower::Scan& scan, const std::string& frame_id);

/// The line features of one scan, in `frame_id` (the gravity frame at the LiDAR).
multilevel_mapping::EdgeFeatures toEdgeFeaturesMsg(const EdgeFeatures& features, double stamp_s,
                                                   const std::string& frame_id);

/// The ramps of the map's last deriveLevels() that have a rectangle, in `frame_id` (the map
/// frame), each with its two levels' ids and floor heights.
multilevel_mapping::SurfaceRamps toSurfaceRampsMsg(const SurfaceMap& map, double stamp_s,
                                                   const std::string& frame_id,
                                                   const std::string& robot_id);

}  // namespace mlm::leader
