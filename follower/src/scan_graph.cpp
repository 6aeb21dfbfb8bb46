#include "multilevel_mapping/follower/scan_graph.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <limits>
#include <utility>

namespace mlm::follower {

namespace {

Eigen::Matrix3d informationOf(double sigma_m, double sigma_rad) {
  return Eigen::Vector3d(1.0 / (sigma_m * sigma_m), 1.0 / (sigma_m * sigma_m),
                         1.0 / (sigma_rad * sigma_rad))
      .asDiagonal();
}

void requirePositive(ConfigReader& reader, const char* key, double value) {
  if (!(value > 0.0)) reader.fail(key, "must be positive");
}

void requireAtLeast(ConfigReader& reader, const char* key, int value, int least) {
  if (value < least) reader.fail(key, "must be at least " + std::to_string(least));
}

}  // namespace

void loadScanGraphConfig(ConfigReader& reader, ScanGraphConfig& config) {
  const auto section = [&](const char* key, auto load) {
    if (!reader.has(key)) return;
    ConfigReader child = reader.child(key);
    load(child);
  };
  section("scan_points", [&](ConfigReader& r) { loadScanPointsConfig(r, config.scan_points); });
  reader.get("target_scans", config.target_scans);
  reader.get("chain_correlative", config.chain_correlative);
  reader.get("chain_max_runner_up", config.chain_max_runner_up);
  section("window", [&](ConfigReader& r) { loadCorrelativeSearchWindow(r, config.window); });
  section("correlative",
          [&](ConfigReader& r) { loadCorrelativeMatcherConfig(r, config.correlative); });
  section("icp", [&](ConfigReader& r) { loadScanMatcherConfig(r, config.icp); });
  reader.get("contour_max_gap_m", config.contour_max_gap_m);
  reader.get("contour_spacing_m", config.contour_spacing_m);
  reader.get("target_min_spacing_m", config.target_min_spacing_m);
  reader.get("target_voxel_m", config.target_voxel_m);
  reader.get("icp_prior_sigma_m", config.icp_prior_sigma_m);
  reader.get("icp_prior_sigma_rad", config.icp_prior_sigma_rad);
  reader.get("chain_sigma_m", config.chain_sigma_m);
  reader.get("chain_sigma_rad", config.chain_sigma_rad);
  reader.get("loop_every", config.loop_every);
  reader.get("loop_min_gap", config.loop_min_gap);
  reader.get("loop_radius_m", config.loop_radius_m);
  reader.get("loop_candidates", config.loop_candidates);
  reader.get("loop_candidate_spacing", config.loop_candidate_spacing);
  reader.get("loop_target_half", config.loop_target_half);
  section("loop_window",
          [&](ConfigReader& r) { loadCorrelativeSearchWindow(r, config.loop_window); });
  reader.get("loop_min_score", config.loop_min_score);
  reader.get("loop_max_runner_up", config.loop_max_runner_up);
  reader.get("loop_sigma_m", config.loop_sigma_m);
  reader.get("loop_sigma_rad", config.loop_sigma_rad);
  section("pose_graph", [&](ConfigReader& r) { loadPoseGraphConfig(r, config.pose_graph); });
  reader.rejectUnknownKeys();
  requireAtLeast(reader, "target_scans", config.target_scans, 1);
  if (!(config.contour_max_gap_m >= 0.0)) reader.fail("contour_max_gap_m", "must not be negative");
  requirePositive(reader, "contour_spacing_m", config.contour_spacing_m);
  if (!(config.target_min_spacing_m >= 0.0)) {
    reader.fail("target_min_spacing_m", "must not be negative");
  }
  requirePositive(reader, "target_voxel_m", config.target_voxel_m);
  requirePositive(reader, "icp_prior_sigma_m", config.icp_prior_sigma_m);
  requirePositive(reader, "icp_prior_sigma_rad", config.icp_prior_sigma_rad);
  requirePositive(reader, "chain_sigma_m", config.chain_sigma_m);
  requirePositive(reader, "chain_sigma_rad", config.chain_sigma_rad);
  requireAtLeast(reader, "loop_every", config.loop_every, 0);
  requireAtLeast(reader, "loop_min_gap", config.loop_min_gap, 1);
  requirePositive(reader, "loop_radius_m", config.loop_radius_m);
  requireAtLeast(reader, "loop_candidates", config.loop_candidates, 1);
  requireAtLeast(reader, "loop_candidate_spacing", config.loop_candidate_spacing, 0);
  requireAtLeast(reader, "loop_target_half", config.loop_target_half, 0);
  if (!(config.loop_min_score >= 0.0 && config.loop_min_score <= 1.0)) {
    reader.fail("loop_min_score", "must be in [0, 1]");
  }
  if (!(config.chain_max_runner_up >= 0.0 && config.chain_max_runner_up <= 1.0)) {
    reader.fail("chain_max_runner_up", "must be in [0, 1]");
  }
  if (!(config.loop_max_runner_up >= 0.0 && config.loop_max_runner_up <= 1.0)) {
    reader.fail("loop_max_runner_up", "must be in [0, 1]");
  }
  if ((config.chain_max_runner_up < 1.0 || config.loop_max_runner_up < 1.0) &&
      !(config.correlative.runner_up_exclusion_m > 0.0)) {
    reader.fail("correlative", "runner_up_exclusion_m must be positive for the runner-up checks "
                               "(chain_max_runner_up, loop_max_runner_up < 1)");
  }
  requirePositive(reader, "loop_sigma_m", config.loop_sigma_m);
  requirePositive(reader, "loop_sigma_rad", config.loop_sigma_rad);
}


void loadLogMappingConfig(ConfigReader& reader, LogMappingConfig& config) {
  reader.getSection("scan_graph", config.scan_graph, loadScanGraphConfig);
  reader.getSection("map", config.map, loadGridMappingConfig);
  reader.rejectUnknownKeys();
}


// The scans [first, last) placed at their current poses, in the map frame.
struct ScanGraphSlam::Target {
  std::vector<Vector2> contour;  // returns joined into lines: the correlative target
  PointMap2d map;                // returns with normals: the ICP target
};

Scan scanFromRecord(const LaserRecord& record) {
  Scan scan;
  scan.stamp_s = record.stamp_s;
  scan.angle_min_rad = record.angle_min_rad;
  scan.angle_increment_rad = record.angle_increment_rad;
  scan.range_min_m = record.range_min_m;
  scan.range_max_m = record.range_max_m;
  scan.ranges_m.reserve(record.ranges_m.size());
  for (const float range : record.ranges_m) {
    if (!(range > 0.0f)) {
      scan.ranges_m.push_back(std::numeric_limits<float>::quiet_NaN());
    } else if (range >= record.range_max_m) {
      scan.ranges_m.push_back(std::numeric_limits<float>::infinity());
    } else {
      scan.ranges_m.push_back(range);
    }
  }
  return scan;
}

ScanGraphSlam::ScanGraphSlam(ScanGraphConfig config) : config_(std::move(config)) {}

ScanGraphStep ScanGraphSlam::addScan(const Scan& scan, const Pose2& T_odom_base) {
  ScanPointsConfig every_return = config_.scan_points;
  every_return.voxel_size_m = 0.0;
  const Pose2& mount = config_.T_base_lidar;
  const Pose3 T_base_lidar = makePose3(
      Vector3(mount.translation().x(), mount.translation().y(), 0.0), 0.0, 0.0, yawOf(mount));
  return addScan(scan.stamp_s, scanToPoints(scan, T_base_lidar, Attitude{}, every_return),
                 T_odom_base);
}

ScanGraphStep ScanGraphSlam::addScan(double stamp_s, const std::vector<ScanPoint>& points_in_base,
                                     const Pose2& T_odom_base) {
  const auto start = std::chrono::steady_clock::now();
  if (!nodes_.empty() && stamp_s < nodes_.back().stamp_s) {
    throw std::invalid_argument("ScanGraphSlam::addScan: stamp " + std::to_string(stamp_s) +
                                " is earlier than the previous scan's");
  }
  for (const ScanPoint& point : points_in_base) {
    if (!point.position.allFinite() || !point.normal.allFinite()) {
      throw std::invalid_argument("ScanGraphSlam::addScan: a point is not finite");
    }
  }
  // 1. The scan's matching points.
  const double voxel_m = config_.scan_points.voxel_size_m;
  nodes_.push_back({stamp_s, T_odom_base,
                    voxel_m > 0.0 ? voxelSubsample(points_in_base, voxel_m) : points_in_base,
                    points_in_base});
  const std::size_t i = nodes_.size() - 1;
  ScanGraphStep step;
  step.node = static_cast<int>(i);
  // 2. Predicted by the odometry increment, registered to the scans before it.
  Pose2 T_map_base = Pose2::Identity();
  if (i > 0) {
    const Pose2 prior =
        graph_.pose(step.node - 1) * nodes_[i - 1].T_odom_base.inverse() * T_odom_base;
    const ChainMatch chained = registerChained(nodes_[i], prior);
    T_map_base = chained.T_map_base;
    step.chain_matched = chained.icp_ok;
  }
  // 3. A node, and the registered increment as its edge.
  graph_.addNode(T_map_base);
  if (i > 0) {
    graph_.addEdge({step.node - 1, step.node, graph_.pose(step.node - 1).inverse() * T_map_base,
                    informationOf(config_.chain_sigma_m, config_.chain_sigma_rad),
                    EdgeKind::kOdometry});
  }
  // 4. Loops to older scans nearby; the graph is optimised when one was added.
  if (config_.loop_every > 0 && i % static_cast<std::size_t>(config_.loop_every) == 0) {
    step.loops_added = closeLoops(i);
    if (step.loops_added > 0) {
      summary_.loops_rejected = graph_.optimize(config_.pose_graph).loops_rejected;
      ++summary_.optimizations;
      step.optimized = true;
    }
  }
  step.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ++summary_.scans;
  summary_.time_per_scan_ms.push_back(step.time_ms);
  return step;
}

std::vector<StampedPose2> ScanGraphSlam::poses() const {
  std::vector<StampedPose2> poses;
  poses.reserve(nodes_.size());
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    poses.push_back({nodes_[i].stamp_s, graph_.pose(static_cast<int>(i))});
  }
  return poses;
}

ScanGraphSlam::Target ScanGraphSlam::targetOf(std::size_t first, std::size_t last) const {
  Target target{{}, PointMap2d(config_.target_voxel_m)};
  std::vector<Vector2> in_map;
  for (std::size_t i = first; i < last; ++i) {
    const Pose2& T_map_base = graph_.pose(static_cast<int>(i));
    in_map.clear();
    for (const ScanPoint& point : nodes_[i].returns_in_base) {
      in_map.push_back(T_map_base * point.position);
      if (!target.map.hasPointWithin(in_map.back(), config_.target_min_spacing_m)) {
        target.map.add({in_map.back(), T_map_base.linear() * point.normal});
      }
    }
    const std::vector<Vector2> dense =
        densifyContour(in_map, config_.contour_max_gap_m, config_.contour_spacing_m);
    target.contour.insert(target.contour.end(), dense.begin(), dense.end());
  }
  return target;
}

ScanGraphSlam::ChainMatch ScanGraphSlam::registerChained(const Node& node,
                                                        const Pose2& T_map_base_prior) {
  const std::size_t i = nodes_.size() - 1;
  const std::size_t first = i - std::min(i, static_cast<std::size_t>(config_.target_scans));
  const Target target = targetOf(first, i);
  // The correlative search finds the basin that ICP, from raw odometry, may miss.
  Pose2 start = T_map_base_prior;
  if (config_.chain_correlative) {
    CorrelativeMatcherConfig correlative = config_.correlative;
    const bool check_runner_up = config_.chain_max_runner_up < 1.0;
    if (!check_runner_up) correlative.runner_up_exclusion_m = 0.0;  // not searched: faster
    const auto coarse = CorrelativeMatcher(target.contour, correlative)
                            .match(node.points_in_base, T_map_base_prior, config_.window);
    // An ambiguous lattice pose (a corridor) is an arbitrary one along the ambiguity: ICP
    // starts from the odometry instead, and holds it along a direction the scans leave open.
    const bool ambiguous = coarse && check_runner_up &&
                           coarse->runner_up_score > config_.chain_max_runner_up * coarse->score;
    if (coarse && !ambiguous) start = coarse->T_target_base;
    summary_.chain_ambiguous += ambiguous ? 1 : 0;
    summary_.correlative_misses += coarse ? 0 : 1;
  }
  const MatchResult fine =
      matchScan(node.points_in_base, target.map, start,
                informationOf(config_.icp_prior_sigma_m, config_.icp_prior_sigma_rad),
                config_.icp);
  summary_.icp_misses += fine.ok() ? 0 : 1;
  return {fine.ok() ? fine.T_map_base : start, fine.ok()};
}

std::vector<std::size_t> ScanGraphSlam::loopCandidates(std::size_t to) const {
  const Vector2 position = graph_.pose(static_cast<int>(to)).translation();
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t i = 0; i + static_cast<std::size_t>(config_.loop_min_gap) <= to; ++i) {
    const double distance = (graph_.pose(static_cast<int>(i)).translation() - position).norm();
    if (distance < config_.loop_radius_m) near.emplace_back(distance, i);
  }
  std::sort(near.begin(), near.end());
  const auto spacing = static_cast<std::size_t>(config_.loop_candidate_spacing);
  std::vector<std::size_t> chosen;
  for (const auto& candidate : near) {
    const std::size_t i = candidate.second;  // not a structured binding: the lambda captures it
    const bool apart = std::all_of(chosen.begin(), chosen.end(), [&](std::size_t c) {
      return std::max(c, i) - std::min(c, i) >= spacing;
    });
    if (apart) chosen.push_back(i);
    if (chosen.size() == static_cast<std::size_t>(config_.loop_candidates)) break;
  }
  return chosen;
}

std::optional<PoseGraphEdge> ScanGraphSlam::loopEdge(std::size_t from, std::size_t to) {
  ++summary_.loops_tried;
  const auto half = static_cast<std::size_t>(config_.loop_target_half);
  const Target target = targetOf(from - std::min(from, half), std::min(to, from + half + 1));
  CorrelativeMatcherConfig correlative = config_.correlative;
  correlative.min_score = config_.loop_min_score;
  if (config_.loop_max_runner_up >= 1.0) correlative.runner_up_exclusion_m = 0.0;  // not needed
  const Pose2& T_map_to = graph_.pose(static_cast<int>(to));
  const auto coarse = CorrelativeMatcher(target.contour, correlative)
                          .match(nodes_[to].points_in_base, T_map_to, config_.loop_window);
  if (!coarse) {
    ++summary_.loops_unmatched;
    return std::nullopt;
  }
  // A scan that fits the old place in two poses (a corridor) says nothing about which.
  if (coarse->runner_up_score > config_.loop_max_runner_up * coarse->score) {
    ++summary_.loops_ambiguous;
    return std::nullopt;
  }
  const MatchResult fine =
      matchScan(nodes_[to].points_in_base, target.map, coarse->T_target_base,
                informationOf(config_.icp_prior_sigma_m, config_.icp_prior_sigma_rad),
                config_.icp);
  if (!fine.ok()) {
    ++summary_.loops_unmatched;
    return std::nullopt;
  }
  if (fine.degenerate) {
    ++summary_.loops_degenerate;
    return std::nullopt;
  }
  ++summary_.loops_added;
  return PoseGraphEdge{static_cast<int>(from), static_cast<int>(to),
                       graph_.pose(static_cast<int>(from)).inverse() * fine.T_map_base,
                       informationOf(config_.loop_sigma_m, config_.loop_sigma_rad),
                       EdgeKind::kLoop};
}

std::size_t ScanGraphSlam::closeLoops(std::size_t to) {
  std::size_t added = 0;
  for (const std::size_t from : loopCandidates(to)) {
    if (const auto edge = loopEdge(from, to)) {
      graph_.addEdge(*edge);
      ++added;
    }
  }
  return added;
}

}  // namespace mlm::follower
