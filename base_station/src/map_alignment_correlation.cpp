#include "map_alignment_correlation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace mlm::base_station::detail {
namespace {

using Complex = std::complex<float>;

int nextPowerOfTwo(int n) {
  int power = 1;
  while (power < n) power *= 2;
  return power;
}

// Written out, as std::complex's operator* checks for infinities on every product.
Complex multiply(const Complex& x, const Complex& y) {
  return {x.real() * y.real() - x.imag() * y.imag(), x.real() * y.imag() + x.imag() * y.real()};
}

// Rows with one FFT, columns with the other, through a buffer.
void fft2d(std::vector<Complex>& image, const Fft1d& fft_x, const Fft1d& fft_y, bool inverse) {
  const auto nx = static_cast<std::size_t>(fft_x.size());
  const auto ny = static_cast<std::size_t>(fft_y.size());
  for (std::size_t row = 0; row < ny; ++row) fft_x.run(image.data() + row * nx, inverse);
  std::vector<Complex> column(ny);
  for (std::size_t col = 0; col < nx; ++col) {
    for (std::size_t row = 0; row < ny; ++row) column[row] = image[row * nx + col];
    fft_y.run(column.data(), inverse);
    for (std::size_t row = 0; row < ny; ++row) image[row * nx + col] = column[row];
  }
}

struct Peak2d {
  float score;
  float overlap;
  int x, y;
};

// X and Y of the image z = x + i y of two real images, from Z = FFT(z), at frequency k and its
// mirror -k.
std::pair<Complex, Complex> unpackReal(const Complex& z_k, const Complex& z_mirror) {
  const Complex c = std::conj(z_mirror);
  return {0.5f * (z_k + c), Complex(0.0f, -0.5f) * (z_k - c)};
}

std::size_t mirrorIndex(std::size_t k, std::size_t nx, std::size_t ny) {
  const std::size_t kx = k % nx, ky = k / nx;
  return ((ny - ky) % ny) * nx + (nx - kx) % nx;
}

// Circular gap of two indices modulo n.
int circularGap(int d, int n) {
  d = std::abs(d) % n;
  return std::min(d, n - d);
}

}  // namespace

Fft1d::Fft1d(int n) : n_(n), twiddles_(static_cast<std::size_t>(n / 2)), reversed_(static_cast<std::size_t>(n)) {
  if (n < 1 || (n & (n - 1)) != 0) throw std::invalid_argument("Fft1d: size must be a power of two");
  for (int k = 0; k < n / 2; ++k) {
    twiddles_[static_cast<std::size_t>(k)] = std::polar(1.0f, static_cast<float>(-2.0 * M_PI * k / n));
  }
  int bits = 0;
  while ((1 << bits) < n) ++bits;
  for (int i = 0; i < n; ++i) {
    int r = 0;
    for (int b = 0; b < bits; ++b) r |= ((i >> b) & 1) << (bits - 1 - b);
    reversed_[static_cast<std::size_t>(i)] = r;
  }
}

void Fft1d::run(Complex* x, bool inverse) const {
  for (int i = 0; i < n_; ++i) {
    const int j = reversed_[static_cast<std::size_t>(i)];
    if (i < j) std::swap(x[i], x[j]);
  }
  for (int length = 2; length <= n_; length *= 2) {
    const int half = length / 2;
    const int stride = n_ / length;
    for (int start = 0; start < n_; start += length) {
      for (int k = 0; k < half; ++k) {
        Complex w = twiddles_[static_cast<std::size_t>(k * stride)];
        if (inverse) w = std::conj(w);
        const Complex u = x[start + k];
        const Complex v = multiply(x[start + k + half], w);
        x[start + k] = u + v;
        x[start + k + half] = u - v;
      }
    }
  }
}

ShiftSearch::ShiftSearch(const RankingGrid& a, int b_extent_cells, double free_penalty)
    : width_(a.states.width),
      height_(a.states.height),
      cell_m_(a.states.cell_m),
      fft_x_(nextPowerOfTwo(std::max(width_, b_extent_cells))),
      fft_y_(nextPowerOfTwo(std::max(height_, b_extent_cells))) {
  // The weights of wallScore: a b wall scores 1 on a's grown walls and -penalty on a's other
  // known cells; a far-free cell of b scores -penalty on a's walls; nothing scores on unknown.
  const auto cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  walls_weight_.assign(cells, 0.0f);
  free_weight_.assign(cells, 0.0f);
  known_.assign(cells, 0.0f);
  const auto penalty = static_cast<float>(free_penalty);
  const auto nx = static_cast<std::size_t>(fft_x_.size());
  const std::size_t size = nx * static_cast<std::size_t>(fft_y_.size());
  std::vector<Complex> weights(size), known(size);
  for (int row = 0; row < height_; ++row) {
    for (int col = 0; col < width_; ++col) {
      const std::uint8_t s = a.states.at(col, row);
      if (s == kUnknown) continue;
      const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(col);
      const std::size_t k = static_cast<std::size_t>(row) * nx + static_cast<std::size_t>(col);
      walls_weight_[i] = a.walls_dilated.at(col, row) == kOccupied ? 1.0f : -penalty;
      free_weight_[i] = s == kOccupied ? -penalty : 0.0f;
      known_[i] = 1.0f;
      weights[k] = {walls_weight_[i], free_weight_[i]};
      known[k] = 1.0f;
    }
  }
  fft2d(weights, fft_x_, fft_y_, false);
  fft2d(known, fft_x_, fft_y_, false);
  spectra_.resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    const auto [walls, free] = unpackReal(weights[k], weights[mirrorIndex(k, nx, size / nx)]);
    spectra_[k] = {walls, free, known[k]};
  }
}

ShiftSearch::TurnedGrid ShiftSearch::turn(const std::vector<Vector2>& walls_b, const StateGrid& far_free_b,
                                          double yaw) const {
  const Eigen::Rotation2Dd rotation(yaw);
  const auto pixelOf = [&](const Vector2& p) -> Eigen::Vector2i {
    return (p / cell_m_).array().floor().cast<int>().matrix();
  };
  TurnedGrid turned;
  Eigen::Vector2i low(INT32_MAX, INT32_MAX), high(INT32_MIN, INT32_MIN);
  for (const double cx : {0.0, 1.0}) {
    for (const double cy : {0.0, 1.0}) {
      const Vector2 corner(cx * far_free_b.width * far_free_b.cell_m, cy * far_free_b.height * far_free_b.cell_m);
      low = low.cwiseMin(pixelOf(rotation * corner));
      high = high.cwiseMax(pixelOf(rotation * corner));
    }
  }
  turned.low = low;
  turned.extent = (high - low + Eigen::Vector2i::Ones()).cwiseMin(Eigen::Vector2i(fft_x_.size(), fft_y_.size()));
  const auto inImage = [&](const Eigen::Vector2i& p) { return (p.array() < turned.extent.array()).all(); };
  // Each turned coarse cell counts once, however many of b's cells fall in it.
  for (const Vector2& p : walls_b) {
    const Eigen::Vector2i pixel = pixelOf(rotation * p) - low;
    if (inImage(pixel)) turned.walls.push_back(pixel);
  }
  const auto pixelLess = [](const Eigen::Vector2i& p, const Eigen::Vector2i& q) {
    return p.y() != q.y() ? p.y() < q.y() : p.x() < q.x();
  };
  std::sort(turned.walls.begin(), turned.walls.end(), pixelLess);
  turned.walls.erase(std::unique(turned.walls.begin(), turned.walls.end()), turned.walls.end());
  // Free cells sampled back through the rotation, so that the turned free space has no holes.
  for (int y = 0; y < turned.extent.y(); ++y) {
    for (int x = 0; x < turned.extent.x(); ++x) {
      const Vector2 centre = (Vector2(x + low.x(), y + low.y()) + Vector2(0.5, 0.5)) * cell_m_;
      if (far_free_b.lookup(rotation.inverse() * centre) == kFree) turned.free.emplace_back(x, y);
    }
  }
  return turned;
}

std::vector<std::complex<float>> ShiftSearch::correlate(const TurnedGrid& b) const {
  const auto nx = static_cast<std::size_t>(fft_x_.size());
  const std::size_t size = nx * static_cast<std::size_t>(fft_y_.size());
  std::vector<Complex> image(size, Complex(0.0f, 0.0f));
  const auto at = [&](const Eigen::Vector2i& p) -> Complex& {
    return image[static_cast<std::size_t>(p.y()) * nx + static_cast<std::size_t>(p.x())];
  };
  for (const Eigen::Vector2i& p : b.walls) at(p).real(1.0f);
  for (const Eigen::Vector2i& p : b.free) at(p).imag(1.0f);
  fft2d(image, fft_x_, fft_y_, false);
  // corr(x, y)(s) = sum_i x(i) y(i + s) has the spectrum conj(X) Y. Both outputs are real, so
  // one inverse FFT gives the score (real part) and the overlap (imaginary part).
  std::vector<Complex> product(size);
  for (std::size_t k = 0; k < size; ++k) {
    const auto [walls, free] = unpackReal(image[k], image[mirrorIndex(k, nx, size / nx)]);
    const Spectra& a = spectra_[k];
    const Complex score = multiply(std::conj(walls), a.walls) + multiply(std::conj(free), a.free);
    const Complex overlap = multiply(std::conj(walls + free), a.known);
    product[k] = score + Complex(-overlap.imag(), overlap.real());
  }
  fft2d(product, fft_x_, fft_y_, true);
  const float scale = 1.0f / static_cast<float>(size);
  for (Complex& value : product) value *= scale;
  return product;
}

std::pair<double, double> ShiftSearch::scoreAt(const TurnedGrid& b, int sx, int sy) const {
  double score = 0.0, overlap = 0.0;
  const auto add = [&](const std::vector<Eigen::Vector2i>& pixels, const std::vector<float>& weight) {
    for (const Eigen::Vector2i& p : pixels) {
      const int x = p.x() + sx, y = p.y() + sy;
      if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      score += weight[i];
      overlap += known_[i];
    }
  };
  add(b.walls, walls_weight_);
  add(b.free, free_weight_);
  return {score, overlap};
}

std::vector<ShiftCandidate> ShiftSearch::search(const std::vector<Vector2>& walls_b, const StateGrid& far_free_b,
                                                double yaw, const Options& options) const {
  const int nx = fft_x_.size();
  const int ny = fft_y_.size();
  const TurnedGrid b = turn(walls_b, far_free_b, yaw);
  const std::vector<Complex> correlation = correlate(b);
  const auto at = [&](int x, int y) -> const Complex& {
    return correlation[static_cast<std::size_t>((y + ny) % ny) * static_cast<std::size_t>(nx) +
                       static_cast<std::size_t>((x + nx) % nx)];
  };
  // Local maxima of the circular score with enough overlap, at least separation_cells apart.
  std::vector<Peak2d> peaks;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      const Complex& v = at(x, y);
      if (v.real() <= 0.0f || v.imag() < options.min_overlap_cells) continue;
      bool is_max = true;
      for (int dy = -1; dy <= 1 && is_max; ++dy) {
        for (int dx = -1; dx <= 1 && is_max; ++dx) {
          const float other = at(x + dx, y + dy).real();
          // Ties go to the first in scan order, so that a flat top gives one peak.
          is_max = other < v.real() || (other == v.real() && (dy > 0 || (dy == 0 && dx >= 0)));
        }
      }
      if (is_max) peaks.push_back({v.real(), v.imag(), x, y});
    }
  }
  std::sort(peaks.begin(), peaks.end(), [](const Peak2d& p, const Peak2d& q) { return p.score > q.score; });
  std::vector<Peak2d> kept;
  for (const Peak2d& peak : peaks) {
    if (kept.size() >= static_cast<std::size_t>(3 * options.count)) break;
    const bool near = std::any_of(kept.begin(), kept.end(), [&](const Peak2d& other) {
      return circularGap(peak.x - other.x, nx) <= options.separation_cells &&
             circularGap(peak.y - other.y, ny) <= options.separation_cells;
    });
    if (!near) kept.push_back(peak);
  }
  // Unfold each peak: the shift s (a's cell = image pixel + s) is the peak or the peak less the
  // image size, whichever overlays b on a; where both may, each is scored directly.
  std::vector<ShiftCandidate> candidates;
  for (const Peak2d& peak : kept) {
    std::vector<int> xs, ys;
    for (const int sx : {peak.x, peak.x - nx}) {
      if (sx > -b.extent.x() && sx < width_) xs.push_back(sx);
    }
    for (const int sy : {peak.y, peak.y - ny}) {
      if (sy > -b.extent.y() && sy < height_) ys.push_back(sy);
    }
    ShiftCandidate best{Pose2::Identity(), 0.0};
    for (const int sx : xs) {
      for (const int sy : ys) {
        const auto [score, overlap] = xs.size() * ys.size() == 1 ? std::pair<double, double>(peak.score, peak.overlap)
                                                                 : scoreAt(b, sx, sy);
        if (score <= best.score || overlap < options.min_overlap_cells) continue;
        // Pixel i is turned b's coarse cell i + low, and lands on a's cell i + s.
        const Vector2 t = Vector2(sx - b.low.x(), sy - b.low.y()) * cell_m_;
        best = {makePose2(t.x(), t.y(), yaw), score};
      }
    }
    if (best.score > 0.0) candidates.push_back(best);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const ShiftCandidate& p, const ShiftCandidate& q) { return p.score > q.score; });
  if (candidates.size() > static_cast<std::size_t>(options.count)) candidates.resize(static_cast<std::size_t>(options.count));
  return candidates;
}

}  // namespace mlm::base_station::detail
