// mlm_replay_log: runs a recorded 2D laser log through the follower core offline.
//   mlm_replay_log --log FILE [--relations FILE] [--output DIR] [--mapper] [--config FILE]
//                  [--max-scans N] [--stamp-offset S] [--stamp-tolerance S]
// Logs: CARMEN (.log, .clf, gzipped or not) and xiaofeng419 JSON (.json). By default the scans go
// to ScanGraphSlam (scan-to-scan matching from the logged odometry, loop closures, pose graph),
// and the map is every scan ray cast at its optimised pose; config/replay_log.yaml. With
// --mapper they go to FollowerMapper (scan-to-map ICP, as follower_node) with a level attitude;
// the mapper: section of a follower_node config. Either way with the laser mount the log gives
// (identity otherwise). Writes DIR/trajectory.tum (T_map_base per scan), DIR/map.pgm +
// DIR/map.yaml, DIR/report.json, and prints a summary; with --relations also the Kuemmerle
// relation error of the laser poses. Exit 2 on bad arguments, 1 on bad input.
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/relations.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/follower/scan_graph.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using mlm::follower::FollowerMapper;

constexpr const char* kDefaultGraphConfig = MLM_SOURCE_DIR "/config/replay_log.yaml";

constexpr const char* kUsage =
    "usage: mlm_replay_log --log FILE [--relations FILE] [--output DIR] [--mapper]\n"
    "                      [--config FILE] [--max-scans N] [--stamp-offset S]\n"
    "                      [--stamp-tolerance S]\n"
    "  --log FILE           CARMEN log (.log, .clf, .gz: FLASER, ROBOTLASER1, RAWLASER1 + ODOM)\n"
    "                       or xiaofeng419 JSON log (.json)\n"
    "  --relations FILE     Kuemmerle .relations file: score the laser poses on it\n"
    "  --output DIR         where the outputs go (default output/replay)\n"
    "  --mapper             run FollowerMapper (scan-to-map ICP, as follower_node) instead of\n"
    "                       the offline graph SLAM (ScanGraphSlam)\n"
    "  --config FILE        graph SLAM: a replay_log.yaml (default: the package's\n"
    "                       config/replay_log.yaml); --mapper: a follower_node config such as\n"
    "                       config/follower.yaml, whose mapper: section is used (default: the\n"
    "                       built-in defaults)\n"
    "  --max-scans N        replay only the first N scans\n"
    "  --stamp-offset S     [s] added to the log's stamps to reach the relation file's clock\n"
    "                       (intel-corrected.log.gz: 976052857.3373)\n"
    "  --stamp-tolerance S  [s] a relation stamp matches a scan this close (default 1e-5)\n";

// A laser mount differing by more than this between scans is reported.
constexpr double kMountToleranceM = 1e-3;
constexpr double kMountToleranceRad = 1e-3;

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string log_path;
  std::string relations_path;      // empty: no scoring
  std::string output_dir = "output/replay";
  bool mapper = false;             // FollowerMapper instead of ScanGraphSlam
  std::string config_path;         // empty: the mode's default
  std::size_t max_scans = std::numeric_limits<std::size_t>::max();
  mlm::RelationMatching matching;
};

template <class T>
T parseValue(const std::string& option, const std::string& text) {
  T value{};
  const char* const end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || stop != end) {
    throw UsageError(option + ": '" + text + "' is not a number");
  }
  return value;
}

// nullopt: --help was asked for.
std::optional<Options> parseArguments(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string option = argv[i];
    if (option == "--help" || option == "-h") return std::nullopt;
    if (option == "--mapper") {
      options.mapper = true;
      continue;
    }
    if (i + 1 >= argc) throw UsageError(option + ": a value is missing");
    const std::string value = argv[++i];
    if (option == "--log") {
      options.log_path = value;
    } else if (option == "--relations") {
      options.relations_path = value;
    } else if (option == "--output") {
      options.output_dir = value;
    } else if (option == "--config") {
      options.config_path = value;
    } else if (option == "--max-scans") {
      const long long n = parseValue<long long>(option, value);
      if (n < 1) throw UsageError(option + ": must be at least 1");
      options.max_scans = static_cast<std::size_t>(n);
    } else if (option == "--stamp-offset") {
      options.matching.stamp_offset_s = parseValue<double>(option, value);
    } else if (option == "--stamp-tolerance") {
      options.matching.max_dt_s = parseValue<double>(option, value);
      if (!(options.matching.max_dt_s >= 0.0)) throw UsageError(option + ": must be >= 0");
    } else {
      throw UsageError("unknown option '" + option + "'");
    }
  }
  if (options.log_path.empty()) throw UsageError("--log is required");
  if (!options.mapper && options.config_path.empty()) options.config_path = kDefaultGraphConfig;
  return options;
}

mlm::follower::LogMappingConfig loadGraphConfig(const std::string& path) {
  mlm::ConfigReader reader = mlm::ConfigReader::fromFile(path);
  mlm::follower::LogMappingConfig config;
  mlm::follower::loadLogMappingConfig(reader, config);
  return config;
}

mlm::follower::FollowerMapperConfig loadMapperConfig(const std::string& path) {
  mlm::follower::FollowerNodeConfig config;
  if (path.empty()) return config.mapper;
  mlm::ConfigReader reader = mlm::ConfigReader::fromFile(path);
  mlm::follower::loadFollowerNodeConfig(reader, "replay", config);
  return config.mapper;
}

// The mount of the first scan that has one (nullopt: the log gives none); a mount that changes
// along the log is reported.
std::optional<mlm::Pose2> laserMount(const mlm::LaserLog& log) {
  std::optional<mlm::Pose2> mount;
  double max_dt_m = 0.0;
  double max_dyaw_rad = 0.0;
  for (const mlm::LaserRecord& record : log.records) {
    if (!record.T_base_laser) continue;
    if (!mount) mount = *record.T_base_laser;
    const mlm::Pose2 change = mount->inverse() * *record.T_base_laser;
    max_dt_m = std::max(max_dt_m, change.translation().norm());
    max_dyaw_rad = std::max(max_dyaw_rad, std::abs(mlm::yawOf(change)));
  }
  if (max_dt_m > kMountToleranceM || max_dyaw_rad > kMountToleranceRad) {
    std::cerr << "mlm_replay_log: warning: the laser pose against the odometry changes along the "
                 "log (up to "
              << max_dt_m << " m, " << max_dyaw_rad << " rad); using the first scan's\n";
  }
  // Corrected logs carry the corrected pose as both laser and robot pose.
  const auto offset = log.params.find("robot_frontlaser_offset");
  double offset_m = 0.0;
  if (offset != log.params.end()) {
    std::from_chars(offset->second.data(), offset->second.data() + offset->second.size(), offset_m);
  }
  if (std::abs(offset_m) > kMountToleranceM &&
      (!mount || mount->translation().norm() < kMountToleranceM)) {
    std::cerr << "mlm_replay_log: note: PARAM robot_frontlaser_offset is " << offset->second
              << " m, but the logged laser and robot poses coincide; T_base_lidar follows the "
                 "poses\n";
  }
  return mount;
}

mlm::Pose3 toPose3(const mlm::Pose2& pose) {
  return mlm::makePose3(mlm::Vector3(pose.translation().x(), pose.translation().y(), 0.0), 0.0,
                        0.0, mlm::yawOf(pose));
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return 1e3 * secondsSince(start);
}

struct ReplayResult {
  mlm::Trajectory base_poses;    // T_map_base per scan
  mlm::Trajectory laser_poses;   // T_map_lidar per scan: what relations are measured on
  std::vector<double> times_ms;  // processScan or addScan per scan
  mlm::OccupancyGrid grid;       // FollowerMapper's level 0, or the scans at the graph's poses
  double map_s = 0.0;            // ray casting that map after the graph SLAM
  std::optional<mlm::follower::ScanGraphSummary> graph;  // graph SLAM only
};

ReplayResult replayMapper(const mlm::LaserLog& log, std::size_t n,
                          const mlm::follower::FollowerMapperConfig& config) {
  FollowerMapper mapper(config);
  ReplayResult result;
  const mlm::Pose3& T_base_lidar = config.T_base_lidar;
  for (std::size_t i = 0; i < n; ++i) {
    mlm::follower::SyncedScan synced;
    synced.scan = mlm::follower::scanFromRecord(log.records[i]);
    synced.T_odom_base = log.records[i].T_odom_base;
    const auto start = std::chrono::steady_clock::now();
    const mlm::follower::ScanResult scan_result = mapper.processScan(synced);
    result.times_ms.push_back(millisecondsSince(start));
    result.base_poses.push_back({synced.scan.stamp_s, scan_result.T_map_base});
    result.laser_poses.push_back({synced.scan.stamp_s, scan_result.T_map_base * T_base_lidar});
  }
  result.grid = mapper.grids().at(0);
  return result;
}

ReplayResult replayGraph(const mlm::LaserLog& log, std::size_t n,
                         const mlm::follower::LogMappingConfig& config) {
  mlm::follower::ScanGraphSlam slam(config.scan_graph);
  ReplayResult result;
  for (std::size_t i = 0; i < n; ++i) {
    const mlm::follower::Scan scan = mlm::follower::scanFromRecord(log.records[i]);
    const auto start = std::chrono::steady_clock::now();
    slam.addScan(scan, log.records[i].T_odom_base);
    result.times_ms.push_back(millisecondsSince(start));
  }
  // The map once the last loop is in: every scan ray cast at its final pose.
  const auto map_start = std::chrono::steady_clock::now();
  const mlm::Pose2& T_base_lidar = config.scan_graph.T_base_lidar;
  result.grid = mlm::OccupancyGrid(config.map.resolution_m, 0, 0, mlm::Pose2::Identity());
  const std::vector<mlm::follower::StampedPose2> poses = slam.poses();
  for (std::size_t i = 0; i < n; ++i) {
    const mlm::Pose2 T_map_lidar = poses[i].T_map_base * T_base_lidar;
    mlm::follower::insertScan(result.grid, mlm::follower::scanFromRecord(log.records[i]), T_map_lidar, config.map);
    result.base_poses.push_back({poses[i].stamp_s, toPose3(poses[i].T_map_base)});
    result.laser_poses.push_back({poses[i].stamp_s, toPose3(T_map_lidar)});
  }
  result.map_s = secondsSince(map_start);
  result.graph = slam.summary();
  return result;
}

// What a run measured, for the summary and report.json.
struct RunFigures {
  std::size_t scans = 0;
  double read_s = 0.0;    // reading the log
  double replay_s = 0.0;  // all processScan / addScan calls and the loop around them
  double map_s = 0.0;     // graph SLAM: ray casting the map
  double total_s = 0.0;   // the whole run, up to writing report.json
  mlm::SummaryStats time_per_scan_ms;
  std::optional<mlm::Pose2> logged_mount;  // nullopt: identity, the log gives none
  std::optional<mlm::RelationScore> score;
  std::optional<mlm::follower::ScanGraphSummary> graph;
  std::size_t occupied_cells = 0;
};

std::size_t occupiedCells(const mlm::OccupancyGrid& grid) {
  std::size_t occupied = 0;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      occupied += grid.state(mlm::CellIndex(col, row)) == mlm::CellState::kOccupied ? 1 : 0;
    }
  }
  return occupied;
}

void printSummary(const Options& options, const mlm::LaserLog& log, const RunFigures& figures,
                  const mlm::OccupancyGrid& grid) {
  const mlm::Pose2 mount = figures.logged_mount.value_or(mlm::Pose2::Identity());
  std::printf("mlm_replay_log: %s: %zu scans replayed of %zu (read in %.2f s; %zu out of time "
              "order in the file, %zu ODOM lines)\n",
              options.log_path.c_str(), figures.scans, log.records.size(), figures.read_s,
              log.reordered_records, log.odometry_messages);
  std::printf("  %s, config %s\n", options.mapper ? "FollowerMapper" : "graph SLAM",
              options.config_path.empty() ? "built-in defaults" : options.config_path.c_str());
  std::printf("  laser mount T_base_lidar: x %.3f m, y %.3f m, yaw %.4f rad (%s)\n",
              mount.translation().x(), mount.translation().y(), mlm::yawOf(mount),
              figures.logged_mount ? "from the log" : "none logged: identity");
  std::printf("  time per scan: median %.3f ms, p99 %.3f ms (replay %.2f s, map %.2f s, total "
              "%.2f s)\n",
              figures.time_per_scan_ms.median, figures.time_per_scan_ms.p99, figures.replay_s,
              figures.map_s, figures.total_s);
  if (figures.graph) {
    const mlm::follower::ScanGraphSummary& g = *figures.graph;
    std::printf("  chain: %zu correlative misses, %zu ambiguous, %zu ICP misses; loops: %zu tried, "
                "%zu added, %zu rejected by the gate (refused: %zu ambiguous, %zu degenerate, %zu "
                "unmatched); %zu optimisations\n",
                g.correlative_misses, g.chain_ambiguous, g.icp_misses, g.loops_tried,
                g.loops_added, g.loops_rejected, g.loops_ambiguous, g.loops_degenerate,
                g.loops_unmatched, g.optimizations);
  }
  std::printf("  map: %d x %d cells of %.3f m (%.1f m x %.1f m), %zu occupied\n", grid.width(),
              grid.height(), grid.resolution(), grid.width() * grid.resolution(),
              grid.height() * grid.resolution(), figures.occupied_cells);
  if (figures.score) {
    const mlm::RelationScore& score = *figures.score;
    std::printf("  relation error (%s): %zu scored, %zu skipped\n", options.relations_path.c_str(),
                score.scored, score.skipped);
    if (score.translation_m) {
      std::printf("    translational %.4f +- %.4f m, rotational %.3f +- %.3f deg\n",
                  score.translation_m->mean, score.translation_m->std, score.rotation_deg->mean,
                  score.rotation_deg->std);
    }
  }
  std::printf("  wrote %s/{trajectory.tum, map.pgm, map.yaml, report.json}\n",
              options.output_dir.c_str());
}

nlohmann::ordered_json meanStdJson(const std::optional<mlm::MeanStd>& stats) {
  if (!stats) return nullptr;
  return {{"mean", stats->mean}, {"std", stats->std}};
}

nlohmann::ordered_json reportJson(const Options& options, const mlm::LaserLog& log,
                                  const RunFigures& figures, const mlm::OccupancyGrid& grid) {
  using Json = nlohmann::ordered_json;
  const mlm::Pose2 mount = figures.logged_mount.value_or(mlm::Pose2::Identity());
  Json skipped = Json::object();
  for (const auto& [type, count] : log.skipped_messages) skipped[type] = count;
  Json report = {
      {"log", options.log_path},
      {"mode", options.mapper ? "mapper" : "scan_graph"},
      {"config", options.config_path.empty() ? Json(nullptr) : Json(options.config_path)},
      {"scans", figures.scans},
      {"scans_in_log", log.records.size()},
      {"reordered_records", log.reordered_records},
      {"odometry_messages", log.odometry_messages},
      {"scans_without_odometry", log.scans_without_odometry},
      {"skipped_messages", skipped},
      {"T_base_lidar", {{"x_m", mount.translation().x()},
                        {"y_m", mount.translation().y()},
                        {"yaw_rad", mlm::yawOf(mount)},
                        {"from_log", figures.logged_mount.has_value()}}},
      {"read_time_s", figures.read_s},
      {"wall_time_s", figures.replay_s},
      {"map_time_s", figures.map_s},
      {"total_time_s", figures.total_s},
      {"timings_ms",
       {{"process_scan",
         {{"median", figures.time_per_scan_ms.median}, {"p99", figures.time_per_scan_ms.p99}}}}},
      {"grid", {{"width", grid.width()},
                {"height", grid.height()},
                {"resolution_m", grid.resolution()},
                {"occupied_cells", figures.occupied_cells}}},
      {"outputs", {{"trajectory", "trajectory.tum"}, {"map", "map.yaml"}}},
  };
  if (figures.graph) {
    const mlm::follower::ScanGraphSummary& g = *figures.graph;
    report["scan_graph"] = {
        {"correlative_misses", g.correlative_misses}, {"chain_ambiguous", g.chain_ambiguous},
        {"icp_misses", g.icp_misses},                 {"loops_tried", g.loops_tried},
        {"loops_added", g.loops_added},               {"loops_rejected", g.loops_rejected},
        {"loops_ambiguous", g.loops_ambiguous},       {"loops_degenerate", g.loops_degenerate},
        {"loops_unmatched", g.loops_unmatched},       {"optimizations", g.optimizations},
    };
  }
  if (figures.score) {
    report["relations"] = {
        {"file", options.relations_path},
        {"max_dt_s", options.matching.max_dt_s},
        {"stamp_offset_s", options.matching.stamp_offset_s},
        {"scored", figures.score->scored},
        {"skipped", figures.score->skipped},
        {"translation_m", meanStdJson(figures.score->translation_m)},
        {"rotation_deg", meanStdJson(figures.score->rotation_deg)},
    };
  }
  return report;
}

int run(int argc, char** argv) {
  // 1. Arguments, config, log and relations.
  const auto run_start = std::chrono::steady_clock::now();
  const std::optional<Options> parsed = parseArguments(argc, argv);
  if (!parsed) {
    std::cout << kUsage;
    return 0;
  }
  const Options& options = *parsed;
  mlm::follower::LogMappingConfig graph_config;
  mlm::follower::FollowerMapperConfig mapper_config;
  if (options.mapper) {
    mapper_config = loadMapperConfig(options.config_path);
  } else {
    graph_config = loadGraphConfig(options.config_path);
  }
  RunFigures figures;
  const auto read_start = std::chrono::steady_clock::now();
  const mlm::LaserLog log = mlm::readLaserLog(options.log_path);
  figures.read_s = secondsSince(read_start);
  if (log.records.empty()) throw mlm::InputError(options.log_path + ": no laser scans");
  std::vector<mlm::Relation> relations;
  if (!options.relations_path.empty()) relations = mlm::readRelations(options.relations_path);

  // 2. The laser mount as the log gives it, then every scan through the core.
  figures.logged_mount = laserMount(log);
  const mlm::Pose2 T_base_lidar = figures.logged_mount.value_or(mlm::Pose2::Identity());
  mapper_config.T_base_lidar = toPose3(T_base_lidar);
  graph_config.scan_graph.T_base_lidar = T_base_lidar;
  const std::size_t n = std::min(options.max_scans, log.records.size());
  const auto replay_start = std::chrono::steady_clock::now();
  const ReplayResult result = options.mapper ? replayMapper(log, n, mapper_config)
                                             : replayGraph(log, n, graph_config);
  figures.replay_s = secondsSince(replay_start) - result.map_s;
  figures.map_s = result.map_s;
  figures.scans = result.base_poses.size();
  figures.time_per_scan_ms = *mlm::summarize(result.times_ms);
  figures.graph = result.graph;

  // 3. Trajectory, map, relation error of the laser poses.
  const fs::path dir = options.output_dir;
  fs::create_directories(dir);
  mlm::writeTum(result.base_poses, (dir / "trajectory.tum").string());
  if (result.grid.width() == 0 || result.grid.height() == 0) {
    throw mlm::InputError(options.log_path + ": no scan had a valid reading: the map is empty");
  }
  mlm::writeMap(result.grid, (dir / "map.yaml").string());
  figures.occupied_cells = occupiedCells(result.grid);
  if (!options.relations_path.empty()) {
    figures.score = mlm::scoreRelations(relations, result.laser_poses, options.matching);
  }

  // 4. report.json and the summary.
  figures.total_s = secondsSince(run_start);
  const fs::path report_path = dir / "report.json";
  std::ofstream report_file(report_path);
  report_file << reportJson(options, log, figures, result.grid).dump(2) << "\n";
  if (!report_file) throw mlm::InputError(report_path.string() + ": cannot write the file");
  printSummary(options, log, figures, result.grid);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "mlm_replay_log: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "mlm_replay_log: " << e.what() << "\n";
    return 1;
  }
}
