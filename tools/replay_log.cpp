// mlm_replay_log: runs a recorded 2D laser log through the follower core offline.
//   mlm_replay_log --log FILE [--relations FILE] [--output DIR] [--config follower.yaml]
//                  [--max-scans N] [--stamp-offset S] [--stamp-tolerance S]
// Logs: CARMEN (.log, .clf, gzipped or not) and xiaofeng419 JSON (.json). Each scan goes to
// FollowerMapper with the logged odometry as T_odom_base, a level attitude, and the laser mount
// the log gives (identity otherwise). Writes DIR/trajectory.tum (T_map_base per scan),
// DIR/map.pgm + DIR/map.yaml (the level-0 grid), DIR/report.json, and prints a summary; with
// --relations also the Kuemmerle relation error of the laser poses. Exit 2 on bad arguments,
// 1 on bad input.
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/laser_log.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/metrics.hpp"
#include "multilevel_mapping/common/relations.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "multilevel_mapping/follower/node_config.hpp"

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

constexpr const char* kUsage =
    "usage: mlm_replay_log --log FILE [--relations FILE] [--output DIR] [--config follower.yaml]\n"
    "                      [--max-scans N] [--stamp-offset S] [--stamp-tolerance S]\n"
    "  --log FILE           CARMEN log (.log, .clf, .gz: FLASER, ROBOTLASER1, RAWLASER1 + ODOM)\n"
    "                       or xiaofeng419 JSON log (.json)\n"
    "  --relations FILE     Kuemmerle .relations file: score the laser poses on it\n"
    "  --output DIR         where the outputs go (default output/replay)\n"
    "  --config FILE        follower_node parameters; the mapper: section is used (default:\n"
    "                       the built-in defaults)\n"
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
  std::string config_path;         // empty: defaults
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
  return options;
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

// REP 117 ranges: readings at or beyond range_max are "no return" (+inf), readings <= 0 invalid.
mlm::follower::SyncedScan toSyncedScan(const mlm::LaserRecord& record) {
  mlm::follower::SyncedScan synced;
  mlm::follower::Scan& scan = synced.scan;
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
  synced.T_odom_base = record.T_odom_base;
  return synced;
}

struct ReplayResult {
  mlm::Trajectory base_poses;   // T_map_base per scan
  mlm::Trajectory laser_poses;  // T_map_lidar per scan: what relations are measured on
  std::vector<double> times_ms;  // processScan per scan
};

ReplayResult replay(const mlm::LaserLog& log, std::size_t max_scans, FollowerMapper& mapper) {
  ReplayResult result;
  const std::size_t n = std::min(max_scans, log.records.size());
  result.base_poses.reserve(n);
  result.laser_poses.reserve(n);
  result.times_ms.reserve(n);
  const mlm::Pose3 T_base_lidar = mapper.config().T_base_lidar;
  for (std::size_t i = 0; i < n; ++i) {
    const mlm::follower::SyncedScan synced = toSyncedScan(log.records[i]);
    const auto start = std::chrono::steady_clock::now();
    const mlm::follower::ScanResult scan_result = mapper.processScan(synced);
    const auto stop = std::chrono::steady_clock::now();
    result.times_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    result.base_poses.push_back({synced.scan.stamp_s, scan_result.T_map_base});
    result.laser_poses.push_back({synced.scan.stamp_s, scan_result.T_map_base * T_base_lidar});
  }
  return result;
}

// What a run measured, for the summary and report.json.
struct RunFigures {
  std::size_t scans = 0;
  double read_s = 0.0;    // reading the log
  double replay_s = 0.0;  // all processScan calls and the loop around them
  mlm::SummaryStats time_per_scan_ms;
  std::optional<mlm::Pose2> logged_mount;  // nullopt: identity, the log gives none
  std::optional<mlm::RelationScore> score;
};

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void printSummary(const Options& options, const mlm::LaserLog& log, const RunFigures& figures) {
  const mlm::Pose2 mount = figures.logged_mount.value_or(mlm::Pose2::Identity());
  std::printf("mlm_replay_log: %s: %zu scans replayed of %zu (read in %.2f s; %zu out of time "
              "order in the file, %zu ODOM lines)\n",
              options.log_path.c_str(), figures.scans, log.records.size(), figures.read_s,
              log.reordered_records, log.odometry_messages);
  std::printf("  laser mount T_base_lidar: x %.3f m, y %.3f m, yaw %.4f rad (%s)\n",
              mount.translation().x(), mount.translation().y(), mlm::yawOf(mount),
              figures.logged_mount ? "from the log" : "none logged: identity");
  std::printf("  time per scan: median %.3f ms, p99 %.3f ms (replay %.2f s)\n",
              figures.time_per_scan_ms.median, figures.time_per_scan_ms.p99, figures.replay_s);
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
                                  const RunFigures& figures) {
  using Json = nlohmann::ordered_json;
  const mlm::Pose2 mount = figures.logged_mount.value_or(mlm::Pose2::Identity());
  Json skipped = Json::object();
  for (const auto& [type, count] : log.skipped_messages) skipped[type] = count;
  Json report = {
      {"log", options.log_path},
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
      {"timings_ms",
       {{"process_scan",
         {{"median", figures.time_per_scan_ms.median}, {"p99", figures.time_per_scan_ms.p99}}}}},
      {"outputs", {{"trajectory", "trajectory.tum"}, {"map", "map.yaml"}}},
  };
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
  const std::optional<Options> parsed = parseArguments(argc, argv);
  if (!parsed) {
    std::cout << kUsage;
    return 0;
  }
  const Options& options = *parsed;
  mlm::follower::FollowerMapperConfig config = loadMapperConfig(options.config_path);
  RunFigures figures;
  const auto read_start = std::chrono::steady_clock::now();
  const mlm::LaserLog log = mlm::readLaserLog(options.log_path);
  figures.read_s = secondsSince(read_start);
  if (log.records.empty()) throw mlm::InputError(options.log_path + ": no laser scans");
  std::vector<mlm::Relation> relations;
  if (!options.relations_path.empty()) relations = mlm::readRelations(options.relations_path);

  // 2. The laser mount as the log gives it, then every scan through the core.
  figures.logged_mount = laserMount(log);
  config.T_base_lidar = toPose3(figures.logged_mount.value_or(mlm::Pose2::Identity()));
  FollowerMapper mapper(config);
  const auto replay_start = std::chrono::steady_clock::now();
  const ReplayResult result = replay(log, options.max_scans, mapper);
  figures.replay_s = secondsSince(replay_start);
  figures.scans = result.base_poses.size();
  figures.time_per_scan_ms = *mlm::summarize(result.times_ms);

  // 3. Trajectory, level-0 map, relation error of the laser poses.
  const fs::path dir = options.output_dir;
  fs::create_directories(dir);
  mlm::writeTum(result.base_poses, (dir / "trajectory.tum").string());
  const mlm::OccupancyGrid& grid = mapper.grids().at(0);
  if (grid.width() == 0 || grid.height() == 0) {
    throw mlm::InputError(options.log_path + ": no scan had a valid reading: the map is empty");
  }
  mlm::writeMap(grid, (dir / "map.yaml").string());
  if (!options.relations_path.empty()) {
    figures.score = mlm::scoreRelations(relations, result.laser_poses, options.matching);
  }

  // 4. report.json and the summary.
  const fs::path report_path = dir / "report.json";
  std::ofstream report_file(report_path);
  report_file << reportJson(options, log, figures).dump(2) << "\n";
  if (!report_file) throw mlm::InputError(report_path.string() + ": cannot write the file");
  printSummary(options, log, figures);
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
