#include "multilevel_mapping/leader/ramp_detector.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace mlm::leader {
namespace {

std::string shapeText(const cv::Mat& blob) {
  std::string text;
  for (int d = 0; d < blob.dims; ++d) text += (d ? "x" : "") + std::to_string(blob.size[d]);
  return text.empty() ? "empty" : text;
}

cv::Mat inputBlob(const std::vector<std::uint8_t>& input) {
  const cv::Mat image(kDetectorInputHeight, kDetectorInputWidth, CV_8UC3,
                      const_cast<std::uint8_t*>(input.data()));
  // Scaled to [0, 1], channel-major, the channels kept in R, G, B order as in training.
  return cv::dnn::blobFromImage(image, 1.0 / 255.0, cv::Size(), cv::Scalar(), false, false,
                                CV_32F);
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

std::vector<std::uint8_t> detectorInput(const RgbImageView& image, const std::string& source) {
  if (image.width <= 0 || image.height <= 0) {
    throw InputError(source + ": empty image (" + std::to_string(image.width) + " x " +
                     std::to_string(image.height) + " px)");
  }
  const std::size_t expected = static_cast<std::size_t>(image.width) * image.height * 3;
  if (image.data == nullptr || image.size != expected) {
    throw InputError(source + ": " + std::to_string(image.size) + " bytes for a " +
                     std::to_string(image.width) + " x " + std::to_string(image.height) +
                     " RGB image, which needs " + std::to_string(expected));
  }
  const cv::Mat in(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data));
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kDetectorInputWidth) *
                                kDetectorInputHeight * 3);
  cv::Mat resized(kDetectorInputHeight, kDetectorInputWidth, CV_8UC3, out.data());
  cv::resize(in, resized, resized.size(), 0.0, 0.0, cv::INTER_AREA);
  return out;
}

double boxIou(const RampDetection& a, const RampDetection& b) {
  const double w = std::min(a.x_max, b.x_max) - std::max(a.x_min, b.x_min);
  const double h = std::min(a.y_max, b.y_max) - std::max(a.y_min, b.y_min);
  if (w <= 0.0 || h <= 0.0) return 0.0;
  const double inter = w * h;
  const double area_a = (a.x_max - a.x_min) * (a.y_max - a.y_min);
  const double area_b = (b.x_max - b.x_min) * (b.y_max - b.y_min);
  return inter / (area_a + area_b - inter);
}

std::vector<RampDetection> decodeDetections(const float* output, double scale_x, double scale_y,
                                            const RampDetectorConfig& config) {
  constexpr int W = kDetectorGridWidth, H = kDetectorGridHeight;
  const auto at = [&](int channel, int gy, int gx) { return output[(channel * H + gy) * W + gx]; };
  const double logit_threshold = std::log(config.score_threshold / (1.0 - config.score_threshold));
  std::vector<RampDetection> candidates;
  for (int gy = 0; gy < H; ++gy) {
    for (int gx = 0; gx < W; ++gx) {
      const float logit = at(0, gy, gx);
      if (!(logit >= logit_threshold)) continue;  // also drops NaN
      bool peak = true;
      for (int dy = -1; dy <= 1 && peak; ++dy) {
        for (int dx = -1; dx <= 1 && peak; ++dx) {
          const int y = gy + dy, x = gx + dx;
          if ((dx || dy) && y >= 0 && y < H && x >= 0 && x < W && at(0, y, x) > logit) peak = false;
        }
      }
      if (!peak) continue;
      // Log distances clamped so that a wild output gives a huge box, never inf or NaN.
      const auto distance = [&](int channel) {
        return std::exp(std::clamp(static_cast<double>(at(channel, gy, gx)), -6.0, 6.0)) *
               kDetectorStride;
      };
      const double cx = (gx + 0.5) * kDetectorStride, cy = (gy + 0.5) * kDetectorStride;
      RampDetection detection;
      detection.x_min = std::max(0.0, cx - distance(1)) * scale_x;
      detection.y_min = std::max(0.0, cy - distance(2)) * scale_y;
      detection.x_max = std::min<double>(kDetectorInputWidth, cx + distance(3)) * scale_x;
      detection.y_max = std::min<double>(kDetectorInputHeight, cy + distance(4)) * scale_y;
      detection.score = sigmoid(logit);
      candidates.push_back(detection);
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const RampDetection& a, const RampDetection& b) { return a.score > b.score; });
  std::vector<RampDetection> kept;
  for (const RampDetection& candidate : candidates) {
    if (static_cast<int>(kept.size()) >= config.max_detections) break;
    const bool overlaps = std::any_of(kept.begin(), kept.end(), [&](const RampDetection& k) {
      return boxIou(k, candidate) > config.nms_iou;
    });
    if (!overlaps) kept.push_back(candidate);
  }
  return kept;
}

struct RampDetector::Net {
  cv::dnn::Net net;
};

RampDetector::RampDetector(const RampDetectorConfig& config) : config_(config) {
  const std::string& path = config.model_path;
  if (!(config.score_threshold > 0.0 && config.score_threshold < 1.0)) {
    throw InputError(path + ": score_threshold " + std::to_string(config.score_threshold) +
                     " is not in (0, 1)");
  }
  if (!(config.nms_iou > 0.0 && config.nms_iou <= 1.0)) {
    throw InputError(path + ": nms_iou " + std::to_string(config.nms_iou) + " is not in (0, 1]");
  }
  if (config.max_detections < 1) throw InputError(path + ": max_detections is below 1");
  if (!std::ifstream(path, std::ios::binary).good()) {
    throw InputError(path + ": cannot open the ramp detector model");
  }
  net_ = std::make_unique<Net>();
  try {
    net_->net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not an ONNX model OpenCV can load: " + e.err);
  }
  if (net_->net.empty()) throw InputError(path + ": the ONNX model holds no network");
  net_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const std::vector<std::uint8_t> zeros(
      static_cast<std::size_t>(kDetectorInputWidth) * kDetectorInputHeight * 3, 0);
  try {
    net_->net.setInput(inputBlob(zeros));
    const cv::Mat output = net_->net.forward();
    const bool shape_ok = output.dims == 4 && output.size[0] == 1 &&
                          output.size[1] == kDetectorChannels &&
                          output.size[2] == kDetectorGridHeight &&
                          output.size[3] == kDetectorGridWidth && output.type() == CV_32F;
    if (!shape_ok) {
      throw InputError(path + ": the model gives a " + shapeText(output) +
                       " output for a 1x3x120x160 input, not 1x5x15x20 floats");
    }
  } catch (const cv::Exception& e) {
    throw InputError(path + ": the model does not take a 1x3x120x160 input: " + e.err);
  }
}

RampDetector::~RampDetector() = default;

std::vector<float> RampDetector::forward(const std::vector<std::uint8_t>& input) {
  if (input.size() != static_cast<std::size_t>(kDetectorInputWidth) * kDetectorInputHeight * 3) {
    throw InputError(config_.model_path + ": forward() takes " +
                     std::to_string(kDetectorInputWidth) + " x " +
                     std::to_string(kDetectorInputHeight) + " RGB bytes, got " +
                     std::to_string(input.size()));
  }
  net_->net.setInput(inputBlob(input));
  const cv::Mat output = net_->net.forward();
  const auto* begin = output.ptr<float>();
  return std::vector<float>(begin, begin + output.total());
}

std::vector<float> mirroredOutputAverage(const std::vector<float>& output,
                                         const std::vector<float>& mirrored) {
  constexpr int W = kDetectorGridWidth, H = kDetectorGridHeight;
  constexpr std::size_t kSize = static_cast<std::size_t>(kDetectorChannels) * H * W;
  if (output.size() != kSize || mirrored.size() != kSize) {
    throw InputError("mirroredOutputAverage: outputs of " + std::to_string(output.size()) +
                     " and " + std::to_string(mirrored.size()) + " floats, not " +
                     std::to_string(kSize));
  }
  const auto index = [](int channel, int gy, int gx) { return (channel * H + gy) * W + gx; };
  // The mirror's cell gx is this image's W - 1 - gx, and its left edge this image's right.
  constexpr int kMirroredChannel[kDetectorChannels] = {0, 3, 2, 1, 4};
  std::vector<float> average(output.size());
  for (int c = 0; c < kDetectorChannels; ++c) {
    for (int gy = 0; gy < H; ++gy) {
      for (int gx = 0; gx < W; ++gx) {
        const float a = output[index(c, gy, gx)];
        const float b = mirrored[index(kMirroredChannel[c], gy, W - 1 - gx)];
        if (c == 0) {  // the mean probability, as a logit again
          const double p = 0.5 * (sigmoid(a) + sigmoid(b));
          average[index(c, gy, gx)] = static_cast<float>(std::log(p / (1.0 - p)));
        } else {
          average[index(c, gy, gx)] = 0.5f * (a + b);
        }
      }
    }
  }
  return average;
}

std::vector<RampDetection> RampDetector::detect(const RgbImageView& image,
                                                const std::string& source) {
  const std::vector<std::uint8_t> input = detectorInput(image, source);
  std::vector<float> output = forward(input);
  if (config_.mirror_test) {
    std::vector<std::uint8_t> mirrored(input.size());
    for (int y = 0; y < kDetectorInputHeight; ++y) {
      for (int x = 0; x < kDetectorInputWidth; ++x) {
        const std::size_t from = (static_cast<std::size_t>(y) * kDetectorInputWidth + x) * 3;
        const std::size_t to =
            (static_cast<std::size_t>(y) * kDetectorInputWidth + (kDetectorInputWidth - 1 - x)) * 3;
        std::copy_n(input.begin() + from, 3, mirrored.begin() + to);
      }
    }
    output = mirroredOutputAverage(output, forward(mirrored));
  }
  return decodeDetections(output.data(), static_cast<double>(image.width) / kDetectorInputWidth,
                          static_cast<double>(image.height) / kDetectorInputHeight, config_);
}

}  // namespace mlm::leader
