#include "multilevel_mapping/leader/ramp_fusion.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>

namespace mlm::leader {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Plane {
  Vector3 normal{0, 0, 1};  // unit, normal.z() > 0
  double offset = 0.0;      // normal . p + offset = 0 on the plane
  double distance(const Vector3& p) const { return std::abs(normal.dot(p) + offset); }
  double heightAt(double x, double y) const {
    return -(normal.x() * x + normal.y() * y + offset) / normal.z();
  }
};

std::optional<Plane> planeThrough(const Vector3& a, const Vector3& b, const Vector3& c) {
  Vector3 n = (b - a).cross(c - a);
  if (n.norm() < 1e-9) return std::nullopt;
  n.normalize();
  if (n.z() < 0) n = -n;
  return Plane{n, -n.dot(a)};
}

// Least-squares plane of `points` (the eigenvector of the smallest covariance eigenvalue).
Plane fitPlane(const std::vector<Vector3>& points) {
  Vector3 mean = Vector3::Zero();
  for (const Vector3& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vector3& p : points) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Vector3 n = solver.eigenvectors().col(0);
  if (n.z() < 0) n = -n;
  return Plane{n, -n.dot(mean)};
}

double quantile(std::vector<double> values, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// The points of the largest 8-connected set of occupied cells, `along_m` x `across_m`.
std::vector<Vector3> largestPatch(const std::vector<Vector3>& points, const Vector2& along,
                                  const Vector2& across, double along_m, double across_m) {
  std::map<std::pair<long, long>, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector2 xy = points[i].head<2>();
    cells[{std::lround(std::floor(xy.dot(along) / along_m)),
           std::lround(std::floor(xy.dot(across) / across_m))}].push_back(i);
  }
  std::map<std::pair<long, long>, int> component;
  std::vector<std::size_t> sizes;
  for (const auto& [cell, members] : cells) {
    if (component.count(cell)) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    std::vector<std::pair<long, long>> stack{cell};
    component[cell] = id;
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      sizes[id] += cells.at({a, b}).size();
      for (long da = -1; da <= 1; ++da) {
        for (long db = -1; db <= 1; ++db) {
          const std::pair<long, long> next{a + da, b + db};
          if (cells.count(next) && !component.count(next)) {
            component[next] = id;
            stack.push_back(next);
          }
        }
      }
    }
  }
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<Vector3> kept;
  for (const auto& [cell, members] : cells) {
    if (component.at(cell) != best) continue;
    for (const std::size_t i : members) kept.push_back(points[i]);
  }
  return kept;
}

double slopeOf(const Plane& plane) { return std::acos(std::clamp(plane.normal.z(), -1.0, 1.0)); }

}  // namespace

Pose2 FusedRamp::entrance() const {
  return entrance_at_top ? makePose2(top.x(), top.y(), yaw_rad + M_PI)
                         : makePose2(foot.x(), foot.y(), yaw_rad);
}

RampFusionResult fuseRampDetection(const RampDetection& detection, const PinholeCamera& camera,
                                   const Pose3& T_map_optical,
                                   const std::vector<Eigen::Vector3f>& points_in_map,
                                   const KnownFloors& floors, const RampFusionConfig& config) {
  RampFusionResult result;
  std::vector<double> floor_heights_m = floors.levels;
  if (floors.under_robot) floor_heights_m.push_back(*floors.under_robot);
  const Pose3 T_optical_map = T_map_optical.inverse();
  std::vector<Vector3> in_box;
  for (const Eigen::Vector3f& point : points_in_map) {
    const Vector3 p_map = point.cast<double>();
    const Vector3 p = T_optical_map * p_map;
    if (!(p.z() > 0.1) || p.norm() > config.max_range_m) continue;
    const double u = camera.fx * p.x() / p.z() + camera.cx + 0.5;  // continuous pixel coords
    const double v = camera.fy * p.y() / p.z() + camera.cy + 0.5;
    if (u >= detection.x_min && u < detection.x_max && v >= detection.y_min && v < detection.y_max) {
      in_box.push_back(p_map);
    }
  }
  result.ramp.box_points = static_cast<int>(in_box.size());
  if (static_cast<int>(in_box.size()) < config.min_inliers) {
    result.rejection = std::to_string(in_box.size()) + " LiDAR points in the box, fewer than " +
                       std::to_string(config.min_inliers);
    return result;
  }
  // RANSAC over planes of a walkable slope only: the floor and the walls in the box have more
  // points than the ramp often, and must not win.
  std::mt19937_64 rng(config.seed);
  std::uniform_int_distribution<std::size_t> pick(0, in_box.size() - 1);
  const double min_slope = config.min_slope_deg * kDeg, max_slope = config.max_slope_deg * kDeg;
  std::optional<Plane> best;
  int best_count = 0;
  for (int i = 0; i < config.ransac_iterations; ++i) {
    const auto plane = planeThrough(in_box[pick(rng)], in_box[pick(rng)], in_box[pick(rng)]);
    if (!plane) continue;
    const double slope = slopeOf(*plane);
    if (slope < min_slope || slope > max_slope) continue;
    int count = 0;
    for (const Vector3& p : in_box) count += plane->distance(p) < config.inlier_distance_m ? 1 : 0;
    if (count > best_count) {
      best = plane;
      best_count = count;
    }
  }
  if (!best || best_count < config.min_inliers) {
    result.rejection = "no inclined plane of " + std::to_string(config.min_inliers) +
                       " or more points among the " + std::to_string(in_box.size()) +
                       " in the box (best " + std::to_string(best_count) + ")";
    return result;
  }
  // Two rounds of least squares on the inliers, then the final inliers. The floors along the
  // foot and top edges fit the plane too, in strips some inlier_distance / tan(slope) wide: the
  // width is taken away from them, and putting the ends on the floors' heights undoes their reach.
  Plane plane = *best;
  std::vector<Vector3> inliers;
  for (int round = 0; round < 3; ++round) {
    inliers.clear();
    for (const Vector3& p : in_box) {
      if (plane.distance(p) < config.inlier_distance_m) inliers.push_back(p);
    }
    if (static_cast<int>(inliers.size()) < config.min_inliers) break;
    if (round < 2) plane = fitPlane(inliers);
  }
  const double slope = slopeOf(plane);
  if (static_cast<int>(inliers.size()) < config.min_inliers || slope < min_slope ||
      slope > max_slope) {
    result.rejection = "no inclined plane: the best refined to a slope of " +
                       std::to_string(slope / kDeg) + " deg with " +
                       std::to_string(inliers.size()) + " points";
    return result;
  }
  // Uphill runs against the normal's horizontal part; across is left of uphill.
  const Vector2 up = -plane.normal.head<2>().normalized();
  const Vector2 across(-up.y(), up.x());
  // Only the largest connected patch of the plane is the ramp: where the plane cuts another
  // surface (a box's top, a floor beside it) it gathers points apart from the ramp's.
  inliers = largestPatch(inliers, up, across, config.patch_along_m, config.patch_across_m);
  if (static_cast<int>(inliers.size()) < config.min_inliers) {
    result.rejection = "no inclined plane: its largest connected patch has " +
                       std::to_string(inliers.size()) + " points";
    return result;
  }
  std::vector<double> along_values;
  for (const Vector3& p : inliers) along_values.push_back(p.head<2>().dot(up));
  double s_foot = quantile(along_values, 0.02);
  const double s_top = quantile(along_values, 0.98);
  // The width from the middle half of the rise, away from the ends' strips.
  const double s_lo = s_foot + 0.25 * (s_top - s_foot), s_hi = s_foot + 0.75 * (s_top - s_foot);
  std::vector<double> across_values;
  for (const Vector3& p : inliers) {
    const double s = p.head<2>().dot(up);
    if (s >= s_lo && s <= s_hi) across_values.push_back(p.head<2>().dot(across));
  }
  if (across_values.size() < 20) {  // the LiDAR's rings left the middle bare: all points then
    across_values.clear();
    for (const Vector3& p : inliers) across_values.push_back(p.head<2>().dot(across));
  }
  const double t_min = quantile(across_values, 0.01), t_max = quantile(across_values, 0.99);
  const double t_mid = 0.5 * (t_min + t_max);
  const auto at = [&](double s) {
    const Vector2 xy = s * up + t_mid * across;
    return Vector3(xy.x(), xy.y(), plane.heightAt(xy.x(), xy.y()));
  };
  // The plane's height grows by tan(slope) per metre uphill. The foot is where it meets the
  // highest known floor from floor_snap_m below its lowest points to just above them, the top
  // where it meets the lowest known floor from just below its highest points to floor_snap_m
  // above. A floor farther off may be another level's at that height, not the ramp's end.
  //
  // A level's height is known, not where the level lies: a ramp seen from its top may pass the
  // height of a platform elsewhere. So an end goes onto a floor other than the robot's own that
  // the LiDAR could see (kGrazingM or more below the camera) only when the scan shows that
  // floor beyond the end: kMinFloorPoints points from kGapM to kSeenFloorM past it, across the
  // ramp's width, within inlier_distance_m of the floor's height and nearer it than the plane.
  constexpr double kJustM = 0.05, kGrazingM = 0.3;
  const double camera_height = T_map_optical.translation().z();
  const auto floorSeenBeyond = [&](double s_end, double height, double outward) {
    constexpr double kGapM = 0.3, kSeenFloorM = 2.0;
    constexpr int kMinFloorPoints = 3;
    const double half_width = 0.5 * (t_max - t_min);
    int count = 0;
    for (const Eigen::Vector3f& point : points_in_map) {
      const Vector3 p = point.cast<double>();
      const double beyond = outward * (p.head<2>().dot(up) - s_end);
      if (beyond < kGapM || beyond > kSeenFloorM) continue;
      if (std::abs(p.head<2>().dot(across) - t_mid) > half_width) continue;
      const double to_floor = std::abs(p.z() - height);
      if (to_floor < config.inlier_distance_m &&
          to_floor < std::abs(p.z() - plane.heightAt(p.x(), p.y()))) {
        ++count;
      }
      if (count >= kMinFloorPoints) return true;
    }
    return false;
  };
  const auto usable = [&](double h, double s_end, double end_height, double outward) {
    if (floors.under_robot && std::abs(h - *floors.under_robot) < 1e-6) return true;
    // Not below the camera by a clear margin: seen edge-on at best, its height must do.
    if (h >= camera_height - kGrazingM) return true;
    return floorSeenBeyond(s_end + (h - end_height) / std::tan(slope), h, outward);
  };
  std::optional<double> foot_floor, top_floor;
  const double foot_height = at(s_foot).z(), top_height = at(s_top).z();
  for (const double h : floor_heights_m) {
    if (h <= foot_height + kJustM && h >= foot_height - config.floor_snap_m &&
        (!foot_floor || h > *foot_floor) && usable(h, s_foot, foot_height, -1.0)) {
      foot_floor = h;
    }
    if (h >= top_height - kJustM && h <= top_height + config.floor_snap_m &&
        h > foot_height + 0.1 && (!top_floor || h < *top_floor) &&
        usable(h, s_top, top_height, 1.0)) {
      top_floor = h;
    }
  }
  double s_top_edge = s_top;
  if (foot_floor) {
    s_foot += (*foot_floor - foot_height) / std::tan(slope);
    result.ramp.foot_on_floor = true;
  }
  if (top_floor) {
    s_top_edge = s_top + (*top_floor - top_height) / std::tan(slope);
    result.ramp.top_on_floor = true;
    result.ramp.entrance_at_top =
        floors.under_robot && std::abs(*top_floor - *floors.under_robot) < config.inlier_distance_m;
  }
  if (s_top - s_foot < config.min_length_m || t_max - t_min < config.min_width_m) {
    result.rejection = "the plane patch is " + std::to_string(s_top - s_foot) + " m long and " +
                       std::to_string(t_max - t_min) + " m wide, less than a ramp";
    return result;
  }
  result.accepted = true;
  result.ramp.normal = plane.normal;
  result.ramp.slope_rad = slope;
  result.ramp.foot = at(s_foot);
  result.ramp.top = at(s_top_edge);
  result.ramp.width_m = t_max - t_min;
  result.ramp.yaw_rad = std::atan2(up.y(), up.x());
  result.ramp.inliers = static_cast<int>(inliers.size());
  return result;
}

namespace {

// Per-coordinate medians of the ends that lay on a known floor (of all, when none did).
Vector3 medianEnd(const std::vector<FusedRamp>& sightings, bool top) {
  std::vector<const FusedRamp*> on_floor;
  for (const FusedRamp& s : sightings) {
    if (top ? s.top_on_floor : s.foot_on_floor) on_floor.push_back(&s);
  }
  if (on_floor.empty()) {
    for (const FusedRamp& s : sightings) on_floor.push_back(&s);
  }
  Vector3 end;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values;
    for (const FusedRamp* s : on_floor) values.push_back(top ? s->top[axis] : s->foot[axis]);
    end[axis] = quantile(values, 0.5);
  }
  return end;
}

FusedRamp estimateOf(const std::vector<FusedRamp>& sightings) {
  FusedRamp estimate = sightings.back();
  // The ends from the sightings as wide as most (within 25 % of the median width): a box over
  // part of the ramp gives a narrow patch whose centre line lies off the ramp's, and one that
  // took in a floor beside it a wide one.
  std::vector<double> all_widths;
  for (const FusedRamp& s : sightings) all_widths.push_back(s.width_m);
  const double typical_width = quantile(all_widths, 0.5);
  std::vector<FusedRamp> typical;
  for (const FusedRamp& s : sightings) {
    if (std::abs(s.width_m - typical_width) <= 0.25 * typical_width) typical.push_back(s);
  }
  estimate.foot = medianEnd(typical, false);
  estimate.top = medianEnd(typical, true);
  std::vector<double> slopes, widths;
  Vector2 heading = Vector2::Zero();
  for (const FusedRamp& s : sightings) {
    slopes.push_back(s.slope_rad);
    widths.push_back(s.width_m);
    heading += Vector2(std::cos(s.yaw_rad), std::sin(s.yaw_rad));
    estimate.foot_on_floor = estimate.foot_on_floor || s.foot_on_floor;
    estimate.top_on_floor = estimate.top_on_floor || s.top_on_floor;
  }
  estimate.slope_rad = quantile(slopes, 0.5);
  estimate.width_m = quantile(widths, 0.5);
  estimate.yaw_rad = std::atan2(heading.y(), heading.x());
  return estimate;
}

double distanceToSegment(const Vector2& p, const Vector2& a, const Vector2& b) {
  const double length2 = (b - a).squaredNorm();
  const double t = length2 > 1e-12 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + t * (b - a))).norm();
}

}  // namespace

constexpr double kMaxCollinearGapM = 3.0;

double RampTracker::matchDistance(const FusedRamp& sighting, const FusedRamp& estimate) const {
  constexpr double kNoMatch = std::numeric_limits<double>::infinity();
  const double turn = std::remainder(sighting.yaw_rad - estimate.yaw_rad, 2.0 * M_PI);
  if (std::abs(turn) > 30.0 * M_PI / 180.0) return kNoMatch;
  const Vector2 a = estimate.foot.head<2>(), b = estimate.top.head<2>();
  double d = std::min(distanceToSegment(sighting.foot.head<2>(), a, b),
                      distanceToSegment(sighting.top.head<2>(), a, b));
  // Seen from its two ends, a ramp gives two stretches of one line that need not overlap.
  const Vector2 dir(std::cos(estimate.yaw_rad), std::sin(estimate.yaw_rad));
  const Vector2 normal(-dir.y(), dir.x());
  const double lateral = std::max(std::abs((sighting.foot.head<2>() - a).dot(normal)),
                                  std::abs((sighting.top.head<2>() - a).dot(normal)));
  const double gap = std::max({0.0, (sighting.foot.head<2>() - b).dot(dir),
                               (a - sighting.top.head<2>()).dot(dir)});
  if (lateral < 0.5 * match_m_ && gap < kMaxCollinearGapM) d = std::min(d, lateral);
  return d < match_m_ ? d : kNoMatch;
}

RampTracker::RampTracker(double match_m, int confirmations)
    : match_m_(match_m), confirmations_(std::max(1, confirmations)) {}

RampTracker::Update RampTracker::add(const FusedRamp& sighting) {
  Ramp* match = nullptr;
  double best = std::numeric_limits<double>::infinity();
  for (Ramp& ramp : ramps_) {
    if (ramp.merged_into >= 0) continue;
    const double d = matchDistance(sighting, ramp.estimate);
    if (d < best) {
      best = d;
      match = &ramp;
    }
  }
  if (!match) {
    ramps_.push_back(Ramp{static_cast<int>(ramps_.size()), sighting, {}, 0, false, -1});
    match = &ramps_.back();
  }
  match->sightings.push_back(sighting);
  match->estimate = estimateOf(match->sightings);
  match->entrances_on_floor += sighting.entranceOnFloor() ? 1 : 0;
  match = &mergeInto(*match);
  Update update{match->id, false, Pose2::Identity()};
  if (!match->confirmed && match->entrances_on_floor >= confirmations_) {
    match->confirmed = true;
    update.confirmed_now = true;
    FusedRamp entrance = match->estimate;
    entrance.entrance_at_top = sighting.entrance_at_top;
    update.entrance = entrance.entrance();
  }
  return update;
}

std::size_t RampTracker::distinctRamps() const {
  return static_cast<std::size_t>(std::count_if(
      ramps_.begin(), ramps_.end(), [](const Ramp& ramp) { return ramp.merged_into < 0; }));
}

RampTracker::Ramp& RampTracker::mergeInto(Ramp& grown) {
  // A sighting that moved a ramp's estimate may have made it match another ramp: one ramp
  // first seen from two places whose views did not overlap. The younger joins the older.
  int id = grown.id;
  for (bool merged = true; merged;) {
    merged = false;
    for (Ramp& other : ramps_) {
      Ramp& ramp = ramps_[static_cast<std::size_t>(id)];
      if (other.id == id || other.merged_into >= 0) continue;
      if (!std::isfinite(matchDistance(other.estimate, ramp.estimate)) &&
          !std::isfinite(matchDistance(ramp.estimate, other.estimate))) {
        continue;
      }
      Ramp& older = other.id < id ? other : ramp;
      Ramp& younger = other.id < id ? ramp : other;
      older.sightings.insert(older.sightings.end(), younger.sightings.begin(),
                             younger.sightings.end());
      older.estimate = estimateOf(older.sightings);
      older.entrances_on_floor += younger.entrances_on_floor;
      // A goal sent for either was sent for the ramp.
      older.confirmed = older.confirmed || younger.confirmed;
      younger.merged_into = older.id;
      id = older.id;
      merged = true;
      break;
    }
  }
  return ramps_[static_cast<std::size_t>(id)];
}

}  // namespace mlm::leader
