// The ramp detector's frames: world seed -> randomised world -> camera views -> rendered,
// domain-randomised images with their ground-truth ramp boxes. Shared by mlm_ramp_dataset
// (training data) and mlm_ramp_eval (held-out test figures), so both see the same frames.
#pragma once

#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/random_world.hpp"
#include "multilevel_mapping/sim/ray_caster.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

namespace mlm::tools {

/// A box counts in the figures only when the ramp shows at least this many pixels (of 320 x
/// 240) and its box is at least kMinScoredBoxSidePx on each side: a smaller one is "difficult"
/// as in PASCAL VOC, neither a miss when not found nor a false detection when found.
constexpr int kMinScoredRampPixels = 300;
constexpr int kMinScoredBoxSidePx = 12;

inline bool scoredBox(const sim::RampBox& box) {
  return box.visible_pixels >= kMinScoredRampPixels &&
         box.x_max - box.x_min + 1 >= kMinScoredBoxSidePx &&
         box.y_max - box.y_min + 1 >= kMinScoredBoxSidePx;
}

/// Reads `--name value` options into their `values` handlers and `--name` ones into `flags`.
/// Throws InputError on an unknown option, a missing value, or a value a handler could not
/// read as a number (std::logic_error from std::stoi and its kin).
inline void parseOptions(int argc, char** argv,
                         const std::map<std::string, std::function<void(const std::string&)>>& values,
                         const std::map<std::string, std::function<void()>>& flags = {}) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (const auto flag = flags.find(arg); flag != flags.end()) {
      flag->second();
      continue;
    }
    const auto handler = values.find(arg);
    if (handler == values.end()) throw InputError(arg + ": unknown option");
    if (i + 1 >= argc) throw InputError(arg + ": needs a value");
    try {
      handler->second(argv[++i]);
    } catch (const std::logic_error&) {
      throw InputError(arg + ": not a number: " + argv[i]);
    }
  }
}

/// The leader's camera (config/sim.yaml) at a view's mount.
inline sim::CameraConfig frameCamera(const sim::CameraView& view) {
  sim::CameraConfig config;
  config.width = 320;
  config.height = 240;
  config.horizontal_fov_deg = 57.0;
  config.max_range_m = 20.0;
  config.mount_height_m = view.mount_height_m;
  config.mount_pitch_deg = view.mount_pitch_deg;
  return config;
}

/// What a frame was rendered from: the world, its ray caster and the view.
struct FrameScene {
  const sim::World& world;
  const sim::RayCaster& caster;
  const sim::CameraView& view;
};

/// Calls `use(frame, view_index, scene)` for `views` frames of world `seed`, each under its own
/// domain randomisation; deterministic in seed.
inline void renderWorldScenes(
    std::uint64_t seed, int views,
    const std::function<void(const sim::CameraFrame&, int, const FrameScene&)>& use) {
  const sim::World world = sim::randomRampWorld(seed);
  const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  const std::vector<sim::CameraView> camera_views = sim::randomCameraViews(world, seed, views);
  std::mt19937_64 rng(seed ^ 0xD1B54A32D192ED03ull);
  for (std::size_t i = 0; i < camera_views.size(); ++i) {
    sim::DomainRandomization randomization = sim::sampleDomainRandomization(rng);
    randomization.material_seed = rng();
    const sim::CameraFrame frame =
        sim::renderCamera(*caster, world, camera_views[i].T_world_base,
                          frameCamera(camera_views[i]), 0.0, rng, &randomization);
    use(frame, static_cast<int>(i), FrameScene{world, *caster, camera_views[i]});
  }
}

/// renderWorldScenes without the scene.
inline void renderWorldFrames(std::uint64_t seed, int views,
                              const std::function<void(const sim::CameraFrame&, int)>& use) {
  renderWorldScenes(seed, views, [&](const sim::CameraFrame& frame, int view, const FrameScene&) {
    use(frame, view);
  });
}

}  // namespace mlm::tools
