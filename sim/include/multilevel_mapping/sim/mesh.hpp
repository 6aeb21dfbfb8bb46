// The world as a triangle mesh, for ray casting and for slicing at a sensor height. ROS-free.
#pragma once

#include "multilevel_mapping/sim/geometry2d.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cstdint>
#include <vector>

namespace mlm::sim {

/// What a triangle belongs to (the 2D LiDAR reports it per beam, for evaluation).
enum class SurfaceClass : std::uint8_t { kFloor, kRamp, kWall, kObject };

/// One triangle in the world frame. Its winding (a, b, c) is counter-clockwise seen from
/// outside the solid it bounds, so (b - a) x (c - a) is the outward normal.
struct Triangle {
  Vector3 a;  ///< [m]
  Vector3 b;  ///< [m]
  Vector3 c;  ///< [m]
  SurfaceClass surface = SurfaceClass::kWall;
  LevelId level = 0;  ///< level the solid belongs to; a ramp's is the lower of its two levels
  std::uint16_t material = 0;  ///< index into World::materials (0: the default material)
  std::int32_t ramp = -1;      ///< index into World::ramps for every face of a ramp, else -1
};

/// Meshes a checked world:
/// - each level as an extruded slab: top face kFloor, side and bottom faces kWall (top and
///   bottom triangulated by ear clipping);
/// - each ramp as a wedge on the lower level: the inclined top kRamp, the two vertical side
///   triangles and the vertical face under the higher edge kWall (no bottom face);
/// - each wall polyline segment as a box (kWall), lengthened by half the thickness at joints
///   so that corners close;
/// - each box as a box (kObject);
/// - each pillar as a `sides`-gon prism (kObject).
/// Every triangle carries its solid's material, and every face of ramp k carries ramp = k.
std::vector<Triangle> buildWorldMesh(const World& world);

/// Cuts the triangles with the horizontal plane at `z_m`: each triangle that crosses the plane
/// gives one segment of the cut in x-y. Triangles that lie in the plane, or only touch it at a
/// vertex, give none; an edge lying in the plane is given once per triangle that has it.
std::vector<Segment2> sliceMesh(const std::vector<Triangle>& triangles, double z_m);

}  // namespace mlm::sim
