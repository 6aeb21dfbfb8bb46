// mlm_ramp_eval: the ramp detector's figures on held-out randomised worlds.
//   mlm_ramp_eval --model FILE --first-seed S --worlds N [--views V] [--threshold T] [--verbose]
//                 [--single-pass]
// Renders worlds S .. S+N-1 as mlm_ramp_dataset does (V views each, default 16), runs the
// detector through OpenCV (one thread) and prints one JSON object:
//   ap50                 PASCAL VOC average precision at IoU 0.5 (all-point interpolation),
//                        over the scored boxes; "difficult" boxes (ramp_frames.hpp) are
//                        neither misses nor false detections
//   at_threshold         precision, recall and false detections at the operating threshold T
//                        (default: the detector's, RampDetectorConfig::score_threshold)
//   false_per_100_no_ramp  detections at T per 100 frames that show no ramp at all
//   detect_ms_median     per 320 x 240 frame, decoding and NMS included (the network on the
//                        image and on its mirror, as the node does; --single-pass: once)
//   with_lidar           the same figures for the detections the 3D LiDAR accepts (as the
//                        leader's fusion does: an inclined walkable plane in the box): a turn
//                        of the leader's LiDAR (config/sim.yaml) at the view, the floor under
//                        it known; and how many detections at T it rejected (with --verbose
//                        each, whether it was true, and why, to stderr)
//   mlm_ramp_eval --model FILE --world NAME|FILE [--verbose] [--single-pass]
// Drives the world's leader route (camera and 3D LiDAR, ground-truth poses), detects every
// camera frame, fuses each detection with the LiDAR turns of the last 0.35 s up to it (as the
// node does) and prints per world ramp when
// it was first found, in how many frames, the entrance position error of the fusions whose
// entrance lies on a floor the leader knows (the one under it or one it has stood on), against
// the world's ramp end there (the lower end's centre; the upper one's for a ramp seen from its
// top), and the slope error;
// and how many fusions matched no ramp, how many boxes the LiDAR rejected, and the detector's
// recall of the route's scored boxes; with the leader's RampTracker (3 sightings; it is given
// every fusion, as in the node), when each ramp's goal went out and the error of the entrance it
// carried (goal_sent_s, goal_error_m), how many goals went out for fusions that match no ramp
// (goals_matching_no_ramp) and how many ramps the tracker holds (tracked_ramps: more than the
// world's are false or split). --verbose prints every fusion.
// Exit 1 on bad input (a missing or broken model included).
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/ramp_detector.hpp"
#include "multilevel_mapping/leader/ramp_fusion.hpp"
#include "multilevel_mapping/sim/geometry2d.hpp"
#include "multilevel_mapping/sim/lidar3d.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include "../tests/leader_sim.hpp"
#include "sim_scan_input.hpp"

#include "ramp_frames.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <deque>
#include <set>
#include <string>

namespace {

using namespace mlm;

struct Options {
  std::string model;
  std::string world;
  std::uint64_t first_seed = 0;
  int worlds = 0;
  int views = 16;
  double threshold = leader::RampDetectorConfig{}.score_threshold;  // the node's default
  bool mirror_test = true;  ///< RampDetectorConfig::mirror_test; --single-pass: false
  bool verbose = false;  ///< --world: every fusion, else every rejection at T, to stderr
};

Options parse(int argc, char** argv) {
  Options options;
  bool have_seed = false;
  tools::parseOptions(
      argc, argv,
      {{"--model", [&](const std::string& v) { options.model = v; }},
       {"--world", [&](const std::string& v) { options.world = v; }},
       {"--first-seed",
        [&](const std::string& v) {
          options.first_seed = std::stoull(v);
          have_seed = true;
        }},
       {"--worlds", [&](const std::string& v) { options.worlds = std::stoi(v); }},
       {"--views", [&](const std::string& v) { options.views = std::stoi(v); }},
       {"--threshold", [&](const std::string& v) { options.threshold = std::stod(v); }}},
      {{"--verbose", [&] { options.verbose = true; }},
       {"--single-pass", [&] { options.mirror_test = false; }}});
  const bool random_worlds = have_seed && options.worlds >= 1 && options.views >= 1;
  if (options.model.empty() || (options.world.empty() && !random_worlds)) {
    throw InputError(
        "usage: mlm_ramp_eval --model FILE (--first-seed S --worlds N [--views V] | --world W) "
        "[--threshold T] [--verbose] [--single-pass]");
  }
  return options;
}

leader::RampDetection continuousBox(const sim::RampBox& box) {
  return {static_cast<double>(box.x_min), static_cast<double>(box.y_min),
          box.x_max + 1.0, box.y_max + 1.0, 1.0};
}

struct Scored {
  double score;
  int outcome;  // 1 true, 0 false, -1 matched a difficult box (ignored)
};

// Each detection, best first, takes the unmatched box it overlaps most (IoU >= 0.5).
std::vector<Scored> matchFrame(const std::vector<leader::RampDetection>& detections,
                               const std::vector<sim::RampBox>& boxes) {
  std::vector<bool> taken(boxes.size(), false);
  std::vector<Scored> out;
  for (const leader::RampDetection& detection : detections) {
    int best = -1;
    double best_iou = 0.5;
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      const double iou = leader::boxIou(detection, continuousBox(boxes[b]));
      if (!taken[b] && iou >= best_iou) {
        best = static_cast<int>(b);
        best_iou = iou;
      }
    }
    if (best < 0) {
      out.push_back({detection.score, 0});
    } else {
      taken[best] = true;
      out.push_back({detection.score, tools::scoredBox(boxes[best]) ? 1 : -1});
    }
  }
  return out;
}

double averagePrecision(std::vector<Scored> all, int positives) {
  std::sort(all.begin(), all.end(), [](const Scored& a, const Scored& b) { return a.score > b.score; });
  std::vector<double> precision, recall;
  int tp = 0, fp = 0;
  for (const Scored& s : all) {
    if (s.outcome < 0) continue;
    (s.outcome ? tp : fp) += 1;
    precision.push_back(static_cast<double>(tp) / (tp + fp));
    recall.push_back(positives ? static_cast<double>(tp) / positives : 0.0);
  }
  // All-point interpolation: precision made monotone from the right, summed over recall steps.
  for (int i = static_cast<int>(precision.size()) - 2; i >= 0; --i) {
    precision[i] = std::max(precision[i], precision[i + 1]);
  }
  double ap = 0.0, previous_recall = 0.0;
  for (std::size_t i = 0; i < precision.size(); ++i) {
    ap += (recall[i] - previous_recall) * precision[i];
    previous_recall = recall[i];
  }
  return ap;
}

double median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

double maximum(const std::vector<double>& values) {
  return values.empty() ? std::nan("") : *std::max_element(values.begin(), values.end());
}

std::string number(double value, const char* format = "%.3f") {
  if (!std::isfinite(value)) return "null";
  char text[32];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

// The detection figures of one set of detections over the test frames.
struct Figures {
  std::vector<Scored> all;
  int tp_at = 0, fp_at = 0, false_no_ramp = 0;

  void add(const std::vector<Scored>& matched, bool no_ramp, double threshold) {
    all.insert(all.end(), matched.begin(), matched.end());
    for (const Scored& s : matched) {
      if (s.score < threshold) continue;
      if (s.outcome == 1) ++tp_at;
      if (s.outcome == 0) ++fp_at;
      if (no_ramp) ++false_no_ramp;
    }
  }
  void print(double threshold, int positives, int no_ramp_frames, const char* indent) const {
    std::printf("%s\"ap50\": %.4f,\n", indent, averagePrecision(all, positives));
    std::printf("%s\"at_threshold\": {\"threshold\": %.2f, \"precision\": %.4f, \"recall\": %.4f, "
                "\"true\": %d, \"false\": %d},\n", indent,
                threshold, tp_at + fp_at ? static_cast<double>(tp_at) / (tp_at + fp_at) : 1.0,
                positives ? static_cast<double>(tp_at) / positives : 0.0, tp_at, fp_at);
    std::printf("%s\"false_per_100_no_ramp\": %.2f", indent,
                no_ramp_frames ? 100.0 * false_no_ramp / no_ramp_frames : 0.0);
  }
};

// A LiDAR turn's points in the world frame.
std::vector<Eigen::Vector3f> turnInWorld(const sim::Scan3d& scan, const Pose3& T_world_lidar) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(scan.points_in_lidar.size());
  for (const Eigen::Vector3f& p : scan.points_in_lidar) {
    points.push_back((T_world_lidar * p.cast<double>()).cast<float>());
  }
  return points;
}

struct RampTally {
  std::optional<double> first_s;
  std::optional<double> confirmed_s;  ///< when the tracker made it new (its goal went out)
  double goal_error_m = NAN;          ///< of the entrance sent then
  int frames = 0;
  std::vector<double> entrance_error_m, slope_error_deg;
};

int driveEval(const Options& options, leader::RampDetector& detector) {
  sim::World world = test::leaderWorldFrom(sim::loadWorld(tools::worldPath(options.world)),
                                           test::LeaderRoute::kLeader);
  world.robots[0].sensors.camera = true;
  const sim::SimConfig sim_config;
  sim::Simulator simulator(world, sim_config);
  const sim::CameraIntrinsics K = sim::intrinsics(sim_config.camera);
  const leader::PinholeCamera camera{K.width, K.height, K.fx, K.fy, K.cx, K.cy};
  const Pose3 T_base_optical = sim::cameraOpticalInBase(sim_config.camera);
  const Pose3 T_base_lidar(Eigen::Translation3d(0, 0, sim_config.lidar3d.mount_height_m));
  std::vector<RampTally> tallies(world.ramps.size());
  int camera_frames = 0, detections = 0, rejected = 0, unmatched = 0, false_goals = 0;
  int scored_boxes = 0, found_boxes = 0;
  std::vector<Eigen::Vector3f> points;
  std::deque<std::pair<double, std::vector<Eigen::Vector3f>>> turns;  // stamp, points in map
  leader::RampTracker tracker;
  std::set<double> visited_heights;
  while (!simulator.done()) {
    const sim::RobotFrame frame = simulator.step().front();
    if (frame.scan3d) {  // the node's: the turns of the last kRampFusionWindowS and this one
      turns.push_back({frame.stamp_s, turnInWorld(*frame.scan3d, frame.T_world_base * T_base_lidar)});
      while (turns.front().first < frame.stamp_s - leader::kRampFusionWindowS - 1e-6) turns.pop_front();
      points.clear();
      for (const auto& [stamp_s, t] : turns) points.insert(points.end(), t.begin(), t.end());
    }
    if (!frame.camera) continue;
    ++camera_frames;
    const sim::CameraFrame& image = *frame.camera;
    std::vector<leader::RampDetection> found = detector.detect(
        {image.width, image.height, image.rgb.data(), image.rgb.size()}, "camera");
    found.erase(std::remove_if(found.begin(), found.end(),
                               [&](const auto& d) { return d.score < options.threshold; }),
                found.end());
    for (const Scored& s : matchFrame(found, image.ramp_boxes)) found_boxes += s.outcome == 1;
    for (const sim::RampBox& box : image.ramp_boxes) scored_boxes += tools::scoredBox(box);
    const Pose3 T_map_optical = frame.T_world_base * T_base_optical;
    // The floor under the robot (none on a ramp), and those of the levels it has stood on (as
    // its map has them).
    leader::KnownFloors floors;
    if (std::abs(rollPitchYawOf(frame.T_world_base).y()) < 2.0 * M_PI / 180.0) {
      floors.under_robot = frame.T_world_base.translation().z();
      visited_heights.insert(world.findLevel(frame.true_level)->height_m);
    }
    floors.levels.assign(visited_heights.begin(), visited_heights.end());
    for (const leader::RampDetection& detection : found) {
      ++detections;
      const leader::RampFusionResult fused =
          leader::fuseRampDetection(detection, camera, T_map_optical, points, floors, {});
      if (!fused.accepted) {
        ++rejected;
        continue;
      }
      // The node tracks every accepted fusion, on a ramp or not: a goal may go out for either.
      const leader::RampTracker::Update update = tracker.add(fused.ramp);
      const Vector2 middle = 0.5 * (fused.ramp.foot + fused.ramp.top).head<2>();
      int match = -1;
      for (std::size_t r = 0; r < world.ramps.size(); ++r) {
        const sim::RampSpec& ramp = world.ramps[r];
        if (sim::distanceToSegment(middle, ramp.start, ramp.end) <= ramp.width_m / 2 + 0.5) {
          match = static_cast<int>(r);
        }
      }
      if (match < 0) {
        ++unmatched;
        false_goals += update.confirmed_now;
        if (options.verbose) {
          const Vector3 at = frame.T_world_base.translation();
          std::fprintf(stderr, "%.1f s at (%.2f %.2f %.2f): matches no ramp: foot (%.2f %.2f %.2f) top "
                       "(%.2f %.2f %.2f), slope %.2f deg, %.2f m wide, %d points, track %d%s\n",
                       frame.stamp_s, at.x(), at.y(), at.z(), fused.ramp.foot.x(), fused.ramp.foot.y(),
                       fused.ramp.foot.z(), fused.ramp.top.x(), fused.ramp.top.y(), fused.ramp.top.z(),
                       fused.ramp.slope_rad * 180.0 / M_PI, fused.ramp.width_m, fused.ramp.inliers,
                       update.id, update.confirmed_now ? " (confirmed)" : "");
        }
        continue;
      }
      const sim::RampSpec& ramp = world.ramps[match];
      const double from_h = world.findLevel(ramp.from_level)->height_m;
      const double to_h = world.findLevel(ramp.to_level)->height_m;
      RampTally& tally = tallies[match];
      if (!tally.first_s) tally.first_s = frame.stamp_s;
      ++tally.frames;
      tally.slope_error_deg.push_back(
          std::abs(fused.ramp.slope_rad - ramp.slopeRad(from_h, to_h)) * 180.0 / M_PI);
      // The world's end the leader would enter by: the top when it looks down the ramp.
      const Vector2 lower_end = from_h <= to_h ? ramp.start : ramp.end;
      const Vector2 upper_end = from_h <= to_h ? ramp.end : ramp.start;
      const Vector2 entrance = fused.ramp.entrance_at_top ? upper_end : lower_end;
      if (fused.ramp.entranceOnFloor()) {
        tally.entrance_error_m.push_back((fused.ramp.entrance().translation() - entrance).norm());
      }
      if (update.confirmed_now && !tally.confirmed_s) {
        tally.confirmed_s = frame.stamp_s;
        tally.goal_error_m = (update.entrance.translation() - entrance).norm();
      }
      if (options.verbose) {
        const Vector3 at = frame.T_world_base.translation();
        std::fprintf(stderr, "%.1f s at (%.2f %.2f %.2f): %s foot (%.2f %.2f %.2f)%s top (%.2f %.2f "
                     "%.2f)%s entrance at %s, error %.3f m, slope %.2f deg, %.2f m wide, %d points, track %d%s\n",
                     frame.stamp_s, at.x(), at.y(), at.z(), ramp.name.c_str(), fused.ramp.foot.x(),
                     fused.ramp.foot.y(), fused.ramp.foot.z(), fused.ramp.foot_on_floor ? " on floor" : "",
                     fused.ramp.top.x(), fused.ramp.top.y(), fused.ramp.top.z(),
                     fused.ramp.top_on_floor ? " on floor" : "", fused.ramp.entrance_at_top ? "top" : "foot",
                     (fused.ramp.entrance().translation() - entrance).norm(),
                     fused.ramp.slope_rad * 180.0 / M_PI, fused.ramp.width_m, fused.ramp.inliers, update.id,
                     update.confirmed_now ? " (confirmed)" : "");
      }
    }
  }
  std::printf("{\n  \"model\": \"%s\",\n  \"world\": \"%s\",\n  \"camera_frames\": %d,\n",
              options.model.c_str(), world.name.c_str(), camera_frames);
  std::printf("  \"detector_recall\": %s,\n  \"detections\": %d,\n  \"rejected_by_lidar\": %d,\n"
              "  \"fused_matching_no_ramp\": %d,\n  \"goals_matching_no_ramp\": %d,\n"
              "  \"tracked_ramps\": %zu,\n  \"ramps\": {\n",
              number(scored_boxes ? static_cast<double>(found_boxes) / scored_boxes : NAN).c_str(),
              detections, rejected, unmatched, false_goals, tracker.distinctRamps());
  for (std::size_t r = 0; r < world.ramps.size(); ++r) {
    const RampTally& t = tallies[r];
    std::printf("    \"%s\": {\"first_found_s\": %s, \"goal_sent_s\": %s, \"goal_error_m\": %s, "
                "\"frames\": %d, \"entrance_error_m\": "
                "{\"n\": %zu, \"median\": %s, \"max\": %s}, \"slope_error_deg\": {\"median\": %s, "
                "\"max\": %s}}%s\n",
                world.ramps[r].name.c_str(), t.first_s ? number(*t.first_s, "%.1f").c_str() : "null",
                t.confirmed_s ? number(*t.confirmed_s, "%.1f").c_str() : "null",
                number(t.goal_error_m).c_str(), t.frames, t.entrance_error_m.size(), number(median(t.entrance_error_m)).c_str(),
                number(maximum(t.entrance_error_m)).c_str(), number(median(t.slope_error_deg), "%.2f").c_str(),
                number(maximum(t.slope_error_deg), "%.2f").c_str(), r + 1 < world.ramps.size() ? "," : "");
  }
  std::printf("  }\n}\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options options = parse(argc, argv);
    cv::setNumThreads(1);
    leader::RampDetectorConfig config;
    config.model_path = options.model;
    config.score_threshold = 0.05;  // the whole precision-recall curve; T applied below
    config.max_detections = 20;
    config.mirror_test = options.mirror_test;
    leader::RampDetector detector(config);
    if (!options.world.empty()) return driveEval(options, detector);
    // The image's figures, and those of the detections the LiDAR accepts.
    Figures image_only, with_lidar;
    std::vector<double> times_ms;
    int frames = 0, no_ramp_frames = 0, positives = 0, difficult = 0, rejected_at = 0;
    const sim::SimConfig sim_config;  // the leader's LiDAR of config/sim.yaml
    std::mt19937_64 lidar_rng(options.first_seed);
    for (int w = 0; w < options.worlds; ++w) {
      const std::uint64_t seed = options.first_seed + static_cast<std::uint64_t>(w);
      tools::renderWorldScenes(seed, options.views, [&](const sim::CameraFrame& frame, int,
                                                        const tools::FrameScene& scene) {
        const leader::RgbImageView image{frame.width, frame.height, frame.rgb.data(),
                                         frame.rgb.size()};
        const auto start = std::chrono::steady_clock::now();
        const std::vector<leader::RampDetection> detections = detector.detect(image, "frame");
        times_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
        for (const sim::RampBox& box : frame.ramp_boxes) {
          (tools::scoredBox(box) ? positives : difficult) += 1;
        }
        no_ramp_frames += frame.ramp_boxes.empty() ? 1 : 0;
        ++frames;
        image_only.add(matchFrame(detections, frame.ramp_boxes), frame.ramp_boxes.empty(),
                       options.threshold);
        // The LiDAR's turn at the view, and the detections whose points hold a ramp.
        const Pose3& T_world_base = scene.view.T_world_base;
        const sim::Scan3d scan = sim::simulateScan3d(scene.caster, T_world_base, sim_config.lidar3d,
                                                     scene.world.materials, 0.0, lidar_rng);
        const std::vector<Eigen::Vector3f> points = turnInWorld(
            scan, T_world_base * Eigen::Translation3d(0, 0, sim_config.lidar3d.mount_height_m));
        const sim::CameraConfig camera_config = tools::frameCamera(scene.view);
        const sim::CameraIntrinsics K = sim::intrinsics(camera_config);
        const leader::PinholeCamera camera{K.width, K.height, K.fx, K.fy, K.cx, K.cy};
        const Pose3 T_map_optical = T_world_base * sim::cameraOpticalInBase(camera_config);
        const leader::KnownFloors floors{T_world_base.translation().z(), {}};
        std::vector<leader::RampDetection> accepted;
        for (const leader::RampDetection& detection : detections) {
          const leader::RampFusionResult fused =
              leader::fuseRampDetection(detection, camera, T_map_optical, points, floors, {});
          if (fused.accepted) {
            accepted.push_back(detection);
          } else if (detection.score >= options.threshold) {
            ++rejected_at;
            if (options.verbose) {
              const std::vector<Scored> one = matchFrame({detection}, frame.ramp_boxes);
              std::fprintf(stderr, "world %llu: %s box (%.0f %.0f %.0f %.0f) rejected: %s\n",
                           static_cast<unsigned long long>(seed),
                           one.at(0).outcome == 1 ? "true" : "false", detection.x_min,
                           detection.y_min, detection.x_max, detection.y_max,
                           fused.rejection.c_str());
            }
          }
        }
        with_lidar.add(matchFrame(accepted, frame.ramp_boxes), frame.ramp_boxes.empty(),
                       options.threshold);
      });
    }
    std::nth_element(times_ms.begin(), times_ms.begin() + times_ms.size() / 2, times_ms.end());
    std::printf("{\n  \"model\": \"%s\",\n  \"worlds\": \"%llu-%llu\",\n  \"frames\": %d,\n",
                options.model.c_str(), static_cast<unsigned long long>(options.first_seed),
                static_cast<unsigned long long>(options.first_seed + options.worlds - 1), frames);
    std::printf("  \"boxes\": {\"scored\": %d, \"difficult\": %d},\n", positives, difficult);
    std::printf("  \"no_ramp_frames\": %d,\n", no_ramp_frames);
    image_only.print(options.threshold, positives, no_ramp_frames, "  ");
    std::printf(",\n  \"detect_ms_median\": %.2f,\n", times_ms.empty() ? 0.0 : times_ms[times_ms.size() / 2]);
    std::printf("  \"with_lidar\": {\"rejected_at_threshold\": %d,\n", rejected_at);
    with_lidar.print(options.threshold, positives, no_ramp_frames, "    ");
    std::printf("}\n}\n");
    return 0;
  } catch (const mlm::InputError& e) {
    std::cerr << "mlm_ramp_eval: " << e.what() << "\n";
    return 1;
  }
}
