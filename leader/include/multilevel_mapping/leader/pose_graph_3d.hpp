// A 6-DoF pose graph over the leader's keyframes: odometry edges between consecutive keyframes
// and loop closures, optimised with Ceres (Levenberg-Marquardt, a unit-quaternion manifold per
// node). Loop edges may be wrong, so they carry a robust (Cauchy) loss. ROS-free; Ceres stays
// inside pose_graph_3d.cpp.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace mlm::leader {

/// Inverse covariance of a 6-DoF pose error, ordered (x, y, z [m], rx, ry, rz [rad]).
using Information6 = Eigen::Matrix<double, 6, 6>;

struct PoseGraph3dConfig {
  int max_iterations = 50;       ///< Levenberg-Marquardt iterations per solve, >= 1
  /// [whitened residual, i.e. sigmas] where the Cauchy loss on loop edges stops being
  /// quadratic, > 0; odometry edges are plain least squares.
  double loop_loss_scale = 3.0;
  int num_threads = 1;           ///< Ceres threads, >= 1
};

/// Reads the keys of PoseGraph3dConfig (all optional); throws InputError on an unknown key or a
/// value outside the ranges above.
void loadPoseGraph3dConfig(ConfigReader& reader, PoseGraph3dConfig& config);

enum class PoseEdgeKind { kOdometry, kLoop };

/// A relative pose measurement between two nodes.
struct PoseGraph3dEdge {
  int from = 0;  ///< node id
  int to = 0;    ///< node id, != from
  Pose3 T_from_to = Pose3::Identity();  ///< measured pose of node `to` in the frame of `from`
  /// Of the error log(T_from_to^-1 * T_from^-1 * T_to) in the `from` frame (see Information6);
  /// symmetric positive definite.
  Information6 information = Information6::Identity();
  PoseEdgeKind kind = PoseEdgeKind::kOdometry;
};

/// What one optimize() did; costs are Ceres costs (0.5 * sum of robustified squared whitened
/// residuals).
struct PoseGraph3dSummary {
  bool converged = false;     ///< the solve met a tolerance, not the iteration limit
  int iterations = 0;         ///< Levenberg-Marquardt iterations
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_ms = 0.0;  ///< wall time of optimize()
};

/// Nodes are poses T_odom_node, ids 0, 1, ... in the order of addNode; node 0 is held fixed.
/// Not thread-safe.
class PoseGraph3d {
 public:
  /// Adds a node with its initial guess and returns its id. Throws std::invalid_argument on a
  /// non-finite pose.
  int addNode(const Pose3& initial_guess);

  /// Adds an edge and returns its index into edges(). Throws std::invalid_argument naming the
  /// edge when an id is missing, from == to, the measurement is not finite or the information
  /// is not symmetric positive definite.
  std::size_t addEdge(const PoseGraph3dEdge& edge);

  /// Optimises every node but node 0 in place, from the current poses. Config values are
  /// trusted (loadPoseGraph3dConfig validates them). With no edge it does nothing (converged,
  /// 0 iterations). Throws std::runtime_error when Ceres fails; the poses are then left as they
  /// were.
  PoseGraph3dSummary optimize(const PoseGraph3dConfig& config);

  /// T_odom_node of node `id`; throws std::invalid_argument on a missing id.
  const Pose3& pose(int id) const;
  const std::vector<Pose3>& poses() const { return poses_; }
  std::size_t size() const { return poses_.size(); }
  const std::vector<PoseGraph3dEdge>& edges() const { return edges_; }

  /// The nodes' poses and the edges, in order. For a checkpoint: a graph that loads it
  /// optimises bit for bit as this one would.
  void saveState(bytes::Writer& out) const;
  /// Throws InputError naming the reader's source and offset when the state is cut short, a
  /// pose is not finite or an edge fails addEdge's checks; the graph is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  void checkId(int id, const char* what) const;

  std::vector<Pose3> poses_;
  std::vector<PoseGraph3dEdge> edges_;
};

/// Information of independent errors with these standard deviations: translation sigma_m [m]
/// on x, y, z and rotation sigma_rad [rad] on each axis (both > 0).
Information6 diagonalInformation(double sigma_m, double sigma_rad);

}  // namespace mlm::leader
