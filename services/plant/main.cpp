// ecoflight-plant: the simulated quadrotor as a DDS participant (docs/cosimulation.md).
// Thin: DDS wiring and the lockstep/realtime loop; the vehicle itself is PlantCore.
#include <ecoflightPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/sim_clock.hpp"
#include "plant_core.hpp"

namespace {

using namespace ecoflight;
namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;

struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  LockstepGate gate;
  std::optional<std::pair<double, std::int64_t>> airspeed;  // latest command: airspeed, sim time
  std::deque<ModeRequest> modes;
  std::optional<std::array<double, 4>> motor;
  std::optional<TrajectoryReference> trajectory;
};

ecoflight::PlantState to_msg(const PlantSample& s, std::uint32_t vehicle) {
  ecoflight::PlantState m;
  m.vehicle_id(vehicle);
  m.sim_time_ns(s.sim_time_ns);
  m.step(s.step);
  m.x(s.x);
  m.last_input_radps2(s.last_input_radps2);
  m.wind_mps(s.wind_mps);
  m.airspeed_mps(s.airspeed_mps);
  m.ground_speed_mps(s.ground_speed_mps);
  m.energy_cvode_eq28_J(s.energy_cvode_eq28_J);
  m.mode(static_cast<ecoflight::FlightMode>(static_cast<int>(s.mode)));
  m.phase(static_cast<ecoflight::FlightPhase>(static_cast<int>(s.phase)));
  m.airspeed_setpoint_mps(s.airspeed_setpoint_mps);
  m.motor_speed_saturated(s.motor_speed_saturated);
  return m;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

int run(edds::ServiceContext& ctx) {
  const Config& cfg = ctx.config;
  const SimConfig& sim = cfg.cosim.sim;
  const Vehicle vehicle = Vehicle::from(cfg.params);
  PlantCore core(vehicle, cfg.cosim);
  const bool lockstep = sim.time_mode == "lockstep";
  const std::uint32_t vid = ctx.participant.settings().vehicle_id;

  Inbox in;
  if (lockstep) {
    for (const std::string& name : split_list(sim.lockstep_wait_for)) {
      if (name == "energy_monitor") in.gate.add(name, 1);
      else if (name == "cruise_regulator")
        in.gate.add(name, core.clock().steps_per(1.0 / cfg.cosim.cruise_regulator.rate_hz, "cruise_regulator.rate_hz"));
      else
        throw ConfigError("sim.lockstep_wait_for", "unknown participant '" + name + "' (known: energy_monitor, cruise_regulator)");
    }
  }

  auto state_writer = ctx.participant.writer<ecoflight::PlantStatePubSubType>(edds::topic::kPlantState, edds::QosClass::Telemetry);
  auto& P = ctx.participant;
  edds::ReaderScope reader_scope(ctx.participant);  // readers die before the state they capture
  P.reader<ecoflight::EnergyStatePubSubType>(edds::topic::kEnergyState, edds::QosClass::Telemetry, [&](const ecoflight::EnergyState& e) {
    {
      std::lock_guard lock(in.mutex);
      in.gate.report("energy_monitor", e.step());
    }
    in.cv.notify_all();
  });
  P.reader<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command, [&](const ecoflight::AirspeedCommand& c) {
    {
      std::lock_guard lock(in.mutex);
      in.airspeed = std::make_pair(c.airspeed_mps(), c.sim_time_ns());
      in.gate.report("cruise_regulator", c.step());
    }
    in.cv.notify_all();
  });
  P.reader<ecoflight::ModeCommandPubSubType>(edds::topic::kModeCommand, edds::QosClass::Command, [&](const ecoflight::ModeCommand& c) {
    const int mode = static_cast<int>(c.mode()), phase = static_cast<int>(c.phase());
    if (mode < 0 || mode > 3 || phase < 0 || phase > 3) {
      spdlog::warn("ignoring mode command with mode {} / phase {} (step {}): out of range", mode, phase, c.step());
      return;
    }
    std::lock_guard lock(in.mutex);
    in.modes.push_back(ModeRequest{static_cast<PlantMode>(mode), static_cast<PlantPhase>(phase), c.altitude_m(),
                                   c.heading_rad(), c.airspeed_mps()});
  });
  P.reader<ecoflight::MotorCommandPubSubType>(edds::topic::kMotorCommand, edds::QosClass::Command, [&](const ecoflight::MotorCommand& c) {
    std::lock_guard lock(in.mutex);
    in.motor = c.motor_accel_radps2();
  });
  P.reader<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched, [&](const ecoflight::TrajectoryReply& r) {
    if (r.status() != ecoflight::TRAJECTORY_OK) {
      spdlog::info("trajectory reply {} has status {} ('{}'); not tracked", r.request_id(), static_cast<int>(r.status()), r.reason());
      return;
    }
    TrajectoryReference ref;
    ref.times_s = r.node_times_s();
    ref.states.assign(r.states().begin(), r.states().end());
    ref.controls.assign(r.controls().begin(), r.controls().end());
    std::lock_guard lock(in.mutex);
    in.trajectory = std::move(ref);
  });

  const std::uint64_t final_step =
      sim.duration_s > 0 ? static_cast<std::uint64_t>(s_to_ns(sim.duration_s) / core.clock().step_ns()) : 0;
  auto publish = [&] {
    auto msg = to_msg(core.sample(), vid);
    if (!state_writer.write(msg)) spdlog::warn("DDS refused plant state of step {}", msg.step());
  };
  spdlog::info("{} mode, step {} ns, {} steps{}, initial mode {} at {} m/s, waiting for [{}]", sim.time_mode, sim.step_ns,
               final_step, final_step ? "" : " (until signalled)", to_string(core.mode()), cfg.cosim.plant.initial_airspeed_mps,
               lockstep ? sim.lockstep_wait_for : std::string());
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "");

  std::uint64_t resends = 0;
  bool waiting = false;  // the heartbeat says SERVICE_WAITING
  std::vector<double> step_us;
  step_us.reserve(final_step ? final_step : 100000);
  const auto wall_start = Clock::now();
  auto step_start = wall_start;
  publish();
  for (;;) {
    const std::uint64_t k = core.clock().step();
    if (lockstep) {
      const double timeout_s = k == 0 ? sim.startup_timeout_s : sim.lockstep_timeout_s;
      const auto wait_start = Clock::now();
      const auto resend_every = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sim.lockstep_resend_s));
      auto next_resend = wait_start + resend_every;
      // Step 0 may also wait for passive subscribers (the recorder), so they see the whole run.
      const auto readers_ok = [&] {
        if (k != 0 || sim.startup_min_plant_readers <= 0) return true;
        eprosima::fastdds::dds::PublicationMatchedStatus st;
        state_writer.raw()->get_publication_matched_status(st);
        return st.current_count >= sim.startup_min_plant_readers;
      };
      const auto ready = [&] { return in.gate.ready(k) && readers_ok(); };
      std::unique_lock lock(in.mutex);
      while (!ready()) {
        if (edds::shutdown_requested()) break;
        // Wakes on every answer (notify) or at the re-send deadline, whichever comes first.
        in.cv.wait_until(lock, std::min(next_resend, wait_start + std::chrono::duration_cast<Clock::duration>(
                                                                     std::chrono::duration<double>(timeout_s))));
        if (ready()) break;
        const double waited = std::chrono::duration<double>(Clock::now() - wait_start).count();
        if (waited > timeout_s) {
          std::string who;
          for (const auto* p : in.gate.missing(k))
            who += (who.empty() ? "" : ", ") + p->name + " (last step " + (p->seen ? std::to_string(p->last_step) : "none") + ")";
          if (!readers_ok())
            who += fmt::format("{}plant-state readers (want {}, sim.startup_min_plant_readers)", who.empty() ? "" : ", ",
                               sim.startup_min_plant_readers);
          const std::string msg = fmt::format("lockstep timeout: no step-{} input from {} within {} s (sim.lockstep_wait_for = '{}')",
                                              k, who, timeout_s, sim.lockstep_wait_for);
          spdlog::error("{}", msg);
          lock.unlock();
          ctx.heartbeat.set(edds::Heartbeat::State::Error, msg, exit_code::kLockstepTimeout);
          return exit_code::kLockstepTimeout;
        }
        if (Clock::now() < next_resend) continue;  // an answer arrived, but not all: keep waiting
        next_resend += resend_every;
        std::string who;
        for (const auto* p : in.gate.missing(k)) who += (who.empty() ? "" : ", ") + p->name;
        if (!readers_ok()) who += std::string(who.empty() ? "" : ", ") + "plant-state readers";
        lock.unlock();
        if (!waiting) {
          ctx.heartbeat.set(edds::Heartbeat::State::Waiting, fmt::format("step {}: waiting for {}", k, who));
          waiting = true;
        }
        ++resends;
        publish();  // best effort: repeat the state the others may have missed
        lock.lock();
      }
      lock.unlock();
      if (waiting) ctx.heartbeat.set(edds::Heartbeat::State::Running, ""), waiting = false;
    }
    if (edds::shutdown_requested()) break;
    const auto now = Clock::now();
    if (k > 0 && step_us.size() < 10'000'000)  // bounded for endless real-time runs
      step_us.push_back(std::chrono::duration<double, std::micro>(now - step_start).count());
    step_start = now;
    if (final_step && k >= final_step) break;
    {
      std::lock_guard lock(in.mutex);
      if (in.airspeed) core.on_airspeed_command(in.airspeed->first, in.airspeed->second), in.airspeed.reset();
      while (!in.modes.empty()) core.on_mode_command(in.modes.front()), in.modes.pop_front();
      if (in.motor) core.on_motor_command(*in.motor, core.clock().time_ns()), in.motor.reset();
      if (in.trajectory) {
        try {
          core.on_trajectory(std::move(*in.trajectory));
        } catch (const std::invalid_argument& e) {
          spdlog::warn("ignoring trajectory reference: {}", e.what());
        }
        in.trajectory.reset();
      }
    }
    try {
      core.step();
    } catch (const std::runtime_error& e) {
      const std::string msg = std::string("integration failed: ") + e.what();
      spdlog::error("{}", msg);
      ctx.heartbeat.set(edds::Heartbeat::State::Error, msg, exit_code::kSimulation);
      return exit_code::kSimulation;
    }
    ctx.heartbeat.progress(core.clock().step(), core.clock().time_ns());
    publish();
    if (!lockstep) {
      const auto target = wall_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                           core.clock().time_s() / sim.speed_factor));
      std::this_thread::sleep_until(target);
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  const auto s = core.sample();
  spdlog::info("finished at step {} (t = {:.3f} s): airspeed {:.4f} m/s, plant eq28 energy {:.3f} J", s.step, ns_to_s(s.sim_time_ns),
               s.airspeed_mps, s.energy_cvode_eq28_J);
  spdlog::info("throughput: {} steps in {:.3f} s wall = {:.0f} steps/s; step latency p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us; "
               "{} lockstep re-sends",
               step_us.size(), wall_s, wall_s > 0 ? static_cast<double>(step_us.size()) / wall_s : 0.0, percentile(step_us, 0.5),
               percentile(step_us, 0.99), step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end()), resends);
  ctx.heartbeat.progress(s.step, s.sim_time_ns);
  return exit_code::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service("plant", "ecoflight plant: 16-state quadrotor (CVODE), wind, onboard flight controller",
                                     argc, argv, nullptr, run);
}
