// ecoflight-plant: the simulated quadrotor as a DDS participant (docs/cosimulation.md).
// Thin: DDS wiring only. The vehicle is PlantCore; the lockstep / real-time loop is
// ecoflight::lockstep::StepLoop (common/), which unit tests drive without DDS.
#include <ecoflightPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include "ecoflight/dds/plant_watch.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/lockstep.hpp"
#include "ecoflight/sim_clock.hpp"
#include "plant_core.hpp"

namespace {

using namespace ecoflight;
namespace edds = ::ecoflight::dds;

/// What the DDS listeners deliver, moved into the core by the loop (under its lock).
struct Inbox {
  std::optional<std::pair<double, std::int64_t>> airspeed;  // latest command: airspeed, sim time
  struct Mode {
    std::uint64_t step, command_id;
    ModeRequest request;
  };
  std::deque<Mode> modes;
  std::optional<std::array<double, 4>> motor;
  std::deque<TrajectoryReference> trajectories;
};

/// The fields PlantState and PlantSampleRecord (the monitor's resume) share.
template <class Msg>
void set_common(const PlantSample& s, Msg& m) {
  m.sim_time_ns(s.sim_time_ns);
  m.step(s.step);
  m.x(s.x);
  m.last_input_radps2(s.last_input_radps2);
  m.airspeed_mps(s.airspeed_mps);
  m.ground_speed_mps(s.ground_speed_mps);
  m.energy_cvode_eq28_J(s.energy_cvode_eq28_J);
  m.mode(static_cast<ecoflight::FlightMode>(static_cast<int>(s.mode)));
  m.phase(static_cast<ecoflight::FlightPhase>(static_cast<int>(s.phase)));
}

ecoflight::PlantState to_msg(const PlantSample& s, std::uint32_t vehicle) {
  ecoflight::PlantState m;
  m.vehicle_id(vehicle);
  set_common(s, m);
  m.wind_mps(s.wind_mps);
  m.airspeed_setpoint_mps(s.airspeed_setpoint_mps);
  m.motor_speed_saturated(s.motor_speed_saturated);
  m.on_ground(s.on_ground);
  m.trajectory_request_id(s.trajectory_request_id);
  m.touchdown_count(s.touchdown.count);
  m.touchdown_time_ns(s.touchdown.sim_time_ns);
  m.touchdown_vertical_speed_mps(s.touchdown.vertical_speed_mps);
  m.touchdown_horizontal_speed_mps(s.touchdown.horizontal_speed_mps);
  return m;
}

ecoflight::PlantSampleRecord to_record(const PlantSample& s) {
  ecoflight::PlantSampleRecord r;
  set_common(s, r);
  return r;
}

/// What a restarted energy monitor or cruise regulator continues from (docs/reliability.md,
/// restart): the newest output the plant received from each, with the writer instance it came
/// from, and for the monitor the plant's own states since that output's step. A follower instance
/// heard (heartbeat) that has not answered yet is handed its snapshot, on the first heartbeat and at
/// every lockstep re-send while the plant waits.
class ResumeKeeper {
 public:
  static constexpr std::size_t kMaxSamples = 1024;  // real time: a longer hole is bridged by the monitor (about 210 kB)

  void on_energy(const ecoflight::EnergyState& e, std::uint64_t instance) {
    std::lock_guard l(m_);
    if (energy_ && e.step() < energy_->step() && instance == energy_instance_) return;
    energy_ = e, energy_instance_ = instance;
    while (samples_.size() > 1 && samples_.front().step() < e.step()) samples_.pop_front();
  }
  void on_command(const ecoflight::AirspeedCommand& c, std::uint64_t instance) {
    std::lock_guard l(m_);
    if (command_ && c.step() < command_->step() && instance == command_instance_) return;
    command_ = c, command_instance_ = instance;
  }
  void on_sample(const PlantSample& s) {
    std::lock_guard l(m_);
    if (!samples_.empty() && s.step <= samples_.back().step()) return;  // a re-send
    samples_.push_back(to_record(s));
    // Keep the state of the snapshot's step (the monitor's previous input) and the newest ones.
    // Before any monitor output the first kept state is step 0's: a monitor that starts late
    // replays from it (or bridges from it with the plant's integral) instead of from zero energy.
    if (samples_.size() > kMaxSamples) samples_.erase(samples_.begin() + 1);
  }
  /// A heartbeat of `service` from `instance`: true when it is another instance than the last one heard.
  bool heard(const std::string& service, std::uint64_t instance) {
    std::lock_guard l(m_);
    auto [it, fresh] = heard_.try_emplace(service, instance);
    if (!fresh && it->second == instance) return false;
    it->second = instance;
    return true;
  }
  /// The snapshots owed: for each follower whose newest instance has not answered yet.
  std::optional<ecoflight::MonitorResume> monitor_owed(std::uint32_t vid) {
    std::lock_guard l(m_);
    const auto it = heard_.find("energy_monitor");
    if (it == heard_.end() || (energy_ && energy_instance_ == it->second)) return std::nullopt;
    ecoflight::MonitorResume r;
    r.vehicle_id(vid);
    if (!samples_.empty()) r.step(samples_.back().step()), r.sim_time_ns(samples_.back().sim_time_ns());
    r.for_instance(it->second);
    r.snapshot_valid(energy_.has_value());
    if (energy_) r.snapshot(*energy_);
    r.samples().assign(samples_.begin(), samples_.end());
    return r;
  }
  std::optional<ecoflight::RegulatorResume> regulator_owed(std::uint32_t vid, std::uint64_t step, std::int64_t time_ns) {
    std::lock_guard l(m_);
    const auto it = heard_.find("cruise_regulator");
    if (it == heard_.end() || (command_ && command_instance_ == it->second)) return std::nullopt;
    ecoflight::RegulatorResume r;
    r.vehicle_id(vid);
    r.step(step), r.sim_time_ns(time_ns);
    r.for_instance(it->second);
    r.snapshot_valid(command_.has_value());
    if (command_) r.snapshot(*command_);
    return r;
  }

 private:
  std::mutex m_;
  std::optional<ecoflight::EnergyState> energy_;
  std::uint64_t energy_instance_ = 0;
  std::optional<ecoflight::AirspeedCommand> command_;
  std::uint64_t command_instance_ = 0;
  std::deque<ecoflight::PlantSampleRecord> samples_;
  std::map<std::string, std::uint64_t> heard_;
};

int run(edds::ServiceContext& ctx) {
  const Config& cfg = ctx.config;
  const SimConfig& sim = cfg.cosim.sim;
  const Vehicle vehicle = Vehicle::from(cfg.params);
  PlantCore core(vehicle, cfg.cosim);
  const bool lockstep = sim.time_mode == "lockstep";
  const std::uint32_t vid = ctx.participant.settings().vehicle_id;

  // sim.plant_state_reliable: every state reaches the monitor (reliable), so the plant need not
  // wait for it every step, only where its output is consumed (the regulator's ticks).
  auto state_writer = ctx.participant.writer<ecoflight::PlantStatePubSubType>(
      edds::topic::kPlantState, sim.plant_state_reliable ? edds::QosClass::Command : edds::QosClass::Telemetry, 1,
      sim.plant_state_reliable ? edds::kReliableStateDepth : 0);
  ResumeKeeper resume;
  auto monitor_resume_writer = ctx.participant.writer<ecoflight::MonitorResumePubSubType>(edds::topic::kMonitorResume, edds::QosClass::Latched);
  auto regulator_resume_writer =
      ctx.participant.writer<ecoflight::RegulatorResumePubSubType>(edds::topic::kRegulatorResume, edds::QosClass::Latched);
  std::mutex sample_mutex;  // core.sample() is read by the loop thread and by the status listener
  PlantSample current = core.sample();
  // Hands a follower instance that has not answered yet (a restarted one) its snapshot.
  auto publish_resumes = [&] {
    if (auto r = resume.monitor_owed(vid)) {
      if (!monitor_resume_writer.write(*r)) spdlog::warn("DDS refused the energy monitor's resume snapshot");
    }
    std::uint64_t step = 0;
    std::int64_t time_ns = 0;
    {
      std::lock_guard l(sample_mutex);
      step = current.step, time_ns = current.sim_time_ns;
    }
    if (auto r = resume.regulator_owed(vid, step, time_ns)) {
      if (!regulator_resume_writer.write(*r)) spdlog::warn("DDS refused the cruise regulator's resume snapshot");
    }
  };
  // A lockstep re-send repeats the step's state as first published: a command applied while
  // waiting (airspeed setpoint, mode) shows from the next step on, so every copy of step k is the
  // same and a follower that lost the first one records what a fault-free run records.
  std::optional<ecoflight::PlantState> published;
  auto publish = [&] {
    const PlantSample s = core.sample();
    {
      std::lock_guard l(sample_mutex);
      current = s;
    }
    const bool first = !published;
    if (!published || published->step() != s.step) {
      resume.on_sample(s);
      published = to_msg(s, vid);
    }
    if (!state_writer.write(*published)) spdlog::warn("DDS refused plant state of step {}", published->step());
    // A monitor heard before the first state got a snapshot without it: it needs the first state to
    // continue from should it miss the live one (real time: the plant does not wait for it).
    if (first) publish_resumes();
  };
  // Step 0 may also wait for passive subscribers (the recorder), so they see the whole run. Once
  // that many have matched the condition holds (a reader leaving later, e.g. another vehicle's
  // recorder at its end, does not take it back).
  bool readers_reached = sim.startup_min_plant_readers <= 0;
  auto readers_short = [&]() -> bool {
    if (readers_reached) return false;
    eprosima::fastdds::dds::PublicationMatchedStatus st;
    state_writer.raw()->get_publication_matched_status(st);
    readers_reached = st.current_count >= sim.startup_min_plant_readers;
    return !readers_reached;
  };

  Inbox in;
  lockstep::Timing timing{sim.lockstep_timeout_s, sim.startup_timeout_s, sim.lockstep_resend_s, sim.busy_timeout_s,
                          sim.liveliness_timeout_s, sim.lockstep_rejoin_timeout_s, sim.lockstep_resend_max_s};
  lockstep::StepLoop::Hooks hooks;
  hooks.publish = publish;
  hooks.apply_inputs = [&] {
    if (in.airspeed) core.on_airspeed_command(in.airspeed->first, in.airspeed->second), in.airspeed.reset();
    while (!in.trajectories.empty()) {
      try {
        core.on_trajectory(std::move(in.trajectories.front()));
      } catch (const std::invalid_argument& e) {
        spdlog::warn("ignoring trajectory reference: {}", e.what());
      }
      in.trajectories.pop_front();
    }
    while (!in.modes.empty()) core.queue_mode_command(in.modes.front().step, in.modes.front().command_id, in.modes.front().request),
        in.modes.pop_front();
    core.apply_due_commands();
    if (in.motor) core.on_motor_command(*in.motor, core.clock().time_ns()), in.motor.reset();
  };
  hooks.extra_missing = [&](std::uint64_t k) {
    std::vector<std::string> extra;
    if (auto id = core.awaited_trajectory()) extra.push_back("trajectory reply to request " + std::to_string(*id));
    if (k == 0 && readers_short())
      extra.push_back("plant-state readers (want " + std::to_string(sim.startup_min_plant_readers) + ", sim.startup_min_plant_readers)");
    return extra;
  };
  hooks.step = [&](std::uint64_t) {
    core.step();
    ctx.heartbeat.progress(core.clock().step(), core.clock().time_ns());
  };
  hooks.waiting = [&](bool waiting, const std::string& detail) {
    ctx.heartbeat.set(waiting ? edds::Heartbeat::State::Waiting : edds::Heartbeat::State::Running, detail);
  };
  hooks.resend = [&](const std::vector<std::string>&) { publish_resumes(); };
  hooks.silent = [&](const std::string& text) { spdlog::warn("step {}: {}", core.clock().step(), text); };
  lockstep::StepLoop loop(timing, lockstep, core.clock().step_ns(), sim.speed_factor, sim.realtime_max_lag_s, hooks);
  loop.set_spin_us(sim.lockstep_spin_us);
  if (lockstep) {
    const auto waits = split_list(sim.lockstep_wait_for);
    const bool regulator = std::find(waits.begin(), waits.end(), "cruise_regulator") != waits.end();
    for (const std::string& name : waits) {
      if (name == "energy_monitor")
        loop.add_participant(name, sim.plant_state_reliable && regulator
                                       ? core.clock().steps_per(1.0 / cfg.cosim.cruise_regulator.rate_hz, "cruise_regulator.rate_hz")
                                       : 1);
      else if (name == "cruise_regulator")
        loop.add_participant(name, core.clock().steps_per(1.0 / cfg.cosim.cruise_regulator.rate_hz, "cruise_regulator.rate_hz"));
      else if (name == "mission")
        loop.add_participant(name, core.clock().steps_per(1.0 / cfg.mission.rate_hz, "mission.rate_hz"));
      else if (name == "recorder")  // a complete recording: step k+1 only after the recorder wrote step k (or every n steps)
        loop.add_participant(name, static_cast<std::uint64_t>(sim.recorder_wait_period_steps));
      else
        throw ConfigError("sim.lockstep_wait_for",
                          "unknown participant '" + name + "' (known: energy_monitor, cruise_regulator, mission, recorder)");
    }
  }

  for (const std::string& name : split_list(sim.end_with)) loop.end_with(name);

  auto& P = ctx.participant;
  edds::ReaderScope reader_scope(ctx.participant);  // readers die before the state they capture
  P.reader_with_info<ecoflight::EnergyStatePubSubType>(edds::topic::kEnergyState, edds::QosClass::Telemetry,
                                                       [&](const ecoflight::EnergyState& e, const eprosima::fastdds::dds::SampleInfo& info) {
                                                         resume.on_energy(e, edds::writer_instance(info));
                                                         loop.report("energy_monitor", e.step());
                                                       });
  // The recorder acknowledges the last step it wrote completely (it answers re-sends too).
  if (loop.watches("recorder"))
    P.reader<ecoflight::ServiceStatusPubSubType>(edds::topic::kRecorderProgress, edds::QosClass::Telemetry,
                                                 [&](const ecoflight::ServiceStatus& s) { loop.report("recorder", s.step()); });
  P.reader_with_info<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command,
                                                           [&](const ecoflight::AirspeedCommand& c, const eprosima::fastdds::dds::SampleInfo& info) {
    resume.on_command(c, edds::writer_instance(info));
    loop.locked([&] { in.airspeed = std::make_pair(c.airspeed_mps(), c.sim_time_ns()); });
    loop.report("cruise_regulator", c.step());
  });
  P.reader<ecoflight::ModeCommandPubSubType>(edds::topic::kModeCommand, edds::QosClass::Command, [&](const ecoflight::ModeCommand& c) {
    const int mode = static_cast<int>(c.mode()), phase = static_cast<int>(c.phase());
    if (mode < 0 || mode > static_cast<int>(PlantMode::Land) || phase < 0 || phase > 3) {
      spdlog::warn("ignoring mode command with mode {} / phase {} (step {}): out of range", mode, phase, c.step());
      return;
    }
    ModeRequest r{static_cast<PlantMode>(mode), static_cast<PlantPhase>(phase), c.altitude_m(), c.heading_rad(), c.airspeed_mps(),
                  c.trajectory_request_id(), c.trajectory_start_time_ns(), c.target_x_m(), c.target_y_m()};
    loop.locked([&] { in.modes.push_back(Inbox::Mode{c.step(), c.command_id(), r}); });
    loop.report("mission", c.step());
  });
  P.reader<ecoflight::MotorCommandPubSubType>(edds::topic::kMotorCommand, edds::QosClass::Command, [&](const ecoflight::MotorCommand& c) {
    loop.locked([&] { in.motor = c.motor_accel_radps2(); });
  });
  P.reader<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched, [&](const ecoflight::TrajectoryReply& r) {
    if (r.status() != ecoflight::TRAJECTORY_OK) {
      spdlog::info("trajectory reply {} has status {} ('{}'); not tracked", r.request_id(), static_cast<int>(r.status()), r.reason());
      return;
    }
    TrajectoryReference ref;
    ref.request_id = r.request_id();
    ref.start_time_ns = r.sim_time_ns();
    ref.times_s = r.node_times_s();
    ref.states.assign(r.states().begin(), r.states().end());
    ref.controls.assign(r.controls().begin(), r.controls().end());
    loop.locked([&] { in.trajectories.push_back(std::move(ref)); });
  });
  // The heartbeats of the participants the plant waits for: who is working, who ended. And of
  // any other plant of this vehicle: the younger of two twins refuses to fly (exit code 15).
  std::mutex twin_mutex;
  lockstep::TwinCheck twin(P.instance(), ctx.heartbeat.started_wall_time_ns(), sim.liveliness_timeout_s);
  std::string refusal;
  std::atomic<bool> refused_as_restart{false};
  P.reader_with_info<ecoflight::ServiceStatusPubSubType>(
      edds::topic::kStatus, edds::QosClass::Latched,
      [&](const ecoflight::ServiceStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
        const std::string service = s.service().to_string();
        if (service == "plant") {
          std::lock_guard l(twin_mutex);
          const bool seen_before = twin.twin_seen();
          twin.heartbeat(edds::writer_instance(info), s.started_wall_time_ns(), edds::peer_state_of(static_cast<int>(s.state()), true), lockstep::Clock::now());
          if (!seen_before && twin.twin_seen())
            spdlog::warn("another plant with vehicle id {} appeared on this domain and prefix (at its step {})", vid, s.step());
          return;
        }
        const std::uint64_t from = edds::writer_instance(info);
        // A new instance of a follower with state (a restart, or the first start): its snapshot.
        if ((service == "energy_monitor" || service == "cruise_regulator") && resume.heard(service, from)) publish_resumes();
        if (!loop.watches(service)) return;
        // A follower that ended with kPlantLost does not follow this plant: we are a restart (or
        // a twin) that it refused.
        if (s.state() == ecoflight::SERVICE_ERROR && s.exit_code() == exit_code::kPlantLost) refused_as_restart = true;
        loop.heartbeat(service, edds::peer_state_of(static_cast<int>(s.state()), true), s.detail().to_string(), from);
      },
      16);
  auto must_stop = [&] {
    if (edds::shutdown_requested()) return true;
    std::lock_guard l(twin_mutex);
    if (refusal.empty()) refusal = twin.must_refuse(lockstep::Clock::now());
    return !refusal.empty();
  };

  const std::uint64_t final_step =
      sim.duration_s > 0 ? static_cast<std::uint64_t>(s_to_ns(sim.duration_s) / core.clock().step_ns()) : 0;
  spdlog::info("{} mode, step {} ns, {} steps{}, initial mode {} at {} m/s, waiting for [{}]", sim.time_mode, sim.step_ns, final_step,
               final_step ? "" : " (until signalled or a participant finishes)", to_string(core.mode()),
               cfg.cosim.plant.initial_airspeed_mps, lockstep ? sim.lockstep_wait_for : std::string());
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "");

  lockstep::StepLoop::Result res;
  try {
    res = loop.run(0, final_step, must_stop);
  } catch (const std::runtime_error& e) {
    const std::string msg = std::string("integration failed: ") + e.what();
    spdlog::error("{}", msg);
    ctx.heartbeat.set(edds::Heartbeat::State::Error, msg, exit_code::kSimulation);
    return exit_code::kSimulation;
  }
  std::string refused;
  {
    std::lock_guard l(twin_mutex);
    refused = refusal;
  }
  // Not under twin_mutex: our own heartbeat reaches our own status reader on this thread.
  if (!refused.empty()) {
    const std::string msg = "vehicle " + std::to_string(vid) + ": " + refused + " (domain " + std::to_string(P.settings().domain_id) +
                            ", prefix '" + P.settings().topic_prefix + "'; give this plant another dds.vehicle_id or ECOFLIGHT_TOPIC_PREFIX)";
    spdlog::error("{}", msg);
    ctx.heartbeat.set(edds::Heartbeat::State::Error, msg, exit_code::kDuplicateVehicle);
    return exit_code::kDuplicateVehicle;
  }
  const auto& st = loop.stats();
  const auto s = core.sample();
  if (res.kind == lockstep::StepLoop::Result::Timeout || res.kind == lockstep::StepLoop::Result::ParticipantFailed) {
    const int code = res.kind == lockstep::StepLoop::Result::Timeout ? exit_code::kLockstepTimeout : exit_code::kParticipantFailed;
    const std::string msg = res.kind == lockstep::StepLoop::Result::Timeout
                                ? res.message + " (sim.lockstep_wait_for = '" + sim.lockstep_wait_for + "')"
                                : "stopping at step " + std::to_string(res.final_step) + ": " + res.message;
    spdlog::error("{}", msg);
    ctx.heartbeat.set(edds::Heartbeat::State::Error, msg, code);
    if (code == exit_code::kParticipantFailed && refused_as_restart) {
      // Refused as a restart by one follower: the others must hear this instance too, or they wait
      // sim.peer_timeout_s for the old one. Discovery of a plant restarted after kill -9 took 3.3 s
      // (Cosim.PlantRestarted), and a follower calls another instance a restart only after
      // 3 heartbeat periods of silence from the old one: keep this ERROR heartbeat up that long and
      // as long again before leaving.
      const double linger_s = 6.0 * cfg.cosim.dds.heartbeat_period_s;
      spdlog::info("keeping this ERROR heartbeat up for {:.1f} s, so that every follower hears the restart", linger_s);
      const auto until = lockstep::Clock::now() + std::chrono::duration_cast<lockstep::Clock::duration>(std::chrono::duration<double>(linger_s));
      edds::wait_until([&] { return edds::shutdown_requested() || lockstep::Clock::now() >= until; });
    }
    return code;
  }
  if (res.kind == lockstep::StepLoop::Result::Finished && !res.message.empty()) spdlog::info("run ends at step {}: {}", s.step, res.message);
  spdlog::info("finished at step {} (t = {:.3f} s): airspeed {:.4f} m/s, plant eq28 energy {:.3f} J", s.step, ns_to_s(s.sim_time_ns),
               s.airspeed_mps, s.energy_cvode_eq28_J);
  spdlog::info("throughput: {} steps in {:.3f} s wall = {:.0f} steps/s; step latency p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us; "
               "{} lockstep re-sends{}",
               st.step_us.size(), st.wall_s, st.wall_s > 0 ? static_cast<double>(st.step_us.size()) / st.wall_s : 0.0, st.p50_us(),
               st.p99_us(), st.max_us(), st.resends,
               lockstep ? std::string() : fmt::format("; {} real-time re-anchorings ({:.3f} s behind in all)", loop.pacer().reanchors(),
                                                      loop.pacer().lag_lost_s()));
  // Where the time went: the plant's own work per step, the rest of a step is waiting.
  using S = lockstep::Stats;
  spdlog::info("per step: integration and controller p50 {:.1f} us (p99 {:.1f}), publishing p50 {:.1f} us (p99 {:.1f}), the rest of the "
               "{:.1f} us p50 step waits for the others",
               S::quantile(st.step_hook_us, 0.5), S::quantile(st.step_hook_us, 0.99), S::quantile(st.publish_hook_us, 0.5),
               S::quantile(st.publish_hook_us, 0.99), st.p50_us());
  // Where the waiting went: a step that waited counts for what it still missed last.
  if (lockstep) spdlog::info("lockstep waits, by what a step waited for last: {}", st.waited_for_text());
  ctx.heartbeat.progress(s.step, s.sim_time_ns);
  return exit_code::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service("plant", "ecoflight plant: 16-state quadrotor (CVODE), wind, onboard flight controller",
                                     argc, argv, nullptr, run);
}
