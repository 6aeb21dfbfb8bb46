#include "multilevel_mapping/base_station/level_layout.hpp"

#include "multilevel_mapping/common/config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>

namespace mlm::base_station {
namespace {

Vector2 toPoint(ConfigReader& reader, const std::string& key) {
  std::array<double, 2> xy{};
  if (!reader.has(key)) reader.fail(key, "required key is missing");
  reader.getArray(key, xy);
  if (!std::isfinite(xy[0]) || !std::isfinite(xy[1])) reader.fail(key, "must be finite");
  return Vector2(xy[0], xy[1]);
}

LevelOutline loadLevel(ConfigReader& reader) {
  LevelOutline level;
  reader.require("id", level.id);
  reader.require("height_m", level.height_m);
  if (!reader.has("outline")) reader.fail("outline", "required key is missing");
  for (const auto& xy : reader.getPoints("outline", 2)) level.outline.emplace_back(xy[0], xy[1]);
  // As in the world format, a closing point equal to the first is dropped.
  if (level.outline.size() > 1 && level.outline.front() == level.outline.back()) {
    level.outline.pop_back();
  }
  if (level.outline.size() < 3) reader.fail("outline", "needs at least 3 points");
  if (!std::isfinite(level.height_m)) reader.fail("height_m", "must be finite");
  return level;
}

Ramp loadRamp(ConfigReader& reader, const LevelLayout& layout) {
  Ramp ramp;
  reader.require("from_level", ramp.from_level);
  reader.require("to_level", ramp.to_level);
  ramp.start = toPoint(reader, "start");
  ramp.end = toPoint(reader, "end");
  reader.require("width_m", ramp.width_m);
  if (layout.find(ramp.from_level) == nullptr) {
    reader.fail("from_level", "level " + std::to_string(ramp.from_level) + " does not exist");
  }
  if (layout.find(ramp.to_level) == nullptr) {
    reader.fail("to_level", "level " + std::to_string(ramp.to_level) + " does not exist");
  }
  if (ramp.from_level == ramp.to_level) reader.fail("to_level", "must differ from from_level");
  if (!(ramp.width_m > 0.0)) reader.fail("width_m", "must be positive");
  if (!(ramp.length_m() > 0.0)) reader.fail("end", "must differ from start");
  return ramp;
}

}  // namespace

const LevelOutline* LevelLayout::find(LevelId id) const {
  for (const LevelOutline& level : levels) {
    if (level.id == id) return &level;
  }
  return nullptr;
}

LevelLayout loadLevelLayout(const std::string& yaml_path) {
  ConfigReader file = ConfigReader::fromFile(yaml_path);
  LevelLayout layout;
  ConfigReader levels = file.child("levels");
  if (!levels.isSequence() || levels.size() == 0) {
    file.fail("levels", "expected a list of at least one level");
  }
  std::set<LevelId> ids;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    ConfigReader entry = levels.element(i);
    layout.levels.push_back(loadLevel(entry));
    if (!ids.insert(layout.levels.back().id).second) entry.fail("id", "repeats an earlier id");
  }
  if (file.has("ramps")) {
    ConfigReader ramps = file.child("ramps");
    if (!ramps.isSequence()) file.fail("ramps", "expected a list of ramps");
    for (std::size_t i = 0; i < ramps.size(); ++i) {
      ConfigReader entry = ramps.element(i);
      layout.ramps.push_back(loadRamp(entry, layout));
    }
  }
  return layout;
}

LevelLayout layoutFromMappedRamps(const std::vector<MappedRamp>& ramps,
                                  const Pose3& T_map_robotmap,
                                  const std::function<LevelId(double)>& level_at,
                                  std::vector<std::string>* problems) {
  LevelLayout layout;
  auto problem = [&](std::size_t i, const std::string& what) {
    if (problems != nullptr) problems->push_back("ramp " + std::to_string(i) + ": " + what);
  };
  auto addLevel = [&](LevelId id, double height_m) {
    if (layout.find(id) == nullptr) layout.levels.push_back({id, height_m, {}});
  };
  for (std::size_t i = 0; i < ramps.size(); ++i) {
    const MappedRamp& mapped = ramps[i];
    if (!mapped.start.allFinite() || !mapped.end.allFinite() || !std::isfinite(mapped.width_m)) {
      problem(i, "not finite");
      continue;
    }
    if (!(mapped.width_m > 0.0)) {
      problem(i, "width_m " + std::to_string(mapped.width_m) + " is not positive");
      continue;
    }
    const Vector3 start = T_map_robotmap * mapped.start;
    const Vector3 end = T_map_robotmap * mapped.end;
    Ramp ramp;
    ramp.start = start.head<2>();
    ramp.end = end.head<2>();
    ramp.width_m = mapped.width_m;
    if (!(ramp.length_m() > 0.0)) {
      problem(i, "start and end are one point");
      continue;
    }
    ramp.from_level = level_at(start.z());
    ramp.to_level = level_at(end.z());
    if (ramp.from_level == ramp.to_level) {
      problem(i, "its ends at " + std::to_string(start.z()) + " m and " +
                     std::to_string(end.z()) + " m are on one level, " +
                     std::to_string(ramp.from_level));
      continue;
    }
    addLevel(ramp.from_level, start.z());
    addLevel(ramp.to_level, end.z());
    layout.ramps.push_back(ramp);
  }
  return layout;
}

bool withinOutline(const LevelLayout& layout, LevelId level, const Vector2& point) {
  const LevelOutline* outline = layout.find(level);
  return outline == nullptr || outline->outline.empty() || pointInPolygon(outline->outline, point);
}

std::optional<LevelId> nearestLevel(const LevelLayout& layout, double z_m) {
  std::optional<LevelId> best;
  double best_dz = 0.0;
  for (const LevelOutline& level : layout.levels) {
    const double dz = std::abs(level.height_m - z_m);
    if (!best || dz < best_dz) {
      best = level.id;
      best_dz = dz;
    }
  }
  return best;
}

bool pointInPolygon(const std::vector<Vector2>& polygon, const Vector2& point) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vector2& a = polygon[i];
    const Vector2& b = polygon[j];
    if ((a.y() > point.y()) != (b.y() > point.y()) &&
        point.x() < (b.x() - a.x()) * (point.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

RampCoordinates rampCoordinates(const Ramp& ramp, const Vector2& point) {
  const Vector2 axis = (ramp.end - ramp.start) / ramp.length_m();
  const Vector2 offset = point - ramp.start;
  return {axis.dot(offset), axis.x() * offset.y() - axis.y() * offset.x()};
}

bool insideRamp(const Ramp& ramp, const Vector2& point) {
  const RampCoordinates c = rampCoordinates(ramp, point);
  return c.along_m >= 0.0 && c.along_m <= ramp.length_m() &&
         std::abs(c.across_m) <= 0.5 * ramp.width_m;
}

RampExit rampExit(const Ramp& ramp, const Vector2& inside, const Vector2& outside) {
  const RampCoordinates a = rampCoordinates(ramp, inside);
  const RampCoordinates b = rampCoordinates(ramp, outside);
  const double length = ramp.length_m();
  const double half_width = 0.5 * ramp.width_m;
  // Fraction of the segment at which each violated edge is crossed; the smallest is the exit.
  double best = std::numeric_limits<double>::infinity();
  RampExit exit = RampExit::kSide;
  auto consider = [&](double from, double to, double edge, RampExit which) {
    const double fraction = (edge - from) / (to - from);
    if (fraction < best) {
      best = fraction;
      exit = which;
    }
  };
  if (b.along_m < 0.0) consider(a.along_m, b.along_m, 0.0, RampExit::kFoot);
  if (b.along_m > length) consider(a.along_m, b.along_m, length, RampExit::kTop);
  if (b.across_m > half_width) consider(a.across_m, b.across_m, half_width, RampExit::kSide);
  if (b.across_m < -half_width) consider(a.across_m, b.across_m, -half_width, RampExit::kSide);
  return exit;
}

RampExit rampEntry(const Ramp& ramp, const Vector2& outside, const Vector2& inside) {
  // A segment crosses a convex rectangle's boundary once on the way in: the edge it enters
  // through is the one it would leave through first when run backwards.
  return rampExit(ramp, inside, outside);
}

}  // namespace mlm::base_station
