// ecoflight-cruise-regulator: energy state in, airspeed command out (eq. 9, CruiseRegulatorCore).
#include <ecoflightPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "cruise_regulator_core.hpp"
#include "ecoflight/dds/plant_watch.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;

int run(edds::ServiceContext& ctx) {
  const auto& rc = ctx.config.cosim.cruise_regulator;
  CruiseRegulatorCore core(rc, ctx.config.cosim.sim.step_ns);
  const std::uint32_t vid = ctx.participant.settings().vehicle_id;
  auto writer = ctx.participant.writer<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command);
  std::mutex mutex;
  bool announced = false;
  edds::PlantWatch plant(ctx.participant, ctx.config.cosim.sim, ctx.config.cosim.dds.heartbeat_period_s);
  edds::ReaderScope reader_scope(ctx.participant);  // readers die before the state they capture
  ctx.participant.reader<ecoflight::EnergyStatePubSubType>(edds::topic::kEnergyState, edds::QosClass::Telemetry,
                                                           [&](const ecoflight::EnergyState& e) {
    RegulatorInput in{e.step(), e.sim_time_ns(), e.airspeed_mps(), e.epm_gradient_Jpm_per_mps(),
                      e.mode() == ecoflight::FLIGHT_MODE_CRUISE};
    std::lock_guard lock(mutex);
    auto r = core.update(in);
    if (!r) return;
    const auto& o = r->out;
    ecoflight::AirspeedCommand m;
    m.vehicle_id(vid);
    m.sim_time_ns(o.sim_time_ns);
    m.step(o.step);
    m.airspeed_mps(o.airspeed_cmd_mps);
    m.regulator_active(o.active);
    m.p_term_mps(o.p_term_mps);
    m.i_term_mps(o.i_term_mps);
    m.d_term_mps(o.d_term_mps);
    if (!writer.write(m)) spdlog::warn("DDS refused airspeed command of step {}", o.step);
    if (r->fresh) {
      ctx.heartbeat.progress(o.step, o.sim_time_ns);
      if (o.active != announced) {
        spdlog::info("regulator {} at t = {:.3f} s (airspeed {:.3f} m/s)", o.active ? "active" : "inactive",
                     static_cast<double>(o.sim_time_ns) * 1e-9, in.airspeed_mps);
        announced = o.active;
      }
    }
  });
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "");
  spdlog::info("kp {} ki {} kd {}, trigger {} s, limits [{}, {}] m/s, rate {} m/s^2, every {} steps", rc.kp, rc.ki, rc.kd,
               rc.trigger_time_s, rc.min_airspeed_mps, rc.max_airspeed_mps, rc.rate_limit_mps2, core.period_steps());
  edds::wait_until([&] { return plant.ended(); });
  std::lock_guard lock(mutex);
  if (plant.ended())
    spdlog::info("plant {} at step {}; last command {:.4f} m/s at step {}", plant.state_name(), plant.final_step(),
                 core.last().airspeed_cmd_mps, core.last().step);
  if (plant.exit_code() != exit_code::kOk) {  // said in the log and in the final heartbeat (a restarted plant reads it)
    spdlog::error("{}; stopping", plant.message());
    ctx.heartbeat.set(edds::Heartbeat::State::Error, plant.message(), plant.exit_code());
  }
  return plant.exit_code();
}
}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service("cruise_regulator", "ecoflight cruise regulator: PID on the EPM gradient (paper eq. 9)", argc,
                                     argv, nullptr, run);
}
