#include "plant_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ecoflight/motor.hpp"

namespace ecoflight {

PlantMode flight_mode_from_string(const std::string& name) {
  if (name == "hold") return PlantMode::Hold;
  if (name == "cruise") return PlantMode::Cruise;
  if (name == "trajectory") return PlantMode::Trajectory;
  if (name == "motor") return PlantMode::Motor;
  throw std::invalid_argument("unknown flight mode '" + name + "'");
}

const char* to_string(PlantMode m) {
  switch (m) {
    case PlantMode::Hold: return "hold";
    case PlantMode::Cruise: return "cruise";
    case PlantMode::Trajectory: return "trajectory";
    case PlantMode::Motor: return "motor";
  }
  return "?";
}

namespace {
BodyDrag drag_from_string(const std::string& s) {
  if (s == "body") return BodyDrag::Body;
  if (s == "all_sections") return BodyDrag::AllSections;
  if (s == "none") return BodyDrag::None;
  throw std::invalid_argument("unknown drag model '" + s + "'");
}
}  // namespace

PlantCore::PlantCore(const Vehicle& vehicle, const CosimConfig& cfg)
    : vehicle_(vehicle),
      cfg_(cfg.plant),
      clock_(cfg.sim.step_ns),
      ctrl_every_(clock_.steps_per(1.0 / cfg.plant.controller_rate_hz, "plant.controller_rate_hz")),
      model_(QuadrotorModel::from(vehicle)),
      wind_(cfg.plant.wind),
      command_timeout_ns_(s_to_ns(cfg.plant.command_timeout_s)) {
  dyn_.drag = drag_from_string(cfg_.drag_model);
  dyn_.wind_mps = wind_.at(0.0);
  IntegratorTolerances tol;
  tol.relative = cfg_.cvode_rtol;
  tol.absolute = cfg_.cvode_atol;
  tol.max_step_s = cfg_.cvode_max_step_s;
  integrator_ = std::make_unique<QuadrotorIntegrator>(model_, MotorPowerModel::from(vehicle), dyn_, tol);
  controller_ = std::make_unique<FlightController>(model_, dyn_, vehicle.p.motor.max_speed_radps, cfg_.clamp_motor_speed,
                                                   ns_to_s(clock_.step_ns()) * static_cast<double>(ctrl_every_));
  altitude_sp_ = cfg_.altitude_m;
  heading_sp_ = cfg_.heading_rad;
  airspeed_sp_ = cfg_.initial_airspeed_mps;
  const PlantMode initial = flight_mode_from_string(cfg_.initial_mode);
  const Eigen::Vector3d start(0.0, 0.0, cfg_.altitude_m);
  const double v0 = initial == PlantMode::Cruise ? cfg_.initial_airspeed_mps : 0.0;
  const QuadState<double> x0 = controller_->trim(v0, heading_sp_, start, dyn_.wind_mps);
  if (cfg_.clamp_motor_speed && x0[sx::W1] > vehicle.p.motor.max_speed_radps)
    spdlog::warn("plant: trim at {} m/s needs {:.1f} rad/s per motor, above omega_max {} rad/s (plant.clamp_motor_speed is on)",
                 v0, x0[sx::W1], vehicle.p.motor.max_speed_radps);
  integrator_->reset(0.0, x0, 0.0);
  phase_ = initial == PlantMode::Cruise ? PlantPhase::Cruise : PlantPhase::Hover;
  // Trajectory mode needs a reference first: hold until it arrives.
  want_trajectory_ = initial == PlantMode::Trajectory;
  enter(want_trajectory_ ? PlantMode::Hold : initial);
  control();
}

PlantCore::~PlantCore() = default;

void PlantCore::reset_state(const QuadState<double>& x) {
  integrator_->reset(clock_.time_s(), x, integrator_->energy_J());
  enter(mode_);
  control();
}

void PlantCore::enter(PlantMode m) {
  const auto& x = integrator_->state();
  mode_ = m;
  controller_->reset_integrators();
  if (m == PlantMode::Hold) {
    hold_position_ = x.segment<3>(sx::X);
    heading_sp_ = x[sx::PSI];
  }
  if (m == PlantMode::Cruise) {
    corridor_point_ = Eigen::Vector2d(x[sx::X], x[sx::Y]);
    last_airspeed_cmd_ns_ = clock_.time_ns();
  }
  if (m == PlantMode::Trajectory) traj_start_ns_ = clock_.time_ns();
}

void PlantCore::on_airspeed_command(double airspeed_mps, std::int64_t sim_time_ns) {
  if (!std::isfinite(airspeed_mps) || airspeed_mps < 0.0) {
    spdlog::warn("plant: ignoring airspeed command {} m/s (sim time {} ns): not a finite non-negative speed", airspeed_mps,
                 sim_time_ns);
    return;
  }
  airspeed_sp_ = airspeed_mps;
  last_airspeed_cmd_ns_ = std::max(last_airspeed_cmd_ns_, std::min(sim_time_ns, clock_.time_ns()));
}

void PlantCore::on_mode_command(const ModeRequest& r) {
  if (!std::isfinite(r.altitude_m) || !std::isfinite(r.heading_rad) || !std::isfinite(r.airspeed_mps)) {
    spdlog::warn("plant: ignoring mode command with non-finite set-points");
    return;
  }
  altitude_sp_ = r.altitude_m;
  phase_ = r.phase;
  want_trajectory_ = r.mode == PlantMode::Trajectory;
  if (want_trajectory_ && traj_.times_s.empty()) {
    spdlog::info("plant: trajectory mode requested; holding until a reference arrives");
    enter(PlantMode::Hold);
    return;
  }
  enter(r.mode);
  if (r.mode == PlantMode::Cruise) {
    heading_sp_ = r.heading_rad;
    airspeed_sp_ = r.airspeed_mps;
  }
}

void PlantCore::on_motor_command(const std::array<double, 4>& a, std::int64_t) {
  for (double v : a)
    if (!std::isfinite(v)) {
      spdlog::warn("plant: ignoring motor command with non-finite accelerations");
      return;
    }
  motor_cmd_ = a;
}

void PlantCore::on_trajectory(TrajectoryReference ref) {
  const std::size_t n = ref.times_s.size();
  if (n < 2 || ref.states.size() != n || ref.controls.size() != n)
    throw std::invalid_argument("trajectory reference needs >= 2 nodes and equal numbers of times (" + std::to_string(n) +
                                "), states (" + std::to_string(ref.states.size()) + ") and controls (" +
                                std::to_string(ref.controls.size()) + ")");
  for (std::size_t i = 1; i < n; ++i)
    if (!(ref.times_s[i] > ref.times_s[i - 1])) throw std::invalid_argument("trajectory node times must increase");
  traj_ = std::move(ref);
  if (want_trajectory_) enter(PlantMode::Trajectory);
}

void PlantCore::control() {
  const auto& x = integrator_->state();
  const Eigen::Vector3d wind = dyn_.wind_mps;
  const std::int64_t now = clock_.time_ns();
  if (mode_ == PlantMode::Cruise && now - last_airspeed_cmd_ns_ > command_timeout_ns_) {
    spdlog::warn("plant: no airspeed command for {:.3f} s (plant.command_timeout_s = {}), falling back to hover at step {}",
                 ns_to_s(now - last_airspeed_cmd_ns_), cfg_.command_timeout_s, clock_.step());
    ++timeout_fallbacks_;
    enter(PlantMode::Hold);
    phase_ = PlantPhase::Hover;
  }
  ControlOutput out;
  switch (mode_) {
    case PlantMode::Hold: out = controller_->hover(x, wind, hold_position_, heading_sp_); break;
    case PlantMode::Cruise:
      out = controller_->cruise(x, wind, airspeed_sp_, heading_sp_, altitude_sp_, corridor_point_);
      break;
    case PlantMode::Trajectory: {
      const double t = ns_to_s(now - traj_start_ns_);
      const auto& T = traj_.times_s;
      const double tr = std::clamp(t + T.front(), T.front(), T.back());
      std::size_t i = static_cast<std::size_t>(std::upper_bound(T.begin(), T.end(), tr) - T.begin());
      i = std::clamp<std::size_t>(i, 1, T.size() - 1);
      const double h = T[i] - T[i - 1], s = (tr - T[i - 1]) / h;
      QuadState<double> ref;
      QuadInput<double> uff;
      for (int k = 0; k < 16; ++k) ref[k] = (1 - s) * traj_.states[i - 1][k] + s * traj_.states[i][k];
      for (int k = 0; k < 4; ++k) uff[k] = (1 - s) * traj_.controls[i - 1][k] + s * traj_.controls[i][k];
      Eigen::Vector3d acc;
      for (int k = 0; k < 3; ++k) acc[k] = (traj_.states[i][sx::VX + k] - traj_.states[i - 1][sx::VX + k]) / h;
      if (t >= T.back() - T.front()) {  // past the end: hold the final state
        acc.setZero();
        uff.setZero();
      }
      out = controller_->track(x, wind, ref, acc, uff);
      break;
    }
    case PlantMode::Motor:
      for (int k = 0; k < 4; ++k) out.u[k] = motor_cmd_[k];
      break;
  }
  u_ = out.u;
  saturated_ = out.saturated;
}

void PlantCore::step() {
  const std::uint64_t k = clock_.step();
  if (k % ctrl_every_ == 0) control();
  const double t_end = ns_to_s(clock_.time_ns_at(k + 1));
  integrator_->advance(t_end, u_);
  last_u_ = u_;
  clock_.advance();
  const auto& x = integrator_->state();
  for (int i = 0; i < sx::kSize; ++i)
    if (!std::isfinite(x[i])) throw std::runtime_error("plant: state " + std::to_string(i) + " is not finite at step " + std::to_string(k + 1));
  const Eigen::Vector3d w = wind_.at(clock_.time_s());
  if (w != dyn_.wind_mps) {
    dyn_.wind_mps = w;
    integrator_->set_options(dyn_);
  }
}

PlantSample PlantCore::sample() const {
  PlantSample s;
  const auto& x = integrator_->state();
  s.step = clock_.step();
  s.sim_time_ns = clock_.time_ns();
  for (int i = 0; i < 16; ++i) s.x[i] = x[i];
  for (int i = 0; i < 4; ++i) s.last_input_radps2[i] = last_u_[i];
  for (int i = 0; i < 3; ++i) s.wind_mps[i] = dyn_.wind_mps[i];
  s.airspeed_mps = (x.segment<3>(sx::VX) - dyn_.wind_mps).norm();
  s.ground_speed_mps = std::hypot(x[sx::VX], x[sx::VY]);
  s.energy_cvode_eq28_J = integrator_->energy_J();
  s.mode = mode_;
  s.phase = phase_;
  s.airspeed_setpoint_mps = airspeed_sp_;
  s.motor_speed_saturated = saturated_;
  return s;
}

}  // namespace ecoflight
