// RampDetector/ours: the camera's ramp detector on one 320 x 240 frame of a held-out
// randomised world, on one thread (cv::setNumThreads(1)), split into its stages: the resize
// to the network's input, the network alone, and the whole of detect() with decoding and NMS.
// The bound is 8 ms median for the whole.
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/random_world.hpp"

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
  leader::RampDetector detector({kModel});
  const sim::CameraFrame& frame = benchFrame();
  std::size_t found = 0;
  for (auto _ : state) found = detector.detect(view(frame), "bench").size();
  state.counters["detections"] = static_cast<double>(found);
}

}  // namespace

BENCHMARK(BM_RampDetectorInput)->Name("RampDetector/ours/input_320x240")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorForward)->Name("RampDetector/ours/network")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampDetectorDetect)->Name("RampDetector/ours/detect_320x240")->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
