// mlm_ramp_dataset: renders the ramp detector's training data from randomised worlds.
//   mlm_ramp_dataset --out DIR --first-seed S --worlds N [--views V]
// Worlds S .. S+N-1 (sim/random_world.hpp), V camera views each (default 16). Writes
//   DIR/images.u8      every frame as the network sees it (detectorInput: 160 x 120 x 3 bytes),
//   DIR/labels.jsonl   one line per frame: {"frame", "seed", "view", "boxes": [[x_min, y_min,
//                      x_max, y_max, visible_pixels, scored], ...]} in 320 x 240 pixels, inclusive
//                      (scored: 0 for a "difficult" box, see ramp_frames.hpp),
//   DIR/meta.json      frame count and sizes.
// Exit 1 on bad arguments.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"

#include "ramp_frames.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

namespace {

using namespace mlm;

struct Options {
  std::string out;
  std::uint64_t first_seed = 0;
  int worlds = 0;
  int views = 16;
};

Options parse(int argc, char** argv) {
  Options options;
  bool have_seed = false;
  tools::parseOptions(argc, argv,
                      {{"--out", [&](const std::string& v) { options.out = v; }},
                       {"--first-seed",
                        [&](const std::string& v) {
                          options.first_seed = std::stoull(v);
                          have_seed = true;
                        }},
                       {"--worlds", [&](const std::string& v) { options.worlds = std::stoi(v); }},
                       {"--views", [&](const std::string& v) { options.views = std::stoi(v); }}});
  if (options.out.empty() || !have_seed || options.worlds < 1 || options.views < 1) {
    throw InputError("usage: mlm_ramp_dataset --out DIR --first-seed S --worlds N [--views V]");
  }
  return options;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options options = parse(argc, argv);
    std::filesystem::create_directories(options.out);
    std::ofstream images(options.out + "/images.u8", std::ios::binary);
    std::ofstream labels(options.out + "/labels.jsonl");
    if (!images || !labels) throw InputError(options.out + ": cannot write there");
    int frames = 0, with_ramp = 0, boxes = 0;
    for (int w = 0; w < options.worlds; ++w) {
      const std::uint64_t seed = options.first_seed + static_cast<std::uint64_t>(w);
      tools::renderWorldFrames(seed, options.views, [&](const sim::CameraFrame& frame, int view) {
        const leader::RgbImageView image{frame.width, frame.height, frame.rgb.data(),
                                         frame.rgb.size()};
        const std::vector<std::uint8_t> input = leader::detectorInput(image, "frame");
        images.write(reinterpret_cast<const char*>(input.data()),
                     static_cast<std::streamsize>(input.size()));
        labels << "{\"frame\": " << frames << ", \"seed\": " << seed << ", \"view\": " << view
               << ", \"boxes\": [";
        for (std::size_t b = 0; b < frame.ramp_boxes.size(); ++b) {
          const sim::RampBox& box = frame.ramp_boxes[b];
          labels << (b ? ", " : "") << "[" << box.x_min << ", " << box.y_min << ", " << box.x_max
                 << ", " << box.y_max << ", " << box.visible_pixels << ", "
                 << (tools::scoredBox(box) ? 1 : 0) << "]";
        }
        labels << "]}\n";
        ++frames;
        with_ramp += frame.ramp_boxes.empty() ? 0 : 1;
        boxes += static_cast<int>(frame.ramp_boxes.size());
      });
    }
    std::ofstream meta(options.out + "/meta.json");
    meta << "{\"frames\": " << frames << ", \"image_width\": 320, \"image_height\": 240, "
         << "\"input_width\": " << leader::kDetectorInputWidth
         << ", \"input_height\": " << leader::kDetectorInputHeight
         << ", \"first_seed\": " << options.first_seed << ", \"worlds\": " << options.worlds
         << "}\n";
    if (!images || !labels || !meta) throw InputError(options.out + ": writing failed");
    std::printf("mlm_ramp_dataset: %d frames (%d with a ramp, %d boxes) from worlds %llu-%llu in %s\n",
                frames, with_ramp, boxes, static_cast<unsigned long long>(options.first_seed),
                static_cast<unsigned long long>(options.first_seed + options.worlds - 1),
                options.out.c_str());
    return 0;
  } catch (const mlm::InputError& e) {
    std::cerr << "mlm_ramp_dataset: " << e.what() << "\n";
    return 1;
  }
}
