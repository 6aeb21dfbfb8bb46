#include "multilevel_mapping/base_station/base_station.hpp"

#include "multilevel_mapping/base_station/figures.hpp"
#include "multilevel_mapping/base_station/grid_merger.hpp"
#include "multilevel_mapping/base_station/json_writer.hpp"
#include "multilevel_mapping/base_station/run_report.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/metrics.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

namespace mlm::base_station {

void loadBaseStationConfig(ConfigReader& reader, BaseStationConfig& config) {
  reader.get("resolution_m", config.resolution_m);
  reader.get("level_tolerance_m", config.level_tolerance_m);
  reader.get("ate_max_dt_s", config.ate_max_dt_s);
  double max_cells = static_cast<double>(config.max_merged_cells);
  reader.get("max_merged_cells", max_cells);
  if (!(max_cells >= 1.0)) reader.fail("max_merged_cells", "must be at least 1");
  config.max_merged_cells = static_cast<std::size_t>(max_cells);
  if (reader.has("log_odds")) {
    ConfigReader log_odds = reader.child("log_odds");
    log_odds.get("clamp_min", config.log_odds.clamp_min);
    log_odds.get("clamp_max", config.log_odds.clamp_max);
    log_odds.rejectUnknownKeys();
  }
  reader.get("align_unknown_starts", config.align_unknown_starts);
  reader.get("verify_known_starts", config.verify_known_starts);
  reader.get("align_retry_period_s", config.align_retry_period_s);
  reader.getSection("alignment", config.alignment, loadMapAlignmentConfig);
  if (!(config.resolution_m > 0.0)) reader.fail("resolution_m", "must be positive");
  if (!(config.level_tolerance_m > 0.0)) reader.fail("level_tolerance_m", "must be positive");
  if (!(config.align_retry_period_s >= 0.0)) {
    reader.fail("align_retry_period_s", "must not be negative");
  }
}

BaseStation::BaseStation(BaseStationConfig config)
    : config_(std::move(config)), levels_(config_.level_tolerance_m) {}

void BaseStation::setRobotPose(const std::string& robot, const Pose3& T_map_robotmap) {
  Robot& entry = robots_[robot];
  entry.T_map_robotmap = T_map_robotmap;
  entry.start_known = true;
  entry.alignment.reset();
}

std::optional<Pose3> BaseStation::robotPose(const std::string& robot) const {
  const auto it = robots_.find(robot);
  if (it == robots_.end()) return std::nullopt;
  return it->second.T_map_robotmap;
}

void BaseStation::updateGrid(const std::string& robot, LevelId robot_level, OccupancyGrid grid) {
  Robot& entry = robots_[robot];
  entry.grids[robot_level] = std::move(grid);
  if (robot_level == 0) ++entry.start_grid_version;
}

bool BaseStation::addEstimate(const std::string& robot, double stamp_s,
                              const Pose3& T_robotmap_base) {
  // In stamp order: over a lossy link a resent pose arrives after newer ones.
  Trajectory& estimate = robots_[robot].estimate_in_robotmap;
  const auto at = std::upper_bound(estimate.begin(), estimate.end(), stamp_s,
                                   [](double t, const StampedPose& p) { return t < p.stamp_s; });
  if (at != estimate.begin() && std::prev(at)->stamp_s == stamp_s) return false;
  estimate.insert(at, {stamp_s, T_robotmap_base});
  return true;
}

void BaseStation::addGroundTruth(const std::string& robot, double stamp_s, const Pose3& T_map_base) {
  robots_[robot].ground_truth_in_map.push_back({stamp_s, T_map_base});
}

void BaseStation::addLocalization(const std::string& robot, double stamp_s,
                                  const Pose3& T_map_base) {
  robots_[robot].localization_in_map.push_back({stamp_s, T_map_base});
}

void BaseStation::addGlobalLocalization(const std::string& robot, double stamp_s) {
  robots_[robot].global_localizations_s.push_back(stamp_s);
}

void BaseStation::addTimings(const std::string& module, const std::vector<double>& samples_ms) {
  auto& all = timings_ms_[module];
  all.insert(all.end(), samples_ms.begin(), samples_ms.end());
}

void BaseStation::addBytesReceived(const std::string& robot, std::uint64_t bytes) {
  robots_[robot].bytes_received += bytes;
}

void BaseStation::setLinkFigures(const std::string& robot, const link::LinkFigures& figures) {
  robots_[robot].link = figures;
}

std::vector<std::string> BaseStation::robots() const {
  std::vector<std::string> names;
  for (const auto& entry : robots_) names.push_back(entry.first);
  return names;
}

std::optional<LevelId> BaseStation::globalLevel(const Robot& robot, const OccupancyGrid& grid) {
  if (!robot.T_map_robotmap) return std::nullopt;
  return levels_.levelAt(robot.T_map_robotmap->translation().z() + grid.levelHeight());
}

std::map<LevelId, MergedLevel> BaseStation::mergeLevels() { return mergePlaced("", false); }

std::map<LevelId, MergedLevel> BaseStation::mergePlaced(const std::string& excluded,
                                                        bool known_only) {
  std::map<LevelId, std::vector<PlacedGrid>> placed_per_level;
  for (auto& [name, robot] : robots_) {
    if (name == excluded || (known_only && !robot.start_known)) continue;
    for (const auto& [robot_level, grid] : robot.grids) {
      const auto level = globalLevel(robot, grid);
      if (!level) continue;
      placed_per_level[*level].push_back({&grid, toPose2(*robot.T_map_robotmap)});
    }
  }
  const bool complete = excluded.empty() && !known_only;
  std::map<LevelId, MergedLevel> merged;
  for (const auto& [level, placed] : placed_per_level) {
    MergedLevel out;
    out.height_m = levels_.heightOf(level);
    try {
      out.grid = mergeGrids(placed, config_.resolution_m, config_.log_odds, config_.max_merged_cells);
    } catch (const InputError& e) {
      warnings_.push_back("level " + std::to_string(level) + " not merged: " + e.what() +
                          (last_merged_.count(level) ? "; its previous merge is kept" : ""));
      if (const auto previous = last_merged_.find(level); previous != last_merged_.end()) {
        merged[level] = previous->second;
      }
      continue;
    }
    out.grid.setLevel(level);
    out.grid.setLevelHeight(out.height_m);
    merged[level] = std::move(out);
  }
  if (complete) last_merged_ = merged;
  return merged;
}

std::vector<std::string> BaseStation::takeWarnings() {
  std::vector<std::string> taken;
  taken.swap(warnings_);
  return taken;
}

void BaseStation::alignUnknownRobots(double now_s) {
  if (!config_.align_unknown_starts) return;
  // In name order, so that a robot aligned here already helps place the next one.
  for (auto& [name, robot] : robots_) {
    const bool wanted =
        !robot.T_map_robotmap || (robot.start_known && config_.verify_known_starts);
    if (!wanted || robot.grids.count(0) == 0) continue;
    if (!alignmentDue(robot.alignment, now_s, robot.start_grid_version,
                      config_.align_retry_period_s)) {
      continue;
    }
    alignRobot(name, robot, now_s);
  }
}

void BaseStation::alignRobot(const std::string& name, Robot& robot, double now_s) {
  // A known start is checked against the other known starts only: an aligned robot was placed
  // from them, so agreeing with it proves nothing.
  const std::map<LevelId, MergedLevel> reference = mergePlaced(name, robot.start_known);
  const bool any = std::any_of(reference.begin(), reference.end(), [](const auto& entry) {
    return entry.second.grid.width() > 0 && entry.second.grid.height() > 0;
  });
  if (!any) return;  // nothing to align against yet: not a try
  const OccupancyGrid& grid = robot.grids.at(0);
  RobotAlignment tried;
  tried.last_try_s = now_s;
  tried.grid_version = robot.start_grid_version;
  tried.known_start = robot.start_known;
  tried.best = alignToMergedLevels(reference, grid, config_.resolution_m, config_.alignment);
  if (tried.best.alignment.merged) {
    const Pose3 T_map_robotmap = robotMapInMap(tried.best, grid);
    if (robot.start_known) {
      tried.error = startPoseError(toPose2(T_map_robotmap), toPose2(*robot.T_map_robotmap), grid,
                                   config_.resolution_m);
    } else {
      robot.T_map_robotmap = T_map_robotmap;
    }
  }
  robot.alignment = std::move(tried);
}

std::vector<MergeStatus> BaseStation::mergeStatus() const {
  std::vector<MergeStatus> statuses;
  for (const auto& [name, robot] : robots_) {
    if (robot.alignment) statuses.push_back(toMergeStatus(name, *robot.alignment));
  }
  return statuses;
}

Trajectory BaseStation::estimateInMap(const Robot& robot) const {
  Trajectory in_map;
  if (!robot.T_map_robotmap) return in_map;
  in_map.reserve(robot.estimate_in_robotmap.size());
  for (const StampedPose& p : robot.estimate_in_robotmap) {
    in_map.push_back({p.stamp_s, *robot.T_map_robotmap * p.pose});
  }
  return in_map;
}

void BaseStation::exportRun(const std::string& output_dir, const RunInfo& info) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(fs::path(output_dir) / "trajectories", error);
  if (error) throw InputError(output_dir + ": cannot create the output folder: " + error.message());

  const std::map<LevelId, MergedLevel> merged_levels = mergeLevels();
  for (const auto& [level, merged] : merged_levels) {
    if (merged.grid.width() == 0 || merged.grid.height() == 0) continue;
    writeMap(merged.grid, (fs::path(output_dir) / ("map_level_" + std::to_string(level) + ".yaml")).string());
  }
  for (const auto& [name, robot] : robots_) {
    const fs::path folder = fs::path(output_dir) / "trajectories";
    if (robot.T_map_robotmap && !robot.estimate_in_robotmap.empty()) {
      writeTum(estimateInMap(robot), (folder / (name + "_estimate.tum")).string());
    }
    if (!robot.ground_truth_in_map.empty()) {
      writeTum(robot.ground_truth_in_map, (folder / (name + "_ground_truth.tum")).string());
    }
    if (!robot.localization_in_map.empty()) {
      writeTum(robot.localization_in_map, (folder / (name + "_localization.tum")).string());
    }
  }
  writeFigures((fs::path(output_dir) / "figures").string(), merged_levels);
  const std::string report_path = (fs::path(output_dir) / "report.json").string();
  // Written to a temporary name first: a reader that waits for report.json never sees half.
  const std::string partial_path = report_path + ".partial";
  {
    std::ofstream out(partial_path);
    out << reportJson(info);
    if (!out) throw InputError(partial_path + ": cannot write the report");
  }
  fs::rename(partial_path, report_path, error);
  if (error) throw InputError(report_path + ": cannot write the report: " + error.message());
}

void BaseStation::writeFigures(const std::string& folder,
                               const std::map<LevelId, MergedLevel>& merged) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw InputError(folder + ": cannot create the figures folder: " + error.message());
  // One hue per robot: the robot's own estimate dark, the base station's localization light.
  static const std::vector<std::pair<Rgb, Rgb>> kPalette = {
      {{200, 30, 30}, {255, 150, 40}}, {{30, 60, 200}, {40, 190, 230}},
      {{140, 40, 170}, {230, 120, 230}}, {{120, 80, 20}, {200, 160, 60}}};
  const Rgb ground_truth_color{20, 150, 40};
  std::map<std::string, Trajectory> estimates;
  for (const auto& [name, robot] : robots_) estimates[name] = estimateInMap(robot);

  std::vector<MapTrace> traces;
  std::vector<ErrorSeries> errors;
  std::size_t index = 0;
  for (const auto& [name, robot] : robots_) {
    const auto& [own, localized] = kPalette[index++ % kPalette.size()];
    traces.push_back({name + " ground truth", &robot.ground_truth_in_map, ground_truth_color, true});
    traces.push_back({name + " estimate", &estimates[name], own, false});
    traces.push_back({name + " localization", &robot.localization_in_map, localized, false});
    errors.push_back({name + " estimate",
                      positionErrorOverTime(estimates[name], robot.ground_truth_in_map,
                                            config_.ate_max_dt_s),
                      own});
    errors.push_back({name + " localization",
                      positionErrorOverTime(robot.localization_in_map, robot.ground_truth_in_map,
                                            config_.ate_max_dt_s),
                      localized});
  }
  // Poses within the level band are drawn on a level: half the spacing that tells levels apart.
  const double band_m = 0.5 * config_.level_tolerance_m;
  for (const auto& [level, merged_level] : merged) {
    if (merged_level.grid.width() == 0 || merged_level.grid.height() == 0) continue;
    writeMapFigure(merged_level.grid, traces, band_m,
                   (fs::path(folder) / ("map_level_" + std::to_string(level) + ".png")).string());
  }
  index = 0;
  for (const auto& [name, robot] : robots_) {
    const Rgb own = kPalette[index++ % kPalette.size()].first;
    if (!robot.T_map_robotmap) continue;
    for (const auto& [robot_level, grid] : robot.grids) {
      const auto level = globalLevel(robot, grid);
      if (!level || grid.width() == 0 || grid.height() == 0) continue;
      OccupancyGrid in_map = mergeGrids({{&grid, toPose2(*robot.T_map_robotmap)}},
                                        config_.resolution_m, config_.log_odds);
      in_map.setLevelHeight(levels_.heightOf(*level));
      writeMapFigure(in_map,
                     {{name + " ground truth", &robot.ground_truth_in_map, ground_truth_color, true},
                      {name + " estimate", &estimates[name], own, false}},
                     band_m,
                     (fs::path(folder) / (name + "_map_level_" + std::to_string(*level) + ".png"))
                         .string());
    }
  }
  writeErrorFigure(errors, (fs::path(folder) / "error_over_time.png").string());
}

std::string BaseStation::reportJson(const RunInfo& info) {
  JsonWriter json;
  json.beginObject();
  if (!info.world.empty()) json.string("world", info.world);
  if (info.seed) json.integer("seed", *info.seed);
  if (info.sim_time_s) json.number("sim_time_s", *info.sim_time_s);
  json.number("wall_time_s", info.wall_time_s);
  if (info.cpu_time_s >= 0.0) {
    // What the base station costs per robot it serves, per second of the run.
    json.beginObject("base_station_cpu");
    json.number("cpu_s", info.cpu_time_s);
    json.integer("robots", static_cast<long long>(robots_.size()));
    if (info.sim_time_s && *info.sim_time_s > 0.0 && !robots_.empty()) {
      json.number("per_robot_per_sim_s",
                  info.cpu_time_s / static_cast<double>(robots_.size()) / *info.sim_time_s);
    }
    json.endObject();
  }

  json.beginObject("robots");
  for (const auto& [name, robot] : robots_) {
    json.beginObject(name);
    const auto writeAte = [&](const AteResult& ate) {
      json.beginObject("ate_rmse_m");
      json.number("x", ate.x_m);
      json.number("y", ate.y_m);
      json.number("z", ate.z_m);
      json.number("xyz", ate.xyz_m);
      json.endObject();
      json.integer("samples", static_cast<long long>(ate.samples));
    };
    const double max_dt_s = config_.ate_max_dt_s;
    if (const auto ate = computeAte(estimateInMap(robot), robot.ground_truth_in_map, max_dt_s)) {
      writeAte(*ate);
    }
    if (const auto ate = computeAte(robot.localization_in_map, robot.ground_truth_in_map, max_dt_s)) {
      json.beginObject("localization");
      writeAte(*ate);
      json.endObject();
    }
    std::set<long long> visited;
    for (const auto& [robot_level, grid] : robot.grids) {
      if (const auto level = globalLevel(robot, grid)) visited.insert(*level);
    }
    if (robot.T_map_robotmap) {
      json.integerList("levels_visited", std::vector<long long>(visited.begin(), visited.end()));
    }
    json.endObject();
  }
  json.endObject();

  json.beginObject("bytes_sent");
  for (const auto& [name, robot] : robots_) {
    // Over the link or not: every byte that came from the robot.
    const std::uint64_t linked = robot.link ? robot.link->bytes_received : 0;
    json.integer(name, static_cast<long long>(robot.bytes_received + linked));
  }
  json.endObject();

  // Robots whose grids and poses came over the store-and-forward link.
  const bool any_link = std::any_of(robots_.begin(), robots_.end(),
                                    [](const auto& entry) { return entry.second.link.has_value(); });
  if (any_link) {
    json.beginObject("link");
    for (const auto& [name, robot] : robots_) {
      if (!robot.link) continue;
      const link::LinkFigures& link = *robot.link;
      const double duration_s = link.durationS();
      json.beginObject(name);
      json.integer("bytes_sent", static_cast<long long>(link.robot_bytes_sent));
      json.integer("bytes_received", static_cast<long long>(link.bytes_received));
      json.integer("packets_resent", static_cast<long long>(link.packets_resent));
      json.integer("duplicates_discarded", static_cast<long long>(link.duplicates));
      json.integer("queued_at_end", static_cast<long long>(link.queued_at_end));
      json.integer("raw_scan_bytes", static_cast<long long>(link.raw_sensor_bytes));
      if (duration_s > 0.0) {
        json.number("bytes_sent_per_s", static_cast<double>(link.robot_bytes_sent) / duration_s);
        json.number("raw_scan_bytes_per_s", static_cast<double>(link.raw_sensor_bytes) / duration_s);
      }
      if (link.raw_sensor_bytes > 0) {
        json.number("sent_over_raw", static_cast<double>(link.robot_bytes_sent) /
                                         static_cast<double>(link.raw_sensor_bytes));
      }
      json.endObject();
    }
    json.endObject();
  }

  json.beginObject("timings_ms");
  for (const auto& [module, samples] : timings_ms_) {
    if (const auto stats = summarize(samples)) {
      json.beginObject(module);
      json.number("median", stats->median);
      json.number("p99", stats->p99);
      json.integer("count", static_cast<long long>(stats->count));
      json.endObject();
    }
  }
  json.endObject();

  json.beginObject("levels");
  for (std::size_t level = 0; level < levels_.size(); ++level) {
    json.beginObject(std::to_string(level));
    json.number("height_m", levels_.heightOf(static_cast<LevelId>(level)));
    json.endObject();
  }
  json.endObject();
  writeMergeReport(json, mergeStatus());

  std::map<std::string, RobotRunTrajectories> runs;
  for (const auto& [name, robot] : robots_) {
    RobotRunTrajectories& run = runs[name];
    run.estimate = estimateInMap(robot);
    run.ground_truth = robot.ground_truth_in_map;
    run.localization = robot.localization_in_map;
    run.global_localizations_s = robot.global_localizations_s;
    run.leader = std::find(info.leaders.begin(), info.leaders.end(), name) != info.leaders.end();
  }
  writeLocalizationEvents(json, runs, FoundTolerance{}, config_.ate_max_dt_s);
  writePaperTables(json, runs, config_.ate_max_dt_s);
  json.endObject();
  return json.text();
}

}  // namespace mlm::base_station
