#include "multilevel_mapping/common/laser_log.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "text_fields.hpp"

#include <nlohmann/json.hpp>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string_view>
#include <utility>

namespace mlm {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
// CARMEN's guess for the SICK LMS of the old FLASER format (readlog.c): its readings stop at
// 81.83 m, the "no return" value.
constexpr double kFlaserMaxRangeM = 80.0;
// Trailing fields after the ipc timestamp: hostname, logger timestamp.
constexpr std::size_t kMaxTrailingFields = 2;

// Lines of a plain or gzipped file: zlib reads a file without the gzip magic bytes as is.
class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path), file_(gzopen(path.c_str(), "rb")) {
    if (!file_) throw InputError(path + ": cannot open the file");
    gzbuffer(file_, 1 << 17);
  }
  ~LineReader() { gzclose(file_); }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line without its end of line; false at the end of the file.
  bool next(std::string& line) {
    line.clear();
    char buffer[8192];
    while (gzgets(file_, buffer, sizeof(buffer)) != nullptr) {
      line += buffer;
      if (!line.empty() && line.back() == '\n') return true;
    }
    int status = Z_OK;
    const char* message = gzerror(file_, &status);
    if (status != Z_OK && status != Z_STREAM_END) {
      throw InputError(path_ + ": cannot read the file: " + message);
    }
    return !line.empty();
  }

 private:
  std::string path_;
  gzFile file_;
};

using detail::parseNumber;
using detail::splitFields;

// Reads the fields of one message in order; errors name the file, the line and the field.
class FieldCursor {
 public:
  FieldCursor(const std::vector<std::string_view>& fields, std::string where)
      : fields_(fields), where_(std::move(where)) {}

  double number(const char* what, long index = -1) {
    if (next_ == fields_.size()) fail(describe(what, index) + " is missing: the line ends early");
    const std::string_view field = fields_[next_++];
    const std::optional<double> value = parseNumber(field);
    if (!value) fail(describe(what, index) + " '" + std::string(field) + "' is not a number");
    return *value;
  }

  // A whole number >= `min` (at most a million: no laser has more readings).
  std::size_t count(const char* what, double min = 1.0) {
    const std::string field = next_ < fields_.size() ? std::string(fields_[next_]) : "";
    const double value = number(what);
    if (value < min || value != std::floor(value) || value > 1e6) {
      fail(std::string(what) + " '" + field + "' is not a whole number >= " +
           std::to_string(static_cast<int>(min)));
    }
    return static_cast<std::size_t>(value);
  }

  void skip(std::size_t n, const char* what) {
    if (fields_.size() - next_ < n) fail(std::string(what) + " are missing: the line ends early");
    next_ += n;
  }

  // After the ipc timestamp only the hostname and the logger timestamp may follow.
  void finish() const {
    const std::size_t trailing = fields_.size() - next_;
    if (trailing > kMaxTrailingFields) {
      fail(std::to_string(trailing) + " fields after the timestamp, expected at most " +
           std::to_string(kMaxTrailingFields) + " (host, logger timestamp): is the reading count "
           "right?");
    }
  }

  [[noreturn]] void fail(const std::string& problem) const { throw InputError(where_ + problem); }

 private:
  static std::string describe(const char* what, long index) {
    return index < 0 ? std::string(what) : std::string(what) + " " + std::to_string(index + 1);
  }

  const std::vector<std::string_view>& fields_;
  std::size_t next_ = 1;  // after the message name
  std::string where_;
};

// Bearings of the old FLASER format, from the reading count only (CARMEN's
// carmen_laser_guess_fov / carmen_laser_guess_angle_increment).
void setFlaserBearings(LaserRecord& record) {
  const std::size_t n = record.ranges_m.size();
  record.angle_min_rad = -M_PI / 2.0;
  if (n == 180 || n == 181) {
    record.angle_increment_rad = kDegToRad;
  } else if (n == 360 || n == 361) {
    record.angle_increment_rad = 0.5 * kDegToRad;
  } else if (n == 400 || n == 401) {
    record.angle_increment_rad = 0.25 * kDegToRad;
  } else {
    record.angle_increment_rad = n > 1 ? M_PI / static_cast<double>(n - 1) : 0.0;
  }
  record.range_max_m = kFlaserMaxRangeM;
}

void readRanges(FieldCursor& cursor, std::size_t n, LaserRecord& record) {
  record.ranges_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    record.ranges_m[i] = static_cast<float>(cursor.number("range", static_cast<long>(i)));
  }
}

Pose2 readPose(FieldCursor& cursor, const char* x, const char* y, const char* theta) {
  const double px = cursor.number(x);
  const double py = cursor.number(y);
  return makePose2(px, py, cursor.number(theta));
}

LaserRecord readFlaser(FieldCursor& cursor) {
  LaserRecord record;
  readRanges(cursor, cursor.count("num_readings"), record);
  setFlaserBearings(record);
  const Pose2 T_odom_laser = readPose(cursor, "laser x", "laser y", "laser theta");
  record.T_odom_base = readPose(cursor, "odom x", "odom y", "odom theta");
  record.T_base_laser = record.T_odom_base.inverse() * T_odom_laser;
  record.stamp_s = cursor.number("ipc_timestamp");
  cursor.finish();
  return record;
}

// The header of ROBOTLASER1 and RAWLASER1 up to the remissions.
LaserRecord readLaserConfigAndRanges(FieldCursor& cursor) {
  LaserRecord record;
  cursor.number("laser_type");
  record.angle_min_rad = cursor.number("start_angle");
  cursor.number("field_of_view");
  record.angle_increment_rad = cursor.number("angular_resolution");
  record.range_max_m = cursor.number("maximum_range");
  cursor.number("accuracy");
  cursor.number("remission_mode");
  readRanges(cursor, cursor.count("num_readings"), record);
  cursor.skip(cursor.count("num_remissions", 0.0), "remissions");
  return record;
}

LaserRecord readRobotLaser(FieldCursor& cursor) {
  LaserRecord record = readLaserConfigAndRanges(cursor);
  const Pose2 T_odom_laser = readPose(cursor, "laser_pose x", "laser_pose y", "laser_pose theta");
  record.T_odom_base = readPose(cursor, "robot_pose x", "robot_pose y", "robot_pose theta");
  record.T_base_laser = record.T_odom_base.inverse() * T_odom_laser;
  cursor.skip(5, "tv, rv, forward_safety_dist, side_safety_dist, turn_axis");
  record.stamp_s = cursor.number("ipc_timestamp");
  cursor.finish();
  return record;
}

// RAWLASER1: no pose, the odometry comes from the ODOM stream.
LaserRecord readRawLaser(FieldCursor& cursor) {
  LaserRecord record = readLaserConfigAndRanges(cursor);
  record.stamp_s = cursor.number("ipc_timestamp");
  cursor.finish();
  return record;
}

struct OdometrySample {
  double stamp_s;
  double x_m;
  double y_m;
  double theta_rad;
};

OdometrySample readOdometry(FieldCursor& cursor) {
  OdometrySample sample{};
  sample.x_m = cursor.number("x");
  sample.y_m = cursor.number("y");
  sample.theta_rad = cursor.number("theta");
  cursor.skip(3, "tv, rv, accel");
  sample.stamp_s = cursor.number("ipc_timestamp");
  cursor.finish();
  return sample;
}

// Odometry at `stamp_s`, linear between the samples around it; nullopt outside the stream.
std::optional<Pose2> interpolateOdometry(const std::vector<OdometrySample>& samples,
                                         double stamp_s) {
  const auto after = std::lower_bound(
      samples.begin(), samples.end(), stamp_s,
      [](const OdometrySample& sample, double stamp) { return sample.stamp_s < stamp; });
  if (after == samples.end()) return std::nullopt;
  if (after->stamp_s == stamp_s) return makePose2(after->x_m, after->y_m, after->theta_rad);
  if (after == samples.begin()) return std::nullopt;
  const OdometrySample& before = *(after - 1);
  const double alpha = (stamp_s - before.stamp_s) / (after->stamp_s - before.stamp_s);
  return makePose2(before.x_m + alpha * (after->x_m - before.x_m),
                   before.y_m + alpha * (after->y_m - before.y_m),
                   before.theta_rad + alpha * wrapAngle(after->theta_rad - before.theta_rad));
}

// Gives the scans at `indices` the odometry at their stamps; drops those outside the stream.
void takeOdometryFromStream(std::vector<OdometrySample> odometry,
                            const std::vector<std::size_t>& indices, LaserLog& log) {
  std::stable_sort(odometry.begin(), odometry.end(),
                   [](const OdometrySample& a, const OdometrySample& b) {
                     return a.stamp_s < b.stamp_s;
                   });
  std::vector<bool> keep(log.records.size(), true);
  for (const std::size_t index : indices) {
    const std::optional<Pose2> pose = interpolateOdometry(odometry, log.records[index].stamp_s);
    if (pose) {
      log.records[index].T_odom_base = *pose;
    } else {
      keep[index] = false;
      ++log.scans_without_odometry;
    }
  }
  std::vector<LaserRecord> kept;
  kept.reserve(log.records.size());
  for (std::size_t i = 0; i < log.records.size(); ++i) {
    if (keep[i]) kept.push_back(std::move(log.records[i]));
  }
  log.records = std::move(kept);
}

void putInTimeOrder(LaserLog& log) {
  for (std::size_t i = 1; i < log.records.size(); ++i) {
    log.reordered_records += log.records[i].stamp_s < log.records[i - 1].stamp_s;
  }
  const auto earlier = [](const LaserRecord& a, const LaserRecord& b) {
    return a.stamp_s < b.stamp_s;
  };
  std::stable_sort(log.records.begin(), log.records.end(), earlier);
}

}  // namespace

LaserLog readCarmenLog(const std::string& path) {
  LaserLog log;
  LineReader reader(path);
  std::vector<OdometrySample> odometry;
  std::vector<std::size_t> raw_scans;  // records whose odometry comes from the ODOM stream
  std::string line;
  for (std::size_t line_number = 1; reader.next(line); ++line_number) {
    const std::vector<std::string_view> fields = splitFields(line);
    if (fields.empty() || fields.front().front() == '#') continue;
    const std::string type(fields.front());
    FieldCursor cursor(fields, path + ": line " + std::to_string(line_number) + ": " + type + ": ");
    if (type == "FLASER") {
      log.records.push_back(readFlaser(cursor));
    } else if (type == "ROBOTLASER1") {
      log.records.push_back(readRobotLaser(cursor));
    } else if (type == "RAWLASER1") {
      raw_scans.push_back(log.records.size());
      log.records.push_back(readRawLaser(cursor));
    } else if (type == "ODOM") {
      odometry.push_back(readOdometry(cursor));
    } else if (type == "PARAM") {
      if (fields.size() < 3) cursor.fail("expected a name and a value");
      log.params[std::string(fields[1])] = std::string(fields[2]);
    } else {
      ++log.skipped_messages[type];
    }
  }
  log.odometry_messages = odometry.size();

  if (!raw_scans.empty()) takeOdometryFromStream(std::move(odometry), raw_scans, log);
  putInTimeOrder(log);
  return log;
}

LaserLog readJsonLaserLog(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw InputError(path + ": cannot open the file");
  // ordered_json keeps the file's order of the scans, so that `reordered_records` means the same
  // as for CARMEN logs.
  nlohmann::ordered_json root;
  try {
    root = nlohmann::ordered_json::parse(file);
  } catch (const nlohmann::ordered_json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  if (!root.is_object() || !root.contains("map") || !root["map"].is_object()) {
    throw InputError(path + ": expected an object with a \"map\" object of scans by stamp");
  }
  LaserLog log;
  for (const auto& item : root["map"].items()) {
    // Not a structured binding: C++17 lambdas cannot capture those (gcc allows it, clang not).
    const std::string& key = item.key();
    const nlohmann::ordered_json& entry = item.value();
    const std::string where = path + ": map: \"" + key + "\": ";
    const std::optional<double> stamp = parseNumber(key);
    if (!stamp) throw InputError(where + "the key is not a stamp");
    if (!entry.is_object()) throw InputError(where + "expected an object");
    const auto number = [&](const char* name) {
      const auto found = entry.find(name);
      if (found == entry.end() || !found->is_number()) {
        throw InputError(where + name + ": expected a number");
      }
      return found->get<double>();
    };
    const auto range = entry.find("range");
    if (range == entry.end() || !range->is_array() || range->empty()) {
      throw InputError(where + "range: expected a list of numbers");
    }
    LaserRecord record;
    record.stamp_s = *stamp;
    record.ranges_m.reserve(range->size());
    for (const auto& value : *range) {
      if (!value.is_number()) throw InputError(where + "range: expected a list of numbers");
      record.ranges_m.push_back(value.get<float>());
    }
    setFlaserBearings(record);
    const double x = number("x");
    const double y = number("y");
    record.T_odom_base = makePose2(x, y, number("theta"));
    log.records.push_back(std::move(record));
  }
  putInTimeOrder(log);
  return log;
}

LaserLog readLaserLog(const std::string& path) {
  const std::string_view extension = ".json";
  const bool json = path.size() >= extension.size() &&
                    path.compare(path.size() - extension.size(), extension.size(), extension) == 0;
  return json ? readJsonLaserLog(path) : readCarmenLog(path);
}

}  // namespace mlm
