#include "multilevel_mapping/sim/mesh.hpp"

#include <cmath>

namespace mlm::sim {
namespace {

// What every face of one solid shares.
struct Owner {
  LevelId level = 0;
  std::uint16_t material = 0;
  std::int32_t ramp = -1;
};

class MeshBuilder {
 public:
  explicit MeshBuilder(std::vector<Triangle>& out) : out_(out) {}

  // Adds (a, b, c), wound so that its normal points along `outward`; skips degenerate ones.
  void triangle(const Vector3& a, const Vector3& b, const Vector3& c, const Vector3& outward,
                SurfaceClass surface, const Owner& owner) {
    const Vector3 normal = (b - a).cross(c - a);
    if (normal.norm() < 1e-12) return;
    const bool as_given = normal.dot(outward) >= 0.0;
    out_.push_back({a, as_given ? b : c, as_given ? c : b, surface, owner.level, owner.material,
                    owner.ramp});
  }

  // A planar quad a-b-c-d (in order around it) as two triangles.
  void quad(const Vector3& a, const Vector3& b, const Vector3& c, const Vector3& d,
            const Vector3& outward, SurfaceClass surface, const Owner& owner) {
    triangle(a, b, c, outward, surface, owner);
    triangle(a, c, d, outward, surface, owner);
  }

  // The solid over a simple polygon footprint between heights z0 < z1.
  void prism(const std::vector<Vector2>& footprint, double z0, double z1, SurfaceClass top,
             SurfaceClass rest, const Owner& owner) {
    const auto at = [](const Vector2& p, double z) { return Vector3(p.x(), p.y(), z); };
    for (const auto& [i, j, k] : triangulatePolygon(footprint)) {
      triangle(at(footprint[i], z1), at(footprint[j], z1), at(footprint[k], z1), Vector3::UnitZ(),
               top, owner);
      triangle(at(footprint[i], z0), at(footprint[j], z0), at(footprint[k], z0),
               -Vector3::UnitZ(), rest, owner);
    }
    const double orientation = signedArea(footprint) > 0.0 ? 1.0 : -1.0;
    for (std::size_t i = 0; i < footprint.size(); ++i) {
      const Vector2& p = footprint[i];
      const Vector2& q = footprint[(i + 1) % footprint.size()];
      const Vector2 edge = q - p;
      const Vector3 outward = orientation * Vector3(edge.y(), -edge.x(), 0.0);
      quad(at(p, z0), at(q, z0), at(q, z1), at(p, z1), outward, rest, owner);
    }
  }

 private:
  std::vector<Triangle>& out_;
};

double levelHeight(const World& world, LevelId id) { return world.findLevel(id)->height_m; }

void addRamp(MeshBuilder& mesh, const RampSpec& ramp, std::int32_t index, const World& world) {
  const double h0 = levelHeight(world, ramp.from_level);
  const double h1 = levelHeight(world, ramp.to_level);
  const double base = std::min(h0, h1);
  const Owner owner{h0 <= h1 ? ramp.from_level : ramp.to_level, ramp.material, index};
  const Vector2 along = (ramp.end - ramp.start).normalized();
  const Vector2 left = 0.5 * ramp.width_m * Vector2(-along.y(), along.x());
  const auto at = [](const Vector2& p, double z) { return Vector3(p.x(), p.y(), z); };
  const Vector3 foot_left = at(ramp.start + left, h0), foot_right = at(ramp.start - left, h0);
  const Vector3 top_left = at(ramp.end + left, h1), top_right = at(ramp.end - left, h1);
  const Vector3 left3(left.x(), left.y(), 0.0);
  const Vector3 along3(along.x(), along.y(), 0.0);
  mesh.quad(foot_right, top_right, top_left, foot_left, Vector3::UnitZ(), SurfaceClass::kRamp,
            owner);
  // Sides: quads with one edge of zero height on the lower end (skipped as degenerate).
  const auto down = [base](const Vector3& p) { return Vector3(p.x(), p.y(), base); };
  mesh.quad(down(foot_left), down(top_left), top_left, foot_left, left3, SurfaceClass::kWall,
            owner);
  mesh.quad(down(foot_right), down(top_right), top_right, foot_right, -left3,
            SurfaceClass::kWall, owner);
  mesh.quad(down(top_left), down(top_right), top_right, top_left, along3, SurfaceClass::kWall,
            owner);
  mesh.quad(down(foot_left), down(foot_right), foot_right, foot_left, -along3,
            SurfaceClass::kWall, owner);
}

void addWall(MeshBuilder& mesh, const WallSpec& wall, double floor_m) {
  const std::size_t n = wall.points.size();
  const bool closed = n > 2 && wall.points.front() == wall.points.back();
  const double half = 0.5 * wall.thickness_m;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Vector2& p = wall.points[k];
    const Vector2& q = wall.points[k + 1];
    const Vector2 u = (q - p).normalized();
    const Vector2 side = half * Vector2(-u.y(), u.x());
    // Free ends stay where the file puts them; joints overlap so that corners close.
    const Vector2 p_out = p - ((k > 0 || closed) ? half : 0.0) * u;
    const Vector2 q_out = q + ((k + 2 < n || closed) ? half : 0.0) * u;
    mesh.prism({p_out - side, q_out - side, q_out + side, p_out + side}, floor_m,
               floor_m + wall.height_m, SurfaceClass::kWall, SurfaceClass::kWall,
               Owner{wall.level, wall.material});
  }
}

std::vector<Vector2> pillarFootprint(const PillarSpec& pillar) {
  std::vector<Vector2> corners;
  for (int k = 0; k < pillar.sides; ++k) {
    const double angle = 2.0 * M_PI * k / pillar.sides;
    corners.push_back(pillar.center + pillar.radius_m * Vector2(std::cos(angle), std::sin(angle)));
  }
  return corners;
}

}  // namespace

std::vector<Triangle> buildWorldMesh(const World& world) {
  std::vector<Triangle> triangles;
  MeshBuilder mesh(triangles);
  for (const LevelSpec& level : world.levels) {
    mesh.prism(level.outline, level.height_m - level.thickness_m, level.height_m,
               SurfaceClass::kFloor, SurfaceClass::kWall, Owner{level.id, level.material});
  }
  for (std::size_t r = 0; r < world.ramps.size(); ++r) {
    addRamp(mesh, world.ramps[r], static_cast<std::int32_t>(r), world);
  }
  for (const WallSpec& wall : world.walls) addWall(mesh, wall, levelHeight(world, wall.level));
  for (const BoxSpec& box : world.boxes) {
    const auto corners = rectangleCorners(box.center, box.size.head<2>(), box.yaw_rad);
    const double floor_m = levelHeight(world, box.level);
    mesh.prism({corners.begin(), corners.end()}, floor_m, floor_m + box.size.z(),
               SurfaceClass::kObject, SurfaceClass::kObject, Owner{box.level, box.material});
  }
  for (const PillarSpec& pillar : world.pillars) {
    const double floor_m = levelHeight(world, pillar.level);
    mesh.prism(pillarFootprint(pillar), floor_m, floor_m + pillar.height_m, SurfaceClass::kObject,
               SurfaceClass::kObject, Owner{pillar.level, pillar.material});
  }
  return triangles;
}

std::vector<Segment2> sliceMesh(const std::vector<Triangle>& triangles, double z_m) {
  std::vector<Segment2> segments;
  for (const Triangle& triangle : triangles) {
    const std::array<const Vector3*, 3> v = {&triangle.a, &triangle.b, &triangle.c};
    const std::array<double, 3> d = {v[0]->z() - z_m, v[1]->z() - z_m, v[2]->z() - z_m};
    if (d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0) continue;  // lies in the plane
    std::vector<Vector2> cut;
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t j = (i + 1) % 3;
      if (d[i] == 0.0) cut.push_back(v[i]->head<2>());
      if ((d[i] < 0.0 && d[j] > 0.0) || (d[i] > 0.0 && d[j] < 0.0)) {
        const double t = d[i] / (d[i] - d[j]);
        cut.push_back(v[i]->head<2>() + t * (v[j]->head<2>() - v[i]->head<2>()));
      }
    }
    if (cut.size() == 2 && cut[0] != cut[1]) segments.push_back({cut[0], cut[1]});
  }
  return segments;
}

}  // namespace mlm::sim
