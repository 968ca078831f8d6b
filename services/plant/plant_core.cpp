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
  if (name == "idle") return PlantMode::Idle;
  if (name == "land") return PlantMode::Land;
  throw std::invalid_argument("unknown flight mode '" + name + "'");
}

const char* to_string(PlantMode m) {
  switch (m) {
    case PlantMode::Hold: return "hold";
    case PlantMode::Cruise: return "cruise";
    case PlantMode::Trajectory: return "trajectory";
    case PlantMode::Motor: return "motor";
    case PlantMode::Idle: return "idle";
    case PlantMode::Land: return "land";
  }
  return "?";
}

PlantCore::PlantCore(const Vehicle& vehicle, const CosimConfig& cfg)
    : vehicle_(vehicle),
      cfg_(cfg.plant),
      clock_(cfg.sim.step_ns),
      ctrl_every_(clock_.steps_per(1.0 / cfg.plant.controller_rate_hz, "plant.controller_rate_hz")),
      model_(QuadrotorModel::from(vehicle)),
      wind_(cfg.plant.wind),
      command_timeout_ns_(s_to_ns(cfg.plant.command_timeout_s)),
      command_loss_descent_ns_(s_to_ns(cfg.plant.command_loss_descent_s)) {
  dyn_.drag = body_drag_from_name(cfg_.drag_model);
  dyn_.wind_mps = wind_.at(0.0);
  dyn_.ground_contact = cfg_.ground_contact;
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
  const Eigen::Vector3d start(cfg_.initial_x_m, cfg_.initial_y_m, initial == PlantMode::Idle ? 0.0 : cfg_.altitude_m);
  const double v0 = initial == PlantMode::Cruise ? cfg_.initial_airspeed_mps : 0.0;
  QuadState<double> x0 = controller_->trim(v0, heading_sp_, start, dyn_.wind_mps);
  if (initial == PlantMode::Idle) {
    if (!cfg_.ground_contact) throw std::invalid_argument("plant.initial_mode 'idle' starts on the ground and needs plant.ground_contact");
    x0.segment<3>(sx::VX).setZero();
    x0[sx::PHI] = x0[sx::THETA] = 0.0;
    x0.segment<4>(sx::W1).setZero();  // motors at rest
    on_ground_ = true;
  }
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
  if (m != PlantMode::Trajectory) traj_.request_id = 0;
  if (m == PlantMode::Hold || m == PlantMode::Land) {
    hold_position_ = x.segment<3>(sx::X);
    heading_sp_ = x[sx::PSI];
  }
  if (m == PlantMode::Cruise) {
    corridor_point_ = Eigen::Vector2d(x[sx::X], x[sx::Y]);
    last_airspeed_cmd_ns_ = clock_.time_ns();
  }
}

bool PlantCore::start_tracking(std::uint64_t request_id, std::int64_t start_time_ns) {
  const TrajectoryReference* found = nullptr;
  for (auto it = refs_.rbegin(); it != refs_.rend() && !found; ++it)
    if (request_id == 0 || it->request_id == request_id) found = &*it;
  if (!found) return false;
  TrajectoryReference ref = *found;  // refs_ may drop it later; tracking keeps its own copy
  enter(PlantMode::Trajectory);
  traj_ = std::move(ref);
  // An explicit start time wins; else a named reference starts at its own time (the request's);
  // "the latest" starts now.
  traj_start_ns_ = start_time_ns >= 0 ? start_time_ns
                   : request_id != 0 && traj_.start_time_ns >= 0 ? traj_.start_time_ns
                                                                 : clock_.time_ns();
  return true;
}

std::optional<std::uint64_t> PlantCore::awaited_trajectory() const {
  if (!want_trajectory_ || mode_ == PlantMode::Trajectory || wanted_request_id_ == 0) return std::nullopt;
  return wanted_request_id_;
}

void PlantCore::on_airspeed_command(double airspeed_mps, std::int64_t sim_time_ns) {
  if (!std::isfinite(airspeed_mps) || airspeed_mps < 0.0 || airspeed_mps > kMaxAirspeedCommand_mps) {
    spdlog::warn("plant: ignoring airspeed command {} m/s (sim time {} ns): not a finite speed in [0, {}] m/s", airspeed_mps,
                 sim_time_ns, kMaxAirspeedCommand_mps);
    return;
  }
  airspeed_sp_ = airspeed_mps;
  const std::int64_t silent_since = last_airspeed_cmd_ns_;
  last_airspeed_cmd_ns_ = std::max(last_airspeed_cmd_ns_, std::min(sim_time_ns, clock_.time_ns()));
  if (command_loss_hold_ && mode_ == PlantMode::Hold && last_airspeed_cmd_ns_ > silent_since &&
      clock_.time_ns() - last_airspeed_cmd_ns_ <= command_timeout_ns_) {
    spdlog::info("plant: airspeed commands are back after {:.3f} s at step {}: cruise again at {} m/s", ns_to_s(last_airspeed_cmd_ns_ - silent_since),
                 clock_.step(), airspeed_mps);
    command_loss_hold_ = false;
    enter(PlantMode::Cruise);
    phase_ = PlantPhase::Cruise;
  }
}

void PlantCore::on_mode_command(const ModeRequest& r) {
  if (!std::isfinite(r.altitude_m) || !std::isfinite(r.heading_rad) || !std::isfinite(r.airspeed_mps)) {
    spdlog::warn("plant: ignoring mode command with non-finite set-points");
    return;
  }
  if (r.mode == PlantMode::Cruise && !(r.airspeed_mps >= 0.0 && r.airspeed_mps <= kMaxAirspeedCommand_mps)) {
    spdlog::warn("plant: ignoring cruise mode command at {} m/s: not in [0, {}] m/s", r.airspeed_mps, kMaxAirspeedCommand_mps);
    return;
  }
  altitude_sp_ = r.altitude_m;
  phase_ = r.phase;
  command_loss_hold_ = false;  // an explicit mode decides from here
  want_trajectory_ = r.mode == PlantMode::Trajectory;
  wanted_request_id_ = want_trajectory_ ? r.trajectory_request_id : 0;
  wanted_start_ns_ = want_trajectory_ ? r.trajectory_start_time_ns : -1;
  if (want_trajectory_) {
    if (start_tracking(wanted_request_id_, wanted_start_ns_)) return;
    spdlog::info("plant: trajectory mode requested (reference {}); holding until it arrives", wanted_request_id_);
    enter(on_ground_ ? PlantMode::Idle : PlantMode::Hold);
    return;
  }
  enter(r.mode);
  if ((r.mode == PlantMode::Hold || r.mode == PlantMode::Land) && std::isfinite(r.target_x_m) && std::isfinite(r.target_y_m))
    hold_position_.head<2>() = Eigen::Vector2d(r.target_x_m, r.target_y_m);
  if (r.mode == PlantMode::Cruise) {
    heading_sp_ = r.heading_rad;
    airspeed_sp_ = r.airspeed_mps;
  }
}

void PlantCore::queue_mode_command(std::uint64_t step, std::uint64_t command_id, const ModeRequest& request) {
  if (command_id != 0 && command_id == last_command_id_) return;  // a repeat of the desired mode
  if (command_id != 0) last_command_id_ = command_id;
  // Kept in step order (arrival order within a step): one command for a far-future step at the
  // front blocked every later one (found by the over-the-wire fuzz test, tests/fuzz).
  const auto at = std::upper_bound(queued_.begin(), queued_.end(), step, [](std::uint64_t s, const QueuedCommand& q) { return s < q.step; });
  queued_.insert(at, QueuedCommand{step, command_id, request});
}

int PlantCore::apply_due_commands() {
  int n = 0;
  while (!queued_.empty() && queued_.front().step <= clock_.step()) {
    if (queued_.front().step < clock_.step())
      spdlog::debug("plant: mode command {} for step {} applied late, at step {}", queued_.front().command_id, queued_.front().step,
                   clock_.step());
    on_mode_command(queued_.front().request);
    queued_.pop_front();
    ++n;
  }
  return n;
}

void PlantCore::on_motor_command(const std::array<double, 4>& a, std::int64_t) {
  for (double v : a)
    if (!std::isfinite(v)) {
      spdlog::warn("plant: ignoring motor command with non-finite accelerations");
      return;
    }
  // The flight controller's own limit bounds an outside controller too: -1e300 rad/s^2, held for
  // one step, made CVODE fail (found by tests/fuzz).
  const double limit = controller_->gains().max_motor_accel_radps2;
  for (double v : a)
    if (std::abs(v) > limit) {
      spdlog::warn("plant: ignoring motor command {:.6g}, {:.6g}, {:.6g}, {:.6g} rad/s^2: beyond the motors' {:.6g} rad/s^2", a[0], a[1], a[2],
                   a[3], limit);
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
  // A NaN or inf state or control, tracked, made the next step fail (found by tests/fuzz).
  for (std::size_t i = 0; i < n; ++i) {
    const bool finite = std::isfinite(ref.times_s[i]) && std::all_of(ref.states[i].begin(), ref.states[i].end(), [](double v) { return std::isfinite(v); }) &&
                        std::all_of(ref.controls[i].begin(), ref.controls[i].end(), [](double v) { return std::isfinite(v); });
    if (!finite) throw std::invalid_argument("trajectory node " + std::to_string(i) + " has a non-finite time, state or control");
  }
  const std::uint64_t id = ref.request_id;
  for (auto it = refs_.begin(); it != refs_.end();)  // a repeat (e.g. a latched re-delivery) replaces
    it = (id != 0 && it->request_id == id) ? refs_.erase(it) : std::next(it);
  refs_.push_back(std::move(ref));
  while (refs_.size() > kKeptReferences) refs_.pop_front();
  if (want_trajectory_ && mode_ != PlantMode::Trajectory && (wanted_request_id_ == 0 || wanted_request_id_ == id))
    start_tracking(id, wanted_start_ns_);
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
    command_loss_hold_ = true;
  }
  if (command_loss_hold_ && mode_ == PlantMode::Hold && command_loss_descent_ns_ > 0 &&
      now - last_airspeed_cmd_ns_ > command_timeout_ns_ + command_loss_descent_ns_) {
    spdlog::warn("plant: still no airspeed command after {:.3f} s (plant.command_loss_descent_s = {}): landing where it is, at step {}",
                 ns_to_s(now - last_airspeed_cmd_ns_), cfg_.command_loss_descent_s, clock_.step());
    command_loss_hold_ = false;
    enter(PlantMode::Land);
    phase_ = PlantPhase::Landing;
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
      QuadState<double> ref_dot;  // the reference is piecewise linear between the nodes
      for (int k = 0; k < 16; ++k) ref_dot[k] = (traj_.states[i][k] - traj_.states[i - 1][k]) / h;
      if (t >= T.back() - T.front()) {  // past the end: hold the final state
        ref_dot.setZero();
        uff.setZero();
      }
      out = controller_->track(x, wind, ref, ref_dot, uff);
      break;
    }
    case PlantMode::Motor:
      // A motor stops accelerating at its limits: at rest (no reverse) and, with
      // plant.clamp_motor_speed, at omega_max.
      for (int k = 0; k < 4; ++k) {
        out.u[k] = motor_cmd_[k];
        const double w = x[sx::W1 + k];
        if ((w <= 0.0 && out.u[k] < 0.0) || (cfg_.clamp_motor_speed && w >= vehicle_.p.motor.max_speed_radps && out.u[k] > 0.0))
          out.u[k] = 0.0, out.saturated = true;
      }
      break;
    case PlantMode::Idle: out = controller_->spin_down(x); break;
    case PlantMode::Land:
      out = controller_->land(x, wind, hold_position_.head<2>(), heading_sp_, cfg_.land_touchdown_speed_mps, cfg_.land_time_constant_s,
                              cfg_.land_max_descent_mps);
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
  if (cfg_.ground_contact) {
    if (x[sx::Z] < 0.0) ground_impact();
    // Resting: on the plane (to within the smooth support's reach) and not moving away from it.
    on_ground_ = integrator_->state()[sx::Z] <= kOnGroundHeight_m && std::abs(integrator_->state()[sx::VZ]) <= kOnGroundSpeed_mps;
    if (on_ground_ && mode_ == PlantMode::Land) {
      spdlog::info("plant: landed at step {} (t = {:.3f} s); motors stopping", clock_.step(), clock_.time_s());
      enter(PlantMode::Idle);
    }
  }
  const Eigen::Vector3d w = wind_.at(clock_.time_s());
  if (w != dyn_.wind_mps) {
    dyn_.wind_mps = w;
    integrator_->set_options(dyn_);
  }
}

void PlantCore::ground_impact() {
  QuadState<double> x = integrator_->state();
  if (on_ground_) {
    // Resting (the smooth support lets it sink a hair below the plane): back onto the plane.
    x[sx::Z] = 0.0;
    x[sx::VZ] = std::max(x[sx::VZ], 0.0);
  } else {
    // An impact, inelastic: on the plane, at rest, level (the landing gear), motors unchanged.
    ++touchdown_.count;
    touchdown_.sim_time_ns = clock_.time_ns();
    touchdown_.vertical_speed_mps = -x[sx::VZ];
    touchdown_.horizontal_speed_mps = std::hypot(x[sx::VX], x[sx::VY]);
    touchdown_.position_m = {x[sx::X], x[sx::Y]};
    spdlog::info("plant: touchdown at step {} (t = {:.3f} s): vertical speed {:.3f} m/s, horizontal {:.3f} m/s, at x {:.3f} y {:.3f} m",
                 clock_.step(), clock_.time_s(), -x[sx::VZ], touchdown_.horizontal_speed_mps, x[sx::X], x[sx::Y]);
    x[sx::Z] = 0.0;
    x.segment<3>(sx::VX).setZero();
    x[sx::PHI] = x[sx::THETA] = 0.0;
    x.segment<3>(sx::P).setZero();
  }
  integrator_->reset(clock_.time_s(), x, integrator_->energy_J());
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
  s.on_ground = on_ground_;
  s.trajectory_request_id = mode_ == PlantMode::Trajectory ? traj_.request_id : 0;
  s.touchdown = touchdown_;
  return s;
}

}  // namespace ecoflight
