// Surface appearance for the camera: procedural textures and domain randomization.
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/noise.hpp"

#include <array>
#include <cmath>

namespace mlm::sim {
namespace {

constexpr double kDark = 0.6;  // the dark parts of a pattern, relative to the colour

// splitmix64's finaliser: a cheap hash whose bits are all well mixed.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t hash3(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return mix(mix(mix(a) ^ b) ^ c);
}

// In [0, 1) from the top 53 bits.
double unitOf(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

std::uint64_t cellBits(double coordinate) {
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(coordinate)));
}

// The two world coordinates across the normal's dominant axis (which one a face is textured
// in must not flip within a planar face, so ties go to z, then x).
Vector2 planarCoordinates(const Vector3& point, const Vector3& normal) {
  const Vector3 a = normal.cwiseAbs();
  if (a.z() >= a.x() && a.z() >= a.y()) return {point.x(), point.y()};
  if (a.x() >= a.y()) return {point.y(), point.z()};
  return {point.x(), point.z()};
}

double valueNoise(const Vector2& st) {
  const double i = std::floor(st.x()), j = std::floor(st.y());
  const auto corner = [](double ci, double cj) {
    return unitOf(hash3(cellBits(ci), cellBits(cj), 0x5EEDull));
  };
  const auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double u = smooth(st.x() - i), v = smooth(st.y() - j);
  const double bottom = (1.0 - u) * corner(i, j) + u * corner(i + 1, j);
  const double top = (1.0 - u) * corner(i, j + 1) + u * corner(i + 1, j + 1);
  return (1.0 - v) * bottom + v * top;
}

// The pattern's factor on the colour at `st` [periods].
double pattern(Texture texture, const Vector2& st) {
  const auto parity = [](double half_periods) { return cellBits(half_periods) & 1u; };
  switch (texture) {
    case Texture::kPlain:
      return 1.0;
    case Texture::kChecker:
      return ((parity(2.0 * st.x()) ^ parity(2.0 * st.y())) != 0u) ? kDark : 1.0;
    case Texture::kStripes:
      return parity(2.0 * st.x()) != 0u ? kDark : 1.0;
    case Texture::kNoise:
      return kDark + (1.0 - kDark) * valueNoise(st);
  }
  return 1.0;
}

double uniformIn(double lo, double hi, std::mt19937_64& rng) {
  return lo + (hi - lo) * sampleUniform(rng);
}

}  // namespace

Vector3 surfaceAlbedo(const Material& material, const Vector3& point_in_world,
                      const Vector3& normal) {
  if (material.texture == Texture::kPlain) return material.color;
  const Vector2 st = planarCoordinates(point_in_world, normal) / material.texture_scale_m;
  return material.color * pattern(material.texture, st);
}

Material randomizedMaterial(const Material& material, std::size_t index,
                            const DomainRandomization& randomization) {
  const auto draw = [&](std::uint64_t what) {
    return unitOf(hash3(randomization.material_seed, index, what));
  };
  Material varied = material;
  for (int c = 0; c < 3; ++c) {
    const double factor = 1.0 + randomization.color_jitter * (2.0 * draw(c) - 1.0);
    varied.color[c] = std::clamp(material.color[c] * factor, 0.0, 1.0);
  }
  if (draw(3) < randomization.texture_swap_probability) {
    constexpr std::array<Texture, 4> kTextures{Texture::kPlain, Texture::kChecker,
                                               Texture::kStripes, Texture::kNoise};
    varied.texture = kTextures[static_cast<std::size_t>(draw(4) * kTextures.size())];
  }
  const double lo = randomization.texture_scale_min, hi = randomization.texture_scale_max;
  varied.texture_scale_m = material.texture_scale_m * lo * std::pow(hi / lo, draw(5));
  return varied;
}

DomainRandomization sampleDomainRandomization(std::mt19937_64& rng) {
  constexpr double kDeg = M_PI / 180.0;
  DomainRandomization r;
  const double azimuth = uniformIn(0.0, 2.0 * M_PI, rng);
  const double elevation = uniformIn(25.0 * kDeg, 80.0 * kDeg, rng);
  r.light_direction = -Vector3(std::cos(elevation) * std::cos(azimuth),
                               std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  r.light_intensity = uniformIn(0.6, 1.3, rng);
  r.ambient = uniformIn(0.15, 0.5, rng);
  r.exposure = uniformIn(0.7, 1.4, rng);
  r.noise_sigma = uniformIn(0.0, 0.03, rng);
  r.color_jitter = 0.15;
  r.texture_swap_probability = 0.3;
  r.texture_scale_min = 0.5;
  r.texture_scale_max = 2.0;
  r.material_seed = rng();
  return r;
}

}  // namespace mlm::sim
