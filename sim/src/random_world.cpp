#include "multilevel_mapping/sim/random_world.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace mlm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kViewClearanceM = 0.3;

// An axis-aligned rectangle of the floor plan.
struct Rect {
  double x0, y0, x1, y1;
  Rect grown(double margin) const { return {x0 - margin, y0 - margin, x1 + margin, y1 + margin}; }
  bool contains(const Vector2& p) const {
    return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
  }
  bool overlaps(const Rect& other) const {
    return x0 < other.x1 && other.x0 < x1 && y0 < other.y1 && other.y0 < y1;
  }
};

Rect rectAround(const Vector2& center, double radius) {
  return {center.x() - radius, center.y() - radius, center.x() + radius, center.y() + radius};
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

int uniformInt(std::mt19937_64& rng, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

bool chance(std::mt19937_64& rng, double p) { return uniform(rng, 0.0, 1.0) < p; }

Material randomMaterial(std::mt19937_64& rng, const std::string& name) {
  Material material;
  material.name = name;
  // A grey level with a tint: rooms are mostly muted, some surfaces are strongly coloured.
  const double grey = uniform(rng, 0.12, 0.85);
  const double tint = chance(rng, 0.3) ? 0.35 : 0.12;
  for (int c = 0; c < 3; ++c) {
    material.color[c] = std::clamp(grey + uniform(rng, -tint, tint), 0.03, 0.95);
  }
  material.texture = static_cast<Texture>(uniformInt(rng, 0, 3));
  material.texture_scale_m = std::exp(uniform(rng, std::log(0.15), std::log(1.5)));
  material.reflectivity = uniform(rng, 0.2, 0.8);
  return material;
}

std::uint16_t addMaterial(World& world, Material material) {
  world.materials.push_back(std::move(material));
  return static_cast<std::uint16_t>(world.materials.size() - 1);
}

// What the clutter and the views must keep clear of.
struct Layout {
  double room_x = 0.0;
  double room_y = 0.0;
  std::vector<Rect> keep_out;  // platforms and ramps, with their approach
};

}  // namespace

World randomRampWorld(std::uint64_t seed, const RandomWorldLimits& limits) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 1);
  World world;
  world.name = "random_ramps_" + std::to_string(seed);
  world.source = "randomRampWorld(" + std::to_string(seed) + ")";
  Layout layout;
  layout.room_x = uniform(rng, 14.0, 22.0);
  layout.room_y = uniform(rng, 10.0, 16.0);
  const double X = layout.room_x, Y = layout.room_y;

  const std::uint16_t floor_material = addMaterial(world, randomMaterial(rng, "floor"));
  const std::uint16_t wall_material = addMaterial(world, randomMaterial(rng, "wall"));
  world.levels.push_back({0, 0.0, {{0, 0}, {X, 0}, {X, Y}, {0, Y}}, 0.2, floor_material});
  const double wall_height = uniform(rng, 2.5, 4.0);
  world.walls.push_back({0, wall_height, 0.15, {{0, 0}, {X, 0}, {X, Y}, {0, Y}, {0, 0}},
                         wall_material});

  const double ramp_draw = uniform(rng, 0.0, 1.0);
  const int ramp_count = ramp_draw < 0.15 ? 0 : (ramp_draw < 0.75 ? 1 : 2);
  for (int k = 0; k < ramp_count; ++k) {
    const double slope = uniform(rng, limits.min_slope_deg, limits.max_slope_deg) * kDeg;
    const double width = uniform(rng, limits.min_width_m, limits.max_width_m);
    const double length = std::clamp(uniform(rng, 2.5, 7.0), 0.2 / std::tan(slope),
                                      limits.max_rise_m / std::tan(slope));
    const double rise = length * std::tan(slope);
    const double depth = uniform(rng, 2.5, 4.0);  // of the platform, along x
    // Ramp 0 climbs +x to a platform at the +x wall, ramp 1 climbs -x to one at the -x wall.
    const double dir = k == 0 ? 1.0 : -1.0;
    const double top_x = k == 0 ? X - depth : depth;
    const double foot_x = top_x - dir * length;
    const double y = uniform(rng, width / 2 + 1.0, Y - width / 2 - 1.0);
    // The platform spans the room's depth or a part around the ramp.
    double py0 = 0.0, py1 = Y;
    if (chance(rng, 0.5)) {
      py0 = std::max(0.0, y - width / 2 - uniform(rng, 0.5, 4.0));
      py1 = std::min(Y, y + width / 2 + uniform(rng, 0.5, 4.0));
    }
    const double px0 = k == 0 ? top_x : 0.0, px1 = k == 0 ? X : top_x;
    const LevelId id = k + 1;
    const std::uint16_t platform_material =
        chance(rng, 0.5) ? floor_material : addMaterial(world, randomMaterial(rng, "platform"));
    world.levels.push_back(
        {id, rise, {{px0, py0}, {px1, py0}, {px1, py1}, {px0, py1}}, rise, platform_material});
    const double material_draw = uniform(rng, 0.0, 1.0);
    std::uint16_t ramp_material = floor_material;
    if (material_draw >= 0.35) {
      Material material = randomMaterial(rng, "ramp_" + std::to_string(k));
      if (material_draw >= 0.75) material.texture = Texture::kStripes;  // a marked ramp
      ramp_material = addMaterial(world, material);
    }
    RampSpec ramp;
    ramp.name = "ramp_" + std::to_string(k);
    ramp.from_level = 0;
    ramp.to_level = id;
    ramp.start = {foot_x, y};
    ramp.end = {top_x, y};
    ramp.width_m = width;
    ramp.material = ramp_material;
    world.ramps.push_back(ramp);
    if (chance(rng, 0.3)) {  // side walls along the ramp
      const double h = rise + uniform(rng, 0.5, 1.5);
      for (const double side : {-1.0, 1.0}) {
        const double wy = y + side * (width / 2 + 0.1);
        world.walls.push_back({0, h, 0.1, {{foot_x, wy}, {top_x, wy}}, wall_material});
      }
    }
    if (chance(rng, 0.5)) {  // guard walls on the platform's edge, open at the ramp
      const double h = uniform(rng, 0.8, 1.1);
      const double gx = top_x + dir * 0.1;
      if (y - width / 2 - py0 > 0.6) {
        world.walls.push_back({id, h, 0.08, {{gx, py0 + 0.1}, {gx, y - width / 2}}, wall_material});
      }
      if (py1 - (y + width / 2) > 0.6) {
        world.walls.push_back({id, h, 0.08, {{gx, y + width / 2}, {gx, py1 - 0.1}}, wall_material});
      }
    }
    layout.keep_out.push_back(Rect{std::min(px0, px1), py0, std::max(px0, px1), py1});
    layout.keep_out.push_back(Rect{std::min(foot_x, top_x) - 1.0, y - width / 2,
                                   std::max(foot_x, top_x), y + width / 2}
                                  .grown(0.3));
  }

  auto clear = [&](const Rect& footprint) {
    for (const Rect& rect : layout.keep_out) {
      if (rect.overlaps(footprint)) return false;
    }
    return footprint.x0 > 0.2 && footprint.y0 > 0.2 && footprint.x1 < X - 0.2 &&
           footprint.y1 < Y - 0.2;
  };
  std::vector<std::uint16_t> object_materials;
  for (int i = 0; i < 3; ++i) {
    object_materials.push_back(addMaterial(world, randomMaterial(rng, "object_" + std::to_string(i))));
  }
  const int box_count = uniformInt(rng, 3, 10);
  for (int i = 0; i < box_count * 4 && static_cast<int>(world.boxes.size()) < box_count; ++i) {
    BoxSpec box;
    const bool slab = chance(rng, 0.25);  // low and wide: the nearest thing to a ramp
    // One draw per statement: the order of a call's arguments is up to the compiler, and the
    // worlds must not depend on it (these are the draws in the order gcc makes them).
    const double size_z = slab ? uniform(rng, 0.05, 0.4) : uniform(rng, 0.3, 1.8);
    const double size_y = slab ? uniform(rng, 0.8, 2.0) : uniform(rng, 0.3, 1.5);
    const double size_x = slab ? uniform(rng, 1.0, 3.0) : uniform(rng, 0.3, 1.5);
    box.size = Vector3(size_x, size_y, size_z);
    box.center = {uniform(rng, 1.0, X - 1.0), uniform(rng, 1.0, Y - 1.0)};
    box.yaw_rad = uniform(rng, -M_PI, M_PI);
    box.material = object_materials[uniformInt(rng, 0, 2)];
    const Rect footprint = rectAround(box.center, 0.5 * box.size.head<2>().norm());
    if (!clear(footprint)) continue;
    world.boxes.push_back(box);
    layout.keep_out.push_back(footprint);
  }
  const int pillar_count = uniformInt(rng, 0, 4);
  for (int i = 0; i < pillar_count * 4 && static_cast<int>(world.pillars.size()) < pillar_count;
       ++i) {
    PillarSpec pillar;
    pillar.center = {uniform(rng, 1.0, X - 1.0), uniform(rng, 1.0, Y - 1.0)};
    pillar.radius_m = uniform(rng, 0.15, 0.4);
    pillar.height_m = wall_height;
    pillar.sides = chance(rng, 0.5) ? 4 : 12;
    pillar.material = object_materials[uniformInt(rng, 0, 2)];
    const Rect footprint = rectAround(pillar.center, pillar.radius_m);
    if (!clear(footprint)) continue;
    world.pillars.push_back(pillar);
    layout.keep_out.push_back(footprint);
  }
  const int interior_walls = uniformInt(rng, 0, 2);
  for (int i = 0; i < interior_walls * 4 && i < 8; ++i) {
    const double a_y = uniform(rng, 1.5, Y - 1.5);  // one draw per statement, as above
    const Vector2 a(uniform(rng, 1.5, X - 1.5), a_y);
    const bool along_x = chance(rng, 0.5);
    const Vector2 b = a + (along_x ? Vector2(uniform(rng, 1.5, 4.0), 0) : Vector2(0, uniform(rng, 1.5, 4.0)));
    const Rect footprint = Rect{std::min(a.x(), b.x()), std::min(a.y(), b.y()),
                                std::max(a.x(), b.x()), std::max(a.y(), b.y())}
                               .grown(0.1);
    if (!clear(footprint.grown(0.5))) continue;
    world.walls.push_back({0, wall_height, 0.12, {a, b}, wall_material});
    layout.keep_out.push_back(footprint);
    if (static_cast<int>(world.walls.size()) >= interior_walls + 1) break;
  }
  return world;
}

namespace {

// Whether a camera at `p` on `level` stands clear of everything by kViewClearanceM.
bool viewClear(const World& world, const Vector2& p, LevelId level) {
  const double X = world.levels[0].outline[2].x(), Y = world.levels[0].outline[2].y();
  if (p.x() < 0.5 || p.y() < 0.5 || p.x() > X - 0.5 || p.y() > Y - 0.5) return false;
  const double c = kViewClearanceM;
  for (const LevelSpec& platform : world.levels) {
    if (platform.id == 0) continue;
    const Rect rect{platform.outline[0].x(), platform.outline[0].y(), platform.outline[2].x(),
                    platform.outline[2].y()};
    // On the floor: away from every platform; on a platform: well inside its own.
    if (level == 0 && rect.grown(c).contains(p)) return false;
    if (level == platform.id && !rect.grown(-c).contains(p)) return false;
  }
  for (const RampSpec& ramp : world.ramps) {
    const Rect rect{std::min(ramp.start.x(), ramp.end.x()), ramp.start.y() - ramp.width_m / 2,
                    std::max(ramp.start.x(), ramp.end.x()), ramp.start.y() + ramp.width_m / 2};
    if (rect.grown(c + 0.1).contains(p)) return false;
  }
  for (const BoxSpec& box : world.boxes) {
    if ((p - box.center).norm() < 0.5 * box.size.head<2>().norm() + c) return false;
  }
  for (const PillarSpec& pillar : world.pillars) {
    if ((p - pillar.center).norm() < pillar.radius_m + c) return false;
  }
  for (const WallSpec& wall : world.walls) {
    if (wall.level != level) continue;
    for (std::size_t j = 1; j < wall.points.size(); ++j) {
      const Vector2 a = wall.points[j - 1], b = wall.points[j];
      const double t = std::clamp((p - a).dot(b - a) / std::max(1e-9, (b - a).squaredNorm()), 0.0, 1.0);
      if ((p - (a + t * (b - a))).norm() < wall.thickness_m / 2 + c) return false;
    }
  }
  return true;
}

}  // namespace

std::vector<CameraView> randomCameraViews(const World& world, std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed * 0xBF58476D1CE4E5B9ull + 7);
  const double X = world.levels[0].outline[2].x(), Y = world.levels[0].outline[2].y();
  std::vector<CameraView> views;
  for (int attempt = 0; static_cast<int>(views.size()) < count && attempt < 200 * count;
       ++attempt) {
    const double kind = uniform(rng, 0.0, 1.0);
    Vector2 p;
    double yaw = 0.0;
    LevelId level = 0;
    double z = 0.0;
    if (!world.ramps.empty() && kind < 0.70) {
      const RampSpec& ramp = world.ramps[uniformInt(rng, 0, static_cast<int>(world.ramps.size()) - 1)];
      const Vector2 up = (ramp.end - ramp.start).normalized();
      if (kind < 0.55) {
        // On the floor: anywhere from behind the foot round to the ramp's sides.
        const Vector2 target = ramp.start + uniform(rng, 0.0, 1.0) * (ramp.end - ramp.start);
        const double bearing = std::atan2(-up.y(), -up.x()) + uniform(rng, -100.0, 100.0) * kDeg;
        p = target + uniform(rng, 1.5, 11.0) * Vector2(std::cos(bearing), std::sin(bearing));
        yaw = std::atan2(target.y() - p.y(), target.x() - p.x()) + uniform(rng, -25.0, 25.0) * kDeg;
      } else {
        // On the platform, behind the top edge, looking down the ramp.
        p = ramp.end + uniform(rng, 0.6, 2.5) * up +
            uniform(rng, -1.0, 1.0) * Vector2(-up.y(), up.x());
        yaw = std::atan2(-up.y(), -up.x()) + uniform(rng, -30.0, 30.0) * kDeg;
        level = ramp.to_level;
        z = world.findLevel(level)->height_m;
      }
    } else {
      p = {uniform(rng, 0.5, X - 0.5), uniform(rng, 0.5, Y - 0.5)};
      yaw = uniform(rng, -M_PI, M_PI);
    }
    if (!viewClear(world, p, level)) continue;
    CameraView view;
    view.T_world_base = makePose3(Vector3(p.x(), p.y(), z), 0.0, 0.0, yaw);
    view.mount_height_m = uniform(rng, 0.6, 1.0);
    view.mount_pitch_deg = uniform(rng, -5.0, 10.0);
    views.push_back(view);
  }
  return views;
}

}  // namespace mlm::sim
