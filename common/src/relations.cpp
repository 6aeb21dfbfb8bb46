#include "multilevel_mapping/common/relations.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "text_fields.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numeric>
#include <stdexcept>

namespace mlm {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

using detail::parseNumber;
using detail::splitFields;

// The pose nearest in time to `stamp_s` (the earlier one on a tie) within `max_dt_s`.
std::optional<std::size_t> poseAt(const Trajectory& trajectory, double stamp_s, double max_dt_s) {
  const auto after = std::lower_bound(
      trajectory.begin(), trajectory.end(), stamp_s,
      [](const StampedPose& pose, double stamp) { return pose.stamp_s < stamp; });
  std::optional<std::size_t> best;
  double best_dt = max_dt_s;
  const auto consider = [&](Trajectory::const_iterator it) {
    const double dt = std::abs(it->stamp_s - stamp_s);
    if (dt < best_dt || (!best && dt <= best_dt)) {
      best_dt = dt;
      best = static_cast<std::size_t>(it - trajectory.begin());
    }
  };
  if (after != trajectory.begin()) consider(after - 1);
  if (after != trajectory.end()) consider(after);
  return best;
}

MeanStd meanStd(const std::vector<double>& samples) {
  const double n = static_cast<double>(samples.size());
  MeanStd result;
  result.mean = std::accumulate(samples.begin(), samples.end(), 0.0) / n;
  if (samples.size() < 2) return result;
  double sum_squared = 0.0;
  for (const double sample : samples) {
    sum_squared += (sample - result.mean) * (sample - result.mean);
  }
  result.std = std::sqrt(sum_squared / (n - 1.0));
  return result;
}

}  // namespace

std::vector<Relation> readRelations(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw InputError(path + ": cannot open the file");
  static const char* const kFieldNames[] = {"timestamp1", "timestamp2", "x",     "y",
                                            "z",          "roll",       "pitch", "yaw"};
  std::vector<Relation> relations;
  std::string line;
  for (std::size_t line_number = 1; std::getline(file, line); ++line_number) {
    const std::vector<std::string_view> fields = splitFields(line);
    if (fields.empty() || fields.front().front() == '#') continue;
    const std::string where = path + ": line " + std::to_string(line_number) + ": ";
    if (fields.size() != 8) {
      throw InputError(where + "expected 8 fields (timestamp1 timestamp2 x y z roll pitch yaw), "
                       "found " + std::to_string(fields.size()));
    }
    std::array<double, 8> values{};
    for (std::size_t i = 0; i < 8; ++i) {
      const std::optional<double> value = parseNumber(fields[i]);
      if (!value) {
        throw InputError(where + kFieldNames[i] + " '" + std::string(fields[i]) +
                         "' is not a number");
      }
      values[i] = *value;
    }
    Relation relation;
    relation.stamp1_s = values[0];
    relation.stamp2_s = values[1];
    relation.T_scan1_scan2 =
        makePose3(Vector3(values[2], values[3], values[4]), values[5], values[6], values[7]);
    relations.push_back(relation);
  }
  if (file.bad()) throw InputError(path + ": cannot read the file");
  return relations;
}

RelationScore scoreRelations(const std::vector<Relation>& relations, const Trajectory& trajectory,
                             const RelationMatching& matching) {
  if (!(matching.max_dt_s >= 0.0)) {
    throw std::invalid_argument("scoreRelations: max_dt_s must be >= 0");
  }
  for (std::size_t i = 1; i < trajectory.size(); ++i) {
    if (trajectory[i].stamp_s < trajectory[i - 1].stamp_s) {
      throw std::invalid_argument("scoreRelations: stamps decrease at pose " + std::to_string(i));
    }
  }
  RelationScore score;
  for (const Relation& relation : relations) {
    const std::optional<std::size_t> first =
        poseAt(trajectory, relation.stamp1_s - matching.stamp_offset_s, matching.max_dt_s);
    const std::optional<std::size_t> second =
        poseAt(trajectory, relation.stamp2_s - matching.stamp_offset_s, matching.max_dt_s);
    if (!first || !second) {
      ++score.skipped;
      continue;
    }
    const Pose3 T_scan1_scan2 = trajectory[*first].pose.inverse() * trajectory[*second].pose;
    const Pose3 error = T_scan1_scan2 * relation.T_scan1_scan2.inverse();
    score.translation_errors_m.push_back(error.translation().norm());
    score.rotation_errors_deg.push_back(Eigen::AngleAxisd(error.linear()).angle() * kRadToDeg);
    ++score.scored;
  }
  if (score.scored > 0) {
    score.translation_m = meanStd(score.translation_errors_m);
    score.rotation_deg = meanStd(score.rotation_errors_deg);
  }
  return score;
}

}  // namespace mlm
