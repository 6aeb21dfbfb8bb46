// A ramp scene for the ramp fusion's tests and benchmark: a 0.8 m platform from x = 11, a
// 1.6 m wide ramp up to it from (6, 6) (9.09 deg), a low slab on the floor to its right and the
// room's walls; a camera frame with its ground-truth boxes and a turn of the 3D LiDAR from a
// pose. gtest-free, so that bench/ can use it too.
#pragma once

#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <memory>
#include <random>
#include <vector>

namespace mlm::test {

inline const char* kRampSceneWorld = R"(
name: fusion
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [16, 0], [16, 12], [0, 12]]}
  - {id: 1, height_m: 0.8, outline: [[11, 0], [16, 0], [16, 12], [11, 12]], thickness_m: 0.8}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [6, 6], end: [11, 6], width_m: 1.6}
boxes:
  - {level: 0, center: [6.5, 3.0], size: [2.0, 1.5, 0.2]}
walls:
  - {level: 0, height_m: 3.0, points: [[0, 0], [16, 0], [16, 12], [0, 12], [0, 0]]}
robots:
  - {name: f, kind: follower, start: [1, 1, 0], route: [[2, 1]]}
)";

/// The scene seen by a robot at `T_world_base` (the default camera and 3D LiDAR mounts).
struct RampScene {
  sim::World world = sim::parseWorld(kRampSceneWorld, "test");
  std::unique_ptr<sim::RayCaster> caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  sim::CameraConfig camera_config;
  leader::PinholeCamera camera;
  Pose3 T_map_optical;
  std::vector<Eigen::Vector3f> points;  ///< the LiDAR's turn in the world (map) frame
  sim::CameraFrame frame;

  explicit RampScene(const Pose3& T_world_base) {
    const sim::CameraIntrinsics K = sim::intrinsics(camera_config);
    camera = {K.width, K.height, K.fx, K.fy, K.cx, K.cy};
    T_map_optical = T_world_base * sim::cameraOpticalInBase(camera_config);
    std::mt19937_64 rng(5);
    frame = sim::renderCamera(*caster, world, T_world_base, camera_config, 0.0, rng);
    const sim::Lidar3dConfig lidar;
    const sim::Scan3d scan = sim::simulateScan3d(*caster, T_world_base, lidar, world.materials, 0.0, rng);
    const Pose3 T_world_lidar = T_world_base * Eigen::Translation3d(0, 0, lidar.mount_height_m);
    for (const Eigen::Vector3f& p : scan.points_in_lidar) {
      points.push_back((T_world_lidar * p.cast<double>()).cast<float>());
    }
  }
  /// The ramp's ground-truth box, as a detection.
  leader::RampDetection rampBox() const {
    const sim::RampBox& b = frame.ramp_boxes.at(0);
    return {double(b.x_min), double(b.y_min), b.x_max + 1.0, b.y_max + 1.0, 0.9};
  }
};

}  // namespace mlm::test
