#include "multilevel_mapping/base_station/figures.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/metrics.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mlm::base_station {
namespace {

cv::Scalar toBgr(const Rgb& rgb) { return cv::Scalar(rgb[2], rgb[1], rgb[0]); }

void writePng(const cv::Mat& image, const std::string& path) {
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot write the figure: " + e.what());
  }
  if (!written) throw InputError(path + ": cannot write the figure");
}

// Legend entries stacked from the top-left corner on a white box.
void drawLegend(cv::Mat& image, const std::vector<std::pair<std::string, cv::Scalar>>& entries,
                const cv::Point& corner) {
  if (entries.empty()) return;
  const int line_px = 22;
  int width_px = 0;
  for (const auto& entry : entries) {
    int baseline = 0;
    width_px = std::max(width_px,
                        cv::getTextSize(entry.first, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline).width);
  }
  const cv::Rect box(corner.x, corner.y, width_px + 44, line_px * static_cast<int>(entries.size()) + 8);
  cv::rectangle(image, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(image, box, cv::Scalar(0, 0, 0), 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = corner.y + 4 + line_px * static_cast<int>(i) + line_px / 2;
    cv::line(image, {corner.x + 6, y}, {corner.x + 30, y}, entries[i].second, 3);
    cv::putText(image, entries[i].first, {corner.x + 36, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
}

std::string formatTick(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `ticks` intervals.
double tickStep(double span, int ticks) {
  const double raw = span / ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double factor : {1.0, 2.0, 5.0}) {
    if (factor * power >= raw) return factor * power;
  }
  return 10.0 * power;
}

}  // namespace

void writeMapFigure(const OccupancyGrid& grid, const std::vector<MapTrace>& traces,
                    double level_band_m, const std::string& path, int min_side_px) {
  if (grid.width() == 0 || grid.height() == 0) throw InputError(path + ": the grid is empty");
  const int scale = std::max(1, (min_side_px + std::max(grid.width(), grid.height()) - 1) /
                                    std::max(grid.width(), grid.height()));
  cv::Mat cells(grid.height(), grid.width(), CV_8UC3);
  for (int row = 0; row < grid.height(); ++row) {
    // Image row 0 is the grid's top row: north up.
    auto* pixel = cells.ptr<cv::Vec3b>(grid.height() - 1 - row);
    for (int col = 0; col < grid.width(); ++col) {
      const CellState state = grid.state(CellIndex(col, row));
      const std::uint8_t value = state == CellState::kOccupied ? 0 : state == CellState::kFree ? 255 : 205;
      pixel[col] = cv::Vec3b(value, value, value);
    }
  }
  cv::Mat image;
  cv::resize(cells, image, cv::Size(), scale, scale, cv::INTER_NEAREST);

  // Grid frame -> pixel: the traces are in the frame the grid's origin is given in.
  const Pose2 T_grid_frame = grid.origin().inverse();
  const double px_per_m = scale / grid.resolution();
  const auto toPixel = [&](const Vector3& p_in_frame) {
    const Vector2 in_grid = T_grid_frame * Vector2(p_in_frame.x(), p_in_frame.y());
    return cv::Point(static_cast<int>(std::lround(in_grid.x() * px_per_m)),
                     static_cast<int>(std::lround(image.rows - in_grid.y() * px_per_m)));
  };
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (const MapTrace& trace : traces) {
    if (trace.poses == nullptr || trace.poses->empty()) continue;
    const cv::Scalar color = toBgr(trace.color);
    std::optional<cv::Point> previous;
    std::size_t drawn = 0;
    for (const StampedPose& pose : *trace.poses) {
      const Vector3 p = pose.pose.translation();
      if (std::abs(p.z() - grid.levelHeight()) > level_band_m) {
        previous.reset();
        continue;
      }
      const cv::Point pixel = toPixel(p);
      if (trace.dashed) {
        if (drawn % 3 == 0) cv::circle(image, pixel, 1, color, cv::FILLED);
      } else if (previous) {
        cv::line(image, *previous, pixel, color, 2, cv::LINE_AA);
      }
      previous = pixel;
      ++drawn;
    }
    if (drawn > 0) legend.emplace_back(trace.label, color);
  }
  drawLegend(image, legend, {10, 10});

  // 1 m scale bar in the bottom-left corner.
  const int bar_px = static_cast<int>(std::lround(px_per_m));
  const cv::Point bar_start(12, image.rows - 14);
  cv::line(image, bar_start, bar_start + cv::Point(bar_px, 0), cv::Scalar(0, 0, 0), 3);
  cv::putText(image, "1 m", bar_start + cv::Point(bar_px + 6, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  writePng(image, path);
}

bool writeErrorFigure(const std::vector<ErrorSeries>& series, const std::string& path,
                      int width_px, int height_px) {
  double t_min = INFINITY, t_max = -INFINITY, e_max = 0.0;
  for (const ErrorSeries& s : series) {
    for (const auto& [t, e] : s.t_error) {
      t_min = std::min(t_min, t);
      t_max = std::max(t_max, t);
      e_max = std::max(e_max, e);
    }
  }
  if (!std::isfinite(t_min)) return false;
  if (t_max <= t_min) t_max = t_min + 1.0;
  if (e_max <= 0.0) e_max = 0.01;
  e_max *= 1.05;

  cv::Mat image(height_px, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect plot(70, 20, width_px - 90, height_px - 70);
  const auto toPixel = [&](double t, double e) {
    return cv::Point(plot.x + static_cast<int>(std::lround((t - t_min) / (t_max - t_min) * plot.width)),
                     plot.y + plot.height -
                         static_cast<int>(std::lround(e / e_max * plot.height)));
  };
  const cv::Scalar axis(0, 0, 0), grid_line(225, 225, 225);
  const double t_step = tickStep(t_max - t_min, 8);
  for (double t = std::ceil(t_min / t_step) * t_step; t <= t_max + 1e-9; t += t_step) {
    const cv::Point bottom = toPixel(t, 0.0);
    cv::line(image, {bottom.x, plot.y}, bottom, grid_line, 1);
    cv::putText(image, formatTick(t), bottom + cv::Point(-12, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                axis, 1, cv::LINE_AA);
  }
  const double e_step = tickStep(e_max, 5);
  for (double e = 0.0; e <= e_max + 1e-12; e += e_step) {
    const cv::Point left = toPixel(t_min, e);
    cv::line(image, left, {plot.x + plot.width, left.y}, grid_line, 1);
    char text[32];
    std::snprintf(text, sizeof(text), "%.3g", e);
    cv::putText(image, text, left + cv::Point(-60, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1,
                cv::LINE_AA);
  }
  cv::rectangle(image, plot, axis, 1);
  cv::putText(image, "time [s]", {plot.x + plot.width / 2 - 30, height_px - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, axis, 1, cv::LINE_AA);
  cv::putText(image, "error [m]", {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, axis, 1, cv::LINE_AA);

  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (const ErrorSeries& s : series) {
    if (s.t_error.empty()) continue;
    std::vector<cv::Point> points;
    points.reserve(s.t_error.size());
    for (const auto& [t, e] : s.t_error) points.push_back(toPixel(t, e));
    cv::polylines(image, points, false, toBgr(s.color), 1, cv::LINE_AA);
    legend.emplace_back(s.label, toBgr(s.color));
  }
  drawLegend(image, legend, {plot.x + plot.width - 260, plot.y + 8});
  writePng(image, path);
  return true;
}

std::vector<std::pair<double, double>> positionErrorOverTime(const Trajectory& estimate,
                                                             const Trajectory& ground_truth,
                                                             double max_dt_s) {
  std::vector<std::pair<double, double>> errors;
  for (const auto& [i, j] : associateByTime(estimate, ground_truth, max_dt_s)) {
    errors.emplace_back(estimate[i].stamp_s,
                        (estimate[i].pose.translation() - ground_truth[j].pose.translation()).norm());
  }
  return errors;
}

}  // namespace mlm::base_station
