#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <utility>

namespace mlm::base_station {

const char* describe(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::kUpdated: return "updated";
    case UpdateStatus::kMotionOnly: return "empty observation: moved by odometry only";
    case UpdateStatus::kBelowMotionThreshold: return "moved less than update_min_d/update_min_a";
    case UpdateStatus::kNoMap: return "no level map yet: call setLevelMap";
    case UpdateStatus::kNotInitialized:
      return "not initialised: call setInitialPose or globalLocalization";
    case UpdateStatus::kNonFiniteOdometry: return "odometry pose is not finite (NaN or inf)";
    case UpdateStatus::kNonFiniteEndpoint:
      return "an endpoint or the sensor origin is not finite (NaN or inf)";
    case UpdateStatus::kAllImpossible:
      return "every particle was impossible: redrawn by global localization";
  }
  return "unknown status";
}

void loadMonteCarloLocalizerConfig(ConfigReader& reader, MonteCarloLocalizerConfig& config) {
  reader.getSection("likelihood_field", config.likelihood_field, loadLikelihoodFieldConfig);
  for (const auto& [key, value] :
       {std::pair<const char*, double*>{"alpha1", &config.alpha1}, {"alpha2", &config.alpha2},
        {"alpha3", &config.alpha3}, {"alpha4", &config.alpha4}}) {
    reader.get(key, *value);
    if (!(*value >= 0.0)) reader.fail(key, "must be >= 0");
  }
  reader.get("likelihood_exponent", config.likelihood_exponent);
  if (!(config.likelihood_exponent > 0.0 && config.likelihood_exponent <= 1.0)) {
    reader.fail("likelihood_exponent", "must be in (0, 1]");
  }
  reader.get("min_particles", config.min_particles);
  reader.get("max_particles", config.max_particles);
  reader.get("kld_epsilon", config.kld_epsilon);
  reader.get("kld_z", config.kld_z);
  reader.get("kld_bin_xy_m", config.kld_bin_xy_m);
  reader.get("kld_bin_yaw_rad", config.kld_bin_yaw_rad);
  reader.get("resample_ratio", config.resample_ratio);
  reader.get("random_injection", config.random_injection);
  reader.get("alpha_slow", config.alpha_slow);
  reader.get("alpha_fast", config.alpha_fast);
  reader.get("update_min_d_m", config.update_min_d_m);
  reader.get("update_min_a_rad", config.update_min_a_rad);
  reader.get("max_beams", config.max_beams);
  reader.get("converged_xy_std_m", config.converged_xy_std_m);
  reader.get("converged_yaw_std_rad", config.converged_yaw_std_rad);
  reader.get("converged_weight", config.converged_weight);
  reader.get("cluster_radius_m", config.cluster_radius_m);
  reader.get("cluster_yaw_rad", config.cluster_yaw_rad);
  reader.get("layout_replay_m", config.layout_replay_m);
  reader.get("injection_ratio", config.injection_ratio);
  reader.get("fit_inlier_distance_m", config.fit_inlier_distance_m);
  reader.get("min_fit", config.min_fit);
  reader.get("hypothesis_std_xy_m", config.hypothesis_std_xy_m);
  reader.get("hypothesis_std_yaw_rad", config.hypothesis_std_yaw_rad);
  reader.get("hypothesis_uniform_share", config.hypothesis_uniform_share);
  int seed = static_cast<int>(config.seed);
  reader.get("seed", seed);
  config.seed = static_cast<std::uint64_t>(seed);
  reader.rejectUnknownKeys();
  if (!(config.converged_weight > 0.0 && config.converged_weight <= 1.0)) {
    reader.fail("converged_weight", "must be in (0, 1]");
  }
  if (!(config.min_fit > 0.0 && config.min_fit <= 1.0)) reader.fail("min_fit", "must be in (0, 1]");
  if (!(config.fit_inlier_distance_m > 0.0)) reader.fail("fit_inlier_distance_m", "must be positive");
  if (!(config.hypothesis_std_xy_m >= 0.0)) reader.fail("hypothesis_std_xy_m", "must be >= 0");
  if (!(config.hypothesis_std_yaw_rad >= 0.0)) reader.fail("hypothesis_std_yaw_rad", "must be >= 0");
  if (!(config.hypothesis_uniform_share >= 0.0 && config.hypothesis_uniform_share <= 1.0)) {
    reader.fail("hypothesis_uniform_share", "must be in [0, 1]");
  }
  if (!(config.cluster_radius_m > 0.0)) reader.fail("cluster_radius_m", "must be positive");
  if (!(config.cluster_yaw_rad > 0.0)) reader.fail("cluster_yaw_rad", "must be positive");
  if (!(config.layout_replay_m >= 0.0)) reader.fail("layout_replay_m", "must be >= 0");
  if (!(config.injection_ratio > 0.0 && config.injection_ratio <= 1.0)) {
    reader.fail("injection_ratio", "must be in (0, 1]");
  }
  if (!(config.min_particles >= 1 && config.min_particles <= config.max_particles)) {
    reader.fail("min_particles", "needs 1 <= min_particles <= max_particles");
  }
  if (!(config.kld_epsilon > 0.0 && config.kld_z > 0.0)) {
    reader.fail("kld_epsilon", "kld_epsilon and kld_z must be positive");
  }
  if (!(config.kld_bin_xy_m > 0.0 && config.kld_bin_yaw_rad > 0.0)) {
    reader.fail("kld_bin_xy_m", "bin sizes must be positive");
  }
  if (!(config.resample_ratio >= 0.0 && config.resample_ratio <= 1.0)) {
    reader.fail("resample_ratio", "must be in [0, 1]");
  }
  if (!(config.alpha_slow > 0.0 && config.alpha_slow < config.alpha_fast &&
        config.alpha_fast <= 1.0)) {
    reader.fail("alpha_slow", "needs 0 < alpha_slow < alpha_fast <= 1");
  }
  if (!(config.update_min_d_m >= 0.0 && config.update_min_a_rad >= 0.0)) {
    reader.fail("update_min_d_m", "update thresholds must be >= 0");
  }
  if (config.max_beams < 1) reader.fail("max_beams", "must be >= 1");
}

MonteCarloLocalizer::MonteCarloLocalizer(const MonteCarloLocalizerConfig& config,
                                         LevelLayout layout)
    : config_(config),
      layout_(std::move(layout)),
      unknown_log_likelihood_(unknownLogLikelihood(config.likelihood_field)),
      rng_(config.seed) {}

void MonteCarloLocalizer::setLevelMap(LevelId level, const OccupancyGrid& grid,
                                      double level_height_m) {
  LikelihoodField field(grid, config_.likelihood_field);
  for (LevelMap& map : maps_) {
    if (map.id == level) {
      map.height_m = level_height_m;
      map.field = std::move(field);
      return;
    }
  }
  maps_.push_back({level, level_height_m, std::move(field)});
}

bool MonteCarloLocalizer::hasMap(LevelId level) const { return mapOf(level) != nullptr; }

std::optional<LevelId> MonteCarloLocalizer::setLayout(LevelLayout layout) {
  layout_ = std::move(layout);
  std::optional<LevelId> moved;
  if (estimate_ && path_.size() >= 2) {
    // A walker along the estimate's path, under the new layout. A step longer than a jump of
    // the estimate (the filter changed its mind) restarts the walk there.
    constexpr double kJumpM = 2.0;
    Particle walker = path_.front();
    classify(walker);
    for (std::size_t k = 1; k < path_.size(); ++k) {
      const Vector2 previous(walker.x_m, walker.y_m);
      const Vector2 next(path_[k].x_m, path_[k].y_m);
      if ((next - previous).norm() > kJumpM) {
        walker = path_[k];
        classify(walker);
        continue;
      }
      walker.x_m = next.x();
      walker.y_m = next.y();
      if (!placeOnLevels(walker, previous)) walker.ramp = -1;  // off a side: stays on its level
    }
    // A walk that ends on a ramp needs nothing: classify() below puts the particles there on
    // the ramp's levels by their place along it.
    const LevelId current = estimate_->level;
    if (walker.ramp < 0 && !estimate_->on_ramp && walker.level != current) {
      for (Particle& p : particles_) {
        if (p.level == current) p.level = walker.level;
      }
      moved = walker.level;
      path_.clear();
      path_length_m_ = 0.0;
    }
  }
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    impossible_[i] = classify(particles_[i]) ? 0 : 1;  // ramp indices of the new layout
  }
  if (moved) estimate_ = computeEstimate();
  return moved;
}

void MonteCarloLocalizer::recordPath() {
  if (!estimate_ || !(config_.layout_replay_m > 0.0)) return;
  Particle place;
  place.x_m = estimate_->T_map_base.translation().x();
  place.y_m = estimate_->T_map_base.translation().y();
  place.level = estimate_->level;
  if (!path_.empty()) {
    path_length_m_ += std::hypot(place.x_m - path_.back().x_m, place.y_m - path_.back().y_m);
  }
  path_.push_back(place);
  while (path_.size() > 2) {
    const double first = std::hypot(path_[1].x_m - path_[0].x_m, path_[1].y_m - path_[0].y_m);
    if (path_length_m_ - first < config_.layout_replay_m) break;
    path_length_m_ -= first;
    path_.pop_front();
  }
}

const MonteCarloLocalizer::LevelMap* MonteCarloLocalizer::mapOf(LevelId level) const {
  for (const LevelMap& map : maps_) {
    if (map.id == level) return &map;
  }
  return nullptr;
}

std::optional<double> MonteCarloLocalizer::fitAt(const Pose2& T_map_base, LevelId level,
                                                 const Observation& observation) const {
  const LevelMap* map = mapOf(level);
  if (map == nullptr || observation.endpoints_in_base.empty()) return std::nullopt;
  const float inlier = static_cast<float>(
      logLikelihoodAtDistance(config_.likelihood_field, config_.fit_inlier_distance_m));
  std::size_t inliers = 0;
  for (const Vector2& endpoint : observation.endpoints_in_base) {
    inliers += map->field.logLikelihoodAt(T_map_base * endpoint) >= inlier;
  }
  return static_cast<double>(inliers) / static_cast<double>(observation.endpoints_in_base.size());
}

double MonteCarloLocalizer::coverageAt(const Pose2& T_map_base, LevelId level,
                                       const Observation& observation) const {
  const LevelMap* map = mapOf(level);
  if (map == nullptr || observation.endpoints_in_base.empty()) return 0.0;
  std::size_t known = 0;
  for (const Vector2& endpoint : observation.endpoints_in_base) {
    known += map->field.knownAt(T_map_base * endpoint);
  }
  return static_cast<double>(known) / static_cast<double>(observation.endpoints_in_base.size());
}

double MonteCarloLocalizer::levelHeight(LevelId level) const {
  if (const LevelMap* map = mapOf(level)) return map->height_m;
  if (const LevelOutline* outline = layout_.find(level)) return outline->height_m;
  return 0.0;
}

double MonteCarloLocalizer::heightOf(const Particle& particle) const {
  if (particle.ramp < 0) return levelHeight(particle.level);
  const Ramp& ramp = layout_.ramps[static_cast<std::size_t>(particle.ramp)];
  const double along = rampCoordinates(ramp, Vector2(particle.x_m, particle.y_m)).along_m;
  const double t = std::clamp(along / ramp.length_m(), 0.0, 1.0);
  return (1.0 - t) * levelHeight(ramp.from_level) + t * levelHeight(ramp.to_level);
}

double MonteCarloLocalizer::gaussian() {
  // Box-Muller, both values used: deterministic across standard libraries.
  if (spare_gaussian_) {
    const double value = *spare_gaussian_;
    spare_gaussian_.reset();
    return value;
  }
  const double radius = std::sqrt(-2.0 * std::log(1.0 - uniform()));
  const double angle = 2.0 * M_PI * uniform();
  spare_gaussian_ = radius * std::sin(angle);
  return radius * std::cos(angle);
}

void MonteCarloLocalizer::setInitialPose(const Pose2& T_map_base,
                                         const Eigen::Matrix3d& covariance, LevelId level) {
  if (mapOf(level) == nullptr && layout_.find(level) == nullptr) {
    throw InputError("setInitialPose: level " + std::to_string(level) +
                     " has no map and is not in the level layout");
  }
  if (!T_map_base.matrix().allFinite() || !covariance.allFinite()) {
    throw InputError("setInitialPose: the pose or the covariance is not finite");
  }
  // Square root of the covariance with negative eigenvalues clipped.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 *
                                                             (covariance + covariance.transpose()));
  const Eigen::Matrix3d sqrt_cov = eigen.eigenvectors() *
                                   eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  const Eigen::Vector3d mean(T_map_base.translation().x(), T_map_base.translation().y(),
                             yawOf(T_map_base));
  const std::size_t count = static_cast<std::size_t>(config_.max_particles);
  particles_.assign(count, Particle{});
  impossible_.assign(count, 0);
  for (std::size_t i = 0; i < count; ++i) {
    // One draw per statement (gcc's order): the same particles from any compiler.
    const double noise_yaw = gaussian();
    const double noise_y = gaussian();
    const double noise_x = gaussian();
    const Eigen::Vector3d noise(noise_x, noise_y, noise_yaw);
    const Eigen::Vector3d sample = mean + sqrt_cov * noise;
    Particle& p = particles_[i];
    p = {sample.x(), sample.y(), wrapAngle(sample.z()), level, -1, 0.0};
    impossible_[i] = classify(p) ? 0 : 1;
  }
  resetWeights();
  initialized_ = true;
  force_update_ = true;
  w_slow_ = w_fast_ = 0.0;  // a new belief: its fit is averaged afresh
  path_.clear();  // and its path starts afresh
  path_length_m_ = 0.0;
  estimate_ = computeEstimate();
}

bool MonteCarloLocalizer::globalLocalization() {
  std::size_t free_cells = 0;
  for (const LevelMap& map : maps_) free_cells += map.field.freeCells().size();
  if (free_cells == 0) return false;
  const std::size_t count = static_cast<std::size_t>(config_.max_particles);
  particles_.resize(count);
  impossible_.assign(count, 0);
  for (std::size_t i = 0; i < count; ++i) {
    particles_[i] = randomParticle();
    impossible_[i] = classify(particles_[i]) ? 0 : 1;
  }
  resetWeights();
  initialized_ = true;
  force_update_ = true;
  w_slow_ = w_fast_ = 0.0;  // a new belief: its fit is averaged afresh
  path_.clear();  // and its path starts afresh
  path_length_m_ = 0.0;
  estimate_ = computeEstimate();
  return true;
}

bool MonteCarloLocalizer::seedFromHypotheses(const std::vector<PoseHypothesis>& hypotheses) {
  const bool usable = std::any_of(hypotheses.begin(), hypotheses.end(), [&](const PoseHypothesis& h) {
    return mapOf(h.level) != nullptr && h.score > 0.0 && h.T_map_base.matrix().allFinite();
  });
  if (!usable) return false;
  const std::size_t count = static_cast<std::size_t>(config_.max_particles);
  particles_.resize(count);
  impossible_.assign(count, 0);
  for (std::size_t i = 0; i < count; ++i) {
    particles_[i] = injectedParticle(hypotheses);
    impossible_[i] = classify(particles_[i]) ? 0 : 1;
  }
  resetWeights();
  initialized_ = true;
  force_update_ = true;
  w_slow_ = w_fast_ = 0.0;  // a new belief: its fit is averaged afresh
  path_.clear();  // and its path starts afresh
  path_length_m_ = 0.0;
  estimate_ = computeEstimate();
  return true;
}

void MonteCarloLocalizer::setInjectionHypotheses(std::vector<PoseHypothesis> hypotheses) {
  injection_hypotheses_ = std::move(hypotheses);
}

void MonteCarloLocalizer::selectBeams(const Observation& observation) {
  beam_x_.clear();
  beam_y_.clear();
  const double max_range = config_.likelihood_field.max_range_m;
  std::vector<std::size_t> in_range;
  in_range.reserve(observation.endpoints_in_base.size());
  for (std::size_t i = 0; i < observation.endpoints_in_base.size(); ++i) {
    if ((observation.endpoints_in_base[i] - observation.sensor_in_base).norm() <= max_range) {
      in_range.push_back(i);
    }
  }
  // Evenly spread over the scan: beam k of n takes endpoint floor(k * size / n).
  const std::size_t n = std::min(in_range.size(), static_cast<std::size_t>(config_.max_beams));
  for (std::size_t k = 0; k < n; ++k) {
    const Vector2& e = observation.endpoints_in_base[in_range[k * in_range.size() / n]];
    beam_x_.push_back(static_cast<float>(e.x()));
    beam_y_.push_back(static_cast<float>(e.y()));
  }
}

UpdateResult MonteCarloLocalizer::update(const Pose2& T_odom_base,
                                         const Observation& observation, bool allow_injection) {
  UpdateResult result;
  auto finish = [&](UpdateStatus status) {
    result.status = status;
    return result;
  };
  // 1. Reject what cannot be used, before anything changes.
  if (!T_odom_base.matrix().allFinite()) return finish(UpdateStatus::kNonFiniteOdometry);
  bool finite = observation.sensor_in_base.allFinite();
  for (const Vector2& e : observation.endpoints_in_base) finite = finite && e.allFinite();
  if (!finite) return finish(UpdateStatus::kNonFiniteEndpoint);
  if (!initialized_) return finish(maps_.empty() ? UpdateStatus::kNoMap : UpdateStatus::kNotInitialized);
  // 2. Run only after enough motion (or right after an initialisation).
  const Pose2 T_odom_previous = T_odom_last_update_.value_or(T_odom_base);
  const Pose2 delta = T_odom_previous.inverse() * T_odom_base;
  if (!force_update_ && delta.translation().norm() < config_.update_min_d_m &&
      std::abs(yawOf(delta)) < config_.update_min_a_rad) {
    return finish(UpdateStatus::kBelowMotionThreshold);
  }
  force_update_ = false;
  T_odom_last_update_ = T_odom_base;
  // 3. Motion model, levels and ramps; without a map yet, that is all.
  sampleMotion(T_odom_previous, T_odom_base);
  if (maps_.empty()) {
    estimate_ = computeEstimate();
    recordPath();
    return finish(UpdateStatus::kNoMap);
  }
  // 4. Sensor model.
  selectBeams(observation);
  result.beams_used = static_cast<int>(beam_x_.size());
  const double log_marginal = weighParticles();
  if (!std::isfinite(log_marginal)) {
    globalLocalization();
    return finish(UpdateStatus::kAllImpossible);
  }
  estimate_ = computeEstimate();
  recordPath();
  if (beam_x_.empty()) return finish(UpdateStatus::kMotionOnly);
  // 5. Augmented MCL on the fit (the weighted share of beams that end near a wall) rather than
  //    on the scan likelihood: with a sharp sensor model the likelihood swings by orders of
  //    magnitude between places, so its long-term average says little; the share of fitting
  //    beams stays high wherever the robot is localized and drops when it is lost or kidnapped.
  const double w_avg = last_fit_;
  result.fit = last_fit_;
  if (!allow_injection) {
    result.resampled = resample(0.0);
    return finish(UpdateStatus::kUpdated);
  }
  w_slow_ = w_slow_ == 0.0 ? w_avg : w_slow_ + config_.alpha_slow * (w_avg - w_slow_);
  w_fast_ = w_fast_ == 0.0 ? w_avg : w_fast_ + config_.alpha_fast * (w_avg - w_fast_);
  if (config_.random_injection) {
    // Thrun's rule against the filter's own long-term fit, and an absolute floor: a filter that
    // converged on a wrong pose from the start has a poor long-term fit to compare against.
    result.injection_probability =
        std::max({0.0, 1.0 - w_fast_ / (config_.injection_ratio * w_slow_),
                  1.0 - w_fast_ / config_.min_fit});
  }
  // 6. Selective resampling.
  result.resampled = resample(result.injection_probability);
  return finish(UpdateStatus::kUpdated);
}

std::optional<LocalizationEstimate> MonteCarloLocalizer::estimate() const { return estimate_; }

LocalizationEstimate MonteCarloLocalizer::computeEstimate() const {
  LocalizationEstimate out;
  out.particle_count = particles_.size();
  double sum_w2 = 0.0;
  for (const Particle& p : particles_) sum_w2 += p.weight * p.weight;
  out.n_eff = sum_w2 > 0.0 ? 1.0 / sum_w2 : 0.0;
  if (particles_.empty()) return out;

  // The estimate is the heaviest cluster, not the mean of all particles: injected or aliased
  // particles elsewhere (the other end of a corridor) must not pull it. Clusters grow by a few
  // mean-shift steps from the heaviest particles; the one holding the most weight wins.
  const double radius_sq = config_.cluster_radius_m * config_.cluster_radius_m;
  const auto inCluster = [&](const Particle& p, LevelId level, const Eigen::Vector3d& mean) {
    return p.level == level && (Vector2(p.x_m, p.y_m) - mean.head<2>()).squaredNorm() <= radius_sq &&
           std::abs(wrapAngle(p.yaw_rad - mean.z())) <= config_.cluster_yaw_rad;
  };
  std::vector<std::size_t> order(particles_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const std::size_t seeds = std::min<std::size_t>(5, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(seeds), order.end(),
                    [&](std::size_t a, std::size_t b) { return particles_[a].weight > particles_[b].weight; });
  Eigen::Vector3d best_mean = Eigen::Vector3d::Zero();
  LevelId best_level = particles_[order[0]].level;
  double best_weight = -1.0;
  for (std::size_t k = 0; k < seeds; ++k) {
    const Particle& seed = particles_[order[k]];
    Eigen::Vector3d mean(seed.x_m, seed.y_m, seed.yaw_rad);
    double weight = 0.0;
    for (int step = 0; step < 3; ++step) {
      double x = 0.0, y = 0.0, c = 0.0, s = 0.0;
      weight = 0.0;
      for (const Particle& p : particles_) {
        if (!inCluster(p, seed.level, mean)) continue;
        x += p.weight * p.x_m;
        y += p.weight * p.y_m;
        c += p.weight * std::cos(p.yaw_rad);
        s += p.weight * std::sin(p.yaw_rad);
        weight += p.weight;
      }
      if (!(weight > 0.0)) break;
      mean = Eigen::Vector3d(x / weight, y / weight, std::atan2(s, c));
    }
    if (weight > best_weight) {
      best_weight = weight;
      best_mean = mean;
      best_level = seed.level;
    }
  }
  out.level = best_level;
  out.cluster_weight = std::max(0.0, best_weight);
  for (const Particle& p : particles_) out.level_weight += p.level == best_level ? p.weight : 0.0;
  if (!(best_weight > 0.0)) return out;

  double z = 0.0, on_ramp = 0.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Particle& p : particles_) {
    if (!inCluster(p, best_level, best_mean)) continue;
    z += p.weight * heightOf(p);
    if (p.ramp >= 0) on_ramp += p.weight;
    const Eigen::Vector3d d(p.x_m - best_mean.x(), p.y_m - best_mean.y(),
                            wrapAngle(p.yaw_rad - best_mean.z()));
    cov += (p.weight / best_weight) * d * d.transpose();
  }
  out.T_map_base = makePose2(best_mean.x(), best_mean.y(), best_mean.z());
  out.covariance = cov;
  out.z_m = z / best_weight;
  out.on_ramp = on_ramp > 0.5 * best_weight;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> xy(cov.topLeftCorner<2, 2>());
  out.position_std_m = std::sqrt(std::max(0.0, xy.eigenvalues().maxCoeff()));
  out.converged = out.position_std_m < config_.converged_xy_std_m &&
                  std::sqrt(cov(2, 2)) < config_.converged_yaw_std_rad &&
                  out.cluster_weight >= config_.converged_weight;
  return out;
}

}  // namespace mlm::base_station
