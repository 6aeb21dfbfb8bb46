#include "multilevel_mapping/base_station/map_alignment.hpp"

#include "map_alignment_correlation.hpp"
#include "map_alignment_grids.hpp"
#include "map_alignment_icp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace mlm::base_station {
namespace {

using namespace detail;

// Both grids at full resolution and coarse, with what every step needs of them.
struct Grids {
  StateGrid fine_a, fine_b;
  std::vector<Vector2> walls_a, walls_b;  // occupied cell centres, full resolution [m]
  int factor = 1;                         // coarse cell / full-resolution cell
  RankingGrid coarse_a;
  StateGrid coarse_b, far_free_b;         // far_free_b: b's free cells with no wall near
};

Grids makeGrids(const OccupancyGrid& a, const OccupancyGrid& b, const MapAlignmentConfig& config) {
  Grids g;
  g.fine_a = classify(a);
  g.fine_b = classify(b);
  g.walls_a = occupiedCenters(g.fine_a);
  g.walls_b = occupiedCenters(g.fine_b);
  g.factor = std::max(1, static_cast<int>(std::lround(config.coarse_resolution_m / a.resolution())));
  g.coarse_a = makeRankingGrid(coarsen(g.fine_a, g.factor));
  g.coarse_b = coarsen(g.fine_b, g.factor);
  const StateGrid near_walls = dilateOccupied(g.coarse_b);
  g.far_free_b = g.coarse_b;
  for (std::size_t i = 0; i < g.far_free_b.state.size(); ++i) {
    g.far_free_b.state[i] = g.coarse_b.state[i] == kFree && near_walls.state[i] != kOccupied ? kFree : kUnknown;
  }
  return g;
}

// Rotations of b onto a: maxima of the circular cross-correlation of the Hough spectra of the
// full-resolution walls binned at the coarse cell (coarse points would put the grid's own 0 and
// 45 degree lines into both spectra), each also + pi.
std::vector<double> rotationCandidates(const Grids& g, const MapAlignmentConfig& config) {
  const double rho_step_m = g.coarse_b.cell_m;
  const std::vector<double> spectrum_a = houghSpectrum(g.walls_a, config.angle_bins, rho_step_m);
  const std::vector<double> spectrum_b = houghSpectrum(g.walls_b, config.angle_bins, rho_step_m);
  std::vector<double> yaws;
  for (const Peak& peak : topPeaks(circularCorrelation(spectrum_a, spectrum_b), config.rotation_peaks, true)) {
    yaws.push_back(M_PI * peak.position / config.angle_bins);
    yaws.push_back(yaws.back() + M_PI);
  }
  return yaws;
}

// For each rotation, the best shifts of all with enough overlap, by the coarse wall score; all of
// them, best first.
std::vector<ShiftCandidate> shiftCandidates(const Grids& g, const std::vector<double>& yaws,
                                            const MapAlignmentConfig& config) {
  const int b_extent = static_cast<int>(std::ceil(std::hypot(g.coarse_b.width, g.coarse_b.height))) + 2;
  const ShiftSearch search(g.coarse_a, b_extent, config.free_penalty);
  ShiftSearch::Options options;
  options.count = config.shift_peaks;
  // The coarse overlap leaves out b's free cells next to walls: it is below the full one.
  options.min_overlap_cells = static_cast<double>(config.min_overlap_cells) / (g.factor * g.factor);
  std::vector<ShiftCandidate> hypotheses;
  for (const double yaw : yaws) {
    const std::vector<ShiftCandidate> shifts = search.search(g.walls_b, g.far_free_b, yaw, options);
    hypotheses.insert(hypotheses.end(), shifts.begin(), shifts.end());
  }
  std::sort(hypotheses.begin(), hypotheses.end(),
            [](const ShiftCandidate& x, const ShiftCandidate& y) { return x.score > y.score; });
  return hypotheses;
}

// Full-resolution refinement and ranking of hypotheses.
class Refiner {
 public:
  Refiner(const Grids& g, const MapAlignmentConfig& config)
      : g_(g), config_(config), icp_(g.fine_a), ranking_a_(makeRankingGrid(g.fine_a)), cells_b_(rankingCells(g.fine_b)) {
    const std::size_t stride = std::max<std::size_t>(1, g.walls_b.size() / static_cast<std::size_t>(config.icp_max_points));
    for (std::size_t i = 0; i < g.walls_b.size(); i += stride) sampled_.push_back(g.walls_b[i]);
  }

  // ICP from T_ga_gb, gated from max_distance_m; keeps the result when it beats the best so far
  // (a pose with overlap >= min_overlap_cells beats one without, as only it can be merged).
  void tryFrom(const Pose2& T_ga_gb, double max_distance_m) {
    const Pose2 T = icp_.refine(sampled_, T_ga_gb, config_.icp_iterations, max_distance_m);
    const double score = wallScore(ranking_a_, cells_b_, T).score(config_.free_penalty);
    const bool plausible = countAgreement(g_.fine_a, g_.fine_b, T).overlap() >= config_.min_overlap_cells;
    if (!found_ || plausible > best_plausible_ || (plausible == best_plausible_ && score > best_score_)) {
      found_ = true;
      best_plausible_ = plausible;
      best_score_ = score;
      best_T_ = T;
    }
  }

  // ICP settles up to a degree off where the overlap is a thin strip: restart it from the best
  // pose turned about the centre of b's walls over a.
  void restartTurned() {
    Vector2 centre = Vector2::Zero();
    double count = 0.0;
    for (const Vector2& p : sampled_) {
      if (g_.fine_a.lookup(best_T_ * p) == kUnknown) continue;
      centre += best_T_ * p;
      count += 1.0;
    }
    if (count > 0.0) centre /= count;
    const Pose2 start = best_T_;
    for (const double turn_deg : {-1.5, -1.0, -0.5, 0.5, 1.0, 1.5}) {
      const Pose2 turn = makePose2(centre.x(), centre.y(), turn_deg * M_PI / 180.0) * makePose2(-centre.x(), -centre.y(), 0.0);
      tryFrom(turn * start, 2.0 * g_.fine_a.cell_m);
    }
  }

  const Pose2& best() const { return best_T_; }
  const std::vector<RankingCell>& cellsB() const { return cells_b_; }
  const RankingGrid& rankingA() const { return ranking_a_; }

 private:
  const Grids& g_;
  const MapAlignmentConfig& config_;
  const WallIcp icp_;
  const RankingGrid ranking_a_;
  const std::vector<RankingCell> cells_b_;
  std::vector<Vector2> sampled_;  // b's walls for ICP
  bool found_ = false, best_plausible_ = false;
  double best_score_ = -INFINITY;
  Pose2 best_T_ = Pose2::Identity();
};

void checkConfig(const MapAlignmentConfig& c) {
  if (!(c.coarse_resolution_m > 0.0) || c.angle_bins < 8 || c.rotation_peaks < 1 ||
      c.shift_peaks < 1 || !(c.free_penalty >= 0.0) || c.refine_hypotheses < 1 || c.icp_iterations < 0 ||
      c.icp_max_points < 10 || !(c.icp_max_distance_m > 0.0) ||
      !(c.min_acceptance > 0.0 && c.min_acceptance <= 1.0) ||
      !(c.min_wall_agreement >= 0.0 && c.min_wall_agreement <= 1.0) ||
      !(c.max_wall_share > 0.0 && c.max_wall_share <= 1.0)) {
    throw std::invalid_argument("alignMaps: invalid MapAlignmentConfig");
  }
}

MapAlignment notMerged(std::string reason) {
  MapAlignment result;
  result.reason = std::move(reason);
  return result;
}

}  // namespace

void loadMapAlignmentConfig(ConfigReader& reader, MapAlignmentConfig& config) {
  reader.get("coarse_resolution_m", config.coarse_resolution_m);
  reader.get("angle_bins", config.angle_bins);
  reader.get("rotation_peaks", config.rotation_peaks);
  reader.get("shift_peaks", config.shift_peaks);
  reader.get("free_penalty", config.free_penalty);
  reader.get("refine_hypotheses", config.refine_hypotheses);
  reader.get("icp_iterations", config.icp_iterations);
  reader.get("icp_max_points", config.icp_max_points);
  reader.get("icp_max_distance_m", config.icp_max_distance_m);
  reader.get("min_acceptance", config.min_acceptance);
  reader.get("min_wall_agreement", config.min_wall_agreement);
  int min_overlap = static_cast<int>(config.min_overlap_cells);
  reader.get("min_overlap_cells", min_overlap);
  reader.get("max_wall_share", config.max_wall_share);
  reader.rejectUnknownKeys();
  if (!(config.coarse_resolution_m > 0.0)) reader.fail("coarse_resolution_m", "must be positive");
  if (config.angle_bins < 8) reader.fail("angle_bins", "must be at least 8");
  if (config.rotation_peaks < 1) reader.fail("rotation_peaks", "must be at least 1");
  if (config.shift_peaks < 1) reader.fail("shift_peaks", "must be at least 1");
  if (!(config.free_penalty >= 0.0)) reader.fail("free_penalty", "must not be negative");
  if (config.refine_hypotheses < 1) reader.fail("refine_hypotheses", "must be at least 1");
  if (config.icp_iterations < 0) reader.fail("icp_iterations", "must not be negative");
  if (config.icp_max_points < 10) reader.fail("icp_max_points", "must be at least 10");
  if (!(config.icp_max_distance_m > 0.0)) reader.fail("icp_max_distance_m", "must be positive");
  if (!(config.min_acceptance > 0.0 && config.min_acceptance <= 1.0)) {
    reader.fail("min_acceptance", "must lie in (0, 1]");
  }
  if (!(config.min_wall_agreement >= 0.0 && config.min_wall_agreement <= 1.0)) {
    reader.fail("min_wall_agreement", "must lie in [0, 1]");
  }
  if (min_overlap < 0) reader.fail("min_overlap_cells", "must not be negative");
  if (!(config.max_wall_share > 0.0 && config.max_wall_share <= 1.0)) {
    reader.fail("max_wall_share", "must lie in (0, 1]");
  }
  config.min_overlap_cells = static_cast<std::size_t>(min_overlap);
}

AcceptanceIndex acceptanceIndex(const OccupancyGrid& a, const OccupancyGrid& b, const Pose2& T_a_b) {
  return countAgreement(classify(a), classify(b), a.origin().inverse() * T_a_b * b.origin());
}

MapAlignment alignMaps(const OccupancyGrid& a, const OccupancyGrid& b, const MapAlignmentConfig& config) {
  checkConfig(config);
  if (a.cells().empty() || b.cells().empty()) return notMerged("a grid is empty");
  if (std::abs(a.resolution() - b.resolution()) > 1e-9 * a.resolution()) {
    return notMerged("the grids' resolutions differ; resample one to the other's first");
  }
  const Grids g = makeGrids(a, b, config);
  if (g.walls_a.size() < 10 || g.walls_b.size() < 10) return notMerged("a grid has (almost) no occupied cells");

  // Hypotheses: rotations from the Hough spectra, for each the best shifts of all.
  const std::vector<ShiftCandidate> hypotheses = shiftCandidates(g, rotationCandidates(g, config), config);
  MapAlignment result;
  result.hypotheses = static_cast<int>(hypotheses.size());
  if (hypotheses.empty()) return notMerged("no rotation and shift overlays the grids' walls");

  // Refine the best distinct hypotheses at full resolution, then the best of them once more.
  Refiner refiner(g, config);
  std::vector<Pose2> refined;
  const double step = g.coarse_b.cell_m;
  for (const ShiftCandidate& hypothesis : hypotheses) {
    if (static_cast<int>(refined.size()) >= config.refine_hypotheses) break;
    const bool duplicate = std::any_of(refined.begin(), refined.end(), [&](const Pose2& other) {
      const Pose2 delta = other.inverse() * hypothesis.T_ga_gb;
      return std::abs(yawOf(delta)) < 2.0 * M_PI / 180.0 && delta.translation().norm() < 2.0 * step;
    });
    if (duplicate) continue;
    refined.push_back(hypothesis.T_ga_gb);
    refiner.tryFrom(hypothesis.T_ga_gb, config.icp_max_distance_m);
  }
  refiner.restartTurned();
  const Pose2 best_T = polish(g.fine_a, g.fine_b, refiner.best());

  // Judge: overlap, and that it is not all walls (unrelated maps laid wall on wall score w and
  // wall agreement near 1), walls both ways (b's few walls may all lie on a's while a's run
  // through b's rooms), Carpin's acceptance index.
  const WallScore walls_b_on_a = wallScore(refiner.rankingA(), refiner.cellsB(), best_T);
  const WallScore walls_a_on_b = wallScore(makeRankingGrid(g.fine_b), rankingCells(g.fine_a), best_T.inverse());
  const AcceptanceIndex best_index = countAgreement(g.fine_a, g.fine_b, best_T);
  result.wall_agreement = std::min(walls_b_on_a.share(), walls_a_on_b.share());
  result.T_a_b = a.origin() * best_T * b.origin().inverse();
  result.acceptance_index = best_index.w;
  result.overlap_cells = best_index.overlap();
  result.wall_share = best_index.wallShare();
  if (result.overlap_cells < config.min_overlap_cells) {
    result.reason = "overlap of " + std::to_string(result.overlap_cells) + " cells is below min_overlap_cells " +
                    std::to_string(config.min_overlap_cells);
  } else if (result.wall_share > config.max_wall_share) {
    result.reason = std::to_string(result.wall_share) + " of the overlap is walls, above max_wall_share " +
                    std::to_string(config.max_wall_share) + ": walls laid on walls, too little free space in both";
  } else if (result.wall_agreement < config.min_wall_agreement) {
    result.reason = "only " + std::to_string(result.wall_agreement) + " of the walls agree, below min_wall_agreement " +
                    std::to_string(config.min_wall_agreement);
  } else if (result.acceptance_index < config.min_acceptance) {
    result.reason = "acceptance index " + std::to_string(result.acceptance_index) + " is below min_acceptance " +
                    std::to_string(config.min_acceptance);
  }
  result.merged = result.reason.empty();
  return result;
}

}  // namespace mlm::base_station
