// Poses, flags and counts in the byte format of byte_io.hpp, for the checkpoints' states: each
// reader throws InputError (naming the reader's source, the byte offset and `what`) on a value
// that is not finite, a flag that is not 0 or 1, or a count the bytes left cannot hold.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace mlm::bytes {

/// A count of items that take at least `item_bytes` each: bounded by what is left to read, so
/// that a corrupt count fails here instead of allocating.
inline std::size_t readCount(Reader& in, std::size_t item_bytes, const std::string& what) {
  const std::uint64_t n = in.u64();
  if (n > in.left() / std::max<std::size_t>(item_bytes, 1)) {
    in.fail(std::to_string(n) + " " + what + " cannot fit in the bytes left");
  }
  return static_cast<std::size_t>(n);
}

inline bool readFlag(Reader& in, const std::string& what) {
  const std::uint8_t value = in.u8();
  if (value > 1) in.fail(what + ": " + std::to_string(value) + " is not 0 or 1");
  return value == 1;
}

inline double readFinite(Reader& in, const std::string& what) {
  const double v = in.f64();
  if (!std::isfinite(v)) in.fail(what + " is not finite");
  return v;
}

/// The rows of the pose's matrix but the last (row-major).
template <typename Pose>
void writePose(Writer& out, const Pose& pose) {
  constexpr int kDim = Pose::Dim;
  for (int r = 0; r < kDim; ++r) {
    for (int c = 0; c <= kDim; ++c) out.f64(pose.matrix()(r, c));
  }
}

template <typename Pose>
Pose readPose(Reader& in, const std::string& what) {
  constexpr int kDim = Pose::Dim;
  Pose pose = Pose::Identity();
  for (int r = 0; r < kDim; ++r) {
    for (int c = 0; c <= kDim; ++c) pose.matrix()(r, c) = readFinite(in, what);
  }
  return pose;
}

template <typename Pose>
void writeOptionalPose(Writer& out, const std::optional<Pose>& pose) {
  out.u8(pose.has_value());
  if (pose) writePose(out, *pose);
}

template <typename Pose>
std::optional<Pose> readOptionalPose(Reader& in, const std::string& what) {
  if (!readFlag(in, "has " + what)) return std::nullopt;
  return readPose<Pose>(in, what);
}

}  // namespace mlm::bytes
