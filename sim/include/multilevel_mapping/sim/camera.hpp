// An RGB camera like a Kinect's: a pinhole ray-cast against the world mesh, shaded with the
// world's materials and procedural textures under one directional light, with per-pixel noise
// and ground-truth boxes of the ramps in view (for training and evaluating a ramp detector).
// ROS-free.
#pragma once

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <cstdint>
#include <random>
#include <vector>

namespace mlm::sim {

/// The camera and its rendering. The camera sits at (0, 0, mount_height_m) in base_link and
/// looks along base_link x, pitched down by mount_pitch_deg.
struct CameraConfig {
  int width = 320;                   ///< image columns [px], in [1, 8192]
  int height = 240;                  ///< image rows [px], in [1, 8192]
  double horizontal_fov_deg = 57.0;  ///< across the full image width [deg], in (0, 180)
  double mount_height_m = 0.8;       ///< above base_link [m], finite
  double mount_pitch_deg = 0.0;      ///< down positive [deg], in [-90, 90]
  double max_range_m = 20.0;         ///< nothing hit within this shows the background [m], > 0
  double noise_sigma = 0.01;         ///< gaussian noise per channel, in [0, 1] output units, >= 0
  /// Direction the light travels, in the world frame (need not be unit; not zero). The default
  /// comes down from above, slightly from +x and +y.
  Vector3 light_direction{-0.3, -0.2, -1.0};
  double ambient = 0.35;   ///< ambient light, relative to the directional light's 1, >= 0
  double exposure = 1.0;   ///< gain on the linear radiance before gamma, > 0
  /// Frames per second [Hz], > 0; the simulator renders every round(1 / (rate_hz dt)) steps
  /// (at least every step). 5 Hz is what the ramp detector needs and keeps a leader's
  /// simulation well above 20x real time; a Kinect gives up to 30.
  double rate_hz = 5.0;
};

/// Reads keys width, height, horizontal_fov_deg, mount_height_m, mount_pitch_deg, max_range_m,
/// noise_sigma, light_direction ([x, y, z]), ambient, exposure (all optional). Throws
/// InputError on an unknown key or a value outside the range given at its field.
void loadCameraConfig(ConfigReader& reader, CameraConfig& config);

/// Pinhole intrinsics as in sensor_msgs/CameraInfo (K = [fx 0 cx; 0 fy cy; 0 0 1], no
/// distortion), in the ROS optical frame (z forward, x right, y down). Pixel centres lie at
/// integer coordinates, so the image spans [-0.5, width - 0.5] x [-0.5, height - 0.5]:
///   fx = fy = width / (2 tan(horizontal_fov / 2))   (square pixels)
///   cx = (width - 1) / 2,  cy = (height - 1) / 2
/// A point p in the optical frame with p.z > 0 shows at (fx p.x / p.z + cx, fy p.y / p.z + cy).
struct CameraIntrinsics {
  int width = 0;    ///< [px]
  int height = 0;   ///< [px]
  double fx = 0.0;  ///< [px]
  double fy = 0.0;  ///< [px]
  double cx = 0.0;  ///< [px]
  double cy = 0.0;  ///< [px]
};

CameraIntrinsics intrinsics(const CameraConfig& config);

/// T_base_optical: the camera's optical frame (z forward, x right, y down) in base_link, for
/// the tf tree and for projecting world points.
Pose3 cameraOpticalInBase(const CameraConfig& config);

/// Where one ramp shows in an image.
struct RampBox {
  int ramp = -1;          ///< index in World::ramps
  int x_min = 0;          ///< leftmost column with a pixel of the ramp [px]
  int y_min = 0;          ///< top row [px]
  int x_max = 0;          ///< rightmost column, inclusive [px]
  int y_max = 0;          ///< bottom row, inclusive [px]
  int visible_pixels = 0; ///< pixels whose ray hits a face of the ramp first
};

/// A ramp is boxed only when at least this many pixels see it: fewer are a sliver at the image
/// edge or behind an obstacle that no detector could be asked to find.
constexpr int kMinRampBoxPixels = 20;

/// One rendered image.
struct CameraFrame {
  double stamp_s = 0.0;  ///< sim time of the image [s]
  int width = 0;         ///< [px]
  int height = 0;        ///< [px]
  /// Row-major from the top-left pixel, 3 bytes (R, G, B) per pixel, sRGB-encoded.
  std::vector<std::uint8_t> rgb;
  /// Ground truth: one box per ramp with >= kMinRampBoxPixels visible pixels, in ramp order.
  std::vector<RampBox> ramp_boxes;
};

/// Variations of light, materials and noise for generating training data. The light, ambient,
/// exposure and noise replace the CameraConfig's; each material is varied by a hash of
/// `material_seed` and its index (see `randomizedMaterial`), so a sample holds for any world.
struct DomainRandomization {
  Vector3 light_direction{-0.3, -0.2, -1.0};  ///< as CameraConfig::light_direction
  double light_intensity = 1.0;          ///< scale of the directional light, >= 0
  double ambient = 0.35;                 ///< as CameraConfig::ambient
  double exposure = 1.0;                 ///< as CameraConfig::exposure
  double noise_sigma = 0.01;             ///< as CameraConfig::noise_sigma
  double color_jitter = 0.0;             ///< each colour channel scaled by [1 - j, 1 + j]
  double texture_swap_probability = 0.0; ///< chance that a material gets a random texture
  double texture_scale_min = 1.0;        ///< texture_scale_m is scaled by a factor drawn
  double texture_scale_max = 1.0;        ///< log-uniformly from [min, max], 0 < min <= max
  std::uint64_t material_seed = 0;       ///< picks each material's jitter, swap and scale
};

/// A random sample: light from any azimuth, 25-80 deg above the horizon, intensity 0.6-1.3;
/// ambient 0.15-0.5; exposure 0.7-1.4; noise 0-0.03; colour jitter 0.15; texture swaps with
/// probability 0.3; texture scales 0.5-2x. Draws a fixed number of values from `rng`.
DomainRandomization sampleDomainRandomization(std::mt19937_64& rng);

/// `material` (World::materials[index]) as varied by `randomization`. Deterministic in
/// (material, index, randomization); colours stay in [0, 1], the texture scale > 0.
Material randomizedMaterial(const Material& material, std::size_t index,
                            const DomainRandomization& randomization);

/// Linear RGB albedo of `material` at `point_in_world` on a surface with unit `normal`: the
/// colour times its texture's pattern (dark parts 0.6 of the colour), laid out in the plane of
/// the two world axes other than the normal's dominant one, with period texture_scale_m:
/// kChecker squares of half a period, kStripes of half a period across the first of the two
/// axes, kNoise smooth value noise on cells of one period.
Vector3 surfaceAlbedo(const Material& material, const Vector3& point_in_world,
                      const Vector3& normal);

/// Renders the camera at T_world_base: one ray through each pixel centre; the nearest hit
/// within max_range_m is shaded as albedo * (ambient + intensity * max(0, n . -light)) *
/// exposure (n facing the camera), a miss shows a pale sky colour (linear (0.62, 0.70, 0.82))
/// times exposure; then sRGB encoding and gaussian noise per channel, rounded to bytes.
/// Draws exactly one 64-bit number from `rng` per pixel, whatever is seen, so frames stay
/// deterministic for a seed. `randomization` may be nullptr (none). The caster must hold
/// `buildWorldMesh(world)`. Throws std::invalid_argument on a width or height <= 0, and
/// std::out_of_range when a hit triangle's material or ramp index is outside `world`.
CameraFrame renderCamera(const RayCaster& caster, const World& world, const Pose3& T_world_base,
                         const CameraConfig& config, double stamp_s, std::mt19937_64& rng,
                         const DomainRandomization* randomization = nullptr);

}  // namespace mlm::sim
