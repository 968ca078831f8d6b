// The vehicles and the default optimizer config the trajectory-optimizer tests share.
#pragma once

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"

namespace ecoflight::trajopt::cases {

/// The paper's drone with the total mass `total_kg`: the body mass m1 = total - m2 - m3, the drag
/// areas unchanged (as `ecoflight-plan --mass`).
inline Vehicle vehicle_with_mass(double total_kg) {
  Params p;
  p.drone.body.mass_kg = total_kg - p.drone.battery.mass_kg - p.drone.payload.mass_kg;
  return Vehicle::from(p);
}
inline const Vehicle kPaper = Vehicle::from(Params{});

inline OptimizerConfig config() { return default_config().optimizer; }

}  // namespace ecoflight::trajopt::cases
