#include "multilevel_mapping/leader/surface_map_eval.hpp"

#include "multilevel_mapping/sim/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace mlm::leader {
namespace {

constexpr double kAboveSurfaceM = 0.02;  // where "just above a surface" is probed
constexpr double kBelowHitM = 1e-4;      // restart below a hit, past its own face

// Signed distance from `height_m` to the nearest of `surfaces`; INFINITY when there is none.
double nearestError(const std::vector<double>& surfaces, double height_m) {
  double best = INFINITY;
  for (const double surface : surfaces) {
    if (std::abs(height_m - surface) < std::abs(best)) best = height_m - surface;
  }
  return best;
}

// The patch's error as SurfaceMapErrors defines it: at the mean x, y, else near it or in its
// cell; `fallback` tells whether the second rule gave it.
// `in_cell(u, v)` is the world x, y of the point at (u, v) in [0, 1]^2 of the patch's cell.
template <class InCell>
double patchError(const TrueSurfaces& truth, const Vector2& xy, const InCell& in_cell,
                  double height_m, bool& fallback) {
  const double at_mean = nearestError(truth.at(xy), height_m);
  fallback = false;
  if (std::abs(at_mean) <= kNearEdgeErrorM) return at_mean;
  std::vector<Vector2> samples;
  for (const double radius : {kNearEdgeRadiusM / 3, 2 * kNearEdgeRadiusM / 3, kNearEdgeRadiusM}) {
    for (int k = 0; k < 8; ++k) {
      const double angle = k * M_PI / 4.0;
      samples.push_back(xy + radius * Vector2(std::cos(angle), std::sin(angle)));
    }
  }
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      samples.push_back(in_cell(0.1 + 0.2 * i, 0.1 + 0.2 * j));
    }
  }
  double error = at_mean;
  for (const Vector2& sample : samples) {
    const double candidate = nearestError(truth.at(sample), height_m);
    if (std::abs(candidate) < std::abs(error)) {
      error = candidate;
      fallback = true;
    }
  }
  return error;
}

// Whether [low, high] comes within `tolerance_m` of two surfaces more than 2 * tolerance apart.
bool mixesSurfaces(const std::vector<double>& surfaces, double low, double high,
                   double tolerance_m) {
  std::vector<double> touched;
  for (const double surface : surfaces) {
    if (surface >= low - tolerance_m && surface <= high + tolerance_m) touched.push_back(surface);
  }
  return touched.size() >= 2 && touched.back() - touched.front() > 2.0 * tolerance_m;
}

}  // namespace

TrueSurfaces::TrueSurfaces(const sim::RayCaster& caster) : caster_(caster) {
  for (std::uint32_t i = 0; i < caster.triangles().size(); ++i) {
    const sim::Triangle& t = caster.triangles()[i];
    top_m_ = std::max({top_m_, t.a.z(), t.b.z(), t.c.z()});
    facing_up_.push_back(caster.normal(i).z() > 0.0 ? 1 : 0);
    facing_down_.push_back(caster.normal(i).z() < 0.0 ? 1 : 0);
  }
  top_m_ += 1.0;
}

bool TrueSurfaces::insideSolid(const Vector3& point) const {
  const double unlimited = std::numeric_limits<double>::infinity();
  const auto up = caster_.castAccepting(point, Vector3::UnitZ(), unlimited, facing_up_);
  if (!up) return false;
  const auto down = caster_.castAccepting(point, Vector3::UnitZ(), unlimited, facing_down_);
  return !down || up->range_m <= down->range_m + 1e-6;
}

std::vector<double> TrueSurfaces::at(const Vector2& xy) const {
  std::vector<double> heights;
  double z = top_m_;
  for (int guard = 0; guard < 64; ++guard) {
    const std::optional<sim::RayHit> hit = caster_.surfaceHit(xy, z, 0.0);
    if (!hit) break;
    const double surface = hit->point.z();
    if (!insideSolid(Vector3(xy.x(), xy.y(), surface + kAboveSurfaceM))) heights.push_back(surface);
    z = surface - kBelowHitM;
  }
  std::reverse(heights.begin(), heights.end());
  return heights;
}

std::string SurfaceMapErrors::json() const {
  std::string text;
  char field[96];
  const auto add = [&](const char* key, double value, const char* format) {
    if (std::isnan(value)) return;
    std::snprintf(field, sizeof(field), format, text.empty() ? "" : ", ", key, value);
    text += field;
  };
  add("surface_height_rmse_m", height_rmse_m, "%s\"%s\": %.5f");
  add("surface_height_rmse_at_cell_center_m", height_rmse_at_cell_center_m, "%s\"%s\": %.5f");
  add("max_abs_height_error_m", max_abs_error_m, "%s\"%s\": %.5f");
  add("cross_level_overwrites", static_cast<double>(cross_level_overwrites), "%s\"%s\": %.0f");
  add("multi_surface_cells", static_cast<double>(multi_surface_cells), "%s\"%s\": %.0f");
  add("cells", static_cast<double>(cells), "%s\"%s\": %.0f");
  add("patches", static_cast<double>(patches), "%s\"%s\": %.0f");
  add("patches_off_levels", static_cast<double>(patches_off_levels), "%s\"%s\": %.0f");
  add("patches_scored_nearby", static_cast<double>(patches_scored_nearby), "%s\"%s\": %.0f");
  add("patches_without_truth", static_cast<double>(patches_without_truth), "%s\"%s\": %.0f");
  return text;
}

SurfaceMapErrors evaluateSurfaceMap(const SurfaceMap& map, const sim::World& world,
                                    const Pose3& T_world_map, double overwrite_tolerance_m,
                                    ScoredPatches scored_patches) {
  const std::unique_ptr<sim::RayCaster> caster = sim::makeRayCaster(sim::buildWorldMesh(world));
  return evaluateSurfaceMap(map, *caster, T_world_map, overwrite_tolerance_m, scored_patches);
}

SurfaceMapErrors evaluateSurfaceMap(const SurfaceMap& map, const sim::RayCaster& caster,
                                    const Pose3& T_world_map, double overwrite_tolerance_m,
                                    ScoredPatches scored_patches) {
  const TrueSurfaces truth(caster);
  const double resolution_m = map.config().resolution_m;
  // A patch at (x, y, z) in the map is at T_world_map * (x, y, z) in the world; the map is
  // gravity-aligned, so its heights only shift by T_world_map's z.
  const auto inWorld = [&](const Vector2& xy_in_map, double z_in_map) {
    return Vector3(T_world_map * Vector3(xy_in_map.x(), xy_in_map.y(), z_in_map));
  };
  const auto min_points = static_cast<std::uint32_t>(map.config().min_patch_points);
  SurfaceMapErrors errors;
  double sum_sq = 0.0, sum_sq_center = 0.0;
  std::size_t scored = 0, scored_center = 0;
  map.forEachCell([&](const CellIndex& cell, const std::vector<SurfacePatch>& patches) {
    bool any = false, overwritten = false;
    const Vector2 center_xy = map.cellCenter(cell);
    const std::vector<double> at_center = truth.at(inWorld(center_xy, 0.0).head<2>());
    for (const SurfacePatch& patch : patches) {
      if (patch.points < min_points) continue;
      if (scored_patches == ScoredPatches::kOnLevelOrRamp && patch.level == kNoLevel &&
          patch.ramp < 0) {
        ++errors.patches_off_levels;
        continue;
      }
      any = true;
      ++errors.patches;
      const Vector3 p = inWorld(patch.mean_xy.cast<double>(), patch.height_m);
      const Vector2 xy = p.head<2>();
      const auto in_cell = [&](double u, double v) {
        return Vector2(inWorld(center_xy + resolution_m * Vector2(u - 0.5, v - 0.5), 0.0).head<2>());
      };
      bool fallback = false;
      const double error = patchError(truth, xy, in_cell, p.z(), fallback);
      if (!std::isfinite(error)) {
        ++errors.patches_without_truth;
        continue;
      }
      if (fallback) ++errors.patches_scored_nearby;
      sum_sq += error * error;
      ++scored;
      errors.max_abs_error_m = std::max(errors.max_abs_error_m, std::abs(error));
      const double error_center = nearestError(at_center, p.z());
      if (std::isfinite(error_center)) {
        sum_sq_center += error_center * error_center;
        ++scored_center;
      }
      if (std::abs(error) > overwrite_tolerance_m ||
          mixesSurfaces(truth.at(xy), p.z() - patch.height_m + patch.min_z_m,
                        p.z() - patch.height_m + patch.max_z_m, overwrite_tolerance_m)) {
        overwritten = true;
      }
    }
    if (!any) return;
    ++errors.cells;
    if (at_center.size() >= 2 &&
        at_center.back() - at_center.front() > 2.0 * overwrite_tolerance_m) {
      ++errors.multi_surface_cells;
    }
    if (overwritten) ++errors.cross_level_overwrites;
  });
  if (scored > 0) errors.height_rmse_m = std::sqrt(sum_sq / static_cast<double>(scored));
  if (scored_center > 0) {
    errors.height_rmse_at_cell_center_m =
        std::sqrt(sum_sq_center / static_cast<double>(scored_center));
  }
  return errors;
}

std::vector<LevelMatch> matchLevels(const SurfaceMap& map, const sim::World& world,
                                    const Pose3& T_world_map, double tolerance_m) {
  std::vector<LevelMatch> matches;
  for (const SurfaceLevel& level : map.levels()) {
    LevelMatch match;
    match.map_level = level.id;
    match.map_height_m = level.height_m;
    for (const sim::LevelSpec& spec : world.levels) {
      const double error = level.height_m + T_world_map.translation().z() - spec.height_m;
      if (std::abs(error) <= tolerance_m &&
          (!match.world_level || std::abs(error) < std::abs(match.error_m))) {
        match.world_level = spec.id;
        match.error_m = error;
      }
    }
    matches.push_back(match);
  }
  return matches;
}

}  // namespace mlm::leader
