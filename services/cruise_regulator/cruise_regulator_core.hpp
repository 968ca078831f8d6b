// CruiseRegulatorCore: the paper's airspeed regulator (eq. 9), without DDS.
//
//   V_cmd = V_a - (k_p g + k_d dg/dt + k_i integral g),   g = grad EPM (eq. 8, from the monitor)
//
// Runs at its own rate (a whole number of simulation steps), switches on at the trigger time and
// only in cruise (enable/disable follows the flight mode). The command is limited to
// [min, max] airspeed and in rate; the integral is bounded and frozen while the output saturates in
// the direction it would push (anti-windup). Before it is active in cruise it repeats the airspeed
// it first saw, so the plant keeps flying its initial cruise speed; outside cruise it follows the
// measured airspeed, so that a hand-over to cruise (after take-off) starts from the speed flown.
//
// Late ticks (real time only): when the state of a tick never arrives (lost, or overtaken by a
// newer one on a lossy link), the first newer state of that tick's period is answered instead, at
// its own step and time, so a lost sample costs one period's delay, not the tick. In lockstep
// every tick state arrives and this is off: the plant waits for the tick's own step.
#pragma once

#include <cstdint>
#include <optional>

#include "ecoflight/cosim_config.hpp"

namespace ecoflight {

struct RegulatorInput {
  std::uint64_t step = 0;
  std::int64_t sim_time_ns = 0;
  double airspeed_mps = 0.0;
  double epm_gradient_Jpm_per_mps = 0.0;
  bool cruise = false;  // the plant is in cruise mode
  double epgm_gradient_Jpm_per_mps = 0.0;  // the monitor's, for objective "epgm" (issue 12)
};

struct RegulatorOutput {
  std::uint64_t step = 0;
  std::int64_t sim_time_ns = 0;
  double airspeed_cmd_mps = 0.0;
  bool active = false;
  double p_term_mps = 0.0, i_term_mps = 0.0, d_term_mps = 0.0;
};

class CruiseRegulatorCore {
 public:
  /// Throws std::invalid_argument when the regulator period is not a multiple of the step or the
  /// airspeed limits are inverted.
  CruiseRegulatorCore(const CruiseRegulatorConfig& cfg, std::int64_t step_ns, bool late_ticks = false);

  std::uint64_t period_steps() const { return every_; }
  /// True when `step` is one the regulator answers (every period_steps()).
  bool due(std::uint64_t step) const { return step % every_ == 0; }
  /// Late ticks on: true when `step` is not a tick but the tick of its period was never answered.
  bool late_tick(std::uint64_t step) const {
    return late_ticks_ && have_ && !due(step) && step - step % every_ > last_.step;
  }
  /// How many ticks were answered late (at a state after the tick's own), since construction.
  std::uint64_t late_ticks_answered() const { return late_answered_; }

  struct Result {
    RegulatorOutput out;
    bool fresh;  // false: a repeat of an already answered step (cached output)
  };
  /// nullopt for steps that are not due (nor a late tick), older than the last answered one, or
  /// carry a non-finite airspeed while active.
  std::optional<Result> update(const RegulatorInput& in);
  const RegulatorOutput& last() const { return last_; }

  /// The regulator's whole state after its last answered tick: the output (published in
  /// AirspeedCommand) and the PID memory (appended to it), for a restarted regulator.
  struct Snapshot {
    RegulatorOutput out;
    double integral = 0.0;
    double prev_gradient_Jpm_per_mps = 0.0;
    std::int64_t prev_time_ns = 0;
    bool was_active = false;
  };
  Snapshot snapshot() const { return {last_, integral_, prev_gradient_, prev_time_ns_, was_active_}; }
  /// Continues from `s`: the next update() is then as in the run that made `s`.
  void restore(const Snapshot& s);
  bool started() const { return have_; }

 private:
  CruiseRegulatorConfig cfg_;
  std::int64_t step_ns_;
  std::uint64_t every_;
  std::int64_t trigger_ns_;
  bool epgm_;  // objective: energy per ground metre instead of eq. (8)'s per air metre
  bool late_ticks_;
  std::uint64_t late_answered_ = 0;
  bool have_ = false;
  bool was_active_ = false;
  double integral_ = 0.0;
  double prev_gradient_ = 0.0;
  std::int64_t prev_time_ns_ = 0;
  RegulatorOutput last_;
};

}  // namespace ecoflight
