// The ramp tracker's state for checkpoints. loadState reads everything into locals first and
// assigns only at the end, so that bad bytes throw InputError and change nothing.
#include "multilevel_mapping/leader/ramp_fusion.hpp"

#include "multilevel_mapping/common/state_bytes.hpp"

#include <string>
#include <utility>

namespace mlm::leader {
namespace {

constexpr std::size_t kFusedRampBytes = 107;  // 11 doubles, 2 ints, 3 flags
constexpr std::size_t kRampBytes = 4 + kFusedRampBytes + 8 + 4 + 1 + 4;

void writeVector3(bytes::Writer& out, const Vector3& v) {
  for (int i = 0; i < 3; ++i) out.f64(v[i]);
}

Vector3 readVector3(bytes::Reader& in, const std::string& what) {
  Vector3 v;
  for (int i = 0; i < 3; ++i) v[i] = bytes::readFinite(in, what);
  return v;
}

void writeFusedRamp(bytes::Writer& out, const FusedRamp& ramp) {
  writeVector3(out, ramp.normal);
  out.f64(ramp.slope_rad);
  writeVector3(out, ramp.foot);
  writeVector3(out, ramp.top);
  out.f64(ramp.width_m);
  out.f64(ramp.yaw_rad);
  out.i32(ramp.inliers);
  out.i32(ramp.box_points);
  out.u8(ramp.foot_on_floor);
  out.u8(ramp.top_on_floor);
  out.u8(ramp.entrance_at_top);
}

FusedRamp readFusedRamp(bytes::Reader& in) {
  FusedRamp ramp;
  ramp.normal = readVector3(in, "a ramp normal");
  ramp.slope_rad = bytes::readFinite(in, "a ramp slope");
  ramp.foot = readVector3(in, "a ramp foot");
  ramp.top = readVector3(in, "a ramp top");
  ramp.width_m = bytes::readFinite(in, "a ramp width");
  ramp.yaw_rad = bytes::readFinite(in, "a ramp heading");
  ramp.inliers = in.i32();
  ramp.box_points = in.i32();
  ramp.foot_on_floor = bytes::readFlag(in, "foot_on_floor");
  ramp.top_on_floor = bytes::readFlag(in, "top_on_floor");
  ramp.entrance_at_top = bytes::readFlag(in, "entrance_at_top");
  return ramp;
}

}  // namespace

void RampTracker::saveState(bytes::Writer& out) const {
  out.u64(ramps_.size());
  for (const Ramp& ramp : ramps_) {
    out.i32(ramp.id);
    writeFusedRamp(out, ramp.estimate);
    out.u64(ramp.sightings.size());
    for (const FusedRamp& sighting : ramp.sightings) writeFusedRamp(out, sighting);
    out.i32(ramp.entrances_on_floor);
    out.u8(ramp.confirmed);
    out.i32(ramp.merged_into);
  }
}

void RampTracker::loadState(bytes::Reader& in) {
  std::vector<Ramp> ramps(bytes::readCount(in, kRampBytes, "tracked ramps"));
  for (std::size_t r = 0; r < ramps.size(); ++r) {
    Ramp& ramp = ramps[r];
    ramp.id = in.i32();
    // add() gives each ramp its position as its id.
    if (ramp.id < 0 || static_cast<std::size_t>(ramp.id) != r) in.fail("a ramp id out of order");
    ramp.estimate = readFusedRamp(in);
    ramp.sightings.resize(bytes::readCount(in, kFusedRampBytes, "ramp sightings"));
    if (ramp.sightings.empty()) in.fail("a ramp without sightings");
    for (FusedRamp& sighting : ramp.sightings) sighting = readFusedRamp(in);
    ramp.entrances_on_floor = in.i32();
    if (ramp.entrances_on_floor < 0 ||
        static_cast<std::size_t>(ramp.entrances_on_floor) > ramp.sightings.size()) {
      in.fail("a ramp with more entrances on a floor than sightings");
    }
    ramp.confirmed = bytes::readFlag(in, "confirmed");
    ramp.merged_into = in.i32();
    // add() merges a ramp only into an older one.
    if (ramp.merged_into < -1 || ramp.merged_into >= static_cast<int>(r)) {
      in.fail("a ramp merged into one not older");
    }
  }
  ramps_ = std::move(ramps);
}

}  // namespace mlm::leader
