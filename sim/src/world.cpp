#include "multilevel_mapping/sim/world.hpp"

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/robot_motion.hpp"
#include "world_checks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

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

// Reads a `materials` entry into world.materials; one named "default" replaces materials[0].
void addMaterial(ConfigReader& reader, std::set<std::string>& declared, World& world) {
  Material material;
  material.name = required<std::string>(reader, "name");
  std::array<double, 3> color = {material.color.x(), material.color.y(), material.color.z()};
  reader.getArray("color", color);
  material.color = Vector3(color[0], color[1], color[2]);
  std::string texture = "plain";
  reader.get("texture", texture);
  reader.get("texture_scale_m", material.texture_scale_m);
  reader.get("reflectivity", material.reflectivity);
  reader.rejectUnknownKeys();
  if (!declared.insert(material.name).second) {
    reader.fail("name", "duplicate material name \"" + material.name + "\"");
  }
  if (!(material.color.minCoeff() >= 0.0 && material.color.maxCoeff() <= 1.0)) {
    reader.fail("color", "each of r, g, b must be in [0, 1], got [" + formatNumber(color[0]) +
                             ", " + formatNumber(color[1]) + ", " + formatNumber(color[2]) + "]");
  }
  const std::map<std::string, Texture> textures = {{"plain", Texture::kPlain},
                                                   {"checker", Texture::kChecker},
                                                   {"stripes", Texture::kStripes},
                                                   {"noise", Texture::kNoise}};
  const auto found = textures.find(texture);
  if (found == textures.end()) {
    reader.fail("texture", "unknown texture \"" + texture +
                               "\" (expected plain, checker, stripes or noise)");
  }
  material.texture = found->second;
  requirePositive(reader, "texture_scale_m", material.texture_scale_m);
  if (!(material.reflectivity >= 0.0 && material.reflectivity <= 1.0)) {
    reader.fail("reflectivity", "must be in [0, 1], got " + formatNumber(material.reflectivity));
  }
  if (material.name == world.materials[0].name) {
    world.materials[0] = material;
    return;
  }
  if (world.materials.size() > std::numeric_limits<std::uint16_t>::max()) {
    reader.fail("name", "too many materials");
  }
  world.materials.push_back(material);
}

// The index of the material named by the optional `material` key; the default (0) without it.
std::uint16_t materialIndex(ConfigReader& reader, const World& world) {
  std::string name = world.materials[0].name;
  reader.get("material", name);
  std::string declared;
  for (std::size_t i = 0; i < world.materials.size(); ++i) {
    if (world.materials[i].name == name) return static_cast<std::uint16_t>(i);
    declared += (i == 0 ? "" : ", ") + world.materials[i].name;
  }
  reader.fail("material", "unknown material \"" + name + "\" (declared: " + declared + ")");
}

LevelSpec readLevel(ConfigReader& reader, const World& world) {
  LevelSpec level;
  level.id = required<LevelId>(reader, "id");
  level.height_m = required<double>(reader, "height_m");
  level.outline = requiredPoints(reader, "outline");
  reader.get("thickness_m", level.thickness_m);
  level.material = materialIndex(reader, world);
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
  ramp.material = materialIndex(reader, world);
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
  wall.material = materialIndex(reader, world);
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
  box.material = materialIndex(reader, world);
  reader.rejectUnknownKeys();
  requireLevel(reader, "level", box.level, world);
  if (!(box.size.minCoeff() > 0.0)) reader.fail("size", "every size must be positive");
  return box;
}

PillarSpec readPillar(ConfigReader& reader, const World& world) {
  constexpr int kMaxSides = 256;
  PillarSpec pillar;
  pillar.level = required<LevelId>(reader, "level");
  pillar.center = requiredXy(reader, "center");
  pillar.radius_m = required<double>(reader, "radius_m");
  reader.get("height_m", pillar.height_m);
  reader.get("sides", pillar.sides);
  pillar.material = materialIndex(reader, world);
  reader.rejectUnknownKeys();
  requireLevel(reader, "level", pillar.level, world);
  requirePositive(reader, "radius_m", pillar.radius_m);
  requirePositive(reader, "height_m", pillar.height_m);
  if (pillar.sides < 3 || pillar.sides > kMaxSides) {
    reader.fail("sides", "must be in [3, " + std::to_string(kMaxSides) + "], got " +
                             std::to_string(pillar.sides));
  }
  return pillar;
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

RobotKind readKind(ConfigReader& reader) {
  const std::string kind = required<std::string>(reader, "kind");
  if (kind == "follower") return RobotKind::kFollower;
  if (kind == "leader") return RobotKind::kLeader;
  reader.fail("kind", "unknown kind \"" + kind + "\" (expected follower or leader)");
}

SensorSet readSensors(ConfigReader& reader, RobotKind kind) {
  std::vector<std::string> names;
  reader.get("sensors", names);
  if (!reader.has("sensors")) return defaultSensors(kind);
  SensorSet sensors;
  const std::map<std::string, bool SensorSet::*> fields = {{"lidar2d", &SensorSet::lidar2d},
                                                           {"lidar3d", &SensorSet::lidar3d},
                                                           {"camera", &SensorSet::camera},
                                                           {"imu", &SensorSet::imu},
                                                           {"odometry", &SensorSet::odometry}};
  for (const std::string& name : names) {
    const auto found = fields.find(name);
    if (found == fields.end()) {
      reader.fail("sensors", "unknown sensor \"" + name +
                                 "\" (expected lidar2d, lidar3d, camera, imu or odometry)");
    }
    if (sensors.*(found->second)) reader.fail("sensors", "lists \"" + name + "\" twice");
    sensors.*(found->second) = true;
  }
  return sensors;
}

// `route` is a list of waypoints or the string "cmd_vel".
void readRoute(ConfigReader& reader, RobotSpec& robot) {
  if (!reader.has("route")) reader.fail("route", "required key is missing");
  if (!reader.isScalar("route")) {
    robot.route = requiredPoints(reader, "route");
    return;
  }
  std::string mode;
  reader.get("route", mode);
  if (mode != "cmd_vel") {
    reader.fail("route", "expected a list of waypoints or cmd_vel, got \"" + mode + "\"");
  }
  robot.command_driven = true;
}

// Keys of the other way of driving are errors, so a forgotten `route: cmd_vel` is noticed.
void checkDrivingKeys(const ConfigReader& reader, const RobotSpec& robot) {
  const std::vector<std::string> route_keys = {"speed_mps", "turn_rate_radps"};
  const std::vector<std::string> command_keys = {"max_speed_mps", "max_turn_rate_radps"};
  for (const std::string& key : robot.command_driven ? route_keys : command_keys) {
    if (reader.has(key)) {
      reader.fail(key, robot.command_driven ? "only for a waypoint route, not route: cmd_vel"
                                            : "only with route: cmd_vel");
    }
  }
  if (robot.command_driven) {
    requirePositive(reader, "max_speed_mps", robot.max_speed_mps);
    requirePositive(reader, "max_turn_rate_radps", robot.max_turn_rate_radps);
  } else {
    requirePositive(reader, "speed_mps", robot.speed_mps);
    requirePositive(reader, "turn_rate_radps", robot.turn_rate_radps);
    if (robot.route.empty()) reader.fail("route", "needs at least one waypoint");
  }
}

// `kidnap: {at_s, to_waypoint}`, after the route and the driving keys are checked.
Kidnap readKidnap(ConfigReader& section, const RobotSpec& robot) {
  Kidnap kidnap;
  kidnap.at_s = required<double>(section, "at_s");
  const int to_waypoint = required<int>(section, "to_waypoint");
  section.rejectUnknownKeys();
  if (to_waypoint < 0) {
    section.fail("to_waypoint", "must be a waypoint index in [0, " +
                                    std::to_string(robot.route.size() - 1) + "], got " +
                                    std::to_string(to_waypoint));
  }
  kidnap.to_waypoint = static_cast<std::size_t>(to_waypoint);
  return kidnap;
}

RobotSpec readRobot(ConfigReader& reader, const World& world) {
  RobotSpec robot;
  robot.name = required<std::string>(reader, "name");
  robot.kind = readKind(reader);
  robot.sensors = readSensors(reader, robot.kind);
  reader.get("start_level", robot.start_level);
  if (!reader.has("start")) reader.fail("start", "required key is missing");
  std::array<double, 3> start{};
  reader.getArray("start", start);
  robot.start_xy = Vector2(start[0], start[1]);
  robot.start_yaw_rad = start[2];
  reader.get("speed_mps", robot.speed_mps);
  reader.get("turn_rate_radps", robot.turn_rate_radps);
  readRoute(reader, robot);
  reader.get("max_speed_mps", robot.max_speed_mps);
  reader.get("max_turn_rate_radps", robot.max_turn_rate_radps);
  if (reader.has("odometry_noise")) {
    robot.odometry_noise = readOdometryNoise(reader.child("odometry_noise"));
  }
  std::optional<ConfigReader> kidnap;
  if (reader.has("kidnap")) {
    kidnap = reader.child("kidnap");
  } else {
    std::string none;
    reader.get("kidnap", none);  // marks `kidnap:` with a null value (no kidnap) as known
  }
  reader.rejectUnknownKeys();
  for (std::size_t i = 0; i < world.robots.size(); ++i) {
    if (world.robots[i].name == robot.name) {
      reader.fail("name", "duplicate robot name \"" + robot.name + "\" (also robots[" +
                              std::to_string(i) + "])");
    }
  }
  requireLevel(reader, "start_level", robot.start_level, world);
  checkDrivingKeys(reader, robot);
  detail::checkRobotPlacement(reader, robot, world);
  if (kidnap) {
    if (robot.command_driven) {
      reader.fail("kidnap", "only for a waypoint route, not route: cmd_vel");
    }
    if (!kidnap->isMap()) reader.fail("kidnap", "expected a mapping {at_s, to_waypoint}");
    robot.kidnap = readKidnap(*kidnap, robot);
    if (const auto problem = kidnapProblem(robot)) kidnap->fail(problem->key, problem->problem);
  }
  return robot;
}

LinkSpec readLink(ConfigReader& reader, const World& world) {
  LinkSpec link;
  std::array<double, 3> base{};
  if (!reader.has("base_station")) reader.fail("base_station", "required key is missing");
  reader.getArray("base_station", base);
  link.base_station_m = Vector3(base[0], base[1], base[2]);
  reader.get("antenna_height_m", link.antenna_height_m);
  reader.get("tx_power_dbm", link.tx_power_dbm);
  reader.get("sensitivity_dbm", link.sensitivity_dbm);
  reader.get("path_loss_1m_db", link.path_loss_1m_db);
  reader.get("path_loss_exponent", link.path_loss_exponent);
  reader.get("wall_loss_db", link.wall_loss_db);
  reader.get("floor_loss_db", link.floor_loss_db);
  reader.get("drop_probability", link.drop_probability);
  reader.get("fade_margin_db", link.fade_margin_db);
  reader.get("latency_s", link.latency_s);
  reader.get("latency_jitter_s", link.latency_jitter_s);
  const auto outages = entries(reader, "outages", false);
  reader.rejectUnknownKeys();
  const auto finite = [&](const char* key, double value) {
    if (!std::isfinite(value)) reader.fail(key, "must be a finite number");
  };
  for (int i = 0; i < 3; ++i) finite("base_station", base[static_cast<std::size_t>(i)]);
  for (const auto& [key, value] :
       {std::pair<const char*, double>{"antenna_height_m", link.antenna_height_m},
        {"tx_power_dbm", link.tx_power_dbm}, {"sensitivity_dbm", link.sensitivity_dbm},
        {"path_loss_1m_db", link.path_loss_1m_db}}) {
    finite(key, value);
  }
  for (const auto& [key, value] :
       {std::pair<const char*, double>{"path_loss_exponent", link.path_loss_exponent},
        {"wall_loss_db", link.wall_loss_db}, {"floor_loss_db", link.floor_loss_db},
        {"fade_margin_db", link.fade_margin_db}, {"latency_s", link.latency_s},
        {"latency_jitter_s", link.latency_jitter_s}}) {
    if (!(value >= 0.0) || !std::isfinite(value)) reader.fail(key, "must be a finite number >= 0");
  }
  if (!(link.drop_probability >= 0.0 && link.drop_probability < 1.0)) {
    reader.fail("drop_probability", "must be in [0, 1)");
  }
  for (ConfigReader entry : outages) {
    LinkOutage outage;
    outage.robot = required<std::string>(entry, "robot");
    outage.from_s = required<double>(entry, "from_s");
    outage.to_s = required<double>(entry, "to_s");
    entry.rejectUnknownKeys();
    const bool known = std::any_of(world.robots.begin(), world.robots.end(),
                                   [&](const RobotSpec& r) { return r.name == outage.robot; });
    if (!known) entry.fail("robot", "no robot is named \"" + outage.robot + "\"");
    if (!std::isfinite(outage.from_s) || !(outage.from_s >= 0.0)) {
      entry.fail("from_s", "must be a finite time >= 0");
    }
    if (!std::isfinite(outage.to_s) || !(outage.to_s > outage.from_s)) {
      entry.fail("to_s", "must be a finite time after from_s");
    }
    link.outages.push_back(outage);
  }
  return link;
}

World readWorld(ConfigReader root, const std::string& source) {
  World world;
  world.source = source;
  world.name = required<std::string>(root, "name");
  const auto materials = entries(root, "materials", false);
  const auto levels = entries(root, "levels", true);
  const auto ramps = entries(root, "ramps", false);
  const auto walls = entries(root, "walls", false);
  const auto boxes = entries(root, "boxes", false);
  const auto pillars = entries(root, "pillars", false);
  const auto robots = entries(root, "robots", true);
  root.get("max_sim_time_s", world.max_sim_time_s);
  std::optional<ConfigReader> link;
  if (root.has("link")) {
    link = root.child("link");
    if (!link->isMap()) root.fail("link", "expected a mapping of link parameters");
  }
  root.rejectUnknownKeys();
  if (!(world.max_sim_time_s >= 0.0)) root.fail("max_sim_time_s", "must not be negative");
  // Materials, then levels: the other entries refer to them; robots last: they check walls,
  // boxes and pillars.
  std::set<std::string> material_names;
  for (ConfigReader entry : materials) addMaterial(entry, material_names, world);
  for (ConfigReader entry : levels) world.levels.push_back(readLevel(entry, world));
  for (ConfigReader entry : ramps) world.ramps.push_back(readRamp(entry, world));
  for (ConfigReader entry : walls) world.walls.push_back(readWall(entry, world));
  for (ConfigReader entry : boxes) world.boxes.push_back(readBox(entry, world));
  for (ConfigReader entry : pillars) world.pillars.push_back(readPillar(entry, world));
  for (ConfigReader entry : robots) world.robots.push_back(readRobot(entry, world));
  if (link) world.link = readLink(*link, world);
  return world;
}

}  // namespace

double RampSpec::slopeRad(double from_height_m, double to_height_m) const {
  return std::atan2(std::abs(to_height_m - from_height_m), (end - start).norm());
}

const char* robotKindName(RobotKind kind) {
  return kind == RobotKind::kLeader ? "leader" : "follower";
}

SensorSet defaultSensors(RobotKind kind) {
  SensorSet sensors;
  sensors.lidar2d = kind == RobotKind::kFollower;
  sensors.lidar3d = kind == RobotKind::kLeader;
  sensors.camera = kind == RobotKind::kLeader;
  sensors.imu = true;
  sensors.odometry = true;
  return sensors;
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
