#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/sim/camera.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace mlm::leader {
namespace {

using test::has;
using test::inputErrorOf;

const std::string kModel = MLM_SOURCE_DIR "/models/ramp_detector.onnx";
const std::string kCheckImage = MLM_SOURCE_DIR "/models/ramp_detector_check.ppm";
const std::string kCheckOutput = MLM_SOURCE_DIR "/models/ramp_detector_check.txt";
const std::string kOneChannelModel = MLM_SOURCE_DIR "/tests/data/ramp_detector_1ch.onnx";

std::string tempFile(const std::string& name, const std::string& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// The same input through OpenCV as through PyTorch (models/train_ramp_detector.py wrote its
// output for this image beside the model).
TEST(RampDetector, OpenCvGivesPyTorchsOutput) {
  const cv::Mat bgr = cv::imread(kCheckImage, cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty()) << kCheckImage;
  ASSERT_EQ(bgr.cols, kDetectorInputWidth);
  ASSERT_EQ(bgr.rows, kDetectorInputHeight);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const std::vector<std::uint8_t> input(rgb.datastart, rgb.dataend);
  std::ifstream file(kCheckOutput);
  std::vector<float> expected;
  for (float v; file >> v;) expected.push_back(v);
  ASSERT_EQ(expected.size(), static_cast<std::size_t>(kDetectorChannels * kDetectorGridHeight *
                                                      kDetectorGridWidth));
  RampDetector detector({kModel});
  const std::vector<float> output = detector.forward(input);
  ASSERT_EQ(output.size(), expected.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < output.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(output[i] - expected[i])));
  }
  EXPECT_LT(worst, 1e-3);
}

// A ramp seen from behind its foot, in a world the model never saw: found, its box on the truth.
TEST(RampDetector, FindsARampInAnUnseenWorld) {
  const sim::World world = sim::parseWorld(R"(
name: ramp
materials:
  - {name: concrete, color: [0.55, 0.55, 0.52], texture: noise, texture_scale_m: 0.4}
  - {name: painted, color: [0.35, 0.45, 0.6]}
levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [16, 0], [16, 12], [0, 12]], material: concrete}
  - {id: 1, height_m: 0.8, outline: [[11, 0], [16, 0], [16, 12], [11, 12]], thickness_m: 0.8,
     material: concrete}
ramps:
  - {name: r, from_level: 0, to_level: 1, start: [6, 6], end: [11, 6], width_m: 1.6,
     material: painted}
walls:
  - {level: 0, height_m: 3.0, points: [[0, 0], [16, 0], [16, 12], [0, 12], [0, 0]]}
robots:
  - {name: f, kind: follower, start: [1, 1, 0], route: [[2, 1]]}
)", "test");
  const auto caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  sim::CameraConfig config;
  std::mt19937_64 rng(3);
  const sim::CameraFrame frame = sim::renderCamera(
      *caster, world, makePose3(Vector3(2.0, 6.3, 0.0), 0.0, 0.0, -0.05), config, 0.0, rng);
  ASSERT_EQ(frame.ramp_boxes.size(), 1u);
  const sim::RampBox& truth = frame.ramp_boxes[0];
  RampDetector detector({kModel});
  const std::vector<RampDetection> found =
      detector.detect({frame.width, frame.height, frame.rgb.data(), frame.rgb.size()}, "frame");
  ASSERT_FALSE(found.empty());
  const RampDetection box{static_cast<double>(truth.x_min), static_cast<double>(truth.y_min),
                          truth.x_max + 1.0, truth.y_max + 1.0, 1.0};
  EXPECT_GT(boxIou(found[0], box), 0.6);
  EXPECT_GT(found[0].score, 0.5);
}

TEST(RampDetector, RejectsAMissingCorruptOrMisshapenModel) {
  EXPECT_TRUE(has(inputErrorOf([] { RampDetector({"/nonexistent/ramps.onnx"}); }),
                  "/nonexistent/ramps.onnx: cannot open"));
  const std::string corrupt = tempFile("mlm_corrupt_ramps.onnx", "this is not a protobuf\x01\x02");
  EXPECT_TRUE(has(inputErrorOf([&] { RampDetector({corrupt}); }),
                  corrupt + ": not an ONNX model OpenCV can load"));
  // The first half of the real model: a truncated download.
  std::ifstream real(kModel, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(real)), {});
  const std::string truncated = tempFile("mlm_truncated_ramps.onnx", bytes.substr(0, bytes.size() / 2));
  EXPECT_TRUE(has(inputErrorOf([&] { RampDetector({truncated}); }), truncated + ": "));
  EXPECT_TRUE(has(inputErrorOf([] { RampDetector({kOneChannelModel}); }),
                  kOneChannelModel + ": the model does not take a 1x3x120x160 input"));
  RampDetectorConfig config{kModel};
  config.score_threshold = 1.5;
  EXPECT_TRUE(has(inputErrorOf([&] { RampDetector{config}; }), "score_threshold"));
}

TEST(RampDetector, RejectsEmptyAndMisencodedImages) {
  RampDetector detector({kModel});
  const std::vector<std::uint8_t> bytes(320 * 240 * 3, 128);
  EXPECT_TRUE(has(inputErrorOf([&] { detector.detect({0, 0, nullptr, 0}, "/leader/camera"); }),
                  "/leader/camera: empty image (0 x 0 px)"));
  // A mono8 image sent as if it were rgb8.
  EXPECT_TRUE(has(inputErrorOf([&] {
                    detector.detect({320, 240, bytes.data(), 320 * 240}, "/leader/camera");
                  }),
                  "/leader/camera: 76800 bytes for a 320 x 240 RGB image, which needs 230400"));
  // A plain grey image is no ramp, and the detector goes on after the errors.
  EXPECT_TRUE(detector.detect({320, 240, bytes.data(), bytes.size()}, "grey").empty());
}

std::vector<float> emptyOutput() {
  return std::vector<float>(kDetectorChannels * kDetectorGridHeight * kDetectorGridWidth, -10.0f);
}

void setCell(std::vector<float>& out, int gx, int gy, float logit, double l, double t, double r,
             double b) {
  const auto at = [&](int c) -> float& {
    return out[(c * kDetectorGridHeight + gy) * kDetectorGridWidth + gx];
  };
  at(0) = logit;
  at(1) = static_cast<float>(std::log(l));
  at(2) = static_cast<float>(std::log(t));
  at(3) = static_cast<float>(std::log(r));
  at(4) = static_cast<float>(std::log(b));
}

TEST(DecodeDetections, BoxesComeFromPeaksInImagePixels) {
  std::vector<float> out = emptyOutput();
  // Cell (5, 4): centre at (44, 36) input px; 2 cells left, 1 up, 3 right, 1.5 down.
  setCell(out, 5, 4, 2.0f, 2.0, 1.0, 3.0, 1.5);
  setCell(out, 6, 4, 1.0f, 3.0, 1.0, 2.0, 1.5);  // its neighbour, lower: no second box
  const std::vector<RampDetection> found = decodeDetections(out.data(), 2.0, 2.0, {});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].x_min, (44 - 16) * 2.0, 1e-4);
  EXPECT_NEAR(found[0].y_min, (36 - 8) * 2.0, 1e-4);
  EXPECT_NEAR(found[0].x_max, (44 + 24) * 2.0, 1e-4);
  EXPECT_NEAR(found[0].y_max, (36 + 12) * 2.0, 1e-4);
  EXPECT_NEAR(found[0].score, 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
}

// The mirrored input's output of the same box, put back in place, is that box again; a box the
// mirror does not see is kept at half its probability.
TEST(MirroredOutputAverage, PutsTheMirrorsCellsAndEdgesBackInPlace) {
  std::vector<float> out = emptyOutput();
  std::vector<float> mirrored = emptyOutput();
  setCell(out, 5, 4, 2.0f, 2.0, 1.0, 3.0, 1.5);
  setCell(mirrored, kDetectorGridWidth - 1 - 5, 4, 2.0f, 3.0, 1.0, 2.0, 1.5);
  setCell(out, 15, 10, 3.0f, 1.0, 1.0, 1.0, 1.0);
  const std::vector<float> average = mirroredOutputAverage(out, mirrored);
  ASSERT_EQ(average.size(), out.size());
  const std::vector<RampDetection> alone = decodeDetections(out.data(), 1.0, 1.0, {});
  RampDetectorConfig low;
  low.score_threshold = 0.3;
  const std::vector<RampDetection> both = decodeDetections(average.data(), 1.0, 1.0, low);
  ASSERT_EQ(alone.size(), 2u);
  ASSERT_EQ(both.size(), 2u);
  const RampDetection& same = both[0].x_min < 60 ? both[0] : both[1];
  const RampDetection& half = both[0].x_min < 60 ? both[1] : both[0];
  const RampDetection& first = alone[0].x_min < 60 ? alone[0] : alone[1];
  EXPECT_NEAR(same.x_min, first.x_min, 1e-4);
  EXPECT_NEAR(same.x_max, first.x_max, 1e-4);
  EXPECT_NEAR(same.y_min, first.y_min, 1e-4);
  EXPECT_NEAR(same.y_max, first.y_max, 1e-4);
  EXPECT_NEAR(same.score, first.score, 1e-6);
  // The empty output's cells hold a logit of -10 (emptyOutput): the mean with ~0.
  EXPECT_NEAR(half.score, 0.5 * (1.0 / (1.0 + std::exp(-3.0)) + 1.0 / (1.0 + std::exp(10.0))), 1e-6);
}

TEST(DecodeDetections, SuppressesOverlapsKeepsSeparateRampsAndSurvivesNan) {
  std::vector<float> out = emptyOutput();
  setCell(out, 4, 7, 3.0f, 2.0, 2.0, 2.0, 2.0);
  setCell(out, 6, 7, 2.0f, 3.0, 2.0, 1.5, 2.0);   // a second peak on the same ramp
  setCell(out, 16, 7, 1.0f, 2.0, 2.0, 2.0, 2.0);  // another ramp
  out[(1 * kDetectorGridHeight + 2) * kDetectorGridWidth + 2] = std::numeric_limits<float>::quiet_NaN();
  out[2 * kDetectorGridWidth + 2] = std::numeric_limits<float>::quiet_NaN();
  setCell(out, 10, 0, 4.0f, 1.0, 1.0, 1.0, 1.0);
  out[(3 * kDetectorGridHeight + 0) * kDetectorGridWidth + 10] = 1e30f;  // a wild width
  const std::vector<RampDetection> found = decodeDetections(out.data(), 1.0, 1.0, {});
  ASSERT_EQ(found.size(), 3u);
  EXPECT_NEAR(found[0].x_max, kDetectorInputWidth, 1e-9);  // clamped to the image
  EXPECT_NEAR(found[1].score, 1.0 / (1.0 + std::exp(-3.0)), 1e-6);
  EXPECT_NEAR(found[2].score, 1.0 / (1.0 + std::exp(-1.0)), 1e-6);
  RampDetectorConfig one;
  one.max_detections = 1;
  EXPECT_EQ(decodeDetections(out.data(), 1.0, 1.0, one).size(), 1u);
}

}  // namespace
}  // namespace mlm::leader
