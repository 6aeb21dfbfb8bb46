// A 2D pose graph over the follower's scan (or keyframe) poses: odometry/ICP edges and loop
// closures, optimised with Ceres. Loop closures may be wrong, so they carry a robust loss and a
// chi-square gate, and a rejected one is left out of the result. ROS-free; Ceres stays inside
// pose_graph.cpp.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <cstddef>
#include <vector>

namespace mlm::follower {

/// The loss on loop edges; odometry edges are always plain least squares.
enum class RobustLoss { kNone, kHuber, kCauchy };

struct PoseGraphConfig {
  int max_iterations = 50;  ///< Levenberg-Marquardt iterations per solve
  RobustLoss loop_loss = RobustLoss::kCauchy;  ///< key `loop_loss`: none, huber or cauchy
  /// [whitened residual, i.e. sigmas] where the loop loss stops being quadratic. About
  /// sqrt(loop_gate_chi2), so that loops inside the gate count fully; a smaller scale lets the
  /// solver give up correct loops that are far from the initial guess.
  double loop_loss_scale = 3.4;
  /// A loop whose e^T * information * e exceeds this after a solve is rejected (default: 99 %
  /// quantile of chi-square with 3 dof). Infinity turns the gate off.
  double loop_gate_chi2 = 11.345;
  /// Solves per optimize(): each converged solve but the last is gated, and a gate that rejects
  /// a loop starts the next solve afresh from the poses optimize() began with.
  int max_solves = 3;
  /// Whether loops rejected by an earlier optimize() take part again (false: out for good).
  bool recheck_rejected_loops = false;
  int num_threads = 1;  ///< Ceres threads for the Jacobians and the linear solver
};

/// Reads the keys of PoseGraphConfig; throws InputError on an unknown key or a bad value.
void loadPoseGraphConfig(ConfigReader& reader, PoseGraphConfig& config);

enum class EdgeKind { kOdometry, kLoop };

/// A relative pose measurement between two nodes.
struct PoseGraphEdge {
  int from = 0;  ///< node id
  int to = 0;    ///< node id, != from
  Pose2 T_from_to = Pose2::Identity();  ///< measured pose of node `to` in the frame of `from`
  /// Inverse covariance of (x [m], y [m], yaw [rad]) of T_from_to, in the `from` frame;
  /// symmetric positive definite.
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  EdgeKind kind = EdgeKind::kOdometry;
};

/// What one optimize() did. Costs are Ceres costs: 0.5 * sum of the (robustified) squared
/// whitened residuals of the edges that took part.
struct PoseGraphSummary {
  bool converged = false;          ///< the last solve met a tolerance (not the iteration limit)
  int solves = 0;                  ///< Ceres solves; 0 when there was no edge to optimise
  int iterations = 0;              ///< Levenberg-Marquardt iterations over all solves
  double initial_cost = 0.0;       ///< before the first solve (every loop not rejected before)
  double final_cost = 0.0;         ///< after the last solve, rejected loops left out
  std::size_t loops_kept = 0;      ///< loop edges in the last solve
  std::size_t loops_rejected = 0;  ///< loop edges left out of it (this call's and earlier ones)
  double solve_time_ms = 0.0;      ///< wall time of optimize()
};

/// Nodes are poses T_map_node, ids 0, 1, ... in the order of addNode. Node 0 is fixed (the map
/// frame) unless setFixed says otherwise; at least one node of every connected part of the graph
/// should be fixed, or that part keeps the rigid motion nearest its start. Not thread-safe.
class PoseGraph2d {
 public:
  /// Adds a node with its initial guess T_map_node and returns its id. Throws
  /// std::invalid_argument on a non-finite pose.
  int addNode(const Pose2& initial_guess);

  /// Adds an edge and returns its index into edges(). Throws std::invalid_argument naming the
  /// edge (index, kind, from -> to) when an id is missing, from == to, the measurement is not
  /// finite or the information is not symmetric positive definite.
  std::size_t addEdge(const PoseGraphEdge& edge);

  /// Holds a node at its current pose during optimize(). Throws std::invalid_argument on a
  /// missing id.
  void setFixed(int id, bool fixed = true);
  bool isFixed(int id) const;

  /// Optimises the poses in place from their current values (the previous result plus the new
  /// nodes in incremental use), then gates the loops: see PoseGraphConfig. A loop can only be
  /// tested against other loops: the first loop over a stretch of odometry can always be bent
  /// into, so the front end must vet it. Config values are trusted (loadPoseGraphConfig validates
  /// them). Throws std::runtime_error when Ceres fails; the graph is then left as it was.
  PoseGraphSummary optimize(const PoseGraphConfig& config);

  /// T_map_node of node `id`; throws std::invalid_argument on a missing id.
  const Pose2& pose(int id) const;
  const std::vector<Pose2>& poses() const { return poses_; }
  std::size_t size() const { return poses_.size(); }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  /// Whether the loop edge `edge_index` is left out of the result; false for odometry edges.
  /// Throws std::invalid_argument on an index past edges().
  bool loopRejected(std::size_t edge_index) const;

 private:
  void checkId(int id, const char* what) const;

  std::vector<Pose2> poses_;
  std::vector<char> fixed_;          // per node; char, not the bit-packed vector<bool>
  std::vector<PoseGraphEdge> edges_;
  std::vector<char> loop_rejected_;  // per edge
};

}  // namespace mlm::follower
