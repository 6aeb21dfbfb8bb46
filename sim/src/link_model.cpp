#include "multilevel_mapping/sim/link_model.hpp"

#include <algorithm>
#include <cmath>

namespace mlm::sim {

namespace {

// A solid is crossed where the line enters it: through a face whose outward normal points
// against the line. Faces lying (nearly) flat are slab tops and bottoms: floors.
constexpr double kFlatNormalZ = 0.7;
constexpr int kMaxCrossings = 512;
constexpr double kStep = 1e-6;  // [m] past a hit, so that the next cast does not find it again

}  // namespace

LinkModel::LinkModel(LinkSpec spec, const RayCaster& caster) : spec_(std::move(spec)), caster_(caster) {}

LinkQuality LinkModel::quality(const std::string& robot, const Vector3& base_in_world,
                               double t_s) const {
  LinkQuality link;
  const Vector3 antenna = base_in_world + Vector3(0.0, 0.0, spec_.antenna_height_m);
  const Vector3 to_station = spec_.base_station_m - antenna;
  link.distance_m = to_station.norm();
  if (link.distance_m > 1e-9) {
    const Vector3 direction = to_station / link.distance_m;
    Vector3 origin = antenna;
    double left = link.distance_m;
    for (int i = 0; i < kMaxCrossings && left > kStep; ++i) {
      const std::optional<RayHit> hit = caster_.cast(origin, direction, left);
      if (!hit) break;
      if (direction.dot(hit->normal) < 0.0) {
        if (std::abs(hit->normal.z()) > kFlatNormalZ) {
          ++link.floors;
        } else {
          ++link.walls;
        }
      }
      origin = hit->point + kStep * direction;
      left -= hit->range_m + kStep;
    }
  }
  const double loss_db = spec_.path_loss_1m_db +
                         10.0 * spec_.path_loss_exponent * std::log10(std::max(link.distance_m, 1.0)) +
                         spec_.wall_loss_db * link.walls + spec_.floor_loss_db * link.floors;
  link.received_dbm = spec_.tx_power_dbm - loss_db;
  link.margin_db = link.received_dbm - spec_.sensitivity_dbm;
  link.outage = std::any_of(spec_.outages.begin(), spec_.outages.end(), [&](const LinkOutage& o) {
    return o.robot == robot && t_s >= o.from_s && t_s < o.to_s;
  });
  if (link.outage || link.margin_db <= 0.0) {
    link.delivery_probability = 0.0;
  } else {
    const double fade = spec_.fade_margin_db > 0.0 ? std::min(1.0, link.margin_db / spec_.fade_margin_db) : 1.0;
    link.delivery_probability = (1.0 - spec_.drop_probability) * fade;
  }
  return link;
}

std::optional<double> LinkModel::transmit(const LinkQuality& link, std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double draw = uniform(rng);
  const double jitter = uniform(rng);  // drawn either way, so one packet's fate never shifts the next's draws
  if (draw >= link.delivery_probability) return std::nullopt;
  return spec_.latency_s + spec_.latency_jitter_s * jitter;
}

}  // namespace mlm::sim
