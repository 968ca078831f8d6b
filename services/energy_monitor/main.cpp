// ecoflight-energy-monitor: plant state in, energy state out (EnergyMonitorCore does the work).
#include <ecoflightPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "ecoflight/dds/plant_watch.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"
#include "energy_monitor_core.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;

ecoflight::EnergyState to_msg(const EnergyOutput& o, std::uint32_t vid) {
  ecoflight::EnergyState m;
  m.vehicle_id(vid);
  m.sim_time_ns(o.sim_time_ns);
  m.step(o.step);
  m.mode(static_cast<ecoflight::FlightMode>(o.mode));
  m.phase(static_cast<ecoflight::FlightPhase>(o.phase));
  m.airspeed_mps(o.airspeed_mps);
  m.motor_power_eq28_W(o.motor_power_eq28_W);
  m.total_power_eq28_W(o.total_power_eq28_W);
  m.energy_eq28_J(o.energy_eq28_J);
  m.energy_phase_eq28_J(o.energy_phase_eq28_J);
  m.battery_energy_left_J(o.battery_energy_left_J);
  m.state_of_charge(o.state_of_charge);
  m.usable_energy_left_fraction(o.usable_energy_left_fraction);
  m.energy_cruise_epm_J(o.energy_cruise_epm_J);
  m.downwash(static_cast<ecoflight::DownwashMethod>(static_cast<int>(o.downwash)));
  m.epm_model_Jpm(o.epm_model_Jpm);
  m.epm_model_perturbed_Jpm(o.epm_model_perturbed_Jpm);
  m.epm_dv_mps(o.epm_dv_mps);
  m.epm_gradient_Jpm_per_mps(o.epm_gradient_Jpm_per_mps);
  m.measured_epm_eq28_Jpm(o.measured_epm_eq28_Jpm);
  m.cruise_energy_per_ground_m_eq28_Jpm(o.cruise_energy_per_ground_m_eq28_Jpm);
  m.ground_distance_m(o.ground_distance_m);
  return m;
}

int run(edds::ServiceContext& ctx) {
  const Vehicle vehicle = Vehicle::from(ctx.config.params);
  EnergyMonitorCore core(vehicle, ctx.config.cosim.energy_monitor);
  const std::uint32_t vid = ctx.participant.settings().vehicle_id;
  auto writer = ctx.participant.writer<ecoflight::EnergyStatePubSubType>(edds::topic::kEnergyState, edds::QosClass::Telemetry);
  std::mutex mutex;
  edds::PlantWatch plant(ctx.participant, ctx.config.cosim.sim, ctx.config.cosim.dds.heartbeat_period_s);
  edds::ReaderScope reader_scope(ctx.participant);  // readers die before the state they capture
  ctx.participant.reader<ecoflight::PlantStatePubSubType>(edds::topic::kPlantState,
                                                          ctx.config.cosim.sim.plant_state_reliable ? edds::QosClass::Command : edds::QosClass::Telemetry,
                                                          [&](const ecoflight::PlantState& s) {
    MonitorInput in;
    in.step = s.step();
    in.sim_time_ns = s.sim_time_ns();
    in.x = s.x();
    in.last_input_radps2 = s.last_input_radps2();
    in.airspeed_mps = s.airspeed_mps();
    in.ground_speed_mps = s.ground_speed_mps();
    in.mode = static_cast<int>(s.mode());
    in.phase = static_cast<int>(s.phase());
    std::lock_guard lock(mutex);
    auto r = core.update(in);
    if (!r) return;  // older than what we already processed
    auto msg = to_msg(r->out, vid);
    if (!writer.write(msg)) spdlog::warn("DDS refused energy state of step {}", msg.step());
    if (r->fresh) ctx.heartbeat.progress(r->out.step, r->out.sim_time_ns);
  });
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "");
  spdlog::info("downwash {}, dV {} m/s; waiting for plant states", ctx.config.cosim.energy_monitor.downwash,
               ctx.config.cosim.energy_monitor.epm_dv_mps);
  edds::wait_until([&] { return plant.ended(); });
  std::lock_guard lock(mutex);
  const auto& o = core.last();
  if (plant.ended())
    spdlog::info("plant {} at step {}; last energy step {}: eq28 energy {:.6f} J, model EPM {:.4f} J/m at {:.4f} m/s",
                 plant.state_name(), plant.final_step(), o.step, o.energy_eq28_J, o.epm_model_Jpm, o.airspeed_mps);
  if (plant.exit_code() != exit_code::kOk) {  // said in the log and in the final heartbeat (a restarted plant reads it)
    spdlog::error("{}; stopping", plant.message());
    ctx.heartbeat.set(edds::Heartbeat::State::Error, plant.message(), plant.exit_code());
  }
  return plant.exit_code();
}
}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service("energy_monitor", "ecoflight energy monitor: eq. 28 power/energy, battery, model EPM (eq. 2) and gradient (eq. 8)",
                                     argc, argv, nullptr, run);
}
