// MonteCarloLocalizer's checkpoint: saveState and loadState.
#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <sstream>

namespace mlm::base_station {
namespace {

constexpr char kMagic[4] = {'M', 'C', 'L', 'S'};
constexpr std::uint32_t kVersion = 1;
// Every count is checked against these before anything is stored, so that a corrupt count
// fails as corrupt rather than as an allocation of gigabytes.
constexpr std::uint64_t kMaxItems = 10'000'000;  // levels, outline points, ramps, path, hypotheses
constexpr std::uint64_t kParticlesPerMax = 10;  // particles per config max_particles
constexpr std::size_t kMaxRngChars = 1 << 16;   // the text of an mt19937_64 is about 6,500

std::uint32_t readCountAtMost(bytes::Reader& in, std::uint64_t limit, const std::string& what) {
  const std::uint32_t n = in.u32();
  if (n > limit) {
    in.fail(std::to_string(n) + " " + what + " (at most " + std::to_string(limit) + ")");
  }
  return n;
}

void writeLayout(bytes::Writer& out, const LevelLayout& layout) {
  out.u32(static_cast<std::uint32_t>(layout.levels.size()));
  for (const LevelOutline& level : layout.levels) {
    out.i32(level.id);
    out.f64(level.height_m);
    out.u32(static_cast<std::uint32_t>(level.outline.size()));
    for (const Vector2& point : level.outline) {
      out.f64(point.x());
      out.f64(point.y());
    }
  }
  out.u32(static_cast<std::uint32_t>(layout.ramps.size()));
  for (const Ramp& ramp : layout.ramps) {
    out.i32(ramp.from_level);
    out.i32(ramp.to_level);
    for (const Vector2* point : {&ramp.start, &ramp.end}) {
      out.f64(point->x());
      out.f64(point->y());
    }
    out.f64(ramp.width_m);
  }
}

LevelLayout readLayout(bytes::Reader& in) {
  LevelLayout layout;
  // Vectors grow as read, never reserved by a count: a count larger than the bytes fails as
  // truncated after allocating no more than the bytes hold.
  const std::uint32_t levels = readCountAtMost(in, kMaxItems, "levels");
  std::uint64_t items = levels;
  for (std::uint32_t i = 0; i < levels; ++i) {
    LevelOutline& level = layout.levels.emplace_back();
    level.id = in.i32();
    level.height_m = in.f64();
    const std::uint32_t points = readCountAtMost(in, kMaxItems - items, "outline points");
    items += points;
    for (std::uint32_t k = 0; k < points; ++k) {
      const double x = in.f64();
      level.outline.emplace_back(x, in.f64());
    }
  }
  const std::uint32_t ramps = readCountAtMost(in, kMaxItems - items, "ramps");
  for (std::uint32_t i = 0; i < ramps; ++i) {
    Ramp& ramp = layout.ramps.emplace_back();
    ramp.from_level = in.i32();
    ramp.to_level = in.i32();
    for (Vector2* point : {&ramp.start, &ramp.end}) {
      point->x() = in.f64();
      point->y() = in.f64();
    }
    ramp.width_m = in.f64();
  }
  return layout;
}

void writeParticle(bytes::Writer& out, const Particle& p) {
  out.f64(p.x_m);
  out.f64(p.y_m);
  out.f64(p.yaw_rad);
  out.i32(p.level);
  out.i32(p.ramp);
  out.f64(p.weight);
}

Particle readParticle(bytes::Reader& in, std::size_t ramps) {
  Particle p;
  p.x_m = in.f64();
  p.y_m = in.f64();
  p.yaw_rad = in.f64();
  p.level = in.i32();
  p.ramp = in.i32();
  p.weight = in.f64();
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad) ||
      !std::isfinite(p.weight)) {
    in.fail("a particle's pose or weight is not finite");
  }
  if (p.ramp < -1 || p.ramp >= static_cast<std::int64_t>(ramps)) {
    in.fail("a particle on ramp " + std::to_string(p.ramp) + " of a layout with " +
            std::to_string(ramps) + " ramps");
  }
  return p;
}

std::vector<Particle> readParticles(bytes::Reader& in, std::uint64_t limit, std::size_t ramps,
                                    const std::string& what) {
  const std::uint32_t count = readCountAtMost(in, limit, what);
  std::vector<Particle> particles;
  for (std::uint32_t i = 0; i < count; ++i) particles.push_back(readParticle(in, ramps));
  return particles;
}

void writeEstimate(bytes::Writer& out, const LocalizationEstimate& e) {
  bytes::writePose(out, e.T_map_base);
  for (int k = 0; k < 9; ++k) out.f64(e.covariance(k));
  out.i32(e.level);
  out.f64(e.level_weight);
  out.f64(e.cluster_weight);
  out.f64(e.z_m);
  out.u8(e.on_ramp ? 1 : 0);
  out.f64(e.position_std_m);
  out.f64(e.n_eff);
  out.u64(e.particle_count);
  out.u8(e.converged ? 1 : 0);
}

LocalizationEstimate readEstimate(bytes::Reader& in) {
  LocalizationEstimate e;
  e.T_map_base = bytes::readPose<Pose2>(in, "the estimate's pose");
  for (int k = 0; k < 9; ++k) e.covariance(k) = in.f64();
  e.level = in.i32();
  e.level_weight = in.f64();
  e.cluster_weight = in.f64();
  e.z_m = in.f64();
  e.on_ramp = bytes::readFlag(in, "the estimate's on_ramp");
  e.position_std_m = in.f64();
  e.n_eff = in.f64();
  e.particle_count = in.u64();
  e.converged = bytes::readFlag(in, "the estimate's converged");
  return e;
}

void writePoseHypothesis(bytes::Writer& out, const PoseHypothesis& h) {
  bytes::writePose(out, h.T_map_base);
  out.i32(h.level);
  out.f64(h.score);
}

PoseHypothesis readPoseHypothesis(bytes::Reader& in) {
  PoseHypothesis h;
  h.T_map_base = bytes::readPose<Pose2>(in, "a hypothesis's pose");
  h.level = in.i32();
  h.score = in.f64();
  if (!std::isfinite(h.score)) in.fail("a hypothesis's score is not finite");
  return h;
}

}  // namespace

void MonteCarloLocalizer::saveState(bytes::Writer& out) const {
  out.header(kMagic, kVersion);
  writeLayout(out, layout_);
  out.u32(static_cast<std::uint32_t>(path_.size()));
  for (const Particle& place : path_) writeParticle(out, place);
  out.f64(path_length_m_);
  out.u32(static_cast<std::uint32_t>(particles_.size()));
  for (const Particle& p : particles_) writeParticle(out, p);
  out.u32(static_cast<std::uint32_t>(log_weights_.size()));
  for (double log_weight : log_weights_) out.f64(log_weight);
  // Not derived: a particle stays impossible from the motion that made it so to the next
  // resampling, whatever its place says then.
  out.u32(static_cast<std::uint32_t>(impossible_.size()));
  out.raw(impossible_.data(), impossible_.size());
  out.u8(T_odom_last_update_ ? 1 : 0);
  if (T_odom_last_update_) bytes::writePose(out, *T_odom_last_update_);
  out.u8(estimate_ ? 1 : 0);
  if (estimate_) writeEstimate(out, *estimate_);
  out.u8(force_update_ ? 1 : 0);
  out.u8(initialized_ ? 1 : 0);
  out.f64(w_slow_);
  out.f64(w_fast_);
  out.f64(last_fit_);
  out.u32(static_cast<std::uint32_t>(injection_hypotheses_.size()));
  for (const PoseHypothesis& h : injection_hypotheses_) writePoseHypothesis(out, h);
  out.f64(static_cast<double>(unknown_log_likelihood_));
  std::ostringstream rng;
  rng << rng_;
  out.str(rng.str());
  out.u8(spare_gaussian_ ? 1 : 0);
  if (spare_gaussian_) out.f64(*spare_gaussian_);
}

void MonteCarloLocalizer::loadState(bytes::Reader& in) {
  // Everything into locals first, then moved in: a failure anywhere leaves the localizer as it
  // was.
  in.expectHeader(kMagic, kVersion, "Monte Carlo localizer state");
  LevelLayout layout = readLayout(in);
  const std::size_t ramps = layout.ramps.size();
  const std::vector<Particle> places = readParticles(in, kMaxItems, ramps, "path places");
  std::deque<Particle> path(places.begin(), places.end());
  const double path_length_m = in.f64();
  const std::uint64_t max_particles =
      kParticlesPerMax * static_cast<std::uint64_t>(std::max(config_.max_particles, 1));
  std::vector<Particle> particles = readParticles(in, max_particles, ramps, "particles");
  const auto expectOnePerParticle = [&](const std::string& what) {
    const std::uint32_t n = in.u32();
    if (n != particles.size()) {
      in.fail(std::to_string(n) + " " + what + " for " + std::to_string(particles.size()) +
              " particles");
    }
  };
  expectOnePerParticle("log weights");
  std::vector<double> log_weights;
  for (std::size_t i = 0; i < particles.size(); ++i) {
    log_weights.push_back(in.f64());
    // A log of a normalised weight: 0 or less, -inf for an impossible particle.
    if (std::isnan(log_weights.back()) || log_weights.back() > 0.0) in.fail("a bad log weight");
  }
  expectOnePerParticle("impossible flags");
  std::vector<std::uint8_t> impossible;
  for (std::size_t i = 0; i < particles.size(); ++i) {
    impossible.push_back(bytes::readFlag(in, "an impossible flag"));
  }
  std::optional<Pose2> T_odom_last_update;
  if (bytes::readFlag(in, "has odometry")) T_odom_last_update = bytes::readPose<Pose2>(in, "the last odometry");
  std::optional<LocalizationEstimate> estimate;
  if (bytes::readFlag(in, "has an estimate")) estimate = readEstimate(in);
  const bool force_update = bytes::readFlag(in, "force_update");
  const bool initialized = bytes::readFlag(in, "initialized");
  const double w_slow = in.f64();
  const double w_fast = in.f64();
  const double last_fit = in.f64();
  std::vector<PoseHypothesis> injection_hypotheses;
  const std::uint32_t hypotheses = readCountAtMost(in, kMaxItems, "injection hypotheses");
  for (std::uint32_t i = 0; i < hypotheses; ++i) {
    injection_hypotheses.push_back(readPoseHypothesis(in));
  }
  const auto unknown_log_likelihood = static_cast<float>(in.f64());
  std::mt19937_64 rng;
  std::istringstream rng_text(in.str(kMaxRngChars));
  if (!(rng_text >> rng) || !(rng_text >> std::ws).eof()) {
    in.fail("the random generator's state does not parse");
  }
  std::optional<double> spare_gaussian;
  if (bytes::readFlag(in, "has a spare gaussian")) spare_gaussian = in.f64();

  layout_ = std::move(layout);
  path_ = std::move(path);
  path_length_m_ = path_length_m;
  particles_ = std::move(particles);
  log_weights_ = std::move(log_weights);
  impossible_ = std::move(impossible);
  beam_x_.clear();  // selected anew by every update
  beam_y_.clear();
  T_odom_last_update_ = T_odom_last_update;
  estimate_ = estimate;
  force_update_ = force_update;
  initialized_ = initialized;
  w_slow_ = w_slow;
  w_fast_ = w_fast;
  last_fit_ = last_fit;
  injection_hypotheses_ = std::move(injection_hypotheses);
  unknown_log_likelihood_ = unknown_log_likelihood;
  rng_ = rng;
  spare_gaussian_ = spare_gaussian;
}

}  // namespace mlm::base_station
