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
  CruiseRegulatorCore(const CruiseRegulatorConfig& cfg, std::int64_t step_ns);

  std::uint64_t period_steps() const { return every_; }
  /// True when `step` is one the regulator answers (every period_steps()).
  bool due(std::uint64_t step) const { return step % every_ == 0; }

  struct Result {
    RegulatorOutput out;
    bool fresh;  // false: a repeat of an already answered step (cached output)
  };
  /// nullopt for steps that are not due, older than the last answered one, or carry a non-finite
  /// airspeed while active.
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
  bool have_ = false;
  bool was_active_ = false;
  double integral_ = 0.0;
  double prev_gradient_ = 0.0;
  std::int64_t prev_time_ns_ = 0;
  RegulatorOutput last_;
};

}  // namespace ecoflight
