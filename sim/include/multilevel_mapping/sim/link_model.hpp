// The radio link between a robot and the base station (a world's `link` key): how much signal
// is left after distance, walls and floor slabs, whether a packet gets through, and when.
// ROS-free and deterministic: every draw comes from the generator the caller passes.
#pragma once

#include "multilevel_mapping/sim/ray_caster.hpp"
#include "multilevel_mapping/sim/world.hpp"

#include <optional>
#include <random>
#include <string>

namespace mlm::sim {

/// The link of one robot at one moment.
struct LinkQuality {
  double distance_m = 0.0;    ///< antenna to antenna [m]
  int walls = 0;              ///< walls, boxes and pillars on the straight line
  int floors = 0;             ///< floor slabs on the straight line
  double received_dbm = 0.0;  ///< tx power minus path loss [dBm]
  double margin_db = 0.0;     ///< received_dbm - sensitivity_dbm [dB]
  bool outage = false;        ///< inside one of the world's outages for this robot
  double delivery_probability = 0.0;  ///< of one packet, in [0, 1]

  bool up() const { return delivery_probability > 0.0; }
};

class LinkModel {
 public:
  /// `caster` must outlive the model (the simulator's).
  LinkModel(LinkSpec spec, const RayCaster& caster);

  /// The link of `robot` whose base_link is at `base_in_world` at sim time `t_s`.
  LinkQuality quality(const std::string& robot, const Vector3& base_in_world, double t_s) const;
  /// One packet sent over `link`: its delay [s], or nullopt when it is lost.
  std::optional<double> transmit(const LinkQuality& link, std::mt19937_64& rng) const;

  const LinkSpec& spec() const { return spec_; }

 private:
  LinkSpec spec_;
  const RayCaster& caster_;
};

}  // namespace mlm::sim
