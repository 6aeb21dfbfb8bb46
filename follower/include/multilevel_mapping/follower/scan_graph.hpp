// An offline graph-SLAM back end for recorded 2D laser logs: each scan is registered to the
// scans just before it (correlative search around the odometry increment, then ICP), becomes a
// node of a PoseGraph2d with that increment as an edge, and is matched against older scans
// nearby; unambiguous matches become robust loop edges and the graph is optimised. Also the
// occupancy grid of the scans ray cast at the optimised poses. ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/follower/correlative_matcher.hpp"
#include "multilevel_mapping/follower/grid_mapping.hpp"
#include "multilevel_mapping/follower/pose_graph.hpp"
#include "multilevel_mapping/follower/scan_matcher.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"

#include <cstddef>
#include <optional>
#include <vector>

namespace mlm::follower {

/// The defaults suit sparse scans (180 beams at 1 deg, as the CARMEN logs) and were tuned on the
/// Intel lab log; config/replay_log.yaml spells them out.
struct ScanGraphConfig {
  /// Returns -> points with normals: for sparse scans a wider normal radius over fewer beams
  /// (neighbours 10 m away lie 17 cm apart), and a finer voxel.
  ScanPointsConfig scan_points = [] {
    ScanPointsConfig points;
    points.max_range_m = 40.0;
    points.normal_radius_m = 0.5;
    points.normal_half_window = 3;
    points.voxel_size_m = 0.05;
    return points;
  }();
  Pose2 T_base_lidar = Pose2::Identity();  ///< laser mount; set by the caller, not from YAML

  // --- Chaining: each scan registered to the ones before it. ---
  int target_scans = 10;  ///< the last this many scans are the next one's target
  /// Correlative search around the odometry prediction before ICP (false: ICP from the
  /// prediction alone).
  bool chain_correlative = true;
  /// A chained correlative match whose runner-up scores above this fraction of its score is
  /// ambiguous (a corridor): ICP starts from the odometry instead (1: not checked, not searched).
  double chain_max_runner_up = 0.9;
  CorrelativeSearchWindow window{0.5, 0.5, 0.4};  ///< of the chained correlative search
  /// Chained and loop searches (loops with min_score = loop_min_score); its
  /// runner_up_exclusion_m sets where the runner-up of both checks lies.
  CorrelativeMatcherConfig correlative = [] {
    CorrelativeMatcherConfig matcher;
    matcher.runner_up_exclusion_m = 0.3;
    return matcher;
  }();
  ScanMatcherConfig icp;  ///< refinement of the correlative poses, chained and loops
  /// [m] consecutive returns at most this far apart are joined into a line in the correlative
  /// target, every contour_spacing_m
  double contour_max_gap_m = 0.5;
  double contour_spacing_m = 0.025;  ///< [m] see contour_max_gap_m
  /// [m] a target return this close to one already in the ICP target is left out
  double target_min_spacing_m = 0.03;
  double target_voxel_m = 0.25;  ///< [m] bucket size of the ICP target's neighbour search
  /// [m], [rad] std-devs of the ICP prior around its start pose: weak, so that the scans decide
  double icp_prior_sigma_m = 1.0;
  double icp_prior_sigma_rad = 1.0;  ///< [rad] see icp_prior_sigma_m
  /// [m], [rad] std-devs of a chained edge (x and y; yaw) in the pose graph
  double chain_sigma_m = 0.02;
  double chain_sigma_rad = 0.005;  ///< [rad] see chain_sigma_m

  // --- Loop closures. ---
  int loop_every = 3;  ///< loops are searched every this many scans (0: never)
  int loop_min_gap = 80;  ///< scans between the two ends of a loop, at least
  double loop_radius_m = 2.0;  ///< [m] older scans estimated within this are candidates
  int loop_candidates = 3;  ///< per search, nearest first, ...
  int loop_candidate_spacing = 20;  ///< ... at least this many scans apart from each other
  int loop_target_half = 5;  ///< a candidate's target: it and this many scans on each side
  CorrelativeSearchWindow loop_window{1.0, 1.0, 0.6};  ///< around the current estimate
  double loop_min_score = 0.6;  ///< correlative score a loop match needs, in [0, 1]
  /// A loop match whose runner-up (see correlative) scores above this fraction of its score is
  /// ambiguous (a corridor, a repeated structure): refused (1: not checked).
  double loop_max_runner_up = 0.9;
  /// [m], [rad] std-devs of a loop edge (x and y; yaw) in the pose graph
  double loop_sigma_m = 0.05;
  double loop_sigma_rad = 0.01;  ///< [rad] see loop_sigma_m
  PoseGraphConfig pose_graph;    ///< solver, robust loss and chi-square gate of the loops
};

/// Reads the keys of ScanGraphConfig (sections `scan_points`, `window`, `correlative`, `icp`,
/// `loop_window`, `pose_graph`); T_base_lidar is not a key. Throws InputError on an unknown key
/// or a bad value.
void loadScanGraphConfig(ConfigReader& reader, ScanGraphConfig& config);

/// What config/replay_log.yaml holds: a log's graph SLAM and the map built from its poses.
struct LogMappingConfig {
  ScanGraphConfig scan_graph;  ///< section `scan_graph`
  GridMappingConfig map;       ///< section `map`
};

/// Reads both sections (either may be absent: defaults); throws InputError on an unknown key or
/// a bad value.
void loadLogMappingConfig(ConfigReader& reader, LogMappingConfig& config);

/// One node of the trajectory.
/// A logged scan as REP 117 ranges: readings at or beyond range_max are "no return" (+inf),
/// readings <= 0 invalid (NaN); the rest as logged.
Scan scanFromRecord(const LaserRecord& record);

struct StampedPose2 {
  double stamp_s = 0.0;                  ///< [s] of the scan
  Pose2 T_map_base = Pose2::Identity();  ///< map frame: the base at the first scan
};

/// What one addScan did.
struct ScanGraphStep {
  int node = 0;                 ///< id of the scan's node
  bool chain_matched = false;   ///< ICP registered it to the scans before (first scan: false)
  std::size_t loops_added = 0;  ///< loop edges this scan added
  bool optimized = false;       ///< the graph was optimised after them
  double time_ms = 0.0;         ///< [ms] wall time of the call
};

/// Counters over all addScan calls.
struct ScanGraphSummary {
  std::size_t scans = 0;
  /// Chained scans without a correlative match: ICP started from the odometry.
  std::size_t correlative_misses = 0;
  std::size_t chain_ambiguous = 0;  ///< ... with an ambiguous one: likewise
  /// Chained scans ICP failed on: the pose is the correlative one, or the odometry's.
  std::size_t icp_misses = 0;
  std::size_t loops_tried = 0;         ///< loop candidates matched
  std::size_t loops_unmatched = 0;     ///< ... without a correlative or ICP match
  std::size_t loops_ambiguous = 0;     ///< ... refused by the runner-up check
  std::size_t loops_degenerate = 0;    ///< ... refused for a degenerate ICP match
  std::size_t loops_added = 0;         ///< ... added to the graph as loop edges
  std::size_t loops_rejected = 0;      ///< added ones the pose graph's gate left out (last solve)
  std::size_t optimizations = 0;       ///< PoseGraph2d::optimize calls
  std::vector<double> time_per_scan_ms;  ///< [ms] per addScan
};

/// The back end. Scans come in time order; the map frame is the base at the first scan. Keeps
/// every scan's points (a few KB each) for loop targets. Not thread-safe.
class ScanGraphSlam {
 public:
  /// Config values are trusted (loadScanGraphConfig validates them).
  explicit ScanGraphSlam(ScanGraphConfig config);

  /// Adds a scan in the laser frame (REP 117 ranges: NaN invalid, +inf no return) taken with
  /// the robot's odometry pose T_odom_base: registered to the target_scans before it, then,
  /// every loop_every scans, matched against older scans nearby and the graph optimised when a
  /// loop was added. A scan that matches nothing (no returns, an empty target) keeps the
  /// odometry increment and is counted in the summary. Throws std::invalid_argument when stamps
  /// decrease, std::runtime_error when Ceres fails (the graph keeps its previous poses).
  ScanGraphStep addScan(const Scan& scan, const Pose2& T_odom_base);
  /// The same with every return already in base_link, in scan order (not subsampled: the
  /// matching points are voxelSubsample'd here); for callers that filter scans themselves.
  /// Throws std::invalid_argument on a non-finite point; the graph is then left as it was.
  ScanGraphStep addScan(double stamp_s, const std::vector<ScanPoint>& points_in_base,
                        const Pose2& T_odom_base);

  /// T_map_base per scan, optimised up to the last accepted loop, chained since.
  std::vector<StampedPose2> poses() const;
  const ScanGraphSummary& summary() const { return summary_; }
  const PoseGraph2d& graph() const { return graph_; }
  const ScanGraphConfig& config() const { return config_; }

 private:
  struct Node {
    double stamp_s = 0.0;
    Pose2 T_odom_base = Pose2::Identity();
    std::vector<ScanPoint> points_in_base;   // voxel-subsampled: matched
    std::vector<ScanPoint> returns_in_base;  // every return, in scan order: targets
  };
  struct Target;
  struct ChainMatch {
    Pose2 T_map_base;  // ICP's, or where it started when it failed
    bool icp_ok;
  };
  Target targetOf(std::size_t first, std::size_t last) const;
  ChainMatch registerChained(const Node& node, const Pose2& T_map_base_prior);
  std::vector<std::size_t> loopCandidates(std::size_t to) const;
  std::optional<PoseGraphEdge> loopEdge(std::size_t from, std::size_t to);
  std::size_t closeLoops(std::size_t to);

  ScanGraphConfig config_;
  std::vector<Node> nodes_;
  PoseGraph2d graph_;
  ScanGraphSummary summary_;
};

}  // namespace mlm::follower
