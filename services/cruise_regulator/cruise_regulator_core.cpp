#include "cruise_regulator_core.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ecoflight/sim_clock.hpp"

namespace ecoflight {

CruiseRegulatorCore::CruiseRegulatorCore(const CruiseRegulatorConfig& cfg, std::int64_t step_ns, bool late_ticks)
    : cfg_(cfg),
      step_ns_(step_ns),
      every_(SimClock(step_ns).steps_per(1.0 / cfg.rate_hz, "cruise_regulator.rate_hz")),
      trigger_ns_(s_to_ns(cfg.trigger_time_s)),
      epgm_(cfg.objective == "epgm"),
      late_ticks_(late_ticks) {
  if (!(cfg.min_airspeed_mps < cfg.max_airspeed_mps))
    throw std::invalid_argument("cruise_regulator: min_airspeed_mps must be below max_airspeed_mps");
}

void CruiseRegulatorCore::restore(const Snapshot& s) {
  last_ = s.out;
  integral_ = s.integral;
  prev_gradient_ = s.prev_gradient_Jpm_per_mps;
  prev_time_ns_ = s.prev_time_ns;
  was_active_ = s.was_active;
  have_ = true;
}

std::optional<CruiseRegulatorCore::Result> CruiseRegulatorCore::update(const RegulatorInput& in) {
  const bool late = late_tick(in.step);
  if (!due(in.step) && !late) return std::nullopt;
  if (have_ && in.step == last_.step) return Result{last_, false};
  if (have_ && in.step < last_.step) return std::nullopt;
  const bool active = in.cruise && in.sim_time_ns >= trigger_ns_;
  const double gradient = epgm_ ? in.epgm_gradient_Jpm_per_mps : in.epm_gradient_Jpm_per_mps;
  const bool finite = std::isfinite(in.airspeed_mps) && std::isfinite(gradient);
  if (active && !finite) return std::nullopt;

  RegulatorOutput o;
  o.step = in.step;
  o.sim_time_ns = in.sim_time_ns;
  o.active = active;
  if (!have_) {
    // First sample: hold the airspeed the plant flies.
    last_.airspeed_cmd_mps = std::isfinite(in.airspeed_mps) ? in.airspeed_mps : 0.0;
    prev_time_ns_ = in.sim_time_ns;
  }
  const double previous_cmd = last_.airspeed_cmd_mps;
  if (!active) {
    // Outside cruise follow the vehicle, so that the command starts where it flies when cruise
    // begins (a hand-over from take-off); in cruise before the trigger hold the speed (Fig. 7).
    o.airspeed_cmd_mps = (!in.cruise && std::isfinite(in.airspeed_mps)) ? in.airspeed_mps : previous_cmd;
    integral_ = 0.0;
    was_active_ = false;
  } else {
    const double g = gradient;
    const double dt = was_active_ ? static_cast<double>(in.sim_time_ns - prev_time_ns_) * 1e-9 : 0.0;
    const double derivative = (was_active_ && dt > 0.0) ? (g - prev_gradient_) / dt : 0.0;
    const double integral_before = integral_;
    integral_ = std::clamp(integral_ + g * dt, -cfg_.integral_limit, cfg_.integral_limit);
    auto command = [&](double integral, RegulatorOutput& out) {
      out.p_term_mps = cfg_.kp * g;
      out.i_term_mps = cfg_.ki * integral;
      out.d_term_mps = cfg_.kd * derivative;
      const double raw = in.airspeed_mps - (out.p_term_mps + out.i_term_mps + out.d_term_mps);
      const double period_s = static_cast<double>(every_ * static_cast<std::uint64_t>(step_ns_)) * 1e-9;
      const double step_max = cfg_.rate_limit_mps2 * period_s;
      double c = std::clamp(raw, previous_cmd - step_max, previous_cmd + step_max);
      c = std::clamp(c, cfg_.min_airspeed_mps, cfg_.max_airspeed_mps);
      out.airspeed_cmd_mps = c;
      return raw - c;  // > 0: output limited from above
    };
    const double excess = command(integral_, o);
    // Conditional integration: while limited, do not let the integral push further into the limit.
    // The integral term enters with a minus sign, so growing the integral lowers the raw command.
    const bool pushes_up = integral_ < integral_before;
    const bool pushes_down = integral_ > integral_before;
    if ((excess > 0.0 && pushes_up) || (excess < 0.0 && pushes_down)) {
      integral_ = integral_before;
      command(integral_, o);
    }
    prev_gradient_ = g;
    was_active_ = true;
  }
  prev_time_ns_ = in.sim_time_ns;
  have_ = true;
  last_ = o;
  if (late) ++late_answered_;
  return Result{o, true};
}

}  // namespace ecoflight
