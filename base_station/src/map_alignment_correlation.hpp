// Exhaustive translation search of mlm_map_alignment: for one rotation of grid b, the wall score
// of every shift of b over a at once, as one FFT cross-correlation on the coarse grids. Internal
// to mlm_map_alignment.
#pragma once

#include "map_alignment_grids.hpp"

#include <complex>
#include <utility>
#include <vector>

namespace mlm::base_station::detail {

/// Radix-2 FFT of 2^k complex samples, in place; the inverse is not scaled by 1 / n.
class Fft1d {
 public:
  explicit Fft1d(int n);  ///< n must be a power of two
  int size() const { return n_; }
  void run(std::complex<float>* samples, bool inverse) const;

 private:
  int n_;
  std::vector<std::complex<float>> twiddles_;  // exp(-2 pi i k / n), k < n / 2
  std::vector<int> reversed_;                  // bit-reversed index of each index
};

/// A shift of b's grid over a's for one rotation: T_ga_gb = Translation(t_m) * Rotation(yaw).
struct ShiftCandidate {
  Pose2 T_ga_gb;
  double score = 0.0;  ///< the wall score of the coarse grids, as `WallScore::score(penalty)`
};

/// The wall score of b over a, as in `wallScore` on the coarse grids (b's walls on a's grown
/// walls agree; b's walls on a's free space and b's free space on a's walls disagree, weighted by
/// `free_penalty`), and the overlap, for every shift of b at once. a's side is transformed once
/// here; each rotation of b costs one forward and one inverse FFT of a power-of-two image that
/// holds a's grid and b's grid turned by any angle. The circular correlation folds shifts that lie
/// one image size apart; where a peak's folded shifts may both overlay b on a, each is scored
/// directly and the best one is kept.
class ShiftSearch {
 public:
  /// `a`: a's coarse grid; `b_extent_cells`: an upper bound of the extent of b's coarse grid
  /// turned by any angle [coarse cells], e.g. its diagonal.
  ShiftSearch(const RankingGrid& a, int b_extent_cells, double free_penalty);

  struct Options {
    int count = 4;                  ///< shifts returned, at most
    int separation_cells = 2;       ///< least gap of two shifts returned [coarse cells]
    double min_overlap_cells = 0.0;  ///< least overlap of a shift returned: b's walls and
                                     ///< far-free cells over a's known cells [coarse cells]
  };

  /// The best shifts by score, best first, of b turned by `yaw`: `walls_b` are b's occupied cell
  /// centres [m] (its grid frame, any resolution), `far_free_b` b's coarse grid with free cells
  /// only where no wall is near (as `rankingCells` keeps them). Only shifts with a positive score
  /// are returned.
  std::vector<ShiftCandidate> search(const std::vector<Vector2>& walls_b, const StateGrid& far_free_b,
                                     double yaw, const Options& options) const;

 private:
  // b turned, on a's coarse cells: pixel i is a's coarse cell i + low when not shifted.
  struct TurnedGrid {
    Eigen::Vector2i low;
    Eigen::Vector2i extent;  // of the image [pixels]
    std::vector<Eigen::Vector2i> walls;
    std::vector<Eigen::Vector2i> free;
  };
  struct Spectra {
    std::complex<float> walls, free, known;  // FFTs of a's weights for b's walls and free, known
  };
  TurnedGrid turn(const std::vector<Vector2>& walls_b, const StateGrid& far_free_b, double yaw) const;
  // The circular correlation: the score in the real part, the overlap in the imaginary part.
  std::vector<std::complex<float>> correlate(const TurnedGrid& b) const;
  // Score and overlap of shift (sx, sy), summed directly.
  std::pair<double, double> scoreAt(const TurnedGrid& b, int sx, int sy) const;

  int width_;   // of a's coarse grid [cells]
  int height_;
  double cell_m_;
  Fft1d fft_x_;
  Fft1d fft_y_;
  std::vector<float> walls_weight_;  // what a b wall scores on each cell of a
  std::vector<float> free_weight_;   // what a far-free cell of b scores on each cell of a
  std::vector<float> known_;         // 1 where a is known
  std::vector<Spectra> spectra_;
};

}  // namespace mlm::base_station::detail
