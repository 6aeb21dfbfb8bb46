// The per-update steps of MonteCarloLocalizer: motion, levels and ramps, weighting, resampling.
#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"

#include <algorithm>
#include <limits>

namespace mlm::base_station {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

double wrapFast(double angle) {
  while (angle > M_PI) angle -= 2.0 * M_PI;
  while (angle <= -M_PI) angle += 2.0 * M_PI;
  return angle;
}

// Low-variance (systematic) resampling: `count` indices into the normalised `particles`.
std::vector<std::size_t> lowVariance(const std::vector<Particle>& particles, std::size_t count,
                                     double uniform01) {
  std::vector<std::size_t> indices(count);
  const double step = 1.0 / static_cast<double>(count);
  // In (0, step]: a zero-weight first particle is never drawn.
  const double start = (1.0 - uniform01) * step;
  std::size_t i = 0;
  double cumulative = particles[0].weight;
  for (std::size_t m = 0; m < count; ++m) {
    const double u = start + static_cast<double>(m) * step;
    while (u > cumulative && i + 1 < particles.size()) cumulative += particles[++i].weight;
    indices[m] = i;
  }
  return indices;
}

}  // namespace

void MonteCarloLocalizer::sampleMotion(const Pose2& T_odom_previous,
                                       const Pose2& T_odom_current) {
  // sample_motion_model_odometry (Probabilistic Robotics, table 5.6) with variances.
  const Vector2 shift = T_odom_current.translation() - T_odom_previous.translation();
  const double yaw_previous = yawOf(T_odom_previous);
  const double turn = wrapAngle(yawOf(T_odom_current) - yaw_previous);
  double trans = shift.norm();
  double rot1 = trans < 0.01 ? 0.0 : wrapAngle(std::atan2(shift.y(), shift.x()) - yaw_previous);
  if (std::abs(rot1) > M_PI / 2) {  // driving backwards: a small rot1 and a negative trans
    rot1 = wrapAngle(rot1 + M_PI);
    trans = -trans;
  }
  const double rot2 = wrapAngle(turn - rot1);
  const double sd_rot1 = std::sqrt(config_.alpha1 * rot1 * rot1 + config_.alpha2 * trans * trans);
  const double sd_trans = std::sqrt(config_.alpha3 * trans * trans +
                                    config_.alpha4 * (rot1 * rot1 + rot2 * rot2));
  const double sd_rot2 = std::sqrt(config_.alpha1 * rot2 * rot2 + config_.alpha2 * trans * trans);
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    Particle& p = particles_[i];
    const double rot1_hat = rot1 - sd_rot1 * gaussian();
    const double trans_hat = trans - sd_trans * gaussian();
    const double rot2_hat = rot2 - sd_rot2 * gaussian();
    const Vector2 previous_xy(p.x_m, p.y_m);
    const double heading = p.yaw_rad + rot1_hat;
    p.x_m += trans_hat * std::cos(heading);
    p.y_m += trans_hat * std::sin(heading);
    p.yaw_rad = wrapFast(heading + rot2_hat);
    if (!impossible_[i] && !placeOnLevels(p, previous_xy)) impossible_[i] = 1;
  }
}

bool MonteCarloLocalizer::placeOnLevels(Particle& p, const Vector2& previous_xy) const {
  const Vector2 xy(p.x_m, p.y_m);
  if (p.ramp >= 0) {
    const Ramp& ramp = layout_.ramps[static_cast<std::size_t>(p.ramp)];
    if (insideRamp(ramp, xy)) {
      const bool upper_half = rampCoordinates(ramp, xy).along_m > 0.5 * ramp.length_m();
      p.level = upper_half ? ramp.to_level : ramp.from_level;
      return true;
    }
    const RampExit exit = rampExit(ramp, previous_xy, xy);
    if (exit == RampExit::kSide) return false;
    p.level = exit == RampExit::kTop ? ramp.to_level : ramp.from_level;
    p.ramp = -1;
  } else {
    for (std::size_t r = 0; r < layout_.ramps.size(); ++r) {
      const Ramp& ramp = layout_.ramps[r];
      if ((p.level != ramp.from_level && p.level != ramp.to_level) || !insideRamp(ramp, xy)) {
        continue;
      }
      // Onto a ramp only from its own level's edge: the foot from below, the top from above.
      const RampExit entry = rampEntry(ramp, previous_xy, xy);
      const bool allowed = (entry == RampExit::kFoot && p.level == ramp.from_level) ||
                           (entry == RampExit::kTop && p.level == ramp.to_level);
      if (!allowed) return false;
      p.ramp = static_cast<std::int32_t>(r);
      const bool upper_half = rampCoordinates(ramp, xy).along_m > 0.5 * ramp.length_m();
      p.level = upper_half ? ramp.to_level : ramp.from_level;
      return true;
    }
  }
  return withinOutline(layout_, p.level, xy);
}

bool MonteCarloLocalizer::classify(Particle& p) const {
  const Vector2 xy(p.x_m, p.y_m);
  p.ramp = -1;
  for (std::size_t r = 0; r < layout_.ramps.size(); ++r) {
    const Ramp& ramp = layout_.ramps[r];
    if ((p.level == ramp.from_level || p.level == ramp.to_level) && insideRamp(ramp, xy)) {
      p.ramp = static_cast<std::int32_t>(r);
      const bool upper_half = rampCoordinates(ramp, xy).along_m > 0.5 * ramp.length_m();
      p.level = upper_half ? ramp.to_level : ramp.from_level;
      return true;
    }
  }
  return withinOutline(layout_, p.level, xy);
}

double MonteCarloLocalizer::weighParticles() {
  const std::size_t beams = beam_x_.size();
  const float* bx = beam_x_.data();
  const float* by = beam_y_.data();
  const LevelMap* map = nullptr;
  // Per map: T_grid_map in cell units, refreshed when the level changes between particles.
  Eigen::Matrix2d R_grid_map = Eigen::Matrix2d::Identity();
  Vector2 t_grid_map = Vector2::Zero();
  double max_log_w = kNegInf;
  // The fit: the share of beams ending within fit_inlier_distance_m of a wall, averaged over the
  // particles by their weights before this scan.
  const float inlier_log_likelihood = static_cast<float>(
      logLikelihoodAtDistance(config_.likelihood_field, config_.fit_inlier_distance_m));
  double fit = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const Particle& p = particles_[i];
    if (impossible_[i]) {
      log_weights_[i] = kNegInf;
      continue;
    }
    if (map == nullptr || map->id != p.level) {
      map = mapOf(p.level);
      if (map != nullptr) {
        const Pose2 T_grid_map = map->field.T_map_grid().inverse();
        R_grid_map = T_grid_map.linear() / map->field.resolution();
        t_grid_map = T_grid_map.translation() / map->field.resolution();
      }
    }
    double log_likelihood = 0.0;
    if (map == nullptr) {
      log_likelihood = static_cast<double>(beams) * unknown_log_likelihood_;
    } else {
      // T_grid_base = T_grid_map * T_map_base, as a 2x2 and a shift in cells, in float.
      const Eigen::Matrix2d R = R_grid_map * Eigen::Rotation2Dd(p.yaw_rad).toRotationMatrix();
      const Vector2 t = R_grid_map * Vector2(p.x_m, p.y_m) + t_grid_map;
      const float a00 = static_cast<float>(R(0, 0)), a01 = static_cast<float>(R(0, 1));
      const float a10 = static_cast<float>(R(1, 0)), a11 = static_cast<float>(R(1, 1));
      const float tx = static_cast<float>(t.x()), ty = static_cast<float>(t.y());
      const LikelihoodField& field = map->field;
      const float width = static_cast<float>(field.width());
      const float height = static_cast<float>(field.height());
      const float* table = field.table();
      const float off_grid = field.offGridLogLikelihood();
      const int stride = field.width();
      float sum = 0.0f;
      int inliers = 0;
      for (std::size_t b = 0; b < beams; ++b) {
        const float gx = a00 * bx[b] + a01 * by[b] + tx;
        const float gy = a10 * bx[b] + a11 * by[b] + ty;
        // Negative values fail the test before the truncating cast.
        const float value = gx >= 0.0f && gy >= 0.0f && gx < width && gy < height
                                ? table[static_cast<int>(gy) * stride + static_cast<int>(gx)]
                                : off_grid;
        sum += value;
        inliers += value >= inlier_log_likelihood;
      }
      log_likelihood = static_cast<double>(sum);
      fit += p.weight * static_cast<double>(inliers) / static_cast<double>(beams);
    }
    log_weights_[i] += config_.likelihood_exponent * log_likelihood;

    max_log_w = std::max(max_log_w, log_weights_[i]);
  }
  last_fit_ = fit;
  if (!std::isfinite(max_log_w)) return kNegInf;
  double sum = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    particles_[i].weight = std::exp(log_weights_[i] - max_log_w);
    sum += particles_[i].weight;
  }
  const double log_sum = std::log(sum);
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    particles_[i].weight /= sum;
    log_weights_[i] -= max_log_w + log_sum;
  }
  // The previous weights were normalised, so this is log sum_i w_i p(z | x_i).
  return max_log_w + log_sum;
}

bool MonteCarloLocalizer::resample(double injection_probability) {
  double sum_w2 = 0.0;
  for (const Particle& p : particles_) sum_w2 += p.weight * p.weight;
  const double n_eff = 1.0 / sum_w2;
  if (n_eff >= config_.resample_ratio * static_cast<double>(particles_.size()) &&
      injection_probability <= 0.0) {
    return false;
  }
  // KLD: the size that bounds the error for the bins the resampled set occupies, found by one
  // fixed-point step from the current size.
  std::vector<std::size_t> indices = lowVariance(particles_, particles_.size(), uniform());
  const std::size_t count = kldParticleCount(indices);
  if (count != indices.size()) indices = lowVariance(particles_, count, uniform());
  std::vector<Particle> resampled(count);
  std::vector<std::uint8_t> impossible(count, 0);
  for (std::size_t m = 0; m < count; ++m) {
    resampled[m] = particles_[indices[m]];
    impossible[m] = impossible_[indices[m]];
  }
  std::size_t free_cells = 0;
  for (const LevelMap& map : maps_) free_cells += map.field.freeCells().size();
  if (injection_probability > 0.0 && free_cells > 0) {
    for (std::size_t m = 0; m < count; ++m) {
      if (uniform() >= injection_probability) continue;
      resampled[m] = injectedParticle(injection_hypotheses_);
      impossible[m] = classify(resampled[m]) ? 0 : 1;
    }
  }
  particles_ = std::move(resampled);
  impossible_ = std::move(impossible);
  injection_hypotheses_.clear();
  resetWeights();
  return true;
}

std::size_t MonteCarloLocalizer::kldParticleCount(const std::vector<std::size_t>& survivors) const {
  const std::size_t min_count = static_cast<std::size_t>(config_.min_particles);
  const std::size_t max_count = static_cast<std::size_t>(config_.max_particles);
  if (min_count >= max_count) return max_count;
  std::vector<std::uint64_t> bins;
  bins.reserve(survivors.size());
  for (std::size_t index : survivors) {
    const Particle& p = particles_[index];
    const auto bx = static_cast<std::int64_t>(std::floor(p.x_m / config_.kld_bin_xy_m));
    const auto by = static_cast<std::int64_t>(std::floor(p.y_m / config_.kld_bin_xy_m));
    const auto byaw = static_cast<std::int64_t>(std::floor((p.yaw_rad + M_PI) / config_.kld_bin_yaw_rad));
    bins.push_back((static_cast<std::uint64_t>(bx) & 0xFFFFF) << 44 |
                   (static_cast<std::uint64_t>(by) & 0xFFFFF) << 24 |
                   (static_cast<std::uint64_t>(byaw) & 0xFFF) << 12 |
                   (static_cast<std::uint64_t>(p.level) & 0xFFF));
  }
  std::sort(bins.begin(), bins.end());
  const auto k = static_cast<double>(std::unique(bins.begin(), bins.end()) - bins.begin());
  if (k <= 1.0) return min_count;
  // Fox 2003, eq. 13: the Wilson-Hilferty approximation of the chi-square quantile.
  const double a = 2.0 / (9.0 * (k - 1.0));
  const double b = 1.0 - a + std::sqrt(a) * config_.kld_z;
  const double n = (k - 1.0) / (2.0 * config_.kld_epsilon) * b * b * b;
  return std::clamp(static_cast<std::size_t>(std::ceil(n)), min_count, max_count);
}

Particle MonteCarloLocalizer::randomParticle() {
  std::size_t total = 0;
  for (const LevelMap& map : maps_) total += map.field.freeCells().size();
  Particle p;
  // A free cell of any level with equal chance, retried a few times when it lies outside its
  // level's outline; the last draw is kept (and is then impossible) after that.
  for (int attempt = 0; attempt < 16; ++attempt) {
    std::size_t pick = std::min(static_cast<std::size_t>(uniform() * static_cast<double>(total)),
                                total - 1);
    const LevelMap* map = &maps_.front();
    for (const LevelMap& candidate : maps_) {
      map = &candidate;
      if (pick < candidate.field.freeCells().size()) break;
      pick -= candidate.field.freeCells().size();
    }
    const LikelihoodField& field = map->field;
    const Vector2 center = field.cellCenterInMap(field.freeCells()[pick]);
    // One draw per statement: a call's arguments come in an order of the compiler's choosing,
    // and a seed must give the same particles from any compiler (this is gcc's order).
    const double jitter_y = uniform() - 0.5;
    const double jitter_x = uniform() - 0.5;
    const Vector2 jitter =
        field.T_map_grid().linear() * Vector2(jitter_x, jitter_y) * field.resolution();
    p = {center.x() + jitter.x(), center.y() + jitter.y(), M_PI * (2.0 * uniform() - 1.0),
         map->id, -1, 0.0};
    Particle placed = p;
    if (classify(placed)) return placed;
  }
  return p;
}

Particle MonteCarloLocalizer::injectedParticle(const std::vector<PoseHypothesis>& hypotheses) {
  double total = 0.0;
  for (const PoseHypothesis& h : hypotheses) total += mapOf(h.level) != nullptr ? h.score : 0.0;
  if (!(total > 0.0) || uniform() < config_.hypothesis_uniform_share) return randomParticle();
  double pick = uniform() * total;
  const PoseHypothesis* chosen = &hypotheses.back();
  for (const PoseHypothesis& h : hypotheses) {
    if (mapOf(h.level) == nullptr) continue;
    chosen = &h;
    if (pick < h.score) break;
    pick -= h.score;
  }
  Particle p;
  p.x_m = chosen->T_map_base.translation().x() + config_.hypothesis_std_xy_m * gaussian();
  p.y_m = chosen->T_map_base.translation().y() + config_.hypothesis_std_xy_m * gaussian();
  p.yaw_rad = wrapAngle(yawOf(chosen->T_map_base) + config_.hypothesis_std_yaw_rad * gaussian());
  p.level = chosen->level;
  classify(p);  // an impossible draw is weighed like any other: it vanishes at resampling
  return p;
}

void MonteCarloLocalizer::resetWeights() {
  // Equal weights over the possible particles; impossible ones get 0 (all equal if none is).
  std::size_t possible = 0;
  for (std::uint8_t flag : impossible_) possible += flag ? 0 : 1;
  const bool any = possible > 0;
  const double n = static_cast<double>(any ? possible : particles_.size());
  log_weights_.resize(particles_.size());
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const bool zero = any && impossible_[i];
    particles_[i].weight = zero ? 0.0 : 1.0 / n;
    log_weights_[i] = zero ? kNegInf : -std::log(n);
  }
}

}  // namespace mlm::base_station
