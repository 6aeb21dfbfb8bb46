#include "multilevel_mapping/base_station/robot_alignment.hpp"

#include <cmath>
#include <sstream>

namespace mlm::base_station {

namespace {

LevelAlignment notTried(const std::string& reason) {
  LevelAlignment result;
  result.alignment.reason = reason;
  return result;
}

// Accepted beats rejected; then the higher acceptance index.
bool better(const MapAlignment& candidate, const MapAlignment& best) {
  if (candidate.merged != best.merged) return candidate.merged;
  return candidate.acceptance_index > best.acceptance_index;
}

}  // namespace

LevelAlignment alignToMergedLevels(const std::map<LevelId, MergedLevel>& merged,
                                   const OccupancyGrid& robot_grid, double merged_resolution_m,
                                   const MapAlignmentConfig& config) {
  if (robot_grid.width() == 0 || robot_grid.height() == 0) {
    return notTried("the robot's start-level grid is empty");
  }
  if (std::abs(robot_grid.resolution() - merged_resolution_m) > 1e-9 * merged_resolution_m) {
    std::ostringstream reason;
    reason << "the robot's grid resolution " << robot_grid.resolution()
           << " m differs from the merged map's " << merged_resolution_m << " m";
    return notTried(reason.str());
  }
  std::optional<LevelAlignment> best;
  for (const auto& [level, merged_level] : merged) {
    if (merged_level.grid.width() == 0 || merged_level.grid.height() == 0) continue;
    LevelAlignment candidate{level, merged_level.height_m,
                             alignMaps(merged_level.grid, robot_grid, config)};
    if (!best || better(candidate.alignment, best->alignment)) best = std::move(candidate);
  }
  if (!best) return notTried("no merged map to align against yet");
  return *best;
}

Pose3 robotMapInMap(const LevelAlignment& aligned, const OccupancyGrid& robot_grid) {
  const Pose2& T = aligned.alignment.T_a_b;
  return makePose3(Vector3(T.translation().x(), T.translation().y(),
                           aligned.height_m - robot_grid.levelHeight()),
                   0.0, 0.0, yawOf(T));
}

StartPoseError startPoseError(const Pose2& T_map_robotmap_aligned,
                              const Pose2& T_map_robotmap_known, const OccupancyGrid& robot_grid,
                              double resolution_m) {
  const Vector2 centre = robot_grid.origin() *
                         Vector2(0.5 * robot_grid.width() * robot_grid.resolution(),
                                 0.5 * robot_grid.height() * robot_grid.resolution());
  StartPoseError error;
  error.rotation_deg =
      std::abs(yawOf(T_map_robotmap_known.inverse() * T_map_robotmap_aligned)) * 180.0 / M_PI;
  error.translation_cells =
      (T_map_robotmap_aligned * centre - T_map_robotmap_known * centre).norm() / resolution_m;
  return error;
}

bool alignmentDue(const std::optional<RobotAlignment>& previous, double now_s,
                  std::uint64_t grid_version, double retry_period_s) {
  if (!previous) return true;
  if (previous->best.alignment.merged) return false;
  return grid_version != previous->grid_version && now_s - previous->last_try_s >= retry_period_s;
}

MergeStatus toMergeStatus(const std::string& robot, const RobotAlignment& alignment) {
  const MapAlignment& result = alignment.best.alignment;
  MergeStatus status;
  status.robot = robot;
  status.merged = result.merged;
  status.known_start = alignment.known_start;
  status.acceptance_index = result.acceptance_index;
  status.hypotheses = result.hypotheses;
  status.reason = result.reason;
  if (alignment.error) {
    status.rotation_error_deg = alignment.error->rotation_deg;
    status.translation_error_cells = alignment.error->translation_cells;
  }
  status.level = alignment.best.level;
  return status;
}

void writeMergeReport(JsonWriter& json, const std::vector<MergeStatus>& statuses) {
  if (statuses.empty()) return;
  long long merged = 0;
  for (const MergeStatus& status : statuses) merged += status.merged ? 1 : 0;
  json.beginObject("merge");
  json.integer("pairs", static_cast<long long>(statuses.size()));
  json.integer("merged", merged);
  json.beginObject("robots");
  for (const MergeStatus& status : statuses) {
    json.beginObject(status.robot);
    json.number("acceptance_index", status.acceptance_index);
    json.integer("hypotheses", status.hypotheses);
    json.boolean("known_start", status.known_start);
    json.boolean("merged", status.merged);
    if (status.rotation_error_deg) json.number("rotation_error_deg", *status.rotation_error_deg);
    if (status.translation_error_cells) {
      json.number("translation_error_cells", *status.translation_error_cells);
    }
    if (!status.merged) json.string("reason", status.reason);
    json.endObject();
  }
  json.endObject();
  json.endObject();
}

}  // namespace mlm::base_station
