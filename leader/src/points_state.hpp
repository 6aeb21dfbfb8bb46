// Points in the leader's checkpoint states: a count and the packed floats.
#pragma once

#include "multilevel_mapping/common/state_bytes.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <cstring>
#include <string>

namespace mlm::leader::state {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "points go as packed floats");

inline void writePoints(bytes::Writer& out, const Points& points) {
  out.u64(points.size());
  if (!points.empty()) out.raw(points.data(), points.size() * sizeof(Eigen::Vector3f));
}

/// `finite`: every point must be finite (a map's); a raw cloud may hold NaN returns.
inline Points readPoints(bytes::Reader& in, const std::string& what, bool finite) {
  Points points(bytes::readCount(in, sizeof(Eigen::Vector3f), what));
  if (points.empty()) return points;
  std::memcpy(static_cast<void*>(points.data()), in.raw(points.size() * sizeof(Eigen::Vector3f)),
              points.size() * sizeof(Eigen::Vector3f));
  if (finite) {
    for (const Eigen::Vector3f& point : points) {
      if (!point.allFinite()) in.fail("a point of " + what + " is not finite");
    }
  }
  return points;
}

}  // namespace mlm::leader::state
