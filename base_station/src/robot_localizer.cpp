#include "multilevel_mapping/base_station/robot_localizer.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <cmath>

namespace mlm::base_station {
namespace {

constexpr char kMagic[4] = {'R', 'L', 'O', 'C'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kMaxTracks = 1'000'000;

}  // namespace

void loadRobotLocalizerConfig(ConfigReader& reader, RobotLocalizerConfig& config) {
  reader.get("scan_matched_hypotheses", config.scan_matched_hypotheses);
  reader.get("relocalize_period_s", config.relocalize_period_s);
  reader.get("verify_scans", config.verify_scans);
  reader.get("verify_min_fit", config.verify_min_fit);
  reader.get("verify_margin", config.verify_margin);
  reader.get("drop_fit", config.drop_fit);
  reader.get("merge_distance_m", config.merge_distance_m);
  reader.get("min_coverage", config.min_coverage);
  reader.getSection("mcl", config.mcl, loadMonteCarloLocalizerConfig);
  reader.getSection("relocalizer", config.relocalizer, loadScanRelocalizerConfig);
  reader.rejectUnknownKeys();
  if (config.verify_scans < 1) reader.fail("verify_scans", "must be at least 1");
  if (!(config.verify_min_fit >= 0.0 && config.verify_min_fit <= 1.0)) reader.fail("verify_min_fit", "must be in [0, 1]");
  if (!(config.verify_margin >= 0.0)) reader.fail("verify_margin", "must be >= 0");
  if (!(config.drop_fit >= 0.0 && config.drop_fit <= 1.0)) reader.fail("drop_fit", "must be in [0, 1]");
  if (!(config.min_coverage >= 0.0 && config.min_coverage <= 1.0)) reader.fail("min_coverage", "must be in [0, 1]");
  if (!(config.merge_distance_m >= 0.0)) reader.fail("merge_distance_m", "must be >= 0");
  if (!(config.relocalize_period_s >= 0.0)) reader.fail("relocalize_period_s", "must be >= 0");
}

RobotLocalizer::RobotLocalizer(const RobotLocalizerConfig& config, LevelLayout layout)
    : config_(config), mcl_(config.mcl, std::move(layout)), relocalizer_(config.relocalizer) {}

void RobotLocalizer::setLevelMap(LevelId level, const OccupancyGrid& grid, double level_height_m) {
  mcl_.setLevelMap(level, grid, level_height_m);
  relocalizer_.setLevelMap(level, grid);
  has_map_ = true;
}

void RobotLocalizer::setInitialPose(const Pose2& T_map_base, const Eigen::Matrix3d& covariance,
                                    LevelId level) {
  mcl_.setInitialPose(T_map_base, covariance, level);
  global_pending_ = false;
  tracks_.clear();
  T_map_odom_.reset();  // set by the next update, which always runs after an initialisation
}

void RobotLocalizer::addHypotheses(const std::vector<PoseHypothesis>& found,
                                   const Pose2& T_odom_base) {
  for (const PoseHypothesis& hypothesis : found) {
    const auto same = std::find_if(tracks_.begin(), tracks_.end(), [&](const Track& track) {
      return track.hypothesis.level == hypothesis.level &&
             (track.now(T_odom_base).translation() - hypothesis.T_map_base.translation()).norm() <
                 config_.merge_distance_m;
    });
    if (same == tracks_.end()) tracks_.push_back({hypothesis, T_odom_base, 0.0, 0});
  }
}

std::optional<RobotLocalizer::Track> RobotLocalizer::scoreTracks(const Pose2& T_odom_base,
                                                                const Observation& observation) {
  for (Track& track : tracks_) {
    if (const auto fit = mcl_.fitAt(track.now(T_odom_base), track.hypothesis.level, observation)) {
      track.fit_sum += *fit;
      ++track.scans;
    }
  }
  const auto mean = [](const Track& t) { return t.scans > 0 ? t.fit_sum / t.scans : 0.0; };
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [&](const Track& t) { return t.scans >= 3 && mean(t) < config_.drop_fit; }),
                tracks_.end());
  const Track* best = nullptr;
  double runner_up = 0.0;
  for (const Track& track : tracks_) {
    if (best == nullptr || mean(track) > mean(*best)) {
      if (best != nullptr) runner_up = std::max(runner_up, mean(*best));
      best = &track;
    } else {
      runner_up = std::max(runner_up, mean(track));
    }
  }
  if (best == nullptr || best->scans < config_.verify_scans || mean(*best) < config_.verify_min_fit ||
      mean(*best) - runner_up < config_.verify_margin) {
    return std::nullopt;
  }
  return *best;
}

RobotLocalizerUpdate RobotLocalizer::update(double stamp_s, const Pose2& T_odom_base,
                                            const Observation& observation) {
  RobotLocalizerUpdate out;
  const bool can_match = config_.scan_matched_hypotheses && has_map_ &&
                         !observation.endpoints_in_base.empty();
  // Where the map around the robot is still unmapped, a poor fit is the map's, not the robot's.
  bool mapped_here = true;
  if (const auto estimate = mcl_.estimate(); estimate && T_map_odom_ && !observation.endpoints_in_base.empty()) {
    mapped_here = mcl_.coverageAt(*T_map_odom_ * T_odom_base, estimate->level, observation) >=
                  config_.min_coverage;
  }
  const auto searchHypotheses = [&] {
    const std::vector<PoseHypothesis> found = relocalizer_.hypotheses(observation);
    hypotheses_stamp_s_ = stamp_s;
    out.hypotheses = found.size();
    addHypotheses(found, T_odom_base);
    return found;
  };
  if (global_pending_ && has_map_ && !observation.endpoints_in_base.empty()) {
    tracks_.clear();
    std::vector<PoseHypothesis> found;
    if (can_match) found = searchHypotheses();
    if (!can_match || !mcl_.seedFromHypotheses(found)) mcl_.globalLocalization();
    global_pending_ = false;
    out.global_seeded = true;
    T_map_odom_.reset();
  } else if (can_match && mapped_here && (last_injection_ > 0.0 || !tracks_.empty())) {
    // The scans fit worse than usual, or hypotheses are being verified: the robot may be lost.
    // Not while a kept hypothesis is where the filter is: a search of the whole map (about
    // 1 s on a 56 m x 24 m building) would find that place again. Should the robot be carried
    // off, that hypothesis stops fitting, is dropped, and the searches start again.
    const auto estimate = mcl_.estimate();
    const auto agrees = [&](const Track& track) {
      return estimate && track.hypothesis.level == estimate->level &&
             (track.now(T_odom_base).translation() - estimate->T_map_base.translation()).norm() <
                 config_.merge_distance_m;
    };
    const bool filter_confirmed = std::any_of(tracks_.begin(), tracks_.end(), agrees);
    if (!filter_confirmed && (!hypotheses_stamp_s_ ||
                              std::abs(stamp_s - *hypotheses_stamp_s_) >= config_.relocalize_period_s)) {
      searchHypotheses();
    }
    const std::optional<Track> verified = scoreTracks(T_odom_base, observation);
    if (verified && agrees(*verified)) {
      // Verified where the filter is (a level still being mapped fits worse than usual): nothing
      // to correct, and the kept track stops the searches until it stops fitting.
    } else if (verified) {
      const Eigen::Vector3d std(config_.mcl.hypothesis_std_xy_m, config_.mcl.hypothesis_std_xy_m,
                                config_.mcl.hypothesis_std_yaw_rad);
      mcl_.setInitialPose(verified->now(T_odom_base), std.cwiseAbs2().asDiagonal(),
                          verified->hypothesis.level);
      tracks_.clear();
      out.verified_reseed = true;
      T_map_odom_.reset();
    } else if (last_injection_ > 0.0) {
      // Particles injected at this update start where the kept hypotheses are now.
      std::vector<PoseHypothesis> carried;
      for (const Track& track : tracks_) {
        carried.push_back({track.now(T_odom_base), track.hypothesis.level, track.hypothesis.score});
      }
      mcl_.setInjectionHypotheses(std::move(carried));
    }
  }
  out.filter = mcl_.update(T_odom_base, observation, mapped_here);
  const UpdateStatus status = out.filter.status;
  if (status == UpdateStatus::kUpdated) last_injection_ = out.filter.injection_probability;
  if (status == UpdateStatus::kUpdated || status == UpdateStatus::kMotionOnly ||
      status == UpdateStatus::kAllImpossible || status == UpdateStatus::kNoMap) {
    if (const auto estimate = mcl_.estimate()) {
      T_map_odom_ = estimate->T_map_base * T_odom_base.inverse();
      z_m_ = estimate->z_m;
    }
  }
  return out;
}

void RobotLocalizer::saveState(bytes::Writer& out) const {
  out.header(kMagic, kVersion);
  out.u8(global_pending_ ? 1 : 0);
  out.f64(last_injection_);
  out.u32(static_cast<std::uint32_t>(tracks_.size()));
  for (const Track& track : tracks_) {
    bytes::writePose(out, track.hypothesis.T_map_base);
    out.i32(track.hypothesis.level);
    out.f64(track.hypothesis.score);
    bytes::writePose(out, track.T_odom_then);
    out.f64(track.fit_sum);
    out.i32(track.scans);
  }
  out.u8(hypotheses_stamp_s_ ? 1 : 0);
  if (hypotheses_stamp_s_) out.f64(*hypotheses_stamp_s_);
  out.u8(T_map_odom_ ? 1 : 0);
  if (T_map_odom_) bytes::writePose(out, *T_map_odom_);
  out.f64(z_m_);
  mcl_.saveState(out);
}

void RobotLocalizer::loadState(bytes::Reader& in) {
  // Own fields into locals; the filter's loadState, last, changes nothing when it throws.
  in.expectHeader(kMagic, kVersion, "robot localizer state");
  const bool global_pending = bytes::readFlag(in, "global_pending");
  const double last_injection = in.f64();
  const std::uint32_t count = in.u32();
  if (count > kMaxTracks) {
    in.fail(std::to_string(count) + " tracks (at most " + std::to_string(kMaxTracks) + ")");
  }
  std::vector<Track> tracks;
  for (std::uint32_t i = 0; i < count; ++i) {
    Track& track = tracks.emplace_back();
    track.hypothesis.T_map_base = bytes::readPose<Pose2>(in, "a track's hypothesis");
    track.hypothesis.level = in.i32();
    track.hypothesis.score = in.f64();
    track.T_odom_then = bytes::readPose<Pose2>(in, "a track's odometry");
    track.fit_sum = in.f64();
    track.scans = in.i32();
    if (!std::isfinite(track.hypothesis.score) || !std::isfinite(track.fit_sum) ||
        track.scans < 0) {
      in.fail("a track's score, fit or scan count is not valid");
    }
  }
  std::optional<double> hypotheses_stamp_s;
  if (bytes::readFlag(in, "has a hypotheses stamp")) hypotheses_stamp_s = in.f64();
  std::optional<Pose2> T_map_odom;
  if (bytes::readFlag(in, "has map -> odom")) T_map_odom = bytes::readPose<Pose2>(in, "map -> odom");
  const double z_m = in.f64();
  mcl_.loadState(in);

  global_pending_ = global_pending;
  last_injection_ = last_injection;
  tracks_ = std::move(tracks);
  hypotheses_stamp_s_ = hypotheses_stamp_s;
  T_map_odom_ = T_map_odom;
  z_m_ = z_m;
}

std::optional<Pose3> RobotLocalizer::poseInMap(const Pose2& T_odom_base) const {
  if (!T_map_odom_) return std::nullopt;
  const Pose2 T_map_base = *T_map_odom_ * T_odom_base;
  return makePose3(Vector3(T_map_base.translation().x(), T_map_base.translation().y(), z_m_), 0.0,
                   0.0, yawOf(T_map_base));
}

}  // namespace mlm::base_station
