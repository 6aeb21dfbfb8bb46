// Level-aware Monte Carlo localization of one robot in a multi-level building: a particle filter
// over (x, y, yaw, level) with the odometry motion model, the likelihood-field sensor model,
// KLD-adaptive sample size, augmented-MCL random injection and selective low-variance
// resampling (Thrun, Burgard, Fox: Probabilistic Robotics, 5.4, 6.4, 8.3; Fox 2003). ROS-free.
//
// Frames: `map` (the frame of every level's grid and of the LevelLayout), `odom` (the robot's
// odometry frame) and `base` (the robot). Particles are poses T_map_base.
//
// Levels: a particle changes level only through a ramp's rectangle. Inside it the particle is
// "on the ramp"; it is scored against the grid of the level whose end of the ramp is nearer
// (the foot's level on the lower half, the top's on the upper half) and reports that level. It
// leaves the ramp through the top edge onto `to_level`, through the foot edge onto
// `from_level`; through a side it is impossible. A particle off every ramp keeps its level, even
// where two levels share x, y (a mezzanine), and is impossible outside its level's outline.
// Impossible particles get weight 0 and vanish at the next resampling.
#pragma once

#include "multilevel_mapping/base_station/level_layout.hpp"
#include "multilevel_mapping/base_station/likelihood_field.hpp"
#include "multilevel_mapping/common/byte_io.hpp"

#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

namespace mlm::base_station {

/// Every parameter of the localizer; defaults follow ROS amcl where it has one.
struct MonteCarloLocalizerConfig {
  LikelihoodFieldConfig likelihood_field;  ///< the sensor model
  /// Each particle's scan log-likelihood is multiplied by this: p(z | x)^exponent. Below 1 it
  /// accounts for beams that are not independent and keeps one lucky particle from taking all
  /// the weight; 1 is the textbook product over beams.
  double likelihood_exponent = 1.0;
  // Motion model (sample_motion_model_odometry, variances as in amcl and the simulator).
  double alpha1 = 0.1;  ///< rotation noise from rotation [rad^2/rad^2]
  double alpha2 = 0.1;  ///< rotation noise from translation [rad^2/m^2]
  double alpha3 = 0.1;  ///< translation noise from translation [m^2/m^2]
  double alpha4 = 0.1;  ///< translation noise from rotation [m^2/rad^2]
  // Sample size: KLD sampling (Fox 2003); min_particles == max_particles fixes the count.
  int min_particles = 200;          ///< lower bound of the particle count
  int max_particles = 5000;         ///< upper bound; also the size of a fresh particle cloud
  double kld_epsilon = 0.05;        ///< bound on the KL divergence to the true posterior
  double kld_z = 2.326;             ///< upper standard-normal quantile of 1 - delta (0.99)
  double kld_bin_xy_m = 0.5;        ///< bin size in x and y [m]
  double kld_bin_yaw_rad = 0.1745;  ///< bin size in yaw [rad] (10 deg)
  // Resampling and recovery.
  double resample_ratio = 0.5;  ///< resample when N_eff < resample_ratio * N
  bool random_injection = true;  ///< augmented MCL: inject uniform particles when w_fast < w_slow
  double alpha_slow = 0.001;     ///< decay of the long-term average likelihood
  double alpha_fast = 0.1;       ///< decay of the short-term average likelihood
  /// Inject with probability max(0, 1 - w_fast / (injection_ratio * w_slow)): 1 is Thrun's
  /// rule; below 1 a scan must fit that much worse than usual before particles are injected,
  /// so that a corridor that fits everywhere equally does not scatter the set.
  double injection_ratio = 1.0;
  /// A beam "fits" when it ends this close to a wall; w_slow and w_fast average the weighted
  /// share of fitting beams [m].
  double fit_inlier_distance_m = 0.1;
  /// Inject also with probability max(0, 1 - w_fast / min_fit): a localized robot has most
  /// beams fitting (0.85-0.95 in the built-in worlds, 0.5 at worst), a wrong pose few (0.1-0.4).
  double min_fit = 0.5;
  // Particles drawn around external pose hypotheses (seedFromHypotheses, injection).
  double hypothesis_std_xy_m = 0.1;     ///< [m]
  double hypothesis_std_yaw_rad = 0.05;  ///< [rad]
  double hypothesis_uniform_share = 0.2;  ///< share drawn uniformly all the same, in [0, 1]
  // When to run the filter (amcl update_min_d / update_min_a).
  double update_min_d_m = 0.2;      ///< translation since the last update [m]
  double update_min_a_rad = 0.5236;  ///< rotation since the last update [rad] (30 deg)
  int max_beams = 60;               ///< endpoints per update, subsampled evenly
  // When the estimate counts as converged.
  double converged_xy_std_m = 0.2;    ///< largest position std [m]
  double converged_yaw_std_rad = 0.1;  ///< yaw std [rad]
  double converged_weight = 0.9;       ///< least share of the weight in the estimate's cluster
  // The estimate's cluster: particles on one level this close to its mean.
  double cluster_radius_m = 0.5;  ///< [m]
  double cluster_yaw_rad = 0.5;   ///< [rad]
  /// A new layout (setLayout) is replayed along the estimate's path of the last this many
  /// metres: a robot whose path crossed a ramp before the layout held it (the robot that maps
  /// the ramps is on each one before its map can know it) moves to the level the ramp led to.
  /// 0: no replay [m].
  double layout_replay_m = 30.0;
  std::uint64_t seed = 1;             ///< of the filter's own random generator
};

/// Fills `config` from a YAML section (keys as the field names, `likelihood_field` a nested
/// section); throws InputError on unknown keys or bad values.
void loadMonteCarloLocalizerConfig(ConfigReader& reader, MonteCarloLocalizerConfig& config);

/// One hypothesis T_map_base with its level.
struct Particle {
  double x_m = 0.0;          ///< in `map` [m]
  double y_m = 0.0;          ///< in `map` [m]
  double yaw_rad = 0.0;      ///< in `map` [rad], (-pi, pi]
  LevelId level = 0;         ///< the level it is on (on a ramp: the level of the nearer end)
  std::int32_t ramp = -1;    ///< index into LevelLayout::ramps while on a ramp, else -1
  double weight = 0.0;       ///< normalised: the weights of all particles sum to 1

  Pose2 pose() const { return makePose2(x_m, y_m, yaw_rad); }  ///< T_map_base
};

/// A pose the robot may be at, from outside the filter (a scan matched over the whole map).
struct PoseHypothesis {
  Pose2 T_map_base = Pose2::Identity();
  LevelId level = 0;
  double score = 0.0;  ///< match quality in [0, 1]; hypotheses are drawn in proportion to it
};

/// Beam endpoints of one scan, in `base`, already projected to the horizontal plane. Beams
/// without a return (max range) are left out by the caller.
struct Observation {
  Vector2 sensor_in_base = Vector2::Zero();  ///< origin of the beams in `base` [m]
  std::vector<Vector2> endpoints_in_base;    ///< [m]
};

/// What an update did. Every status but kUpdated, kMotionOnly and kNoMap (when initialised)
/// leaves the filter unchanged.
enum class UpdateStatus : std::int8_t {
  kUpdated,               ///< motion, sensor update and (maybe) resampling
  kMotionOnly,            ///< empty observation: particles moved by odometry, not weighted
  kBelowMotionThreshold,  ///< moved less than update_min_d / update_min_a: nothing done
  kNoMap,                 ///< no level has a map yet: an initialised filter moved by odometry
  kNotInitialized,        ///< neither setInitialPose nor globalLocalization was called
  kNonFiniteOdometry,     ///< the odometry pose holds NaN or inf
  kNonFiniteEndpoint,     ///< an endpoint or the sensor origin holds NaN or inf
  kAllImpossible,         ///< every particle was impossible: they were redrawn globally
};

/// A short English description of a status, for log messages.
const char* describe(UpdateStatus status);

/// The result of one update.
struct UpdateResult {
  UpdateStatus status = UpdateStatus::kUpdated;
  bool resampled = false;              ///< whether the particles were resampled
  double injection_probability = 0.0;  ///< share of resampled particles drawn uniformly
  int beams_used = 0;                  ///< endpoints scored per particle
  /// Weighted share of the beams ending within fit_inlier_distance_m of a wall, in [0, 1]
  /// (0 without beams): near 1 when the robot is where the filter thinks.
  double fit = 0.0;
};

/// The pose estimate: the weighted mean of the heaviest cluster of particles (one level, within
/// cluster_radius_m and cluster_yaw_rad of its mean).
struct LocalizationEstimate {
  Pose2 T_map_base = Pose2::Identity();  ///< mean position, circular mean of yaw
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of (x [m], y [m], yaw [rad])
  LevelId level = 0;           ///< the cluster's level
  double level_weight = 0.0;   ///< share of the total weight on `level`, in [0, 1]
  double cluster_weight = 0.0;  ///< share of the total weight in the cluster, in [0, 1]
  double z_m = 0.0;            ///< floor height under the robot in `map`, ramps interpolated [m]
  bool on_ramp = false;        ///< most of the level's weight lies on a ramp
  double position_std_m = 0.0;  ///< sqrt of the largest eigenvalue of the x, y covariance [m]
  double n_eff = 0.0;           ///< effective sample size 1 / sum(w^2) over all particles
  std::size_t particle_count = 0;  ///< all particles, every level
  bool converged = false;  ///< cluster stds below the config's limits, weight >= converged_weight
};

/// The localizer of one robot. Deterministic for a given seed and call sequence. Not thread-safe.
class MonteCarloLocalizer {
 public:
  /// `layout` may be empty: then no level has an outline and there are no ramps.
  explicit MonteCarloLocalizer(const MonteCarloLocalizerConfig& config = {},
                               LevelLayout layout = {});

  /// Sets (or replaces) the grid of a level, in `map`, and its floor height [m]: rebuilds the
  /// level's likelihood table in O(cells); particles are kept.
  void setLevelMap(LevelId level, const OccupancyGrid& grid, double level_height_m);
  bool hasMap(LevelId level) const;
  /// Replaces the layout (a robot's 2.5D map found more of its ramps). The estimate's path of
  /// the last layout_replay_m is walked through the new layout from the level it started on;
  /// when that walk ends on another level than the estimate's, the particles on the estimate's
  /// level move to the walk's (the robot crossed a ramp the old layout lacked). Then every
  /// particle is placed on the new layout's ramps and levels as an initialisation places it; the
  /// weights stay. Returns the level the particles moved to, if they did.
  std::optional<LevelId> setLayout(LevelLayout layout);

  /// A Gaussian cloud of max_particles around T_map_base with `covariance` of (x, y, yaw) on
  /// `level`. Throws InputError when the level is neither in the layout nor has a map, or the
  /// pose or covariance is not finite; a covariance that is not positive semi-definite is
  /// projected onto the nearest one.
  void setInitialPose(const Pose2& T_map_base, const Eigen::Matrix3d& covariance, LevelId level);
  /// max_particles drawn uniformly over the free cells of every level (inside the level's
  /// outline or on a ramp of it), yaw uniform. False, and nothing changes, when no map has a
  /// free cell.
  bool globalLocalization();
  /// Global localization from pose hypotheses: max_particles around them (Gaussian with the
  /// config's hypothesis_std_*), in proportion to their scores, and hypothesis_uniform_share of
  /// them uniform as globalLocalization() draws. False, and nothing changes, when `hypotheses`
  /// is empty or names only levels without a map.
  bool seedFromHypotheses(const std::vector<PoseHypothesis>& hypotheses);
  /// Where the next resampling's injected particles come from: around these hypotheses (all but
  /// hypothesis_uniform_share of them), instead of uniformly. Used by that one resampling only.
  void setInjectionHypotheses(std::vector<PoseHypothesis> hypotheses);

  /// One filter step with the odometry pose T_odom_base and the scan taken there. The first
  /// update after an (re)initialisation always runs; later ones only after the robot moved
  /// update_min_d_m or update_min_a_rad since the last one.
  /// `allow_injection` false: no particles are injected at this update and the fit averages
  /// are left as they are (the caller knows the scan says nothing about being lost).
  UpdateResult update(const Pose2& T_odom_base, const Observation& observation,
                      bool allow_injection = true);

  /// The estimate, from the weighted particles of the last sensor update before they were
  /// resampled (so that freshly injected particles do not pull it), or from the fresh cloud
  /// after an initialisation; nullopt before initialisation.
  std::optional<LocalizationEstimate> estimate() const;
  /// Every particle, weights normalised.
  const std::vector<Particle>& particles() const { return particles_; }
  const MonteCarloLocalizerConfig& config() const { return config_; }
  const LevelLayout& layout() const { return layout_; }
  /// Share of the observation's endpoints (all of them, not the selected beams) that end within
  /// fit_inlier_distance_m of a wall of `level`'s grid for the robot at T_map_base; nullopt
  /// when the level has no map or the observation no endpoint.
  std::optional<double> fitAt(const Pose2& T_map_base, LevelId level,
                              const Observation& observation) const;
  /// Share of the observation's endpoints that end in observed cells of `level`'s grid for the
  /// robot at T_map_base (0 without a map or endpoints): low where the map is still unmapped.
  double coverageAt(const Pose2& T_map_base, LevelId level, const Observation& observation) const;
  /// Floor height [m] of a particle's place: its level's, or interpolated along its ramp.
  double heightOf(const Particle& particle) const;

  /// Appends everything that decides the filter's future updates but the config and the level
  /// maps: the layout, the particles with their weights, the odometry of the last update, the
  /// estimate and its path, the fit averages, the injection hypotheses and the random generator.
  void saveState(bytes::Writer& out) const;
  /// Restores what saveState wrote into a localizer with the config it was saved with; the level
  /// maps are kept (set them before or after, the same as when saved). Throws InputError naming
  /// the reader's source and byte offset when the state is truncated, of another format or
  /// version, or not consistent (a count out of bounds, a particle not finite or on a ramp the
  /// layout lacks, weights that do not match the particles, an unreadable generator state); the
  /// localizer is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  struct LevelMap {
    LevelId id = 0;
    double height_m = 0.0;
    LikelihoodField field;
  };

  // Filter steps (monte_carlo_localizer_filter.cpp).
  void sampleMotion(const Pose2& T_odom_previous, const Pose2& T_odom_current);
  // Both return whether the particle is possible, and set its ramp and level.
  bool placeOnLevels(Particle& particle, const Vector2& previous_xy) const;
  bool classify(Particle& particle) const;
  double weighParticles();  // log of the scan's marginal likelihood
  bool resample(double injection_probability);
  std::size_t kldParticleCount(const std::vector<std::size_t>& survivors) const;
  Particle randomParticle();
  // Uniform, or around one of `hypotheses` (chosen by score) when any.
  Particle injectedParticle(const std::vector<PoseHypothesis>& hypotheses);
  void resetWeights();

  LocalizationEstimate computeEstimate() const;
  void recordPath();  // the estimate after an update, for setLayout's replay
  const LevelMap* mapOf(LevelId level) const;
  double levelHeight(LevelId level) const;
  void selectBeams(const Observation& observation);
  double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  double gaussian();

  MonteCarloLocalizerConfig config_;
  LevelLayout layout_;
  std::deque<Particle> path_;  // the estimate's place after each update (x, y, level), oldest first
  double path_length_m_ = 0.0;  // along path_
  std::vector<LevelMap> maps_;
  std::vector<Particle> particles_;
  std::vector<double> log_weights_;        // normalised: log of Particle::weight
  std::vector<std::uint8_t> impossible_;   // per particle: off its level or left a ramp's side
  std::vector<float> beam_x_, beam_y_;     // selected endpoints in `base` (per update, not saved)
  std::optional<Pose2> T_odom_last_update_;
  std::optional<LocalizationEstimate> estimate_;
  bool force_update_ = false;
  bool initialized_ = false;
  double w_slow_ = 0.0;
  double w_fast_ = 0.0;
  double last_fit_ = 0.0;  // share of fitting beams in the last weighing
  std::vector<PoseHypothesis> injection_hypotheses_;  // for the next resampling only
  float unknown_log_likelihood_ = 0.0f;  // per beam, for particles on a level without a map
  std::mt19937_64 rng_;
  std::optional<double> spare_gaussian_;
};

}  // namespace mlm::base_station
