// Issue 12, wind-aware cruise regulation, in one process without DDS: the plant, energy-monitor and
// regulator cores in the lockstep order (state k -> monitor -> regulator at its ticks -> step),
// the Fig. 7 cruise in a steady along-track wind. The closed loops the services fly over DDS.
#include <gtest/gtest.h>

#include <cmath>

#include "cruise_regulator_core.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/cruise.hpp"
#include "energy_monitor_core.hpp"
#include "plant_core.hpp"

namespace ecoflight {
namespace {

struct Flown {
  double airspeed_mps;          // at the end
  double wind_estimate_mps;     // the monitor's filtered along-track wind at the end
  double energy_per_ground_m;   // eq. (28) energy / ground distance over the last `window_s`
};

/// The vehicle flies +x; `tailwind_mps` < 0 is a headwind (wind towards -x).
Flown fly(double tailwind_mps, const std::string& objective, double v0_mps, double seconds, double window_s = 30.0) {
  Config c = default_config();
  c.cosim.plant.initial_airspeed_mps = v0_mps;
  c.cosim.plant.wind.steady_x_mps = tailwind_mps;
  c.cosim.cruise_regulator.objective = objective;
  const Vehicle v = Vehicle::from(c.params);
  PlantCore plant(v, c.cosim);
  EnergyMonitorCore monitor(v, c.cosim.energy_monitor);
  CruiseRegulatorCore regulator(c.cosim.cruise_regulator, c.cosim.sim.step_ns);
  const auto steps = static_cast<std::uint64_t>(std::llround(seconds / ns_to_s(c.cosim.sim.step_ns)));
  const auto window_start = steps - static_cast<std::uint64_t>(std::llround(window_s / ns_to_s(c.cosim.sim.step_ns)));
  double e0 = 0.0, d0 = 0.0;
  EnergyOutput last;
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const PlantSample s = plant.sample();
    const MonitorInput in{s.step, s.sim_time_ns, s.x, s.last_input_radps2, s.airspeed_mps, s.ground_speed_mps, static_cast<int>(s.mode),
                          static_cast<int>(s.phase)};
    const auto e = monitor.update(in);
    EXPECT_TRUE(e.has_value());
    last = e->out;
    if (k == window_start) e0 = last.energy_eq28_J, d0 = last.ground_distance_m;
    if (regulator.due(s.step)) {
      const RegulatorInput ri{s.step, s.sim_time_ns, last.airspeed_mps, last.epm_gradient_Jpm_per_mps,
                              s.mode == PlantMode::Cruise, last.epgm_gradient_Jpm_per_mps};
      if (auto r = regulator.update(ri)) plant.on_airspeed_command(r->out.airspeed_cmd_mps, r->out.sim_time_ns);
    }
    if (k < steps) plant.step();
  }
  return {last.airspeed_mps, last.wind_along_track_mps, (last.energy_eq28_J - e0) / (last.ground_distance_m - d0)};
}

// The estimator on the real plant: ground speed (GNSS) minus airspeed (pitot), filtered with a 2 s
// time constant, within 0.02 m/s of the steady wind once the airspeed has settled.
TEST(WindAware, TheAlongTrackWindEstimateConvergesOnASteadyWind) {
  for (double w : {-6.0, 3.0}) {
    const Flown f = fly(w, "epm", 12.0, 60.0);
    EXPECT_NEAR(f.wind_estimate_mps, w, 0.02) << "wind " << w;
  }
}

// The tolerance: within 0.2 m/s of the offline EPGM optimum in a steady headwind (3 m/s:
// optimum 13.18 m/s). The paper's regulator (objective epm) settles at the EPM optimum whatever the
// wind, and pays more per ground metre (eq. 28, measured on the plant).
TEST(WindAware, InASteadyHeadwindTheEpgmRegulatorSettlesAtTheOfflineOptimumAndSavesEnergy) {
  const Vehicle v = Vehicle::from(default_config().params);
  const double w = -3.0;
  const EpmOptimum epgm = epgm_minimum(v, Downwash::Root, w);
  const EpmOptimum epm = epm_minimum(v, Downwash::Root);
  ASSERT_GT(epgm.airspeed_mps, epm.airspeed_mps + 1.0);  // the headwind raises the optimum
  const Flown aware = fly(w, "epgm", 12.0, 180.0);
  const Flown paper = fly(w, "epm", 12.0, 180.0);
  EXPECT_NEAR(aware.airspeed_mps, epgm.airspeed_mps, 0.2);
  EXPECT_NEAR(paper.airspeed_mps, epm.airspeed_mps, 0.2);
  EXPECT_LT(aware.energy_per_ground_m, paper.energy_per_ground_m);
  // In calm air the two objectives are the same.
  const Flown calm_aware = fly(0.0, "epgm", 12.0, 120.0), calm_paper = fly(0.0, "epm", 12.0, 120.0);
  EXPECT_NEAR(calm_aware.airspeed_mps, calm_paper.airspeed_mps, 1e-3);
}

// Where the model's optimum lies beyond what the plant can fly: in a 6 m/s headwind the EPGM
// optimum is 14.98 m/s, but with the motors at omega_max the plant's level flight tops out near
// 14.47 m/s (its drag, not the EPM model's). The regulator then flies at that envelope, motors
// saturated, and still pays less per ground metre than the paper's 11.93 m/s.
TEST(WindAware, BeyondThePlantsEnvelopeTheEpgmRegulatorFliesAtItsTopSpeed) {
  const Vehicle v = Vehicle::from(default_config().params);
  const EpmOptimum epgm = epgm_minimum(v, Downwash::Root, -6.0);
  EXPECT_GT(epgm.airspeed_mps, 14.9);
  const Flown aware = fly(-6.0, "epgm", 12.0, 180.0);
  const Flown paper = fly(-6.0, "epm", 12.0, 180.0);
  EXPECT_LT(aware.airspeed_mps, epgm.airspeed_mps - 0.3);  // short of the model's optimum ...
  EXPECT_GT(aware.airspeed_mps, 14.2);                      // ... at the plant's top speed
  EXPECT_LT(aware.energy_per_ground_m, paper.energy_per_ground_m);
}

}  // namespace
}  // namespace ecoflight
