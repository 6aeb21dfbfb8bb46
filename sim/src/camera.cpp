#include "multilevel_mapping/sim/camera.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace mlm::sim {
namespace {

const Vector3 kSkyColor{0.62, 0.70, 0.82};

// Light, exposure and noise of one frame: the config's, or the randomization's instead.
struct Lighting {
  Vector3 towards_light;  // unit, opposite to the direction the light travels
  double intensity;
  double ambient;
  double exposure;
  double noise_sigma;
};

Lighting lightingOf(const CameraConfig& config, const DomainRandomization* randomization) {
  if (randomization == nullptr) {
    return {-config.light_direction.normalized(), 1.0, config.ambient, config.exposure,
            config.noise_sigma};
  }
  return {-randomization->light_direction.normalized(), randomization->light_intensity,
          randomization->ambient, randomization->exposure, randomization->noise_sigma};
}

// Linear [0, 1] -> sRGB [0, 1], tabulated: std::pow per channel would cost more than the ray.
class SrgbTable {
 public:
  SrgbTable() {
    for (std::size_t i = 0; i < kSize; ++i) {
      const double x = static_cast<double>(i) / (kSize - 1);
      table_[i] = static_cast<float>(x <= 0.0031308 ? 12.92 * x
                                                    : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055);
    }
  }
  float operator()(double linear) const {
    const double x = std::clamp(linear, 0.0, 1.0) * (kSize - 1);
    const auto i = std::min(static_cast<std::size_t>(x), kSize - 2);
    const double t = x - static_cast<double>(i);
    return static_cast<float>((1.0 - t) * table_[i] + t * table_[i + 1]);
  }

 private:
  static constexpr std::size_t kSize = 4097;
  std::array<float, kSize> table_{};
};

// Standard normal quantiles on a grid of probabilities: three gaussians from one 64-bit draw,
// where Box-Muller would need six draws and three logs per pixel. The tails end at +-3.3 sigma,
// which no 8-bit image noise would show.
class NormalTable {
 public:
  NormalTable() {
    for (std::size_t i = 0; i <= kSize; ++i) {
      table_[i] = static_cast<float>(quantile((static_cast<double>(i) + 0.5) / (kSize + 1)));
    }
  }
  // A standard normal from 21 uniform bits.
  float operator()(std::uint64_t bits21) const {
    const std::uint64_t i = bits21 >> 11;
    const float t = static_cast<float>(bits21 & 2047u) * (1.0f / 2048.0f);
    return (1.0f - t) * table_[i] + t * table_[i + 1];
  }

 private:
  static constexpr std::size_t kSize = 1024;
  // Inverse of the standard normal CDF by bisection on std::erfc (built once, so speed is moot).
  static double quantile(double p) {
    double lo = -8.0, hi = 8.0;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return 0.5 * (lo + hi);
  }
  std::array<float, kSize + 1> table_{};
};

// Writes one pixel: sRGB encoding, one noise draw split into three channels, rounding.
void writePixel(const Vector3& linear, double noise_sigma, std::mt19937_64& rng,
                std::uint8_t* out) {
  static const SrgbTable srgb;
  static const NormalTable normal;
  const std::uint64_t bits = rng();
  for (int c = 0; c < 3; ++c) {
    const double noise = noise_sigma * normal((bits >> (21 * c)) & 0x1FFFFFu);
    const double value = (srgb(linear[c]) + noise) * 255.0 + 0.5;
    out[c] = static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0));
  }
}

// The bounding boxes of the pixels that see each ramp.
class RampBoxes {
 public:
  explicit RampBoxes(std::size_t ramps) : boxes_(ramps) {
    for (std::size_t k = 0; k < ramps; ++k) {
      constexpr int kNone = std::numeric_limits<int>::max();
      boxes_[k] = {static_cast<int>(k), kNone, kNone, -1, -1, 0};
    }
  }
  void add(std::int32_t ramp, int x, int y) {
    if (ramp < 0) return;
    if (static_cast<std::size_t>(ramp) >= boxes_.size()) {
      throw std::out_of_range("renderCamera: triangle of ramp " + std::to_string(ramp) +
                              ", but the world has " + std::to_string(boxes_.size()) + " ramps");
    }
    RampBox& box = boxes_[static_cast<std::size_t>(ramp)];
    box.x_min = std::min(box.x_min, x);
    box.y_min = std::min(box.y_min, y);
    box.x_max = std::max(box.x_max, x);
    box.y_max = std::max(box.y_max, y);
    ++box.visible_pixels;
  }
  std::vector<RampBox> visible() const {
    std::vector<RampBox> kept;
    for (const RampBox& box : boxes_) {
      if (box.visible_pixels >= kMinRampBoxPixels) kept.push_back(box);
    }
    return kept;
  }

 private:
  std::vector<RampBox> boxes_;
};

// The world's materials as this frame sees them.
std::vector<Material> frameMaterials(const World& world,
                                     const DomainRandomization* randomization) {
  std::vector<Material> materials = world.materials;
  if (randomization == nullptr) return materials;
  for (std::size_t i = 0; i < materials.size(); ++i) {
    materials[i] = randomizedMaterial(world.materials[i], i, *randomization);
  }
  return materials;
}

// Unit ray directions in the world frame through the pixel centres of row `y`.
void rowDirections(const CameraIntrinsics& K, const Eigen::Matrix3d& R_world_optical, int y,
                   std::vector<Vector3>& directions) {
  for (std::size_t x = 0; x < directions.size(); ++x) {
    const Vector3 ray_in_optical((static_cast<double>(x) - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
    directions[x] = R_world_optical * ray_in_optical.normalized();
  }
}

// What one pixel sees: its linear radiance, and the ramp it shows (-1 for none).
struct Shaded {
  Vector3 linear;
  std::int32_t ramp;
};

Shaded shadePixel(const std::optional<RayHit>& hit, const Vector3& direction,
                  const std::vector<Triangle>& triangles, const std::vector<Material>& materials,
                  const Lighting& lighting) {
  if (!hit) return {kSkyColor * lighting.exposure, -1};
  const Triangle& triangle = triangles.at(hit->triangle);
  if (triangle.material >= materials.size()) {
    throw std::out_of_range("renderCamera: triangle material " +
                            std::to_string(triangle.material) + ", but the world has " +
                            std::to_string(materials.size()) + " materials");
  }
  // Back faces (inside a solid, or a wall seen from behind its winding) are lit as front ones.
  const Vector3 normal = hit->normal.dot(direction) > 0.0 ? Vector3(-hit->normal) : hit->normal;
  const double diffuse = std::max(0.0, normal.dot(lighting.towards_light));
  const double light = lighting.ambient + lighting.intensity * diffuse;
  const Vector3 albedo = surfaceAlbedo(materials[triangle.material], hit->point, normal);
  return {albedo * (light * lighting.exposure), triangle.ramp};
}

}  // namespace

CameraFrame renderCamera(const RayCaster& caster, const World& world, const Pose3& T_world_base,
                         const CameraConfig& config, double stamp_s, std::mt19937_64& rng,
                         const DomainRandomization* randomization) {
  if (config.width <= 0 || config.height <= 0) {
    throw std::invalid_argument("renderCamera: image size must be positive");
  }
  const CameraIntrinsics K = intrinsics(config);
  const Lighting lighting = lightingOf(config, randomization);
  const std::vector<Material> materials = frameMaterials(world, randomization);
  const Pose3 T_world_optical = T_world_base * cameraOpticalInBase(config);
  const auto width = static_cast<std::size_t>(K.width);
  CameraFrame frame{stamp_s, K.width, K.height, {}, {}};
  frame.rgb.resize(width * static_cast<std::size_t>(K.height) * 3);
  RampBoxes boxes(world.ramps.size());
  const std::vector<Vector3> origins(width, T_world_optical.translation());
  std::vector<Vector3> directions(width);
  std::vector<std::optional<RayHit>> hits(width);
  for (int y = 0; y < K.height; ++y) {
    // A row at a time, so that the backend can trace packets of coherent rays.
    rowDirections(K, T_world_optical.linear(), y, directions);
    caster.castMany(origins.data(), directions.data(), width, config.max_range_m, hits.data());
    std::uint8_t* row = frame.rgb.data() + static_cast<std::size_t>(y) * width * 3;
    for (std::size_t x = 0; x < width; ++x) {
      const Shaded pixel = shadePixel(hits[x], directions[x], caster.triangles(), materials,
                                      lighting);
      boxes.add(pixel.ramp, static_cast<int>(x), y);
      writePixel(pixel.linear, lighting.noise_sigma, rng, row + 3 * x);
    }
  }
  frame.ramp_boxes = boxes.visible();
  return frame;
}

}  // namespace mlm::sim
