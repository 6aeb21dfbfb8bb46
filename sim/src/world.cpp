#include "multilevel_mapping/sim/world.hpp"

#include "multilevel_mapping/common/config.hpp"
#include "world_checks.hpp"

#include <cmath>
#include <map>

namespace mlm::sim {
namespace {

using detail::formatNumber;

template <class T>
T required(ConfigReader& reader, const std::string& key) {
  T value{};
  reader.require(key, value);
  return value;
}

Vector2 requiredXy(ConfigReader& reader, const std::string& key) {
  if (!reader.has(key)) reader.fail(key, "required key is missing");
  std::array<double, 2> xy{};
  reader.getArray(key, xy);
  return Vector2(xy[0], xy[1]);
}

std::vector<Vector2> requiredPoints(ConfigReader& reader, const std::string& key) {
  if (!reader.has(key)) reader.fail(key, "required key is missing");
  std::vector<Vector2> points;
  for (const auto& point : reader.getPoints(key, 2)) points.emplace_back(point[0], point[1]);
  return points;
}

void requirePositive(const ConfigReader& reader, const std::string& key, double value) {
  if (!(value > 0.0)) reader.fail(key, "must be positive, got " + formatNumber(value));
}

void requireLevel(const ConfigReader& reader, const std::string& key, LevelId id,
                  const World& world) {
  if (world.findLevel(id) == nullptr) {
    reader.fail(key, "level " + std::to_string(id) + " does not exist");
  }
}

// The entries of an optional (or, when `needed`, required) list section.
std::vector<ConfigReader> entries(ConfigReader& root, const std::string& key, bool needed) {
  std::vector<ConfigReader> list;
  if (!root.has(key)) {
    if (needed) root.fail(key, "required section is missing");
    std::string empty;
    root.get(key, empty);  // marks a key with a null value (an empty section) as known
    return list;
  }
  ConfigReader section = root.child(key);
  if (!section.isSequence()) root.fail(key, "expected a list of entries");
  if (needed && section.size() == 0) root.fail(key, "needs at least one entry");
  for (std::size_t i = 0; i < section.size(); ++i) list.push_back(section.element(i));
  return list;
}

LevelSpec readLevel(ConfigReader& reader, const World& world) {
  LevelSpec level;
  level.id = required<LevelId>(reader, "id");
  level.height_m = required<double>(reader, "height_m");
  level.outline = requiredPoints(reader, "outline");
  reader.get("thickness_m", level.thickness_m);
  reader.rejectUnknownKeys();
  for (std::size_t i = 0; i < world.levels.size(); ++i) {
    if (world.levels[i].id == level.id) {
      reader.fail("id", "duplicate level id " + std::to_string(level.id) + " (also levels[" +
                            std::to_string(i) + "])");
    }
  }
  // A closed outline (last point = first) is accepted and opened.
  if (level.outline.size() > 3 && level.outline.front() == level.outline.back()) {
    level.outline.pop_back();
  }
  detail::checkOutline(reader, "outline", level.outline);
  requirePositive(reader, "thickness_m", level.thickness_m);
  return level;
}

RampSpec readRamp(ConfigReader& reader, const World& world) {
  RampSpec ramp;
  ramp.name = required<std::string>(reader, "name");
  ramp.from_level = required<LevelId>(reader, "from_level");
  ramp.to_level = required<LevelId>(reader, "to_level");
  ramp.start = requiredXy(reader, "start");
  ramp.end = requiredXy(reader, "end");
  ramp.width_m = required<double>(reader, "width_m");
  reader.rejectUnknownKeys();
  requireLevel(reader, "from_level", ramp.from_level, world);
  requireLevel(reader, "to_level", ramp.to_level, world);
  if (ramp.from_level == ramp.to_level) {
    reader.fail("to_level", "equals from_level (" + std::to_string(ramp.from_level) + ")");
  }
  requirePositive(reader, "width_m", ramp.width_m);
  detail::checkRampGeometry(reader, ramp, world);
  return ramp;
}

WallSpec readWall(ConfigReader& reader, const World& world) {
  WallSpec wall;
  wall.level = required<LevelId>(reader, "level");
  reader.get("height_m", wall.height_m);
  reader.get("thickness_m", wall.thickness_m);
  wall.points = requiredPoints(reader, "points");
  reader.rejectUnknownKeys();
  requireLevel(reader, "level", wall.level, world);
  requirePositive(reader, "height_m", wall.height_m);
  requirePositive(reader, "thickness_m", wall.thickness_m);
  if (wall.points.size() < 2) {
    reader.fail("points", "needs at least 2 points, got " + std::to_string(wall.points.size()));
  }
  for (std::size_t k = 1; k < wall.points.size(); ++k) {
    if (wall.points[k] == wall.points[k - 1]) {
      reader.fail("points", "point " + std::to_string(k) + " repeats point " +
                                std::to_string(k - 1));
    }
  }
  return wall;
}

BoxSpec readBox(ConfigReader& reader, const World& world) {
  BoxSpec box;
  box.level = required<LevelId>(reader, "level");
  box.center = requiredXy(reader, "center");
  if (!reader.has("size")) reader.fail("size", "required key is missing");
  std::array<double, 3> size{};
  reader.getArray("size", size);
  box.size = Vector3(size[0], size[1], size[2]);
  reader.get("yaw_rad", box.yaw_rad);
  reader.rejectUnknownKeys();
  requireLevel(reader, "level", box.level, world);
  if (!(box.size.minCoeff() > 0.0)) reader.fail("size", "every size must be positive");
  return box;
}

OdometryNoise readOdometryNoise(ConfigReader reader) {
  OdometryNoise noise;
  const std::map<std::string, double*> alphas = {{"alpha1", &noise.alpha1},
                                                 {"alpha2", &noise.alpha2},
                                                 {"alpha3", &noise.alpha3},
                                                 {"alpha4", &noise.alpha4}};
  for (const auto& [key, value] : alphas) {
    reader.get(key, *value);
    if (!(*value >= 0.0)) reader.fail(key, "must not be negative, got " + formatNumber(*value));
  }
  reader.rejectUnknownKeys();
  return noise;
}

RobotSpec readRobot(ConfigReader& reader, const World& world) {
  RobotSpec robot;
  robot.name = required<std::string>(reader, "name");
  const std::string kind = required<std::string>(reader, "kind");
  reader.get("start_level", robot.start_level);
  if (!reader.has("start")) reader.fail("start", "required key is missing");
  std::array<double, 3> start{};
  reader.getArray("start", start);
  robot.start_xy = Vector2(start[0], start[1]);
  robot.start_yaw_rad = start[2];
  reader.get("speed_mps", robot.speed_mps);
  reader.get("turn_rate_radps", robot.turn_rate_radps);
  robot.route = requiredPoints(reader, "route");
  if (reader.has("odometry_noise")) {
    robot.odometry_noise = readOdometryNoise(reader.child("odometry_noise"));
  }
  reader.rejectUnknownKeys();
  for (std::size_t i = 0; i < world.robots.size(); ++i) {
    if (world.robots[i].name == robot.name) {
      reader.fail("name", "duplicate robot name \"" + robot.name + "\" (also robots[" +
                              std::to_string(i) + "])");
    }
  }
  if (kind == "follower") {
    robot.kind = RobotKind::kFollower;
  } else if (kind == "leader") {
    robot.kind = RobotKind::kLeader;
  } else {
    reader.fail("kind", "unknown kind \"" + kind + "\" (expected follower or leader)");
  }
  requireLevel(reader, "start_level", robot.start_level, world);
  requirePositive(reader, "speed_mps", robot.speed_mps);
  requirePositive(reader, "turn_rate_radps", robot.turn_rate_radps);
  if (robot.route.empty()) reader.fail("route", "needs at least one waypoint");
  detail::checkRobotPlacement(reader, robot, world);
  return robot;
}

World readWorld(ConfigReader root, const std::string& source) {
  World world;
  world.source = source;
  world.name = required<std::string>(root, "name");
  const auto levels = entries(root, "levels", true);
  const auto ramps = entries(root, "ramps", false);
  const auto walls = entries(root, "walls", false);
  const auto boxes = entries(root, "boxes", false);
  const auto robots = entries(root, "robots", true);
  root.rejectUnknownKeys();
  // Levels first: every other entry refers to them; robots last: they check walls and boxes.
  for (ConfigReader entry : levels) world.levels.push_back(readLevel(entry, world));
  for (ConfigReader entry : ramps) world.ramps.push_back(readRamp(entry, world));
  for (ConfigReader entry : walls) world.walls.push_back(readWall(entry, world));
  for (ConfigReader entry : boxes) world.boxes.push_back(readBox(entry, world));
  for (ConfigReader entry : robots) world.robots.push_back(readRobot(entry, world));
  return world;
}

}  // namespace

double RampSpec::slopeRad(double from_height_m, double to_height_m) const {
  return std::atan2(std::abs(to_height_m - from_height_m), (end - start).norm());
}

const char* robotKindName(RobotKind kind) {
  return kind == RobotKind::kLeader ? "leader" : "follower";
}

const LevelSpec* World::findLevel(LevelId id) const {
  for (const LevelSpec& level : levels) {
    if (level.id == id) return &level;
  }
  return nullptr;
}

World loadWorld(const std::string& path) {
  return readWorld(ConfigReader::fromFile(path), path);
}

World parseWorld(const std::string& yaml, const std::string& source) {
  return readWorld(ConfigReader::fromString(yaml, source), source);
}

}  // namespace mlm::sim
