// RampDetector/ours: the camera's ramp detector on one 320 x 240 frame of a held-out
// randomised world, on one thread (cv::setNumThreads(1)), split into its stages: the resize
// to the network's input, the network alone, and the whole of detect() with decoding and NMS,
// the network run on the image and its mirror (the default) or once (single_pass). The
// issue's bound is 8 ms median for the whole.
// RampFusion/ours: one box (the ground truth's) measured with the 3D LiDAR's scan
// (fuseRampDetection) in tests/ramp_scene.hpp's room, from a ramp's foot and from its platform
// looking down; there a level's height within reach of the points makes it look for that
// floor in the scan too.
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/random_world.hpp"

#include "../tests/ramp_scene.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

namespace {

using namespace mlm;

const char* kModel = MLM_SOURCE_DIR "/models/ramp_detector.onnx";

// The first view of world 900000 (beyond every seed the model was trained or tested on).
const sim::CameraFrame& benchFrame() {
  static const sim::CameraFrame frame = [] {
    const sim::World world = sim::randomRampWorld(900000);
    const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
    const sim::CameraView view = sim::randomCameraViews(world, 900000, 1).at(0);
    sim::CameraConfig config;
    config.mount_height_m = view.mount_height_m;
    config.mount_pitch_deg = view.mount_pitch_deg;
    std::mt19937_64 rng(1);
    return sim::renderCamera(*caster, world, view.T_world_base, config, 0.0, rng);
  }();
  return frame;
}

leader::RgbImageView view(const sim::CameraFrame& frame) {
  return {frame.width, frame.height, frame.rgb.data(), frame.rgb.size()};
}

void BM_RampDetectorInput(benchmark::State& state) {
  const sim::CameraFrame& frame = benchFrame();
  for (auto _ : state) benchmark::DoNotOptimize(leader::detectorInput(view(frame), "bench"));
}

void BM_RampDetectorForward(benchmark::State& state) {
  cv::setNumThreads(1);
  leader::RampDetector detector({kModel});
  const std::vector<std::uint8_t> input = leader::detectorInput(view(benchFrame()), "bench");
  for (auto _ : state) benchmark::DoNotOptimize(detector.forward(input));
}

void BM_RampDetectorDetect(benchmark::State& state) {
  cv::setNumThreads(1);
  leader::RampDetectorConfig config{kModel};
  config.mirror_test = state.range(0) != 0;
  leader::RampDetector detector(config);
  const sim::CameraFrame& frame = benchFrame();
  std::size_t found = 0;
  for (auto _ : state) found = detector.detect(view(frame), "bench").size();
  state.counters["detections"] = static_cast<double>(found);
}

void fuse(benchmark::State& state, const test::RampScene& scene, const leader::KnownFloors& floors) {
  bool accepted = false;
  for (auto _ : state) {
    const leader::RampFusionResult result =
        leader::fuseRampDetection(scene.rampBox(), scene.camera, scene.T_map_optical, scene.points, floors, {});
    accepted = result.accepted;
    benchmark::DoNotOptimize(result.ramp.foot);
  }
  state.counters["accepted"] = accepted ? 1.0 : 0.0;
  state.counters["scan_points"] = static_cast<double>(scene.points.size());
}

void BM_RampFusionFromFoot(benchmark::State& state) {
  static const test::RampScene scene(makePose3(Vector3(2.0, 6.2, 0.0), 0, 0, 0.05));
  fuse(state, scene, {0.0, {0.8}});
}

void BM_RampFusionFromAbove(benchmark::State& state) {
  static const test::RampScene scene(makePose3(Vector3(13.0, 6.0, 0.8), 0, 0, M_PI));
  fuse(state, scene, {0.8, {0.0, 0.4}});
}

}  // namespace

BENCHMARK(BM_RampFusionFromFoot)->Name("RampFusion/ours/from_foot")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampFusionFromAbove)->Name("RampFusion/ours/from_above")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorInput)->Name("RampDetector/ours/input_320x240")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorForward)->Name("RampDetector/ours/network")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorDetect)->Name("RampDetector/ours/detect_320x240")->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorDetect)->Name("RampDetector/ours/detect_320x240_single_pass")->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
