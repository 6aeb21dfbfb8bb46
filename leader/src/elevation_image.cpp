// The elevation PNGs; the only translation unit of the library that includes OpenCV.
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/leader/map_export.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mlm::leader {
namespace {

const cv::Scalar kUnknown(110, 110, 110);
const cv::Scalar kInk(0, 0, 0);

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `ticks` intervals.
double tickStep(double span, int ticks) {
  const double raw = span / ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double factor : {1.0, 2.0, 5.0}) {
    if (factor * power >= raw) return factor * power;
  }
  return 10.0 * power;
}

// Whether a patch belongs in level `level`'s image: on it, or on a ramp linked to it.
bool shownOn(const SurfaceMap& surface, const SurfacePatch& patch, LevelId level) {
  if (patch.points < static_cast<std::uint32_t>(surface.config().min_patch_points)) return false;
  if (patch.level == level) return true;
  if (patch.ramp < 0) return false;
  const SurfaceRamp& ramp = surface.ramps()[static_cast<std::size_t>(patch.ramp)];
  return ramp.levels[0] == level || ramp.levels[1] == level;
}

void writePng(const cv::Mat& image, const std::string& path) {
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot write the elevation image: " + e.what());
  }
  if (!written) throw InputError(path + ": cannot write the elevation image");
}

}  // namespace

void writeElevationPng(const SurfaceMap& surface, LevelId level, const std::string& path,
                       int min_side_px) {
  if (surface.cellCount() == 0) throw InputError(path + ": the surface map is empty");
  CellIndex low(INT32_MAX, INT32_MAX), high(INT32_MIN, INT32_MIN);
  double z_low = INFINITY, z_high = -INFINITY;
  const auto min_points = static_cast<std::uint32_t>(surface.config().min_patch_points);
  surface.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>& patches) {
    // Bounds from the patches that count, so that one stray return far away cannot blow up
    // the image.
    if (std::any_of(patches.begin(), patches.end(),
                    [&](const SurfacePatch& patch) { return patch.points >= min_points; })) {
      low = low.min(cell);
      high = high.max(cell);
    }
    for (const SurfacePatch& patch : patches) {
      if (!shownOn(surface, patch, level)) continue;
      z_low = std::min(z_low, static_cast<double>(patch.height_m));
      z_high = std::max(z_high, static_cast<double>(patch.height_m));
    }
  });
  if (low.x() > high.x()) {
    throw InputError(path + ": the surface map has no patch of min_patch_points points");
  }
  const SurfaceLevel* info = surface.findLevel(level);
  if (!std::isfinite(z_low)) z_low = z_high = info != nullptr ? info->height_m : 0.0;
  if (z_high - z_low < 0.1) {  // a flat level: a 0.1 m scale around it
    const double middle = 0.5 * (z_low + z_high);
    z_low = middle - 0.05;
    z_high = middle + 0.05;
  }

  // Height -> 0..255 per cell, then viridis; unknown cells painted over afterwards.
  const int width = high.x() - low.x() + 1, height = high.y() - low.y() + 1;
  cv::Mat value(height, width, CV_8UC1, cv::Scalar(0));
  cv::Mat known(height, width, CV_8UC1, cv::Scalar(0));
  surface.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>& patches) {
    for (const SurfacePatch& patch : patches) {
      if (!shownOn(surface, patch, level)) continue;
      const int row = high.y() - cell.y(), col = cell.x() - low.x();  // north up
      const double t = (patch.height_m - z_low) / (z_high - z_low);
      value.at<std::uint8_t>(row, col) =
          static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(t, 0.0, 1.0)));
      known.at<std::uint8_t>(row, col) = 255;
    }
  });
  cv::Mat cells;
  cv::applyColorMap(value, cells, cv::COLORMAP_VIRIDIS);
  cells.setTo(kUnknown, known == 0);
  const int scale = std::max(1, (std::max(min_side_px, 1) + std::max(width, height) - 1) /
                                    std::max(width, height));
  cv::Mat map_image;
  cv::resize(cells, map_image, cv::Size(), scale, scale, cv::INTER_NEAREST);

  // Canvas: title above, colour bar with labels to the right.
  const int top = 34, margin = 10, bar_width = 24, label_width = 70;
  cv::Mat image(map_image.rows + top + margin, map_image.cols + 2 * margin + bar_width + label_width,
                CV_8UC3, cv::Scalar(255, 255, 255));
  map_image.copyTo(image(cv::Rect(margin, top, map_image.cols, map_image.rows)));
  char title[96];
  if (info != nullptr) {
    // -0.001 would print as "-0.00".
    const double floor_m = std::abs(info->height_m) < 0.005 ? 0.0 : info->height_m;
    std::snprintf(title, sizeof(title), "level %d: floor at %.2f m, height [m]", level, floor_m);
  } else {
    std::snprintf(title, sizeof(title), "level %d: height [m]", level);
  }
  cv::putText(image, title, {margin, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, kInk, 1, cv::LINE_AA);

  const int bar_x = margin + map_image.cols + margin, bar_top = top, bar_rows = map_image.rows;
  cv::Mat ramp(bar_rows, 1, CV_8UC1);
  for (int r = 0; r < bar_rows; ++r) {
    ramp.at<std::uint8_t>(r, 0) = static_cast<std::uint8_t>(
        std::lround(255.0 * (bar_rows - 1 - r) / std::max(1, bar_rows - 1)));
  }
  cv::Mat bar;
  cv::applyColorMap(ramp, bar, cv::COLORMAP_VIRIDIS);
  cv::resize(bar, bar, cv::Size(bar_width, bar_rows), 0, 0, cv::INTER_NEAREST);
  bar.copyTo(image(cv::Rect(bar_x, bar_top, bar_width, bar_rows)));
  cv::rectangle(image, cv::Rect(bar_x, bar_top, bar_width, bar_rows), kInk, 1);
  const double step = tickStep(z_high - z_low, 5);
  for (double z = std::ceil(z_low / step) * step; z <= z_high + 1e-9; z += step) {
    const int y = bar_top + static_cast<int>(std::lround((z_high - z) / (z_high - z_low) *
                                                         (bar_rows - 1)));
    cv::line(image, {bar_x + bar_width, y}, {bar_x + bar_width + 4, y}, kInk, 1);
    char label[32];
    std::snprintf(label, sizeof(label), "%.2f m", std::abs(z) < 1e-9 ? 0.0 : z);
    cv::putText(image, label, {bar_x + bar_width + 7, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                kInk, 1, cv::LINE_AA);
  }
  writePng(image, path);
}

std::vector<std::string> writeElevationPngs(const SurfaceMap& surface,
                                            const std::string& path_prefix, int min_side_px) {
  std::vector<std::string> paths;
  for (const SurfaceLevel& level : surface.levels()) {
    paths.push_back(path_prefix + std::to_string(level.id) + ".png");
    writeElevationPng(surface, level.id, paths.back(), min_side_px);
  }
  return paths;
}

}  // namespace mlm::leader
