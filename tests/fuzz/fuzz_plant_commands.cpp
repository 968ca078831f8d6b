// Fuzz target: the plant's handling of every command topic, driving PlantCore (no DDS) as the
// plant's main.cpp does: airspeed commands, mode commands (immediate and queued for a step: stale,
// future, reordered, repeated ids), motor commands and trajectory references (huge, unsorted,
// non-finite), interleaved with steps. Values come with NaN, inf, 1e300, negative and raw bits.
// The enums stay in range here: main.cpp drops out-of-range modes and phases before the core
// (the over-the-wire test, tests/fuzz/wire_fuzz_publisher.cpp, sends those).
// Invariants:
//  - a command with a non-finite set-point, or an airspeed outside [0, 40] m/s, is refused with a
//    warning and changes nothing (mode, airspeed set-point);
//  - a reference is accepted or refused with std::invalid_argument, and one with a non-finite time,
//    state or control is refused;
//  - step() never fails: the state stays finite whatever was commanded, and the sample is finite.
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <mutex>

#include "ecoflight/config.hpp"
#include "fuzz_support.hpp"
#include "plant_core.hpp"

namespace {

using namespace ecoflight;

/// Counts the warnings logged (the core's way of saying it refused something).
class WarnCounter : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::size_t warnings = 0;

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (msg.level >= spdlog::level::warn) ++warnings;
  }
  void flush_() override {}
};

WarnCounter& counter() {
  static std::shared_ptr<WarnCounter> sink = [] {
    auto s = std::make_shared<WarnCounter>();
    auto logger = std::make_shared<spdlog::logger>("fuzz", s);
    logger->set_level(spdlog::level::warn);
    spdlog::set_default_logger(logger);
    return s;
  }();
  return *sink;
}

const Config& config() {
  static const Config c = [] {
    Config k = default_config();
    k.cosim.plant.ground_contact = true;
    k.cosim.plant.command_timeout_s = 0.2;  // reach the fall-backs within the few steps of one input
    k.cosim.plant.command_loss_descent_s = 0.3;
    return k;
  }();
  return c;
}

bool finite_sample(const PlantSample& s) {
  for (double v : s.x)
    if (!std::isfinite(v)) return false;
  for (double v : s.last_input_radps2)
    if (!std::isfinite(v)) return false;
  return std::isfinite(s.airspeed_mps) && std::isfinite(s.ground_speed_mps) && std::isfinite(s.energy_cvode_eq28_J) &&
         std::isfinite(s.airspeed_setpoint_mps);
}

ModeRequest mode_request(fuzz::Bytes& in) {
  ModeRequest r;
  r.mode = static_cast<PlantMode>(in.u8() % 6);
  r.phase = static_cast<PlantPhase>(in.u8() % 4);
  r.altitude_m = in.number(200.0);
  r.heading_rad = in.number(0.5);
  r.airspeed_mps = in.number(10.0);
  r.trajectory_request_id = in.u8() % 4;
  r.trajectory_start_time_ns = in.integer(0);
  r.target_x_m = in.number(5.0);
  r.target_y_m = in.number(5.0);
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  WarnCounter& warn = counter();
  fuzz::Bytes in(data, size);
  const Config& cfg = config();
  PlantCore plant(Vehicle::from(cfg.params), cfg.cosim);
  int steps_left = 200;
  for (int op = 0; op < 64 && !in.empty() && steps_left > 0; ++op) {
    const std::size_t warned = warn.warnings;
    const PlantMode mode_before = plant.mode();
    const double sp_before = plant.sample().airspeed_setpoint_mps;
    switch (in.u8() % 6) {
      case 0: {
        const double v = in.number(10.0);
        plant.on_airspeed_command(v, in.integer(plant.clock().time_ns()));  // stale, current, future, extreme
        if (!std::isfinite(v) || v < 0.0 || v > PlantCore::kMaxAirspeedCommand_mps) {
          FUZZ_CHECK(warn.warnings > warned, "airspeed command %g refused without a warning", v);
          FUZZ_CHECK(plant.sample().airspeed_setpoint_mps == sp_before, "refused airspeed command %g changed the set-point", v);
        }
        break;
      }
      case 1: {
        const ModeRequest r = mode_request(in);
        plant.on_mode_command(r);
        if (!std::isfinite(r.altitude_m) || !std::isfinite(r.heading_rad) || !std::isfinite(r.airspeed_mps) ||
            (r.mode == PlantMode::Cruise && !(r.airspeed_mps >= 0.0 && r.airspeed_mps <= PlantCore::kMaxAirspeedCommand_mps))) {
          FUZZ_CHECK(warn.warnings > warned, "mode command with non-finite set-points refused without a warning");
          FUZZ_CHECK(plant.mode() == mode_before, "refused mode command changed the mode");
        }
        break;
      }
      case 2: {  // the mission's queued commands: for a past, current or future step, ids repeated
        const auto now = static_cast<std::int64_t>(plant.clock().step());
        const std::int64_t at = std::max<std::int64_t>(0, now + static_cast<std::int8_t>(in.u8()));
        plant.queue_mode_command(static_cast<std::uint64_t>(at), in.u8() % 5, mode_request(in));
        plant.apply_due_commands();
        break;
      }
      case 3: {
        std::array<double, 4> a{};
        for (double& v : a) v = in.number(0.0);
        plant.on_motor_command(a, plant.clock().time_ns());
        break;
      }
      case 4: {
        TrajectoryReference ref;
        ref.request_id = in.u8() % 4;
        ref.start_time_ns = in.integer(plant.clock().time_ns());
        const std::uint8_t b = in.u8();
        const std::size_t n = b < 200 ? b % 40 : static_cast<std::size_t>(b - 199) * 400;  // up to 22,400 nodes
        const bool mismatch = (in.u8() & 15) == 0;
        const PlantSample s = plant.sample();
        double t = 0.0;
        bool finite = true;
        for (std::size_t i = 0; i < n; ++i) {
          const bool fuzzed = i < 64;  // the bytes would run out on huge ones: their tail repeats the state
          t += fuzzed ? in.number(0.1) : 0.1;
          ref.times_s.push_back(t);
          std::array<double, 16> x = s.x;
          std::array<double, 4> u{};
          if (fuzzed && (in.u8() & 3) == 0) x[in.u8() % 16] = in.number(1.0);
          if (fuzzed && (in.u8() & 3) == 0) u[in.u8() % 4] = in.number(0.0);
          for (double v : x) finite = finite && std::isfinite(v);
          for (double v : u) finite = finite && std::isfinite(v);
          finite = finite && std::isfinite(t);
          ref.states.push_back(x);
          ref.controls.push_back(u);
        }
        if (mismatch && !ref.controls.empty()) ref.controls.pop_back();
        try {
          plant.on_trajectory(std::move(ref));
          FUZZ_CHECK(finite, "a reference with a non-finite time, state or control was accepted");
        } catch (const std::invalid_argument& e) {
          FUZZ_CHECK(std::strlen(e.what()) > 0, "a refused reference without a reason");
        }
        break;
      }
      default: {
        const int k = 1 + in.u8() % 50;
        for (int i = 0; i < k && steps_left > 0; ++i, --steps_left) {
          try {
            plant.step();
          } catch (const std::exception& e) {
            FUZZ_CHECK(false, "step %llu failed in mode %s: %s", static_cast<unsigned long long>(plant.clock().step()),
                       to_string(plant.mode()), e.what());
          }
          FUZZ_CHECK(finite_sample(plant.sample()), "a non-finite sample at step %llu", static_cast<unsigned long long>(plant.clock().step()));
        }
      }
    }
  }
  return 0;
}
