#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>

namespace mlm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A wall from (6, 2) to (6, 8), 2.5 m high, its front face at x = 5.95.
const std::string kWallWorld = R"(
name: wall
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [10, 0], [10, 10], [0, 10]]}
walls:
  - {level: 0, points: [[6, 2], [6, 8]]}
robots:
  - {name: f, kind: follower, start: [1, 1, 0], route: [[2, 1]]}
)";

// A 7 deg ramp from (4, 5) at z = 0 up to a 0.5 m platform at x = 8; `extra` adds entries.
std::string rampWorld(const std::string& extra = "") {
  return R"(
name: ramp
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [12, 0], [12, 10], [0, 10]]}
  - {id: 1, height_m: 0.5, outline: [[8, 0], [12, 0], [12, 10], [8, 10]], thickness_m: 0.5}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [4, 5], end: [8, 5], width_m: 1.5}
robots:
  - {name: f, kind: follower, start: [1, 1, 0], route: [[2, 1]]}
)" + extra;
}

// The camera of the ramp tests: behind the ramp's foot, on its centre line, looking up it.
const Pose3 kBehindRampFoot = makePose3(Vector3(1.0, 5.0, 0.0), 0.0, 0.0, 0.0);

CameraConfig rampCamera(int width, int height) {
  CameraConfig config;
  config.width = width;
  config.height = height;
  config.mount_height_m = 1.5;
  config.mount_pitch_deg = 15.0;
  return config;
}

// sRGB encoding of one linear channel, in byte units before rounding.
double srgbLevel(double linear) {
  const double x = std::clamp(linear, 0.0, 1.0);
  return 255.0 * (x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055);
}

int srgbByte(double linear) { return static_cast<int>(std::lround(srgbLevel(linear))); }

// Pixel coordinates of a world point, or nullopt behind the camera.
std::optional<Vector2> project(const CameraConfig& config, const Pose3& T_world_base,
                               const Vector3& point_in_world) {
  const CameraIntrinsics K = intrinsics(config);
  const Vector3 p = (T_world_base * cameraOpticalInBase(config)).inverse() * point_in_world;
  if (p.z() <= 0.0) return std::nullopt;
  return Vector2(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy);
}

double medianRenderMs(const RayCaster& caster, const World& world, const CameraConfig& config,
                      int repeats) {
  std::vector<double> times_ms;
  std::mt19937_64 rng(1);
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const CameraFrame frame = renderCamera(caster, world, kBehindRampFoot, config, 0.0, rng);
    const std::chrono::duration<double, std::milli> elapsed =
        std::chrono::steady_clock::now() - start;
    times_ms.push_back(elapsed.count());
    EXPECT_EQ(frame.rgb.size(), static_cast<std::size_t>(config.width * config.height * 3));
  }
  std::nth_element(times_ms.begin(), times_ms.begin() + repeats / 2, times_ms.end());
  return times_ms[static_cast<std::size_t>(repeats / 2)];
}

TEST(CameraConfigTest, IntrinsicsAndMount) {
  CameraConfig config;
  const CameraIntrinsics K = intrinsics(config);
  EXPECT_EQ(K.width, 320);
  EXPECT_EQ(K.height, 240);
  EXPECT_NEAR(K.fx, 160.0 / std::tan(28.5 * kDeg), 1e-9);
  EXPECT_DOUBLE_EQ(K.fy, K.fx);
  EXPECT_DOUBLE_EQ(K.cx, 159.5);
  EXPECT_DOUBLE_EQ(K.cy, 119.5);
  // The image edges lie at half the field of view.
  EXPECT_NEAR(std::atan((K.width - 1 - K.cx + 0.5) / K.fx), 28.5 * kDeg, 1e-12);

  config.mount_pitch_deg = 30.0;
  const Pose3 T_base_optical = cameraOpticalInBase(config);
  EXPECT_TRUE(T_base_optical.translation().isApprox(Vector3(0, 0, 0.8)));
  const Eigen::Matrix3d& R = T_base_optical.linear();
  EXPECT_TRUE(R.col(2).isApprox(Vector3(std::cos(30 * kDeg), 0, -std::sin(30 * kDeg))));  // z
  EXPECT_TRUE(R.col(0).isApprox(Vector3(0, -1, 0)));  // x: right
  EXPECT_NEAR(R.col(1).z(), -std::cos(30 * kDeg), 1e-12);  // y: down
}

TEST(CameraConfigTest, LoadsValuesAndRejectsBadOnes) {
  ConfigReader good = ConfigReader::fromString(
      "{width: 640, height: 480, horizontal_fov_deg: 60, mount_pitch_deg: 10, "
      "light_direction: [0, 0, -1], ambient: 0.2, exposure: 1.5, noise_sigma: 0}",
      "camera.yaml");
  CameraConfig config;
  loadCameraConfig(good, config);
  EXPECT_EQ(config.width, 640);
  EXPECT_EQ(config.height, 480);
  EXPECT_DOUBLE_EQ(config.horizontal_fov_deg, 60.0);
  EXPECT_TRUE(config.light_direction.isApprox(Vector3(0, 0, -1)));
  EXPECT_DOUBLE_EQ(config.exposure, 1.5);

  const auto errorOf = [](const std::string& yaml) {
    return test::inputErrorOf([&] {
      ConfigReader reader = ConfigReader::fromString(yaml, "camera.yaml");
      CameraConfig ignored;
      loadCameraConfig(reader, ignored);
    });
  };
  EXPECT_TRUE(test::has(errorOf("{colour: 1}"), "camera.yaml: colour")) << errorOf("{colour: 1}");
  for (const char* bad_text :
       {"width: 0", "height: -3", "horizontal_fov_deg: 180", "mount_pitch_deg: 91",
        "max_range_m: 0", "noise_sigma: -0.1", "ambient: -1", "exposure: 0"}) {
    const std::string bad = bad_text;
    const std::string key = bad.substr(0, bad.find(':'));
    EXPECT_TRUE(test::has(errorOf("{" + bad + "}"), "camera.yaml: " + key)) << errorOf(bad);
  }
  EXPECT_TRUE(test::has(errorOf("{light_direction: [0, 0, 0]}"), "light_direction"));
  EXPECT_TRUE(test::has(errorOf("{light_direction: [0, 1]}"), "light_direction"));
}

TEST(CameraShadingTest, TexturesAlternateWithTheirPeriod) {
  Material material;
  material.color = Vector3(0.5, 0.4, 0.3);
  material.texture_scale_m = 0.5;
  const Vector3 up = Vector3::UnitZ();
  material.texture = Texture::kChecker;
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(0.1, 0.1, 0), up).isApprox(material.color));
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(0.35, 0.1, 0), up).isApprox(0.6 * material.color));
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(0.35, 0.35, 0), up).isApprox(material.color));
  // On a wall facing x the pattern lies in y-z.
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(9.0, 0.35, 0.1), Vector3::UnitX())
                  .isApprox(0.6 * material.color));
  material.texture = Texture::kStripes;
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(0.35, 0.1, 0), up).isApprox(0.6 * material.color));
  EXPECT_TRUE(surfaceAlbedo(material, Vector3(0.35, 0.35, 0), up).isApprox(0.6 * material.color));
  material.texture = Texture::kNoise;
  double lo = 1.0, hi = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double factor = surfaceAlbedo(material, Vector3(0.037 * i, 0.011 * i, 0), up).x() / 0.5;
    lo = std::min(lo, factor);
    hi = std::max(hi, factor);
  }
  EXPECT_GE(lo, 0.6);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(hi - lo, 0.1);  // it varies
}

TEST(CameraShadingTest, DomainRandomizationIsDeterministicAndBounded) {
  std::mt19937_64 rng_a(5), rng_b(5);
  const DomainRandomization a = sampleDomainRandomization(rng_a);
  const DomainRandomization b = sampleDomainRandomization(rng_b);
  EXPECT_TRUE(a.light_direction.isApprox(b.light_direction));
  EXPECT_EQ(a.material_seed, b.material_seed);
  EXPECT_LT(a.light_direction.z(), 0.0);  // from above
  EXPECT_GE(a.ambient, 0.15);
  EXPECT_LE(a.noise_sigma, 0.03);
  Material material;
  material.color = Vector3(0.9, 0.5, 0.0);
  for (std::size_t index = 0; index < 50; ++index) {
    const Material varied = randomizedMaterial(material, index, a);
    EXPECT_TRUE((varied.color.array() >= 0.0).all() && (varied.color.array() <= 1.0).all());
    EXPECT_GE(varied.texture_scale_m, 0.5 * material.texture_scale_m - 1e-12);
    EXPECT_LE(varied.texture_scale_m, 2.0 * material.texture_scale_m + 1e-12);
    EXPECT_TRUE(randomizedMaterial(material, index, a).color.isApprox(varied.color));
  }
  // The defaults leave a material as it is.
  const Material same = randomizedMaterial(material, 3, DomainRandomization{});
  EXPECT_TRUE(same.color.isApprox(material.color));
  EXPECT_DOUBLE_EQ(same.texture_scale_m, material.texture_scale_m);
  EXPECT_EQ(same.texture, material.texture);
}

std::string backendName(const ::testing::TestParamInfo<RayCasterBackend>& info) {
  return info.param == RayCasterBackend::kEmbree ? "embree" : "bvh";
}

class CameraTest : public ::testing::TestWithParam<RayCasterBackend> {
 protected:
  std::unique_ptr<RayCaster> casterOf(const World& world) const {
    return makeRayCaster(buildWorldMesh(world), GetParam());
  }
};

TEST_P(CameraTest, WallShowsItsColourAcrossItsProjection) {
  World world = parseWorld(kWallWorld, "wall.yaml");
  world.materials[0].color = Vector3(0.8, 0.25, 0.1);
  const auto caster = casterOf(world);
  CameraConfig config;
  config.noise_sigma = 0.0;
  config.light_direction = Vector3(1.0, 0.0, -1.0);  // onto the wall's face at 45 deg
  const Pose3 T_world_base = makePose3(Vector3(2.0, 5.0, 0.0), 0.0, 0.0, 0.0);
  std::mt19937_64 rng(3);
  const CameraFrame frame = renderCamera(*caster, world, T_world_base, config, 4.5, rng);
  EXPECT_DOUBLE_EQ(frame.stamp_s, 4.5);
  ASSERT_EQ(frame.rgb.size(), 320u * 240u * 3u);
  EXPECT_TRUE(frame.ramp_boxes.empty());

  const double light = config.ambient + std::sqrt(0.5);
  const Vector3 wall = world.materials[0].color * light;
  // The face's corners: (5.95, 2..8, 0..2.5); its rectangle, shrunk by a pixel for the edges.
  const Vector2 top_left = *project(config, T_world_base, Vector3(5.95, 8.0, 2.5));
  const Vector2 bottom_right = *project(config, T_world_base, Vector3(5.95, 2.0, 0.0));
  int checked = 0;
  for (int y = 0; y < frame.height; ++y) {
    for (int x = 0; x < frame.width; ++x) {
      if (x < top_left.x() + 1 || x > bottom_right.x() - 1 || y < top_left.y() + 1 ||
          y > bottom_right.y() - 1) {
        continue;
      }
      const std::uint8_t* pixel = &frame.rgb[3 * static_cast<std::size_t>(y * frame.width + x)];
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(pixel[c], srgbByte(wall[c]), 1) << "pixel " << x << ", " << y << " c " << c;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 320 * 150);  // the wall fills the width down to the floor at row ~179

  // With noise, the wall's pixels scatter around its colour by noise_sigma.
  config.noise_sigma = 0.02;
  const CameraFrame noisy = renderCamera(*caster, world, T_world_base, config, 4.5, rng);
  double sum = 0.0, sum_squares = 0.0;
  const int rows = 150;
  for (std::size_t i = 0; i < static_cast<std::size_t>(rows * frame.width); ++i) {
    const double error = noisy.rgb[3 * i] - srgbLevel(wall[0]);
    sum += error;
    sum_squares += error * error;
  }
  const double n = rows * frame.width;
  EXPECT_NEAR(sum / n, 0.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum_squares / n), 0.02 * 255.0, 0.2);
}

TEST_P(CameraTest, RampBoxMatchesTheProjectedRampAt320And640) {
  const World world = parseWorld(rampWorld(), "ramp.yaml");
  const auto caster = casterOf(world);
  const std::vector<Vector3> corners{{4, 4.25, 0}, {4, 5.75, 0}, {8, 4.25, 0.5}, {8, 5.75, 0.5}};
  for (const auto& [width, height] : {std::pair{320, 240}, std::pair{640, 480}}) {
    const CameraConfig config = rampCamera(width, height);
    Vector2 lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const Vector3& corner : corners) {
      const Vector2 pixel = *project(config, kBehindRampFoot, corner);
      ASSERT_TRUE(pixel.x() > 0 && pixel.y() > 0 && pixel.x() < width - 1 &&
                  pixel.y() < height - 1) << "the ramp must be fully in view";
      lo = lo.cwiseMin(pixel);
      hi = hi.cwiseMax(pixel);
    }
    std::mt19937_64 rng(9);
    const CameraFrame frame = renderCamera(*caster, world, kBehindRampFoot, config, 0.0, rng);
    ASSERT_EQ(frame.rgb.size(), static_cast<std::size_t>(width * height * 3));
    ASSERT_EQ(frame.ramp_boxes.size(), 1u) << width << "x" << height;
    const RampBox& box = frame.ramp_boxes[0];
    EXPECT_EQ(box.ramp, 0);
    EXPECT_NEAR(box.x_min, lo.x(), 2.0) << width;
    EXPECT_NEAR(box.y_min, lo.y(), 2.0) << width;
    EXPECT_NEAR(box.x_max, hi.x(), 2.0) << width;
    EXPECT_NEAR(box.y_max, hi.y(), 2.0) << width;
    EXPECT_GE(box.visible_pixels, kMinRampBoxPixels);
    // A trapezoid: more than half its bounding box, less than all of it.
    const double area = (box.x_max - box.x_min + 1.0) * (box.y_max - box.y_min + 1.0);
    EXPECT_GT(box.visible_pixels, 0.5 * area);
    EXPECT_LT(box.visible_pixels, area);
  }
}

TEST_P(CameraTest, NoRampBoxBehindTheCameraOrBehindAWall) {
  const World open = parseWorld(rampWorld(), "ramp.yaml");
  const CameraConfig config = rampCamera(320, 240);
  std::mt19937_64 rng(2);
  const Pose3 facing_away = makePose3(Vector3(1.0, 5.0, 0.0), 0.0, 0.0, M_PI);
  EXPECT_TRUE(renderCamera(*casterOf(open), open, facing_away, config, 0.0, rng)
                  .ramp_boxes.empty());
  const World walled =
      parseWorld(rampWorld("walls:\n  - {level: 0, points: [[3, 3], [3, 7]]}\n"), "walled.yaml");
  EXPECT_TRUE(renderCamera(*casterOf(walled), walled, kBehindRampFoot, config, 0.0, rng)
                  .ramp_boxes.empty());
}

TEST_P(CameraTest, FramesAreDeterministicForASeed) {
  const World world = parseWorld(rampWorld(), "ramp.yaml");
  const auto caster = casterOf(world);
  const CameraConfig config = rampCamera(320, 240);
  std::mt19937_64 rng_a(42), rng_b(42), rng_c(43);
  const CameraFrame a = renderCamera(*caster, world, kBehindRampFoot, config, 0.0, rng_a);
  const CameraFrame b = renderCamera(*caster, world, kBehindRampFoot, config, 0.0, rng_b);
  const CameraFrame c = renderCamera(*caster, world, kBehindRampFoot, config, 0.0, rng_c);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_NE(a.rgb, c.rgb);
  // One draw per pixel.
  std::mt19937_64 reference(42);
  reference.discard(320 * 240);
  EXPECT_EQ(rng_a(), reference());

  // Without noise the seed does not matter; with a randomization the image changes.
  CameraConfig quiet = config;
  quiet.noise_sigma = 0.0;
  std::mt19937_64 rng_d(1), rng_e(2);
  const CameraFrame d = renderCamera(*caster, world, kBehindRampFoot, quiet, 0.0, rng_d);
  EXPECT_EQ(d.rgb, renderCamera(*caster, world, kBehindRampFoot, quiet, 0.0, rng_e).rgb);
  std::mt19937_64 rng_r(8);
  const DomainRandomization randomization = sampleDomainRandomization(rng_r);
  const CameraFrame r =
      renderCamera(*caster, world, kBehindRampFoot, quiet, 0.0, rng_d, &randomization);
  EXPECT_NE(d.rgb, r.rgb);
  EXPECT_EQ(r.ramp_boxes.size(), 1u);  // geometry, not looks
}

TEST_P(CameraTest, RejectsAMaterialTheWorldLacks) {
  const World world = parseWorld(rampWorld(), "ramp.yaml");
  std::vector<Triangle> triangles = buildWorldMesh(world);
  for (Triangle& triangle : triangles) triangle.material = 7;
  const auto caster = makeRayCaster(std::move(triangles), GetParam());
  std::mt19937_64 rng(1);
  EXPECT_THROW(renderCamera(*caster, world, kBehindRampFoot, rampCamera(32, 24), 0.0, rng),
               std::out_of_range);
}

// Not a check: prints the render time for the report (median of several frames, one core).
TEST_P(CameraTest, PrintsRenderTime) {
  const World world = parseWorld(rampWorld("walls:\n  - {level: 0, points: [[0.5, 0.5], "
                                           "[11.5, 0.5], [11.5, 9.5], [0.5, 9.5], [0.5, 0.5]]}\n"),
                                 "room.yaml");
  const auto caster = casterOf(world);
  const char* backend = GetParam() == RayCasterBackend::kEmbree ? "embree" : "bvh";
  for (const auto& [width, height] : {std::pair{320, 240}, std::pair{640, 480}}) {
    const double ms = medianRenderMs(*caster, world, rampCamera(width, height), 9);
    std::printf("[ timing ] %s %dx%d: %.2f ms median\n", backend, width, height, ms);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, CameraTest,
                         ::testing::Values(RayCasterBackend::kEmbree, RayCasterBackend::kBvh),
                         backendName);

}  // namespace
}  // namespace mlm::sim
