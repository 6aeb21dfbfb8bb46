// Randomised one-room buildings with ramps and camera views into them: the training, validation
// and test data of the ramp detector (models/ramp_detector.md). ROS-free.
#pragma once

#include "multilevel_mapping/sim/world.hpp"

#include <cstdint>
#include <vector>

namespace mlm::sim {

/// Bounds of what `randomRampWorld` draws, in the detector's documented terms.
struct RandomWorldLimits {
  double min_slope_deg = 5.0;    ///< ramp slope [deg]
  double max_slope_deg = 15.0;
  double min_width_m = 0.8;      ///< ramp width [m]
  double max_width_m = 2.5;
  double max_rise_m = 2.0;       ///< height of a ramp's platform above the floor [m]
};

/// A room of 14-22 x 10-16 m with perimeter walls 2.5-4 m high and, with probability 0.85, one or
/// two ramps up to solid platforms at its two x ends (slope, width and rise within `limits`,
/// length 2.5-7 m); some ramps have side walls, some platforms guard walls. Clutter: 3-10
/// boxes (some of them low slabs, a ramp's look-alikes), 0-4 pillars, 0-2 interior walls,
/// all clear of the ramps. Each surface gets a random colour and texture; a ramp is made of
/// the floor's material with probability 0.35. Deterministic in `seed`. Level 0 is the floor,
/// level k the platform of ramp k - 1; walls[0] is the perimeter; there are no robots.
World randomRampWorld(std::uint64_t seed, const RandomWorldLimits& limits = {});

/// Where a camera stands and how it is mounted.
struct CameraView {
  Pose3 T_world_base = Pose3::Identity();  ///< on a floor, level (roll = pitch = 0)
  double mount_height_m = 0.8;              ///< CameraConfig::mount_height_m
  double mount_pitch_deg = 0.0;             ///< CameraConfig::mount_pitch_deg
};

/// `count` views into `world` (from `randomRampWorld`), deterministic in `seed`: 55 % on the
/// floor facing a ramp from 1.5-11 m (its foot, its side or along it), 15 % on a platform
/// looking down its ramp, the rest anywhere on the floor in any direction (most of these show
/// no ramp). Every view stands clear of walls, boxes, pillars, platforms and ramps by 0.3 m;
/// mounts 0.6-1.0 m high, pitched -5 to 10 deg down.
std::vector<CameraView> randomCameraViews(const World& world, std::uint64_t seed, int count);

}  // namespace mlm::sim
