// Poses, grids, flags and counts in the byte format of byte_io.hpp, for the checkpoints'
// states: each reader throws InputError (naming the reader's source, the byte offset and `what`)
// on a value that is not finite, a flag that is not 0 or 1, or a count the bytes left cannot
// hold.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/occupancy_grid.hpp"
#include "multilevel_mapping/common/types.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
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

/// A float by its bits, so that a NaN comes back as it was.
inline void writeFloat(Writer& out, float v) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, 4);
  out.u32(bits);
}

inline float readFloat(Reader& in) {
  const std::uint32_t bits = in.u32();
  float v = 0.f;
  std::memcpy(&v, &bits, 4);
  return v;
}

inline float readFiniteFloat(Reader& in, const std::string& what) {
  const float v = readFloat(in);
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

/// The grid whole: resolution, size, origin, level, floor height and the log-odds of every cell.
inline void writeGrid(Writer& out, const OccupancyGrid& grid) {
  out.f64(grid.resolution());
  out.i32(grid.width());
  out.i32(grid.height());
  writePose(out, grid.origin());
  out.i32(grid.level());
  out.f64(grid.levelHeight());
  out.raw(grid.cells().data(), grid.cells().size() * sizeof(float));
}

inline OccupancyGrid readGrid(Reader& in) {
  const double resolution = in.f64();
  if (!(resolution > 0.0) || !std::isfinite(resolution)) in.fail("a grid resolution is not positive");
  const std::int32_t width = in.i32();
  const std::int32_t height = in.i32();
  if (width < 0 || height < 0) in.fail("a grid size is negative");
  const Pose2 origin = readPose<Pose2>(in, "a grid origin");
  const LevelId level = in.i32();
  const double level_height = readFinite(in, "a level height");
  const std::uint64_t cells = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  if (cells > in.left() / sizeof(float)) in.fail("a grid's cells are cut short");
  OccupancyGrid grid(resolution, width, height, origin, level, level_height);
  const std::uint8_t* raw = in.raw(cells * sizeof(float));
  std::memcpy(grid.cells().data(), raw, cells * sizeof(float));
  return grid;
}

}  // namespace mlm::bytes
