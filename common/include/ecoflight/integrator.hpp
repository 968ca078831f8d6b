// SUNDIALS CVODE integration of the 16-state quadrotor (eqs. 12-27), plus the motor energy
// (eq. 28 integrated over time) as a 17th state so both come from one error-controlled solve.
//
// Used by the plant service (zero-order hold on the motor accelerations between steps) and by
// the optimizer's independent check (inputs linearly interpolated between collocation nodes).
#pragma once

#include <functional>
#include <memory>

#include "ecoflight/motor.hpp"
#include "ecoflight/quadrotor.hpp"

namespace ecoflight {

struct IntegratorTolerances {
  double relative = 1e-8;
  double absolute = 1e-8;      // on every state (m, m/s, rad, rad/s) and on the energy in J
  double max_step_s = 0.0;     // 0 = no limit
  long max_steps = 100000;     // per advance() call
};

class QuadrotorIntegrator {
 public:
  using InputFunction = std::function<QuadInput<double>(double t_s)>;

  QuadrotorIntegrator(const QuadrotorModel& model, const MotorPowerModel& power, const DynamicsOptions& options,
                      const IntegratorTolerances& tolerances = {});
  ~QuadrotorIntegrator();
  QuadrotorIntegrator(const QuadrotorIntegrator&) = delete;
  QuadrotorIntegrator& operator=(const QuadrotorIntegrator&) = delete;

  /// Restarts at time t with state x and accumulated energy energy_J.
  void reset(double t_s, const QuadState<double>& x, double energy_J = 0.0);
  /// Changes the dynamics options (wind, incentive, ...) from the current time on.
  void set_options(const DynamicsOptions& options);

  /// Integrates to t_end with the input held constant. Throws std::runtime_error on solver failure.
  void advance(double t_end_s, const QuadInput<double>& u);
  /// Integrates to t_end with a time-varying input u(t).
  void advance_with(double t_end_s, const InputFunction& u);

  double time_s() const { return t_s_; }
  const QuadState<double>& state() const { return x_; }
  double energy_J() const { return energy_J_; }
  long rhs_evaluations() const;

 private:
  void integrate_to(double t_end_s);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_s_ = 0.0;
  QuadState<double> x_ = QuadState<double>::Zero();
  double energy_J_ = 0.0;
};

}  // namespace ecoflight
