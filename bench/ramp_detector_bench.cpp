// RampDetector/ours: the camera's ramp detector on one 320 x 240 frame of a held-out
// randomised world, on one thread (cv::setNumThreads(1)), split into its stages: the resize
// to the network's input, the network alone, and the whole of detect() with decoding and NMS,
// the network run on the image and its mirror (the default) or once (single_pass). The
// issue's bound is 8 ms median for the whole.
// RampFusion/ours: one box measured with the 3D LiDAR's scan (fuseRampDetection), from a
// ramp's foot and from its platform looking down; there a level's height within reach of the
// points makes it look for that floor in the scan too.
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/random_world.hpp"
#include "multilevel_mapping/sim/world.hpp"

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

// A 0.8 m platform from x = 11 and a 1.6 m wide ramp up to it from (6, 6), as in
// ramp_fusion_test; the camera's ground-truth box and the 3D LiDAR's scan from `T_world_base`.
struct FusionScene {
  leader::PinholeCamera camera;
  Pose3 T_map_optical;
  std::vector<Eigen::Vector3f> points;
  leader::RampDetection box;

  explicit FusionScene(const Pose3& T_world_base) {
    const sim::World world = sim::parseWorld(R"(
name: fusion
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [16, 0], [16, 12], [0, 12]]}
  - {id: 1, height_m: 0.8, outline: [[11, 0], [16, 0], [16, 12], [11, 12]], thickness_m: 0.8}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [6, 6], end: [11, 6], width_m: 1.6}
walls:
  - {level: 0, height_m: 3.0, points: [[0, 0], [16, 0], [16, 12], [0, 12], [0, 0]]}
robots:
  - {name: f, kind: follower, start: [1, 1, 0], route: [[2, 1]]}
)", "bench");
    const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
    const sim::CameraConfig camera_config;
    const sim::CameraIntrinsics K = sim::intrinsics(camera_config);
    camera = {K.width, K.height, K.fx, K.fy, K.cx, K.cy};
    T_map_optical = T_world_base * sim::cameraOpticalInBase(camera_config);
    std::mt19937_64 rng(5);
    const sim::CameraFrame frame = sim::renderCamera(*caster, world, T_world_base, camera_config, 0.0, rng);
    const sim::RampBox& b = frame.ramp_boxes.at(0);
    box = {double(b.x_min), double(b.y_min), b.x_max + 1.0, b.y_max + 1.0, 0.9};
    const sim::Lidar3dConfig lidar;
    const sim::Scan3d scan = sim::simulateScan3d(*caster, T_world_base, lidar, world.materials, 0.0, rng);
    const Pose3 T_world_lidar = T_world_base * Eigen::Translation3d(0, 0, lidar.mount_height_m);
    for (const Eigen::Vector3f& p : scan.points_in_lidar) {
      points.push_back((T_world_lidar * p.cast<double>()).cast<float>());
    }
  }
};

void fuse(benchmark::State& state, const FusionScene& scene, const leader::KnownFloors& floors) {
  bool accepted = false;
  for (auto _ : state) {
    const leader::RampFusionResult result =
        leader::fuseRampDetection(scene.box, scene.camera, scene.T_map_optical, scene.points, floors, {});
    accepted = result.accepted;
    benchmark::DoNotOptimize(result.ramp.foot);
  }
  state.counters["accepted"] = accepted ? 1.0 : 0.0;
  state.counters["scan_points"] = static_cast<double>(scene.points.size());
}

void BM_RampFusionFromFoot(benchmark::State& state) {
  static const FusionScene scene(makePose3(Vector3(2.0, 6.2, 0.0), 0, 0, 0.05));
  fuse(state, scene, {0.0, {0.8}});
}

void BM_RampFusionFromAbove(benchmark::State& state) {
  static const FusionScene scene(makePose3(Vector3(13.0, 6.0, 0.8), 0, 0, M_PI));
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
