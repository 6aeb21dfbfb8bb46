// The base station's localization of one robot: the level-aware Monte Carlo localizer, seeded
// and, when the robot is lost, fed with scan-matched pose hypotheses, and the map -> odom
// transform that carries its estimate between filter updates. ROS-free.
#pragma once

#include "multilevel_mapping/base_station/monte_carlo_localizer.hpp"
#include "multilevel_mapping/base_station/scan_relocalizer.hpp"

#include <optional>

namespace mlm::base_station {

struct RobotLocalizerConfig {
  MonteCarloLocalizerConfig mcl;        ///< the filter
  ScanRelocalizerConfig relocalizer;    ///< the whole-map scan matcher
  /// Global localization seeds the particles around scan-matched poses (else uniformly), and
  /// particles injected when the robot seems lost are drawn around them too.
  bool scan_matched_hypotheses = true;
  /// Scan-matched hypotheses are searched at most this often while the robot seems lost, and
  /// carried by odometry in between (one search costs about 0.2 s on a 20 m x 15 m level) [s].
  double relocalize_period_s = 1.0;
  // Verification of scan-matched hypotheses: each is carried by odometry and scored on every
  // later scan; one that fits well over enough scans, clearly better than every other, replaces
  // the filter's belief. A single scan fits a look-alike room as well as the true one.
  int verify_scans = 10;          ///< scans a hypothesis must be scored on
  double verify_min_fit = 0.8;    ///< least mean fit of the winner, in [0, 1]
  double verify_margin = 0.1;     ///< its mean fit beats every other's by this much
  double drop_fit = 0.6;          ///< hypotheses whose mean fit falls below this are dropped
  double merge_distance_m = 0.3;  ///< a new hypothesis this close to a kept one refreshes it [m]
  /// Below this share of the scan ending in mapped cells around the estimate (a level still
  /// being mapped, as right after a ramp), a poor fit says nothing about being lost: no
  /// particles are injected and no hypotheses searched.
  double min_coverage = 0.6;
};

/// Reads the keys of RobotLocalizerConfig (the fields by name, and the sections mcl and
/// relocalizer); throws InputError on unknown keys or bad values.
void loadRobotLocalizerConfig(ConfigReader& reader, RobotLocalizerConfig& config);

/// What one scan did to the robot's localization.
struct RobotLocalizerUpdate {
  UpdateResult filter;              ///< the filter's own result
  bool global_seeded = false;       ///< a pending global localization was seeded by this scan
  std::size_t hypotheses = 0;       ///< scan-matched hypotheses computed for this scan
  bool verified_reseed = false;     ///< a verified hypothesis replaced the filter's belief
};

class RobotLocalizer {
 public:
  RobotLocalizer(const RobotLocalizerConfig& config, LevelLayout layout);

  /// A level's grid in `map` and its floor height [m], for the filter and the matcher.
  void setLevelMap(LevelId level, const OccupancyGrid& grid, double level_height_m);
  bool hasMap() const { return has_map_; }
  /// A known pose (x, y, yaw covariance) on a level; throws as MonteCarloLocalizer does.
  void setInitialPose(const Pose2& T_map_base, const Eigen::Matrix3d& covariance, LevelId level);
  /// Global localization at the next scan that has endpoints and finds a map.
  void requestGlobalLocalization() { global_pending_ = true; }
  /// Replaces the level layout; the level the particles moved to, if the estimate's path
  /// crossed a ramp the old layout lacked (MonteCarloLocalizer::setLayout).
  std::optional<LevelId> setLayout(LevelLayout layout) { return mcl_.setLayout(std::move(layout)); }
  bool globalLocalizationPending() const { return global_pending_; }

  /// One scan taken at `stamp_s` [s] with the odometry pose it was taken at.
  RobotLocalizerUpdate update(double stamp_s, const Pose2& T_odom_base,
                              const Observation& observation);

  /// The filter's estimate; nullopt before any initialisation.
  std::optional<LocalizationEstimate> estimate() const { return mcl_.estimate(); }
  /// T_map_odom of the last estimate: the estimate carried by odometry between updates.
  std::optional<Pose2> T_map_odom() const { return T_map_odom_; }
  /// The robot at odometry pose T_odom_base in `map`, at the last estimate's floor height.
  std::optional<Pose3> poseInMap(const Pose2& T_odom_base) const;
  const MonteCarloLocalizer& filter() const { return mcl_; }

  /// Appends the state for a checkpoint: the pending global localization, the hypotheses being
  /// verified, map -> odom and the filter's (MonteCarloLocalizer::saveState). Neither the config
  /// nor the maps, and hasMap() follows setLevelMap; the scan matcher holds nothing else.
  void saveState(bytes::Writer& out) const;
  /// Restores what saveState wrote into a localizer with the config it was saved with; the maps
  /// are kept (set them before or after). Throws InputError as MonteCarloLocalizer::loadState
  /// does, and on a track that is not finite; the localizer is then unchanged.
  void loadState(bytes::Reader& in);

 private:
  RobotLocalizerConfig config_;
  MonteCarloLocalizer mcl_;
  ScanRelocalizer relocalizer_;
  bool has_map_ = false;
  bool global_pending_ = false;
  double last_injection_ = 0.0;
  // Scan-matched hypotheses being verified: poses carried by odometry, scored on every scan.
  struct Track {
    PoseHypothesis hypothesis;  // at T_odom_then
    Pose2 T_odom_then = Pose2::Identity();
    double fit_sum = 0.0;
    int scans = 0;
    Pose2 now(const Pose2& T_odom_base) const {
      return hypothesis.T_map_base * (T_odom_then.inverse() * T_odom_base);
    }
  };
  void addHypotheses(const std::vector<PoseHypothesis>& found, const Pose2& T_odom_base);
  std::optional<Track> scoreTracks(const Pose2& T_odom_base, const Observation& observation);
  std::vector<Track> tracks_;
  std::optional<double> hypotheses_stamp_s_;
  std::optional<Pose2> T_map_odom_;
  double z_m_ = 0.0;
};

}  // namespace mlm::base_station
