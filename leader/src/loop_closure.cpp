// LidarOdometry's loop closure: the newest keyframe against the map of an old one nearby, a loop
// edge in the pose graph when the match is good, and the local map rebuilt on the optimised
// keyframes so that the next scans register to the corrected map.
#include "multilevel_mapping/leader/lidar_odometry.hpp"

#include <algorithm>
#include <vector>

namespace mlm::leader {

bool LidarOdometry::closeLoop(const Points& points_in_base, Pose3& T_odom_base) {
  const LoopClosureConfig& loops = config_.loop_closure;
  if (!loops.enabled || keyframes_.size() < 2) return false;
  if (travel_m_ - last_loop_travel_m_ < loops.min_travel_between_loops_m) return false;
  const int current = static_cast<int>(graph_.size()) - 1;
  const Pose3 T_odom_current = graph_.pose(current);
  // The nearest old keyframe that the leader drove away from and came back to.
  int candidate = -1;
  double nearest_m = loops.search_radius_m;
  for (int k = 0; k < current; ++k) {
    if (travel_m_ - keyframes_[static_cast<std::size_t>(k)].travel_m < loops.min_travel_m) break;
    const double distance_m =
        (graph_.pose(k).translation() - T_odom_current.translation()).norm();
    if (distance_m < nearest_m) {
      nearest_m = distance_m;
      candidate = k;
    }
  }
  if (candidate < 0) return false;
  // Its map: it and its neighbours at their graph poses; one VLP-16 turn alone is too sparse
  // for the floor's normals.
  LocalMap old_map(config_.local_map);
  const int first = std::max(0, candidate - loops.neighbour_keyframes);
  const int last = std::min(current - 1, candidate + loops.neighbour_keyframes);
  for (int k = first; k <= last; ++k) insertKeyframe(old_map, k);
  // A negligible prior keeps the normal equations regular; a degenerate match is refused below.
  const IcpResult icp = alignPointToPlane(points_in_base, T_base_lidar_.translation(), old_map,
                                          T_odom_current,
                                          PriorInformation::Constant(1e-3), config_.icp);
  if (!icp.ok() || icp.degenerate || icp.inlier_fraction < loops.min_inlier_fraction ||
      icp.rms_m > loops.max_rms_m) {
    return false;
  }
  PoseGraph3dEdge edge;
  edge.from = candidate;
  edge.to = current;
  edge.T_from_to = graph_.pose(candidate).inverse() * icp.T_odom_base;
  edge.information = diagonalInformation(loops.loop_sigma_m, loops.loop_sigma_rad);
  edge.kind = PoseEdgeKind::kLoop;
  graph_.addEdge(edge);
  const std::vector<Pose3> before = graph_.poses();
  graph_.optimize(config_.pose_graph);
  ++loop_closures_;
  last_loop_travel_m_ = travel_m_;
  double moved_m = 0.0;
  for (std::size_t k = 0; k < before.size(); ++k) {
    moved_m = std::max(moved_m,
                       (before[k].translation() - graph_.poses()[k].translation()).norm());
  }
  if (moved_m > loops.rebuild_map_m) rebuildMap();
  T_odom_base = graph_.pose(current);
  return true;
}

void LidarOdometry::rebuildMap() {
  const Vector3 position = graph_.poses().back().translation();
  const double reach_sq = config_.local_map.radius_m * config_.local_map.radius_m;
  map_.clear();
  for (std::size_t k = 0; k < keyframes_.size(); ++k) {
    if ((graph_.poses()[k].translation() - position).squaredNorm() > reach_sq) continue;
    insertKeyframe(map_, static_cast<int>(k));
  }
  map_.removeFarFrom(position);
}

void LidarOdometry::insertKeyframe(LocalMap& map, int keyframe) const {
  const Pose3& T_odom_keyframe = graph_.pose(keyframe);
  map.insert(transformPoints(keyframes_[static_cast<std::size_t>(keyframe)].points_in_base,
                             T_odom_keyframe),
             (T_odom_keyframe * T_base_lidar_.translation()).cast<float>());
}

}  // namespace mlm::leader
