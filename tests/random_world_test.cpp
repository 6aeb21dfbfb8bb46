#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/random_world.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mlm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(RandomRampWorld, RampsStayWithinTheirLimitsAndEndOnTheirPlatforms) {
  int ramps = 0, worlds_without = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const World world = randomRampWorld(seed);
    ASSERT_EQ(world.levels.size(), world.ramps.size() + 1) << "seed " << seed;
    worlds_without += world.ramps.empty() ? 1 : 0;
    for (const RampSpec& ramp : world.ramps) {
      ++ramps;
      const LevelSpec* from = world.findLevel(ramp.from_level);
      const LevelSpec* to = world.findLevel(ramp.to_level);
      ASSERT_NE(from, nullptr);
      ASSERT_NE(to, nullptr);
      const double slope_deg = ramp.slopeRad(from->height_m, to->height_m) / kDeg;
      EXPECT_GE(slope_deg, 5.0 - 1e-9) << "seed " << seed;
      EXPECT_LE(slope_deg, 15.0 + 1e-9) << "seed " << seed;
      EXPECT_GE(ramp.width_m, 0.8);
      EXPECT_LE(ramp.width_m, 2.5);
      EXPECT_LE(to->height_m, 2.0 + 1e-9);
      // The top edge lies on the platform's edge facing the ramp.
      const double x0 = to->outline[0].x(), x1 = to->outline[1].x();
      EXPECT_TRUE(std::abs(ramp.end.x() - x0) < 1e-9 || std::abs(ramp.end.x() - x1) < 1e-9);
      EXPECT_GT(ramp.start.y() - ramp.width_m / 2, to->outline[0].y() - 1e-9);
    }
  }
  // About 85 % of the worlds have ramps, and some have two.
  EXPECT_GT(ramps, 200);
  EXPECT_GT(worlds_without, 10);
  EXPECT_LT(worlds_without, 60);
}

TEST(RandomRampWorld, IsDeterministicInItsSeed) {
  const World a = randomRampWorld(42), b = randomRampWorld(42), c = randomRampWorld(43);
  ASSERT_EQ(a.ramps.size(), b.ramps.size());
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (std::size_t i = 0; i < a.boxes.size(); ++i) {
    EXPECT_EQ(a.boxes[i].center, b.boxes[i].center);
  }
  EXPECT_NE(a.levels[0].outline[2], c.levels[0].outline[2]);
}

// Views keep clear of everything, and most of those meant to face a ramp show one.
TEST(RandomCameraViews, StandClearAndMostlyShowARamp) {
  int frames = 0, with_ramp = 0;
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const World world = randomRampWorld(seed);
    const auto caster = makeRayCaster(buildWorldMesh(world));
    const std::vector<CameraView> views = randomCameraViews(world, seed, 10);
    ASSERT_EQ(views.size(), 10u) << "seed " << seed;
    std::mt19937_64 rng(seed);
    for (const CameraView& view : views) {
      const Vector3 p = view.T_world_base.translation();
      // Nothing within 0.3 m around the camera's foot, on its own floor.
      for (int k = 0; k < 16; ++k) {
        const double a = k * M_PI / 8;
        const auto hit = caster->cast(p + Vector3(0, 0, 0.3), Vector3(std::cos(a), std::sin(a), 0.0),
                                      0.3);
        EXPECT_FALSE(hit.has_value()) << "seed " << seed << " view at " << p.transpose();
      }
      CameraConfig config;
      config.width = 80;
      config.height = 60;
      config.mount_height_m = view.mount_height_m;
      config.mount_pitch_deg = view.mount_pitch_deg;
      const CameraFrame frame = renderCamera(*caster, world, view.T_world_base, config, 0.0, rng);
      ++frames;
      with_ramp += frame.ramp_boxes.empty() ? 0 : 1;
    }
  }
  EXPECT_GT(with_ramp, frames * 4 / 10);
  EXPECT_LT(with_ramp, frames * 9 / 10);
}

}  // namespace
}  // namespace mlm::sim
