// The camera's ramp detector: a small single-stage network (models/ramp_detector.md), trained
// here on the simulator's randomised worlds and run through OpenCV's dnn module. ROS-free;
// OpenCV stays inside ramp_detector.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mlm::leader {

/// An RGB image: row-major from the top-left pixel, 3 bytes (R, G, B) per pixel, no padding.
struct RgbImageView {
  int width = 0;                     ///< [px]
  int height = 0;                    ///< [px]
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;              ///< bytes at data; must be width * height * 3
};

/// The network's input and output grid: 160 x 120 RGB in, one cell per 8 x 8 input pixels out.
constexpr int kDetectorInputWidth = 160;
constexpr int kDetectorInputHeight = 120;
constexpr int kDetectorStride = 8;
constexpr int kDetectorGridWidth = kDetectorInputWidth / kDetectorStride;    // 20
constexpr int kDetectorGridHeight = kDetectorInputHeight / kDetectorStride;  // 15
/// Output channels per cell: the centre score's logit, then the log distances [cells] from the
/// cell's centre to the box's left, top, right and bottom edges.
constexpr int kDetectorChannels = 5;

/// `image` scaled to kDetectorInputWidth x kDetectorInputHeight by area averaging
/// (cv::INTER_AREA): the bytes the network sees, the same in training (mlm_ramp_dataset) and
/// in use. Throws InputError "<source>: ..." on an empty image, a size other than
/// width * height * 3, or no data.
std::vector<std::uint8_t> detectorInput(const RgbImageView& image, const std::string& source);

struct RampDetectorConfig {
  std::string model_path;        ///< the ONNX file (models/ramp_detector.onnx)
  /// A centre score below this is no detection, in (0, 1). 0.6 is the lowest (in steps of 0.05)
  /// that holds false detections to at most 1 per 100 ramp-free frames of the validation worlds
  /// with the mirror (0.51; models/ramp_detector.md).
  double score_threshold = 0.6;
  double nms_iou = 0.45;         ///< of two boxes overlapping more than this, the lower goes
  int max_detections = 8;        ///< per image, >= 1
  /// Runs the network on the mirrored image too and decodes the average of the two outputs
  /// (mirroredOutputAverage): twice the time, AP@0.5 0.823 instead of 0.795 on the validation
  /// worlds and fewer false detections on the test worlds (models/ramp_detector.md).
  bool mirror_test = true;
};

/// One ramp in an image. The box is continuous: pixel (u, v) covers [u, u + 1) x [v, v + 1), so
/// a box of pixels x_min..x_max (inclusive) spans [x_min, x_max + 1).
struct RampDetection {
  double x_min = 0.0;  ///< [px] in the image given to detect()
  double y_min = 0.0;
  double x_max = 0.0;
  double y_max = 0.0;
  double score = 0.0;  ///< the centre score, in (0, 1)
};

/// Intersection over union of two boxes (0 when either is empty).
double boxIou(const RampDetection& a, const RampDetection& b);

/// Boxes from a raw output of kDetectorChannels x kDetectorGridHeight x kDetectorGridWidth
/// floats: each cell whose score is at least the threshold and no lower than its 8 neighbours',
/// its box scaled from input to image pixels by (scale_x, scale_y); then non-maximum
/// suppression and the max_detections best, best first.
std::vector<RampDetection> decodeDetections(const float* output, double scale_x, double scale_y,
                                            const RampDetectorConfig& config);

/// The mean of `output` and of `mirrored`, the output of the left-right mirrored input, put back
/// in place (its cells mirrored, its left and right distances swapped): the centre scores
/// averaged as probabilities (and made logits again), the log distances as they are. Throws
/// InputError when either is not kDetectorChannels x kDetectorGridHeight x kDetectorGridWidth.
std::vector<float> mirroredOutputAverage(const std::vector<float>& output,
                                         const std::vector<float>& mirrored);

class RampDetector {
 public:
  /// Loads and checks the model: a forward pass of one 3 x 120 x 160 input must give a
  /// 5 x 15 x 20 output. Throws InputError "<model_path>: ..." on a missing or unreadable file,
  /// one OpenCV cannot parse, a wrong input or output shape, or a config value out of range.
  explicit RampDetector(const RampDetectorConfig& config);
  ~RampDetector();
  RampDetector(const RampDetector&) = delete;
  RampDetector& operator=(const RampDetector&) = delete;

  /// The ramps in `image` (any size; scaled to the input). Throws InputError "<source>: ..." on
  /// a bad image (see detectorInput). Not thread-safe (one network).
  std::vector<RampDetection> detect(const RgbImageView& image, const std::string& source);

  /// The raw output for `input` (kDetectorInputWidth x kDetectorInputHeight x 3 bytes, as
  /// detectorInput gives), channel-major: for comparing with PyTorch's.
  std::vector<float> forward(const std::vector<std::uint8_t>& input);

  const RampDetectorConfig& config() const { return config_; }

 private:
  struct Net;
  RampDetectorConfig config_;
  std::unique_ptr<Net> net_;
};

}  // namespace mlm::leader
