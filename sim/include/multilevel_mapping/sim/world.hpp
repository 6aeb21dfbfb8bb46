// The simulated building: floor slabs (levels), ramps between them, walls, boxes, pillars, the
// materials they are made of and the robots with their sensors and routes, read from a world
// YAML file (format: sim/worlds/README.md). ROS-free.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mlm::sim {

/// A floor slab. Its floor surface lies at `height_m`; the slab fills
/// [height_m - thickness_m, height_m] over the outline.
struct LevelSpec {
  LevelId id = 0;                ///< unique level id
  double height_m = 0.0;         ///< floor surface height [m]
  std::vector<Vector2> outline;  ///< simple polygon, CCW or CW, not closed (first != last) [m]
  double thickness_m = 0.2;      ///< slab thickness [m], > 0
  std::uint16_t material = 0;    ///< index into World::materials
};

/// A straight ramp from the foot edge (at `from_level`'s height) to the top edge (at
/// `to_level`'s height); the ramp is a solid wedge standing on the lower of the two heights.
struct RampSpec {
  std::string name;      ///< for messages
  LevelId from_level = 0;  ///< level of the foot edge
  LevelId to_level = 0;    ///< level of the top edge
  Vector2 start{0, 0};     ///< centre of the foot edge [m]
  Vector2 end{0, 0};       ///< centre of the top edge [m]
  double width_m = 0.0;    ///< width across the ramp [m], > 0
  std::uint16_t material = 0;  ///< index into World::materials

  /// Slope [rad] = atan(|height difference| / |end - start|), given the two heights.
  double slopeRad(double from_height_m, double to_height_m) const;
};

/// A polyline of wall boxes standing on a level's floor, centred on the polyline.
struct WallSpec {
  LevelId level = 0;            ///< level whose floor the wall stands on
  double height_m = 2.5;        ///< above that floor [m], > 0
  double thickness_m = 0.1;     ///< across the polyline [m], > 0
  std::vector<Vector2> points;  ///< >= 2 points; closed when the last equals the first [m]
  std::uint16_t material = 0;   ///< index into World::materials
};

/// A box obstacle standing on a level's floor.
struct BoxSpec {
  LevelId level = 0;         ///< level whose floor the box stands on
  Vector2 center{0, 0};      ///< centre of the footprint [m]
  Vector3 size{0, 0, 0};     ///< extent along its own x, y and z [m], each > 0
  double yaw_rad = 0.0;      ///< turn of its x axis from the world x axis [rad]
  std::uint16_t material = 0;  ///< index into World::materials
};

/// A pillar standing on a level's floor: a regular prism whose corners lie on the circle of
/// `radius_m` (so it fits inside that circle), one corner on the +x side of the centre.
struct PillarSpec {
  LevelId level = 0;           ///< level whose floor the pillar stands on
  Vector2 center{0, 0};        ///< axis position [m]
  double radius_m = 0.0;       ///< corner radius [m], > 0
  double height_m = 2.5;       ///< above that floor [m], > 0
  int sides = 12;              ///< corners of the cross-section, >= 3
  std::uint16_t material = 0;  ///< index into World::materials
};

/// Wheel odometry noise of Thrun's sample_motion_model_odometry (variances are
/// alpha * [rad^2 or m^2] of the increment's parts).
struct OdometryNoise {
  double alpha1 = 0.002;   ///< rotation noise from rotation
  double alpha2 = 0.0002;  ///< rotation noise from translation [rad^2/m^2]
  double alpha3 = 0.002;   ///< translation noise from translation
  double alpha4 = 0.0002;  ///< translation noise from rotation [m^2/rad^2]
};

enum class RobotKind : std::uint8_t { kFollower, kLeader };

/// "follower" or "leader".
const char* robotKindName(RobotKind kind);

/// Which sensors a robot carries (the simulator and its node publish only these).
struct SensorSet {
  bool lidar2d = false;
  bool lidar3d = false;
  bool camera = false;
  bool imu = false;
  bool odometry = false;
};

/// The sensors of a robot whose file gives none: follower {lidar2d, imu, odometry}, leader
/// {lidar3d, camera, imu, odometry}.
SensorSet defaultSensors(RobotKind kind);

/// A kidnap of a waypoint-route robot ("teleported by the sim"): at the end of the first
/// simulation step at or after `at_s`, the robot is lifted to route waypoint `to_waypoint`,
/// which it has already reached, with the z, yaw and level it had when it reached it; it then
/// drives on from there (turning towards the waypoint after it), driving that part of the
/// route again. Wheel odometry and the IMU's gyro do not see the lift; the ground truth jumps.
struct Kidnap {
  double at_s = 0.0;            ///< sim time [s], > 0 and before the planned route's end
  std::size_t to_waypoint = 0;  ///< 0-based index into RobotSpec::route, reached by at_s
};

/// One robot and how it moves: along a waypoint route, or by velocity commands (`route:
/// cmd_vel`).
struct RobotSpec {
  std::string name;                    ///< unique robot name
  RobotKind kind = RobotKind::kFollower;
  SensorSet sensors = defaultSensors(RobotKind::kFollower);
  LevelId start_level = 0;             ///< level whose floor (or ramp) it starts on
  Vector2 start_xy{0, 0};              ///< start position [m]; z comes from the terrain
  double start_yaw_rad = 0.0;          ///< start heading [rad]
  double speed_mps = 0.4;              ///< waypoint route: horizontal driving speed [m/s], > 0
  double turn_rate_radps = 0.6;        ///< waypoint route: turning in place [rad/s], > 0
  std::vector<Vector2> route;          ///< waypoints driven in order; empty when command_driven
  bool command_driven = false;         ///< driven by velocity commands instead of a route
  double max_speed_mps = 0.5;          ///< command_driven: limit of |linear command| [m/s], > 0
  double max_turn_rate_radps = 1.0;    ///< command_driven: limit of |angular command| [rad/s], > 0
  OdometryNoise odometry_noise;
  std::optional<Kidnap> kidnap;        ///< waypoint route only: lifted once to a waypoint
};

/// Procedural surface pattern for the camera.
enum class Texture : std::uint8_t { kPlain, kChecker, kStripes, kNoise };

/// How a surface looks to the camera and to the 3D LiDAR's intensity channel.
struct Material {
  std::string name = "default";          ///< referenced by `material:` keys
  Vector3 color{0.7, 0.7, 0.7};          ///< linear RGB albedo, each in [0, 1]
  Texture texture = Texture::kPlain;     ///< pattern modulating the colour
  double texture_scale_m = 0.5;          ///< period of the pattern [m], > 0
  double reflectivity = 0.5;             ///< LiDAR reflectivity in [0, 1]
};

/// A whole world as loaded and checked by `parseWorld`.
/// A stretch of sim time in which one robot has no link to the base station at all.
struct LinkOutage {
  std::string robot;    ///< robot name
  double from_s = 0.0;  ///< [s] sim time, inclusive
  double to_s = 0.0;    ///< [s] sim time, exclusive; > from_s
};

/// The radio link between every robot and the base station (the world file's `link` key): a
/// multi-wall path-loss model (log-distance loss plus a fixed loss per wall and per floor slab
/// that the straight line crosses), packet loss that grows as the margin above the receiver's
/// sensitivity shrinks, a latency, and outages. See sim/worlds/README.md.
struct LinkSpec {
  Vector3 base_station_m = Vector3::Zero();  ///< the base station's antenna [m]
  double antenna_height_m = 0.3;       ///< a robot's antenna above its base_link [m]
  double tx_power_dbm = 20.0;          ///< transmit power [dBm]
  double sensitivity_dbm = -85.0;      ///< weakest signal still received [dBm]
  double path_loss_1m_db = 40.0;       ///< loss at 1 m [dB] (40 dB: 2.4 GHz free space)
  double path_loss_exponent = 2.0;     ///< loss grows by 10 n dB per decade of distance
  double wall_loss_db = 5.0;           ///< per wall, box or pillar crossed [dB]
  double floor_loss_db = 15.0;         ///< per floor slab crossed [dB]
  double drop_probability = 0.0;       ///< packets lost on a good link, in [0, 1)
  double fade_margin_db = 6.0;         ///< below this margin the loss grows linearly to 1 [dB]
  double latency_s = 0.02;             ///< one-way delay [s]
  double latency_jitter_s = 0.0;       ///< plus a uniform delay in [0, jitter) [s]
  std::vector<LinkOutage> outages;
};

struct World {
  std::string name;    ///< world name
  std::string source;  ///< file (or other source) it came from, for messages
  std::vector<LevelSpec> levels;
  std::vector<RampSpec> ramps;
  std::vector<WallSpec> walls;
  std::vector<BoxSpec> boxes;
  std::vector<PillarSpec> pillars;
  std::vector<RobotSpec> robots;
  std::vector<Material> materials{Material{}};  ///< [0] is the default material
  /// A run ends at this sim time at the latest (0: no limit). Routes driven by cmd_vel never
  /// end, so a world of only such robots needs it to end by itself [s].
  double max_sim_time_s = 0.0;
  /// The robot <-> base station link; nullopt: no link model, everything arrives at once.
  std::optional<LinkSpec> link;

  /// The level with this id; nullptr when there is none.
  const LevelSpec* findLevel(LevelId id) const;
};

/// Reads and checks a world file. Throws InputError "<path>: <entry>: <key>: <problem>" (for
/// example "worlds/a.yaml: ramps[0]: to_level: level 3 does not exist") on a missing file, bad
/// YAML, a missing or unknown key, or a geometric problem (see sim/worlds/README.md).
World loadWorld(const std::string& path);

/// As `loadWorld`, from YAML text; `source` names it in messages and in `World::source`.
World parseWorld(const std::string& yaml, const std::string& source);

}  // namespace mlm::sim
