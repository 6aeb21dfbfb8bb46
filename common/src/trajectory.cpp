#include "multilevel_mapping/common/trajectory.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <locale>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace mlm {
namespace {

constexpr double kQuaternionNormTolerance = 1e-3;

// Classic locale: a node that sets a locale with a decimal comma must not change the file format.
std::optional<double> parseDouble(const std::string& token) {
  std::istringstream in(token);
  in.imbue(std::locale::classic());
  double value = 0.0;
  if (!(in >> value) || in.peek() != std::char_traits<char>::eof()) return std::nullopt;
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace

Trajectory readTum(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw InputError(path + ": cannot open the file");
  static const char* const kFieldNames[] = {"timestamp", "tx", "ty", "tz",
                                            "qx",        "qy", "qz", "qw"};
  Trajectory trajectory;
  std::string line;
  for (std::size_t line_number = 1; std::getline(file, line); ++line_number) {
    const std::string where = path + ": line " + std::to_string(line_number) + ": ";
    std::istringstream fields_in(line);
    std::vector<std::string> fields;
    for (std::string field; fields_in >> field;) fields.push_back(field);
    if (fields.empty() || fields.front().front() == '#') continue;
    if (fields.size() != 8) {
      throw InputError(where + "expected 8 fields (timestamp tx ty tz qx qy qz qw), found " +
                       std::to_string(fields.size()));
    }
    std::array<double, 8> values{};
    for (std::size_t i = 0; i < 8; ++i) {
      const std::optional<double> value = parseDouble(fields[i]);
      if (!value) throw InputError(where + kFieldNames[i] + " '" + fields[i] + "' is not a number");
      values[i] = *value;
    }
    Quaternion q(values[7], values[4], values[5], values[6]);
    if (std::abs(q.norm() - 1.0) > kQuaternionNormTolerance) {
      throw InputError(where + "quaternion norm " + std::to_string(q.norm()) +
                       " is not 1 (tolerance 1e-3)");
    }
    q.normalize();
    if (!trajectory.empty() && values[0] < trajectory.back().stamp_s) {
      throw InputError(where + "timestamp " + fields[0] + " is earlier than the line before");
    }
    StampedPose stamped;
    stamped.stamp_s = values[0];
    stamped.pose.linear() = q.toRotationMatrix();
    stamped.pose.translation() = Vector3(values[1], values[2], values[3]);
    trajectory.push_back(stamped);
  }
  if (file.bad()) throw InputError(path + ": cannot read the file");
  return trajectory;
}

void writeTum(const Trajectory& trajectory, const std::string& path) {
  for (std::size_t i = 1; i < trajectory.size(); ++i) {
    if (trajectory[i].stamp_s < trajectory[i - 1].stamp_s) {
      throw std::invalid_argument("writeTum: stamps decrease at pose " + std::to_string(i));
    }
  }
  std::ofstream file(path);
  file.imbue(std::locale::classic());
  file << "# timestamp tx ty tz qx qy qz qw\n";
  for (const StampedPose& stamped : trajectory) {
    Quaternion q(stamped.pose.linear());
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Vector3& t = stamped.pose.translation();
    file << std::fixed << std::setprecision(9) << stamped.stamp_s << ' ' << t.x() << ' ' << t.y()
         << ' ' << t.z() << std::defaultfloat << std::setprecision(17) << ' ' << q.x() << ' '
         << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  file.close();
  if (!file) throw InputError(path + ": cannot write the file");
}

}  // namespace mlm
