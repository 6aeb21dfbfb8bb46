#include "multilevel_mapping/base_station/traversed_ramps.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/state_bytes.hpp"

#include <algorithm>
#include <cmath>

namespace mlm::base_station {

namespace {

constexpr char kMagic[4] = {'M', 'L', 'T', 'R'};
constexpr std::uint32_t kFormat = 1;
constexpr double kPathStepM = 0.05;  // path points closer to the last one are not kept

Vector2 midpoint(const Ramp& ramp) { return 0.5 * (ramp.start + ramp.end); }

bool samePlace(const Ramp& a, const Ramp& b) {
  return insideRamp(a, midpoint(b)) || insideRamp(b, midpoint(a));
}

const LevelFloor* floorNear(const std::vector<LevelFloor>& levels, double z_m, double tolerance_m) {
  const LevelFloor* nearest = nullptr;
  for (const LevelFloor& level : levels) {
    const double d = std::abs(level.height_m - z_m);
    if (d <= tolerance_m && (nearest == nullptr || d < std::abs(nearest->height_m - z_m))) nearest = &level;
  }
  return nearest;
}

void writeVector3(bytes::Writer& out, const Vector3& v) {
  for (int i = 0; i < 3; ++i) out.f64(v[i]);
}

Vector3 readVector3(bytes::Reader& in) {
  Vector3 v;
  for (int i = 0; i < 3; ++i) v[i] = bytes::readFinite(in, "a point");
  return v;
}

void writeRamp(bytes::Writer& out, const Ramp& ramp) {
  out.i32(ramp.from_level);
  out.i32(ramp.to_level);
  out.f64(ramp.start.x());
  out.f64(ramp.start.y());
  out.f64(ramp.end.x());
  out.f64(ramp.end.y());
  out.f64(ramp.width_m);
}

constexpr std::size_t kRampBytes = 48;

Ramp readRamp(bytes::Reader& in) {
  Ramp ramp;
  ramp.from_level = in.i32();
  ramp.to_level = in.i32();
  ramp.start.x() = bytes::readFinite(in, "a ramp's start");
  ramp.start.y() = bytes::readFinite(in, "a ramp's start");
  ramp.end.x() = bytes::readFinite(in, "a ramp's end");
  ramp.end.y() = bytes::readFinite(in, "a ramp's end");
  ramp.width_m = bytes::readFinite(in, "a ramp's width");
  return ramp;
}

}  // namespace

void checkTraversedRampConfig(const TraversedRampConfig& config,
                              const std::function<void(const char*, const std::string&)>& fail) {
  const auto positive = [&fail](const char* key, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) fail(key, "must be positive, not " + std::to_string(value));
  };
  positive("on_level_tolerance_m", config.on_level_tolerance_m);
  positive("landing_m", config.landing_m);
  positive("width_m", config.width_m);
  positive("min_slope_deg", config.min_slope_deg);
  positive("max_length_m", config.max_length_m);
  if (!(config.max_slope_deg > config.min_slope_deg && config.max_slope_deg < 90.0)) {
    fail("max_slope_deg", "must lie between min_slope_deg and 90, not " + std::to_string(config.max_slope_deg));
  }
  if (!(config.min_straightness > 0.0 && config.min_straightness <= 1.0)) {
    fail("min_straightness", "must lie in (0, 1], not " + std::to_string(config.min_straightness));
  }
}

TraversedRamps::TraversedRamps(TraversedRampConfig config) : config_(config) {
  checkTraversedRampConfig(config_, [](const char* key, const std::string& problem) {
    throw InputError(std::string("traversed ramps: ") + key + ": " + problem);
  });
}

std::optional<std::size_t> TraversedRamps::addPosition(const std::string& robot, const Vector3& p_map,
                                                       const std::vector<LevelFloor>& levels) {
  if (!p_map.allFinite()) return std::nullopt;
  Track& track = tracks_[robot];
  const LevelFloor* near = floorNear(levels, p_map.z(), config_.on_level_tolerance_m);
  const double step_m = track.last ? (p_map - *track.last).head<2>().norm() : 0.0;
  track.last = p_map;
  // A floor's height is passed on the way up a ramp to a higher one: the robot is on a floor
  // only once it drove landing_m at its height.
  if (near == nullptr) {
    track.landing.reset();
  } else if (!track.landing || track.landing->id != near->id) {
    track.landing = *near;
    track.landing_m = 0.0;
  } else {
    track.landing_m += step_m;
  }
  const bool landed = track.landing && track.landing_m >= config_.landing_m;
  if (!landed || (track.level && track.level->id == track.landing->id)) {
    if (landed) {
      track.path.assign(1, p_map);  // on its floor still: the climb starts from here
    } else if (track.level && (p_map - track.path.back()).norm() >= kPathStepM) {
      track.path.push_back(p_map);
      // Off its floor for longer than any ramp: whatever it drives is not one ramp.
      if (track.path.size() > static_cast<std::size_t>(4.0 * config_.max_length_m / kPathStepM)) {
        track.level.reset();
        track.path.clear();
      }
    }
    return std::nullopt;
  }
  std::optional<std::size_t> found;
  if (track.level) {
    track.path.push_back(p_map);
    if (const std::optional<Ramp> ramp = rampOf(*track.level, *track.landing, track.path); ramp && !known(*ramp)) {
      ramps_.push_back(*ramp);
      found = ramps_.size() - 1;
    }
  }
  track.level = *track.landing;
  track.path.assign(1, p_map);
  return found;
}

// The climb is the part of the path strictly between the two floors; a line fitted to its
// height over the distance along it gives the slope and, extended to both floors' heights, the
// foot and the top.
std::optional<Ramp> TraversedRamps::rampOf(const LevelFloor& from, const LevelFloor& to,
                                           const std::vector<Vector3>& path) const {
  const double low = std::min(from.height_m, to.height_m) + config_.on_level_tolerance_m;
  const double high = std::max(from.height_m, to.height_m) - config_.on_level_tolerance_m;
  std::vector<Vector3> climb;
  for (const Vector3& p : path) {
    if (p.z() > low && p.z() < high) climb.push_back(p);
  }
  if (climb.size() < 3) return std::nullopt;
  double driven_m = 0.0;
  for (std::size_t i = 1; i < climb.size(); ++i) driven_m += (climb[i] - climb[i - 1]).head<2>().norm();
  const Vector2 run = (climb.back() - climb.front()).head<2>();
  const double run_m = run.norm();
  if (run_m < 0.5 || driven_m > config_.max_length_m || run_m < config_.min_straightness * driven_m) {
    return std::nullopt;
  }
  const Vector2 direction = run / run_m;
  // Least squares z = a + b s, s the distance along `direction` from the climb's first point.
  double sum_s = 0.0, sum_z = 0.0, sum_ss = 0.0, sum_sz = 0.0;
  for (const Vector3& p : climb) {
    const double s = direction.dot((p - climb.front()).head<2>());
    sum_s += s;
    sum_z += p.z();
    sum_ss += s * s;
    sum_sz += s * p.z();
  }
  const double n = static_cast<double>(climb.size());
  const double denominator = n * sum_ss - sum_s * sum_s;
  if (!(denominator > 0.0)) return std::nullopt;
  const double b = (n * sum_sz - sum_s * sum_z) / denominator;
  const double a = (sum_z - b * sum_s) / n;
  const double slope_deg = std::atan(std::abs(b)) * 180.0 / M_PI;
  if (slope_deg < config_.min_slope_deg || slope_deg > config_.max_slope_deg) return std::nullopt;
  const auto at_height = [&](double z_m) {
    return Vector2(climb.front().head<2>() + direction * ((z_m - a) / b));
  };
  const bool up = to.height_m > from.height_m;
  const LevelFloor& foot = up ? from : to;
  const LevelFloor& top = up ? to : from;
  Ramp ramp;
  ramp.from_level = foot.id;
  ramp.to_level = top.id;
  ramp.start = at_height(foot.height_m);
  ramp.end = at_height(top.height_m);
  ramp.width_m = config_.width_m;
  return ramp;
}

bool TraversedRamps::known(const Ramp& ramp) const {
  return std::any_of(ramps_.begin(), ramps_.end(), [&ramp](const Ramp& other) {
    const bool same_levels = (other.from_level == ramp.from_level && other.to_level == ramp.to_level) ||
                             (other.from_level == ramp.to_level && other.to_level == ramp.from_level);
    return same_levels && samePlace(other, ramp);
  });
}

void TraversedRamps::save(bytes::Writer& out) const {
  out.header(kMagic, kFormat);
  out.u64(ramps_.size());
  for (const Ramp& ramp : ramps_) writeRamp(out, ramp);
  out.u64(tracks_.size());
  for (const auto& [robot, track] : tracks_) {
    out.str(robot);
    out.u8(track.level.has_value());
    if (track.level) {
      out.i32(track.level->id);
      out.f64(track.level->height_m);
    }
    out.u64(track.path.size());
    for (const Vector3& p : track.path) writeVector3(out, p);
    out.u8(track.landing.has_value());
    if (track.landing) {
      out.i32(track.landing->id);
      out.f64(track.landing->height_m);
      out.f64(track.landing_m);
    }
    out.u8(track.last.has_value());
    if (track.last) writeVector3(out, *track.last);
  }
}

void TraversedRamps::load(bytes::Reader& in) {
  in.expectHeader(kMagic, kFormat, "traversed ramps");
  std::vector<Ramp> ramps;
  for (std::size_t i = bytes::readCount(in, kRampBytes, "ramps"); i > 0; --i) ramps.push_back(readRamp(in));
  std::map<std::string, Track> tracks;
  for (std::size_t i = bytes::readCount(in, 19, "robots"); i > 0; --i) {
    Track& track = tracks[in.str(256)];
    if (bytes::readFlag(in, "whether it was on a level")) {
      const LevelId id = in.i32();
      track.level = LevelFloor{id, bytes::readFinite(in, "a floor height")};
    }
    for (std::size_t j = bytes::readCount(in, 24, "path points"); j > 0; --j) track.path.push_back(readVector3(in));
    if (track.level && track.path.empty()) in.fail("a robot on a level without its last point");
    if (bytes::readFlag(in, "whether it was at a floor's height")) {
      const LevelId id = in.i32();
      track.landing = LevelFloor{id, bytes::readFinite(in, "a floor height")};
      track.landing_m = bytes::readFinite(in, "the distance driven at a floor's height");
    }
    if (bytes::readFlag(in, "whether it has a last position")) track.last = readVector3(in);
  }
  ramps_ = std::move(ramps);
  tracks_ = std::move(tracks);
}

bool HeightCheck::mismatch(double stamp_s, double own_z_m, double estimate_z_m) {
  if (gave_up_ || !(config_.max_mismatch_m > 0.0)) return false;
  if (!(std::abs(own_z_m - estimate_z_m) > config_.max_mismatch_m)) {
    first_mismatch_s_.reset();
    return false;
  }
  if (!first_mismatch_s_) first_mismatch_s_ = stamp_s;
  if (stamp_s - *first_mismatch_s_ > config_.give_up_s) {
    gave_up_ = true;
    return false;
  }
  return true;
}

void writeLayout(bytes::Writer& out, const LevelLayout& layout) {
  out.u64(layout.levels.size());
  for (const LevelOutline& level : layout.levels) {
    out.i32(level.id);
    out.f64(level.height_m);
    out.u64(level.outline.size());
    for (const Vector2& p : level.outline) {
      out.f64(p.x());
      out.f64(p.y());
    }
  }
  out.u64(layout.ramps.size());
  for (const Ramp& ramp : layout.ramps) writeRamp(out, ramp);
}

LevelLayout readLayout(bytes::Reader& in) {
  LevelLayout layout;
  for (std::size_t i = bytes::readCount(in, 20, "levels"); i > 0; --i) {
    LevelOutline level;
    level.id = in.i32();
    level.height_m = bytes::readFinite(in, "a level's height");
    for (std::size_t j = bytes::readCount(in, 16, "outline points"); j > 0; --j) {
      const double x = bytes::readFinite(in, "an outline point");
      level.outline.emplace_back(x, bytes::readFinite(in, "an outline point"));
    }
    layout.levels.push_back(std::move(level));
  }
  for (std::size_t i = bytes::readCount(in, kRampBytes, "ramps"); i > 0; --i) layout.ramps.push_back(readRamp(in));
  return layout;
}

LevelLayout withRampsAdded(LevelLayout base, const std::vector<Ramp>& extra,
                           const std::vector<LevelFloor>& levels) {
  const std::size_t given = base.ramps.size();
  for (const Ramp& ramp : extra) {
    const auto end = base.ramps.begin() + static_cast<std::ptrdiff_t>(given);
    if (std::any_of(base.ramps.begin(), end, [&ramp](const Ramp& b) { return samePlace(b, ramp); })) continue;
    base.ramps.push_back(ramp);
    for (const LevelId id : {ramp.from_level, ramp.to_level}) {
      if (base.find(id) != nullptr) continue;
      const auto floor = std::find_if(levels.begin(), levels.end(), [id](const LevelFloor& l) { return l.id == id; });
      base.levels.push_back({id, floor != levels.end() ? floor->height_m : 0.0, {}});
    }
  }
  return base;
}

}  // namespace mlm::base_station
