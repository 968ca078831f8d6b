#include "mission_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "ecoflight/cruise.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/filters.hpp"
#include "ecoflight/sim_clock.hpp"

namespace ecoflight::mission {

namespace {
// IDL FlightMode / FlightPhase (= plant_core's PlantMode / PlantPhase).
constexpr int kHold = 0, kCruise = 1, kTrajectory = 2, kIdle = 4, kLand = 5;
constexpr int kPhaseHover = 0, kPhaseTakeoff = 1, kPhaseCruise = 2, kPhaseLanding = 3;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr int kFinalAttempts = 3;  // final solves after a horizon search (each 1 resolution longer)
constexpr double kMaxBusyBackoffS = 30.0;  // the busy back-off doubles up to this
constexpr int kMaxReasserts = 10;  // re-sent desired modes before the mission gives up
constexpr double kLadderFactor = 1.15;  // horizon search: the ladder's step when the bracket's top probe failed

std::string num(double v, int precision = 4) {
  std::ostringstream o;
  o.precision(precision);
  o << v;
  return o.str();
}

long plan_nodes_of(const Config& c) { return c.mission.plan_nodes > 0 ? c.mission.plan_nodes : c.optimizer.nodes; }
}  // namespace

const char* to_string(Phase p) {
  switch (p) {
    case Phase::Preflight: return "pre-flight";
    case Phase::Takeoff: return "take-off";
    case Phase::Cruise: return "cruise";
    case Phase::Landing: return "landing";
    case Phase::Landed: return "landed";
    case Phase::Hold: return "hold";
    case Phase::Aborted: return "aborted";
  }
  return "?";
}

const char* to_string(Purpose p) {
  switch (p) {
    case Purpose::Takeoff: return "take-off";
    case Purpose::Landing: return "landing";
    case Purpose::Prediction: return "landing (prediction)";
  }
  return "?";
}

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::Ok: return "OK";
    case PlanStatus::MaxIterations: return "MAX_ITERATIONS";
    case PlanStatus::Infeasible: return "INFEASIBLE";
    case PlanStatus::Invalid: return "INVALID_REQUEST";
    case PlanStatus::Error: return "ERROR";
    case PlanStatus::Busy: return "BUSY";
    case PlanStatus::Timeout: return "TIMEOUT";
  }
  return "?";
}

double PhaseRecord::tracking_rms_m() const {
  return tracking_samples ? std::sqrt(tracking_sq_sum / static_cast<double>(tracking_samples)) : 0.0;
}

MissionCore::MissionCore(const Config& cfg, bool lockstep, std::uint64_t request_id_base)
    : cfg_(cfg),
      vehicle_(Vehicle::from(cfg.params)),
      model_(QuadrotorModel::from(vehicle_)),
      power_(MotorPowerModel::from(vehicle_)),
      lockstep_(lockstep),
      period_(0),
      step_ns_(cfg.cosim.sim.step_ns),
      next_id_(request_id_base) {
  const auto& m = cfg_.mission;
  try {
    period_ = SimClock(step_ns_).steps_per(1.0 / m.rate_hz, "mission.rate_hz");
  } catch (const std::invalid_argument& e) {
    throw ConfigError("mission.rate_hz", e.what());
  }
  const double dx = m.destination_x_m - m.origin_x_m, dy = m.destination_y_m - m.origin_y_m;
  route_length_ = std::hypot(dx, dy);
  if (route_length_ <= 0.0) throw ConfigError("mission.destination_x_m", "the destination pad is the origin pad");
  ux_ = dx / route_length_, uy_ = dy / route_length_;
  heading_ = std::atan2(uy_, ux_);
  if (m.takeoff_distance_m + m.landing_distance_m >= route_length_)
    throw ConfigError("mission.landing_distance_m", "take-off (" + num(m.takeoff_distance_m) + " m) and landing (" +
                                                        num(m.landing_distance_m) + " m) leave no cruise on a " +
                                                        num(route_length_) + " m route");
  if (m.tf_search_max_s <= m.takeoff_tf_s && m.infeasible_policy == "shortest_feasible_tf")
    throw ConfigError("mission.tf_search_max_s", "must exceed mission.takeoff_tf_s for the horizon search");
  realtime_lead_s_ = m.realtime_plan_lead_s * cfg_.cosim.sim.speed_factor;
  report_.prediction.usable_J = vehicle_.d.usable_energy_J;
  desired_.command_id = 0;
}

bool MissionCore::due(std::uint64_t step) const {
  if (lockstep_) return step % period_ == 0;
  return step >= next_tick_;
}

double MissionCore::along_track_m(const std::array<double, 16>& x) const {
  return (x[sx::X] - cfg_.mission.origin_x_m) * ux_ + (x[sx::Y] - cfg_.mission.origin_y_m) * uy_;
}

std::uint64_t MissionCore::flown_request_id() const { return flown_ ? flown_->request_id : 0; }

int MissionCore::exit_code() const { return aborted_code_; }

std::string MissionCore::waiting_detail(double wall_s) const {
  if (pending_)
    return "re-sending the " + std::string(to_string(pending_->request.purpose)) + " request " +
           (pending_->busy ? "after the optimizer's busy back-off" : "once a trajectory optimizer is back") + " (waited " +
           num(wall_s - optimizer_wait_since_.value_or(wall_s), 3) + " s of mission.optimizer_wait_s = " + num(cfg_.mission.optimizer_wait_s) +
           " s)";
  if (!outstanding_) return "";
  const auto& r = outstanding_->request;
  return "planning " + std::string(to_string(r.purpose)) + (r.probe ? " probe" : "") + " (request " + std::to_string(r.request_id) +
         ", tf " + num(r.tf_s) + " s, N " + std::to_string(r.nodes) + "), waited " + num(wall_s - outstanding_->sent_wall_s, 3) + " s";
}

// ------------------------------------------------------------------------------------- helpers

ModeOut MissionCore::mode(std::uint64_t step, std::int64_t t_ns, int plant_mode, int flight_phase) {
  ModeOut o;
  o.step = step;
  o.sim_time_ns = t_ns;
  o.mode = plant_mode;
  o.phase = flight_phase;
  o.altitude_m = cfg_.mission.cruise_altitude_m;
  o.heading_rad = heading_;
  o.target_x_m = kNan, o.target_y_m = kNan;
  o.command_id = ++command_id_;
  return o;
}

bool MissionCore::settled_at_hold_point(const PlantView& s) const {
  constexpr double kMaxSpeed_mps = 0.1, kMaxTilt_rad = 0.02, kMaxRate_radps = 0.05, kMaxOffset_m = 0.5;
  return std::hypot(std::hypot(s.x[sx::VX], s.x[sx::VY]), s.x[sx::VZ]) < kMaxSpeed_mps && std::abs(s.x[sx::PHI]) < kMaxTilt_rad &&
         std::abs(s.x[sx::THETA]) < kMaxTilt_rad && std::abs(s.x[sx::P]) < kMaxRate_radps &&
         std::abs(s.x[sx::Q]) < kMaxRate_radps &&
         std::hypot(s.x[sx::X] - hold_point_m_[0], s.x[sx::Y] - hold_point_m_[1]) < kMaxOffset_m;
}

ModeOut MissionCore::hold_or_idle(const PlantView& s) {
  return mode(s.step, s.sim_time_ns, s.on_ground ? kIdle : kHold, kPhaseHover);
}

void MissionCore::enter(Phase p, const PlantView& s, const std::string& why, Output& out) {
  if (!report_.phases.empty()) close_phase(s);
  out.events.push_back(std::string("phase ") + to_string(phase_) + " -> " + to_string(p) + " at step " + std::to_string(s.step) + " (t = " +
                       num(ns_to_s(s.sim_time_ns), 6) + " s): " + why);
  phase_ = p;
  detail_ = why;
  PhaseRecord r;
  r.phase = p;
  r.start_step = r.end_step = s.step;
  r.start_ns = r.end_ns = s.sim_time_ns;
  r.energy_start_J = r.energy_end_J = s.energy_cvode_eq28_J;
  r.along_track_m = 0.0;
  r.usable_fraction_end = 1.0 - s.energy_cvode_eq28_J / vehicle_.d.usable_energy_J;
  report_.phases.push_back(r);
}

void MissionCore::close_phase(const PlantView& s) {
  PhaseRecord& r = report_.phases.back();
  r.end_step = s.step;
  r.end_ns = s.sim_time_ns;
  r.energy_end_J = s.energy_cvode_eq28_J;
  r.usable_fraction_end = 1.0 - s.energy_cvode_eq28_J / vehicle_.d.usable_energy_J;
}

void MissionCore::update_phase_stats(const PlantView& s) {
  if (report_.phases.empty()) return;
  PhaseRecord& r = report_.phases.back();
  if (last_state_) {
    r.ground_distance_m += std::hypot(s.x[sx::X] - last_state_->x[sx::X], s.x[sx::Y] - last_state_->x[sx::Y]);
    r.along_track_m += along_track_m(s.x) - along_track_m(last_state_->x);
  }
  last_tracking_error_ = 0.0;
  if (flown_ && (phase_ == Phase::Takeoff || phase_ == Phase::Landing) && s.mode == kTrajectory &&
      s.trajectory_request_id == flown_->request_id) {
    if (auto p = plan_position(*flown_, flown_start_ns_, s.sim_time_ns)) {
      const double e = std::hypot(std::hypot(s.x[0] - (*p)[0], s.x[1] - (*p)[1]), s.x[2] - (*p)[2]);
      last_tracking_error_ = e;
      r.tracking_sq_sum += e * e;
      r.tracking_max_m = std::max(r.tracking_max_m, e);
      ++r.tracking_samples;
    }
  }
  close_phase(s);
}

std::optional<std::array<double, 3>> MissionCore::plan_position(const PlanReply& plan, std::int64_t start_ns, std::int64_t t_ns) const {
  const auto& T = plan.times_s;
  if (T.size() < 2) return std::nullopt;
  const double t = std::clamp(ns_to_s(t_ns - start_ns) + T.front(), T.front(), T.back());
  std::size_t i = static_cast<std::size_t>(std::upper_bound(T.begin(), T.end(), t) - T.begin());
  i = std::clamp<std::size_t>(i, 1, T.size() - 1);
  const double a = (t - T[i - 1]) / (T[i] - T[i - 1]);
  std::array<double, 3> p{};
  for (std::size_t k = 0; k < 3; ++k) p[k] = (1 - a) * plan.states[i - 1][k] + a * plan.states[i][k];
  return p;
}

double MissionCore::eq28_power_W(const PlantView& s) const {
  double p = 0.0;
  for (int i = 0; i < 4; ++i) p += power_.power_W(s.x[static_cast<std::size_t>(sx::W1 + i)], s.last_input_radps2[static_cast<std::size_t>(i)]);
  return p + vehicle_.p.energy.avionics_power_W;
}

double MissionCore::gate_descent_speed() const {
  const auto& pl = cfg_.cosim.plant;
  return std::min(pl.land_max_descent_mps, pl.land_touchdown_speed_mps + cfg_.mission.landing_gate_height_m / pl.land_time_constant_s);
}

std::array<double, 16> MissionCore::gate_state() const {
  std::array<double, 16> xf{};
  xf[sx::X] = cfg_.mission.destination_x_m;
  xf[sx::Y] = cfg_.mission.destination_y_m;
  xf[sx::Z] = cfg_.mission.landing_gate_height_m;
  xf[sx::VZ] = -gate_descent_speed();
  return xf;  // level, no rates; yaw and motor speeds are left free (landing_request)
}

PlanRequest MissionCore::takeoff_request(const Search& sr, double tf, long nodes) {
  const auto& m = cfg_.mission;
  PlanRequest r;
  r.purpose = Purpose::Takeoff;
  r.step = sr.step;
  r.sim_time_ns = sr.start_ns;
  r.x0 = sr.x0;
  // Eq. (31), along the route: 200 m out, 200 m up, 11 m/s, pitched 0.3 rad, motors 1172.3 rad/s.
  r.xf = {};
  r.xf[sx::X] = m.origin_x_m + ux_ * m.takeoff_distance_m;
  r.xf[sx::Y] = m.origin_y_m + uy_ * m.takeoff_distance_m;
  r.xf[sx::Z] = m.cruise_altitude_m;
  r.xf[sx::VX] = ux_ * m.takeoff_speed_mps;
  r.xf[sx::VY] = uy_ * m.takeoff_speed_mps;
  r.xf[sx::THETA] = m.takeoff_pitch_rad;
  r.xf[sx::PSI] = heading_;
  for (int i = 0; i < 4; ++i) r.xf[static_cast<std::size_t>(sx::W1 + i)] = m.takeoff_motor_speed_radps;
  r.xf_free = {};
  r.tf_s = tf;
  r.nodes = nodes;
  r.incentive = false;  // the paper sets the factor to 1 for take-off
  r.destination_m = {r.xf[0], r.xf[1], r.xf[2]};
  return r;
}

PlanRequest MissionCore::landing_request(const Search& sr, double tf, long nodes) {
  const auto& m = cfg_.mission;
  PlanRequest r;
  r.purpose = sr.purpose;
  r.step = sr.step;
  r.sim_time_ns = sr.start_ns;
  r.x0 = sr.x0;
  r.xf = gate_state();
  r.xf_free = {};
  r.xf_free[sx::PSI] = true;
  for (int i = 0; i < 4; ++i) r.xf_free[static_cast<std::size_t>(sx::W1 + i)] = true;
  r.tf_s = tf;
  r.nodes = nodes;
  r.incentive = m.landing_incentive;
  r.destination_m = {m.destination_x_m, m.destination_y_m, 0.0};  // eq. (17): the pad itself
  if (sr.purpose == Purpose::Landing) r.wind_mps = report_.landing_wind_mps;  // the prediction: calm air
  return r;
}

void MissionCore::send(PlanRequest r, double wall_s, Output& out, int attempt) {
  r.request_id = ++next_id_;
  if (r.probe && r.max_iterations == 0) r.max_iterations = static_cast<std::uint32_t>(cfg_.mission.tf_search_probe_max_iter);
  PlanRecord rec;
  rec.request = r;
  report_.plans.push_back(rec);
  outstanding_ = Outstanding{r, wall_s, attempt, report_.plans.size() - 1};
  out.events.push_back("request " + std::to_string(r.request_id) + ": " + to_string(r.purpose) + (r.probe ? " probe" : "") + ", tf " +
                       num(r.tf_s) + " s, N " + std::to_string(r.nodes) +
                       (r.warm_start_request_id ? ", warm from " + std::to_string(r.warm_start_request_id) : std::string()) +
                       (r.max_iterations ? ", at most " + std::to_string(r.max_iterations) + " iterations" : std::string()) +
                       (attempt ? " (attempt " + std::to_string(attempt + 1) + ")" : ""));
  out.requests.push_back(r);
}

// --------------------------------------------------------------------------------------- ticks

MissionCore::Output MissionCore::on_tick(const PlantView& s, double wall_s) {
  Output out;
  if (!lockstep_) next_tick_ = s.step + period_;
  if (done_) {
    out.answer = desired_;
    out.answer->step = s.step, out.answer->sim_time_ns = s.sim_time_ns;
    out.done = true;
    return out;
  }
  if (deferred_) return out;  // lockstep: the plant holds this step until the plan is here
  if (!started_) {
    started_ = true;
    last_state_ = s;
    enter(Phase::Preflight, s, "first plant state: " + std::string(s.on_ground ? "on the ground" : "airborne") + " at x " +
                                   num(s.x[0], 6) + " y " + num(s.x[1], 6) + " z " + num(s.x[2], 6),
          out);
    desired_ = hold_or_idle(s);
    // The prediction's landing plan first, then the take-off (the plant keeps the newest replies).
    send(prediction_request(), wall_s, out);
    if (lockstep_) {
      deferred_ = s.step, deferred_state_ = s;
    } else {
      out.answer = desired_;
    }
    return out;
  }
  update_phase_stats(s);
  if (phase_ == Phase::Cruise && last_state_) {
    const double raw = std::hypot(s.x[sx::VX], s.x[sx::VY]) - s.airspeed_mps;
    const double dt = ns_to_s(s.sim_time_ns - last_state_->sim_time_ns);
    wind_estimate_mps_ =
        wind_estimate_mps_ ? low_pass_step(*wind_estimate_mps_, raw, dt, cfg_.cosim.energy_monitor.wind_filter_time_constant_s) : raw;
    const auto epm_power = [&](double v) { return v > 0.1 ? epm_Jpm(vehicle_, v, downwash_from_string(cfg_.cosim.energy_monitor.downwash)) * v : 0.0; };
    tick_epm_J_ += 0.5 * (epm_power(last_state_->airspeed_mps) + epm_power(s.airspeed_mps)) * ns_to_s(s.sim_time_ns - last_state_->sim_time_ns);
  }
  report_.ticks.push_back(TickRecord{s.step, s.sim_time_ns, phase_, {s.x[0], s.x[1], s.x[2]}, s.airspeed_mps, along_track_m(s.x),
                                     last_tracking_error_, s.energy_cvode_eq28_J,
                                     1.0 - s.energy_cvode_eq28_J / vehicle_.d.usable_energy_J, eq28_power_W(s), tick_epm_J_});
  const auto& m = cfg_.mission;
  const double t = ns_to_s(s.sim_time_ns);
  if (t > m.max_duration_s) {
    abort("the flight has lasted " + num(t, 6) + " s, more than mission.max_duration_s = " + num(m.max_duration_s) + " s, in phase " +
              to_string(phase_),
          out);
    out.answer = desired_;
    out.answer->step = s.step, out.answer->sim_time_ns = s.sim_time_ns;
    return out;
  }
  check_mode_kept(s, out);
  if (done_) {
    out.answer = desired_;
    out.answer->step = s.step, out.answer->sim_time_ns = s.sim_time_ns;
    return out;
  }
  switch (phase_) {
    case Phase::Takeoff:
      if (flown_ && s.sim_time_ns - flown_start_ns_ >= s_to_ns(flown_->times_s.back())) {
        desired_ = mode(s.step, s.sim_time_ns, kCruise, kPhaseCruise);
        desired_.airspeed_mps = s.airspeed_mps;
        desired_.target_x_m = m.origin_x_m, desired_.target_y_m = m.origin_y_m;  // the corridor line
        enter(Phase::Cruise, s,
              "take-off plan flown (" + num(flown_->times_s.back()) + " s); cruise regulator takes over at " + num(s.airspeed_mps) + " m/s",
              out);
        flown_.reset();
      }
      break;
    case Phase::Cruise: {
      const double along = along_track_m(s.x);
      const double start_at = route_length_ - m.landing_distance_m;
      const double v_along = s.x[sx::VX] * ux_ + s.x[sx::VY] * uy_;
      const double lead = lockstep_ ? 0.0 : realtime_lead_s_;
      if (!landing_requested_ && along + v_along * lead >= start_at) {
        // Lockstep: from the live state, now (the plant holds this step). Real time: from the state
        // predicted `lead` ahead (straight, at constant velocity), when the plan will start.
        landing_requested_ = true;
        std::array<double, 16> x0 = s.x;
        x0[sx::X] += s.x[sx::VX] * lead, x0[sx::Y] += s.x[sx::VY] * lead, x0[sx::Z] += s.x[sx::VZ] * lead;
        const std::int64_t start_ns = s.sim_time_ns + s_to_ns(lead);
        const std::string why = "landing start reached at " + num(along + v_along * lead, 7) + " m along the route (" +
                                num(route_length_ - along - v_along * lead, 5) + " m to the pad); planning from the " +
                                (lockstep_ ? "live state" : "state predicted " + num(lead, 4) + " s ahead");
        touchdowns_at_landing_start_ = s.touchdown_count;
        if (m.plan_wind == "estimate" && wind_estimate_mps_) {
          // Latched here, in cruise, where ground speed minus airspeed is the along-track wind. Slow,
          // near the pad, it is not: hovering reads any wind as a headwind (|ground| - |air| < 0).
          const double w = *wind_estimate_mps_;
          report_.landing_wind_mps = {w * ux_, w * uy_, 0.0};
          out.events.push_back("landing plans assume the estimated along-track wind " + num(w, 4) + " m/s (mission.plan_wind = estimate)");
        }
        if (lockstep_) enter(Phase::Landing, s, why, out);
        else out.events.push_back(why);
        // The pre-flight prediction planned this landing from the nominal start: the live start is
        // near it, so the full solve starts from that solution, with no probe.
        start_search(Purpose::Landing, s, start_ns, x0, wall_s, out, m.warm_start_plans ? prediction_request_id_ : 0);
        if (lockstep_) deferred_ = s.step, deferred_state_ = s;
      } else if (!lockstep_ && landing_requested_ && flown_ && desired_.mode == kTrajectory && s.step >= desired_.step) {
        enter(Phase::Landing, s, "landing plan " + std::to_string(flown_->request_id) + " starts", out);
      }
      break;
    }
    case Phase::Landing:
      if (s.touchdown_count > touchdowns_at_landing_start_ && report_.impacts == 0) {
        // The first impact: it is the touchdown, wherever it happened (the plant's record is of its
        // latest impact, the first one unless two came within one tick).
        report_.touched_down = true;
        report_.touchdown_time_ns = s.touchdown_time_ns;
        report_.touchdown_vertical_speed_mps = s.touchdown_vertical_speed_mps;
        report_.touchdown_horizontal_speed_mps = s.touchdown_horizontal_speed_mps;
        report_.first_impact_distance_m = std::hypot(s.x[sx::X] - m.destination_x_m, s.x[sx::Y] - m.destination_y_m);
        report_.first_impact_along_track_m = along_track_m(s.x);
        if (!(s.on_ground && s.mode == kIdle))
          out.events.push_back("ground impact at t = " + num(ns_to_s(s.touchdown_time_ns), 6) + " s, " +
                               num(report_.first_impact_distance_m, 4) + " m from the pad, at " + num(s.touchdown_vertical_speed_mps, 3) +
                               " m/s down and " + num(s.touchdown_horizontal_speed_mps, 3) + " m/s across, in plant mode " +
                               std::to_string(s.mode) + ": it is the touchdown judged");
      }
      report_.impacts = std::max<std::uint32_t>(report_.impacts, s.touchdown_count - std::min(s.touchdown_count, touchdowns_at_landing_start_));
      if (flown_ && desired_.mode == kTrajectory && s.sim_time_ns - flown_start_ns_ >= s_to_ns(flown_->times_s.back())) {
        desired_ = mode(s.step, s.sim_time_ns, kLand, kPhaseLanding);
        desired_.target_x_m = m.destination_x_m, desired_.target_y_m = m.destination_y_m;
        out.events.push_back("landing plan flown; land mode over the pad from z = " + num(s.x[sx::Z], 4) + " m at " + num(s.x[sx::VZ], 3) +
                             " m/s");
      } else {
        maybe_replan(s, wall_s, out);
      }
      if (s.on_ground && s.mode == kIdle && s.touchdown_count > touchdowns_at_landing_start_) {
        // At rest: the position is where it stopped; the speeds are the first impact's (above).
        report_.touchdown_position_error_m = std::hypot(s.x[sx::X] - m.destination_x_m, s.x[sx::Y] - m.destination_y_m);
        report_.touchdown_within_limits = report_.touchdown_position_error_m <= m.touchdown_max_error_m &&
                                          report_.first_impact_distance_m <= m.touchdown_max_error_m &&
                                          report_.touchdown_vertical_speed_mps <= m.touchdown_max_vertical_speed_mps;
        if (!report_.touchdown_within_limits) {
          // Not a landing to report as one: the mission ends with exit 31 and says by how much.
          aborted_code_ = exit_code::kMissionHardLanding;
          out.events.push_back("touchdown OUTSIDE the limits: first impact " + num(report_.first_impact_distance_m, 4) + " m from the pad at " +
                               num(report_.touchdown_vertical_speed_mps, 3) + " m/s down (limits " + num(m.touchdown_max_error_m, 3) + " m, " +
                               num(m.touchdown_max_vertical_speed_mps, 3) + " m/s), at rest " + num(report_.touchdown_position_error_m, 3) +
                               " m from the pad; exit code 31");
        }
        desired_ = mode(s.step, s.sim_time_ns, kIdle, kPhaseHover);
        landed_ns_ = s.sim_time_ns;
        enter(Phase::Landed, s,
              "touchdown at t = " + num(ns_to_s(report_.touchdown_time_ns), 6) + " s, " + num(report_.touchdown_position_error_m, 3) +
                  " m from the pad, " + num(report_.touchdown_vertical_speed_mps, 3) + " m/s down" +
                  (report_.impacts > 1 ? " (first of " + std::to_string(report_.impacts) + " impacts, " + num(report_.first_impact_distance_m, 4) + " m from the pad)" : std::string()),
              out);
        flown_.reset();
      }
      break;
    case Phase::Landed:
      if (s.sim_time_ns - landed_ns_ >= s_to_ns(m.post_landing_s)) {
        // The final tick waits for the monitor's state of this very step (deterministic totals).
        if (energy_ && energy_->step >= s.step) {
          last_state_ = s;
          finish(out);
        } else {
          final_pending_ = true;
          deferred_ = s.step, deferred_state_ = s;
          last_state_ = s;
          return out;
        }
      }
      break;
    case Phase::Hold:
      // Real time: a landing plan came late; re-plan once the vehicle hovers at the hold point,
      // where the hold keeps it until the plan starts. Slow alone is not enough: coming from
      // cruise speed it is slowest where it turns back, pitched, metres past the point.
      if (!outstanding_ && settled_at_hold_point(s)) {
        const std::int64_t start_ns = s.sim_time_ns + s_to_ns(realtime_lead_s_);
        out.events.push_back("hovering; re-planning the landing from here");
        touchdowns_at_landing_start_ = s.touchdown_count;
        start_search(Purpose::Landing, s, start_ns, s.x, wall_s, out);
      }
      break;
    default: break;
  }
  (void)t;
  last_state_ = s;
  if (!deferred_) {
    out.answer = desired_;
    if (lockstep_ || desired_.mode != kTrajectory) out.answer->step = s.step, out.answer->sim_time_ns = s.sim_time_ns;
  }
  out.done = done_;
  return out;
}

void MissionCore::check_mode_kept(const PlantView& s, Output& out) {
  if (s.step < desired_.step + period_) return;  // the plant has not had the command for a whole tick yet
  bool kept = s.mode == desired_.mode || (desired_.mode == kLand && s.mode == kIdle);  // land mode stops itself
  // Real time: trajectory mode waits (hold or idle) until the plan's reference reached the plant.
  if (desired_.mode == kTrajectory && !kept && (s.mode == kHold || s.mode == kIdle) &&
      s.sim_time_ns < desired_.trajectory_start_time_ns + s_to_ns(2.0))
    kept = true;
  if (kept) {
    mismatch_ticks_ = 0;
    return;
  }
  if (++mismatch_ticks_ < 2) return;
  mismatch_ticks_ = 0;
  if (++reasserts_ > kMaxReasserts)
    return abort("the plant keeps leaving the commanded mode " + std::to_string(desired_.mode) + " (it flies mode " + std::to_string(s.mode) +
                     "; re-sent " + std::to_string(kMaxReasserts) + " times)",
                 out);
  out.events.push_back("the plant flies mode " + std::to_string(s.mode) + " at step " + std::to_string(s.step) + ", the mission wants mode " +
                       std::to_string(desired_.mode) + " (e.g. a command-timeout fallback): re-sending it");
  desired_.command_id = ++command_id_;
  if (desired_.mode != kTrajectory) desired_.step = s.step, desired_.sim_time_ns = s.sim_time_ns;
  if (desired_.mode == kCruise) desired_.airspeed_mps = s.airspeed_mps;
}

// ------------------------------------------------------------------------------------ planning

PlanRequest MissionCore::prediction_request() {
  const auto& m = cfg_.mission;
  const auto opt = epm_minimum(vehicle_, downwash_from_string(cfg_.cosim.energy_monitor.downwash));
  const double s0 = route_length_ - m.landing_distance_m;
  const Eigen::Vector3d p(m.origin_x_m + ux_ * s0, m.origin_y_m + uy_ * s0, m.cruise_altitude_m);
  const QuadState<double> x = level_flight_trim(model_, body_drag_from_name(cfg_.cosim.plant.drag_model), opt.airspeed_mps, heading_, p,
                                                Eigen::Vector3d::Zero());
  Search sr{};
  sr.purpose = Purpose::Prediction;
  sr.step = 0;
  sr.start_ns = 0;
  for (int i = 0; i < 16; ++i) sr.x0[static_cast<std::size_t>(i)] = x[i];
  auto& pr = report_.prediction;
  pr.cruise_airspeed_mps = opt.airspeed_mps;
  pr.cruise_epm_Jpm = opt.epm_Jpm;
  pr.cruise_distance_m = route_length_ - m.takeoff_distance_m - m.landing_distance_m;
  pr.cruise_epm_J = opt.epm_Jpm * pr.cruise_distance_m;
  pr.cruise_eq28_W = 4.0 * power_.power_W(x[sx::W1], 0.0);
  pr.cruise_eq28_J = pr.cruise_eq28_W * pr.cruise_distance_m / opt.airspeed_mps;
  // Land mode from the gate: |z'| = min(v_max, v_td + z / tau); the time is the integral of dz / |z'|.
  const auto& pl = cfg_.cosim.plant;
  const double h = m.landing_gate_height_m, vtd = pl.land_touchdown_speed_mps, tau = pl.land_time_constant_s, vmax = pl.land_max_descent_mps;
  const double z_cap = std::max(tau * (vmax - vtd), 0.0);
  pr.land_mode_s = h <= z_cap ? tau * std::log((vtd + h / tau) / vtd) : tau * std::log(vmax / vtd) + (h - z_cap) / vmax;
  pr.land_mode_J = 4.0 * power_.power_W(vehicle_.d.hover_speed_radps, 0.0) * pr.land_mode_s;
  return landing_request(sr, m.landing_tf_s, m.prediction_nodes > 0 ? m.prediction_nodes : plan_nodes_of(cfg_));
}

std::array<double, 16> MissionCore::admissible(std::array<double, 16> x, Output& out) const {
  // The optimizer rejects an x0 outside its bounds. The live state can be a hair outside them: a
  // pitch above pi/10 while cruise accelerates, a motor overshooting omega_max by a fraction of a
  // rad/s, a vehicle resting a hair below the plane. Such a state is moved onto the bound (the
  // tracking controller absorbs the difference), and the log says so.
  const double tilt = cfg_.optimizer.max_tilt_rad * (1.0 - 1e-9), w_max = vehicle_.p.motor.max_speed_radps;
  std::string changed;
  auto note = [&](const char* what, double from, double to) {
    changed += (changed.empty() ? "" : ", ") + std::string(what) + " " + num(from, 10) + " -> " + num(to, 10);
  };
  if (cfg_.optimizer.tilt_constraint == "total_tilt") {
    const double c = std::cos(x[sx::PHI]) * std::cos(x[sx::THETA]);
    if (c < std::cos(tilt)) {
      // Shrink both angles alike until the total tilt is on the bound (bisection on the factor).
      double lo = 0.0, hi = 1.0;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (std::cos(mid * x[sx::PHI]) * std::cos(mid * x[sx::THETA]) >= std::cos(tilt) ? lo : hi) = mid;
      }
      note("phi", x[sx::PHI], lo * x[sx::PHI]), note("theta", x[sx::THETA], lo * x[sx::THETA]);
      x[sx::PHI] *= lo, x[sx::THETA] *= lo;
    }
  } else {
    for (int i : {sx::PHI, sx::THETA}) {
      const auto k = static_cast<std::size_t>(i);
      if (std::abs(x[k]) > tilt) note(i == sx::PHI ? "phi" : "theta", x[k], std::copysign(tilt, x[k])), x[k] = std::copysign(tilt, x[k]);
    }
  }
  for (int i = sx::W1; i <= sx::W4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double w = std::clamp(x[k], 0.0, w_max);
    if (w != x[k]) note("motor speed", x[k], w), x[k] = w;
  }
  if (x[sx::Z] < 0.0) note("z", x[sx::Z], 0.0), x[sx::Z] = 0.0;
  if (!changed.empty()) out.events.push_back("x0 moved onto the optimizer's bounds: " + changed);
  return x;
}

void MissionCore::start_search(Purpose p, const PlantView& s, std::int64_t start_ns, const std::array<double, 16>& x0, double wall_s,
                               Output& out, std::uint64_t warm_first) {
  Search sr{};
  sr.purpose = p;
  sr.step = lockstep_ ? s.step : static_cast<std::uint64_t>(start_ns / step_ns_);
  sr.start_ns = start_ns;
  sr.x0 = admissible(x0, out);
  sr.tf_first = p == Purpose::Takeoff ? cfg_.mission.takeoff_tf_s : cfg_.mission.landing_tf_s;
  sr.stage = warm_first ? Search::FirstFinal : Search::FirstProbe;
  search_ = sr;
  if (warm_first) {
    PlanRequest q = p == Purpose::Takeoff ? takeoff_request(*search_, sr.tf_first, plan_nodes_of(cfg_))
                                          : landing_request(*search_, sr.tf_first, plan_nodes_of(cfg_));
    q.warm_start_request_id = warm_first;
    send(q, wall_s, out);
    return;
  }
  // A coarse probe first: it tells an infeasible horizon (the paper's 22 s take-off) in a fraction
  // of the time the full solve takes to prove it.
  const long n = cfg_.mission.tf_search_nodes;
  PlanRequest q = p == Purpose::Takeoff ? takeoff_request(*search_, sr.tf_first, n) : landing_request(*search_, sr.tf_first, n);
  q.probe = true;
  send(q, wall_s, out);
}

void MissionCore::search_next(double wall_s, Output& out) {
  Search& sr = *search_;
  const auto& m = cfg_.mission;
  auto make = [&](double tf, long nodes, bool probe) {
    PlanRequest r = sr.purpose == Purpose::Takeoff ? takeoff_request(sr, tf, nodes) : landing_request(sr, tf, nodes);
    r.probe = probe;
    return r;
  };
  if (sr.hi - sr.lo <= m.tf_search_resolution_s) {
    sr.stage = Search::Final;
    PlanRequest q = make(sr.hi + m.tf_margin_s, plan_nodes_of(cfg_), false);
    // From the probe at this very horizon (on its coarser grid), instead of a cold coarse start.
    if (m.warm_start_plans && m.tf_margin_s == 0.0) q.warm_start_request_id = sr.hi_probe_id;
    send(q, wall_s, out);
  } else {
    sr.stage = Search::Bisect;
    sr.mid = 0.5 * (sr.lo + sr.hi);
    send(make(sr.mid, m.tf_search_nodes, true), wall_s, out);
  }
}

void MissionCore::search_reply(const PlanReply& r, double wall_s, Output& out) {
  Search& sr = *search_;
  const auto& m = cfg_.mission;
  const bool ok = r.status == PlanStatus::Ok;
  const std::string what = std::string(to_string(sr.purpose));
  if (r.status == PlanStatus::Invalid) return abort(what + " request rejected by the optimizer: " + r.reason, out);
  switch (sr.stage) {
    case Search::FirstProbe:
      if (ok) {
        sr.stage = Search::FirstFinal;
        PlanRequest q = sr.purpose == Purpose::Takeoff ? takeoff_request(sr, sr.tf_first, plan_nodes_of(cfg_))
                                                       : landing_request(sr, sr.tf_first, plan_nodes_of(cfg_));
        if (m.warm_start_plans) q.warm_start_request_id = r.request_id;
        send(q, wall_s, out);
        return;
      }
      [[fallthrough]];
    case Search::FirstFinal:
      if (ok) return plan_ready(r, wall_s, out);
      sr.note = what + " at tf = " + num(sr.tf_first) + " s: " + to_string(r.status) + " on " + std::to_string(r.times_s.size()) +
                " nodes (" + r.reason + ", " + std::to_string(r.iterations) + " iterations)";
      if (m.infeasible_policy == "abort") return abort(sr.note + "; mission.infeasible_policy = abort", out);
      sr.stage = Search::ProbeMax;
      {
        PlanRequest q = sr.purpose == Purpose::Takeoff ? takeoff_request(sr, m.tf_search_max_s, m.tf_search_nodes)
                                                       : landing_request(sr, m.tf_search_max_s, m.tf_search_nodes);
        q.probe = true;
        out.events.push_back(sr.note + "; searching the shortest feasible horizon in [" + num(sr.tf_first) + ", " + num(m.tf_search_max_s) +
                             "] s on " + std::to_string(m.tf_search_nodes) + "-node probes");
        send(q, wall_s, out);
      }
      return;
    case Search::ProbeMax:
    case Search::Ladder:
      if (!ok) {
        const double next = (sr.stage == Search::ProbeMax ? sr.tf_first : sr.mid) * kLadderFactor;
        if (next >= m.tf_search_max_s)
          return abort(sr.note + "; no feasible " + what + " up to tf = " + num(m.tf_search_max_s) + " s either (" + to_string(r.status) +
                           (sr.stage == Search::Ladder ? ", nor on the ladder of horizons below it" : "") + ")",
                       out);
        if (sr.stage == Search::ProbeMax)
          out.events.push_back("the probe at tf = " + num(m.tf_search_max_s) + " s failed too (" + to_string(r.status) + "); trying horizons " +
                               num(kLadderFactor) + "x apart from " + num(next) + " s");
        sr.lo = sr.stage == Search::ProbeMax ? sr.tf_first : sr.mid;
        sr.stage = Search::Ladder;
        sr.mid = next;
        PlanRequest q = sr.purpose == Purpose::Takeoff ? takeoff_request(sr, next, m.tf_search_nodes) : landing_request(sr, next, m.tf_search_nodes);
        q.probe = true;
        send(q, wall_s, out);
        return;
      }
      if (sr.stage == Search::ProbeMax) sr.lo = sr.tf_first;
      sr.hi = sr.stage == Search::ProbeMax ? m.tf_search_max_s : sr.mid;
      sr.hi_probe_id = r.request_id;
      return search_next(wall_s, out);
    case Search::Bisect:
      (ok ? sr.hi : sr.lo) = sr.mid;
      if (ok) sr.hi_probe_id = r.request_id;
      return search_next(wall_s, out);
    case Search::Final:
      if (ok) {
        sr.note += "; shortest feasible horizon in (" + num(sr.lo) + ", " + num(sr.hi) + "] s on " + std::to_string(m.tf_search_nodes) +
                   "-node probes; flown: tf = " + num(r.times_s.empty() ? 0.0 : r.times_s.back()) + " s";
        return plan_ready(r, wall_s, out);
      }
      if (++sr.final_attempts >= kFinalAttempts)
        return abort(sr.note + "; the final " + std::to_string(plan_nodes_of(cfg_)) + "-node solve failed " +
                         std::to_string(kFinalAttempts) + " times (last: " + to_string(r.status) + ", " + r.reason + ")",
                     out);
      sr.hi += m.tf_search_resolution_s;
      sr.lo = sr.hi - m.tf_search_resolution_s;
      sr.hi_probe_id = 0;  // no probe there: cold
      out.events.push_back("final " + what + " solve " + to_string(r.status) + "; trying " + num(sr.hi + m.tf_margin_s) + " s");
      {
        PlanRequest q = sr.purpose == Purpose::Takeoff ? takeoff_request(sr, sr.hi + m.tf_margin_s, plan_nodes_of(cfg_))
                                                       : landing_request(sr, sr.hi + m.tf_margin_s, plan_nodes_of(cfg_));
        send(q, wall_s, out);
      }
      return;
  }
}

void MissionCore::finish_prediction(const PlanReply* landing) {
  auto& pr = report_.prediction;
  pr.landing_known = landing && landing->status == PlanStatus::Ok;
  pr.landing_ocp_J = pr.landing_known ? landing->energy_J : 0.0;
  prediction_request_id_ = pr.landing_known ? landing->request_id : 0;
  prediction_done_ = true;
}

void MissionCore::plan_ready(const PlanReply& r, double wall_s, Output& out) {
  const Search sr = *search_;
  search_.reset();
  const PlantView s = deferred_state_ ? *deferred_state_ : (last_state_ ? *last_state_ : PlantView{});
  Search sr_used = sr;
  if (!lockstep_ && last_state_ && last_state_->sim_time_ns >= sr.start_ns && sr.purpose == Purpose::Takeoff && last_state_->on_ground &&
      last_state_->touchdown_count == 0) {
    // Real time, late, but still resting on the pad where it was planned from: the state it
    // starts from has not changed, so the plan simply starts later (two ticks from now).
    ++report_.late_plans;
    sr_used.start_ns = last_state_->sim_time_ns + 2 * static_cast<std::int64_t>(period_) * step_ns_;
    sr_used.step = static_cast<std::uint64_t>(sr_used.start_ns / step_ns_);
    out.events.push_back("take-off plan " + std::to_string(r.request_id) + " came " + num(ns_to_s(last_state_->sim_time_ns - sr.start_ns), 3) +
                         " s (sim) after its start; the vehicle is still on the pad, so it starts at t = " + num(ns_to_s(sr_used.start_ns), 6) + " s");
  } else if (!lockstep_ && last_state_ && last_state_->sim_time_ns >= sr.start_ns) {
    // Real time: the plan starts in the past. Ask again with twice the lead.
    ++report_.late_plans;
    realtime_lead_s_ *= 2.0;
    out.events.push_back(std::string(to_string(sr.purpose)) + " plan " + std::to_string(r.request_id) + " came " +
                         num(ns_to_s(last_state_->sim_time_ns - sr.start_ns), 3) + " s (sim) after its start; lead now " +
                         num(realtime_lead_s_, 3) + " s (sim)");
    if (report_.late_plans > static_cast<std::uint32_t>(cfg_.mission.plan_retries) + 2)
      return abort("plans keep coming after their start (" + std::to_string(report_.late_plans) + " late)", out);
    const PlantView& now = *last_state_;
    if (sr.purpose == Purpose::Landing && !now.on_ground) {
      // Hold here: the point is named, so that the re-plan below knows where the vehicle will
      // hover (it overshoots it first when it comes from cruise speed).
      desired_ = mode(now.step, now.sim_time_ns, kHold, kPhaseLanding);
      desired_.target_x_m = now.x[sx::X], desired_.target_y_m = now.x[sx::Y];
      hold_point_m_ = {now.x[sx::X], now.x[sx::Y]};
      enter(Phase::Hold, now, "landing plan late; hovering to re-plan", out);
      out.answer = desired_;  // now, not at the next tick
      return;
    }
    std::array<double, 16> x0 = now.x;
    start_search(sr.purpose, now, now.sim_time_ns + s_to_ns(realtime_lead_s_), x0, wall_s, out);
    search_->tf_first = r.times_s.empty() ? search_->tf_first : r.times_s.back();
    return;
  }
  flown_ = r;
  flown_start_ns_ = sr_used.start_ns;
  const std::uint64_t start_step = lockstep_ ? s.step : sr_used.step;
  if (sr.purpose == Purpose::Takeoff) {
    report_.takeoff_plan = r;
    report_.takeoff_plan_start_ns = sr_used.start_ns;
    report_.takeoff_policy_note = sr.note.empty() ? "take-off at the requested tf = " + num(sr.tf_first) + " s: feasible" : sr.note;
    report_.prediction.takeoff_ocp_J = r.energy_J;
    const auto& pr = report_.prediction;
    const std::string verdict = std::string(pr.verdict_ok() ? "within" : "ABOVE") + " the usable " + num(pr.usable_J, 6) + " J";
    out.events.push_back("energy prediction (eq. 28 for the OCPs, EPM for the cruise): " + num(pr.paper_models_J(), 6) + " J, " + verdict +
                         "; eq. 28 throughout: " + num(pr.eq28_only_J(), 6) + " J");
    if (!pr.verdict_ok() && cfg_.mission.energy_verdict == "abort")
      return abort("energy prediction " + num(pr.paper_models_J(), 6) + " J exceeds the usable " + num(pr.usable_J, 6) +
                       " J (mission.energy_verdict = abort)",
                   out);
    desired_ = mode(start_step, sr_used.start_ns, kTrajectory, kPhaseTakeoff);
    desired_.trajectory_request_id = r.request_id;
    desired_.trajectory_start_time_ns = sr_used.start_ns;
    enter(Phase::Takeoff, s, "take-off plan " + std::to_string(r.request_id) + ": " + num(r.energy_J, 7) + " J over " + num(r.times_s.back()) + " s",
          out);
  } else {
    report_.landing_plan = r;
    report_.landing_plan_start_ns = sr_used.start_ns;
    last_replan_ns_ = sr_used.start_ns;
    first_arrival_ns_ = sr_used.start_ns + s_to_ns(r.times_s.back());
    report_.landing_policy_note = sr.note.empty() ? "landing at the requested tf = " + num(sr.tf_first) + " s: feasible" : sr.note;
    desired_ = mode(start_step, sr_used.start_ns, kTrajectory, kPhaseLanding);
    desired_.trajectory_request_id = r.request_id;
    desired_.trajectory_start_time_ns = sr_used.start_ns;
    out.events.push_back("landing plan " + std::to_string(r.request_id) + ": " + num(r.energy_J, 7) + " J over " + num(r.times_s.back()) +
                         " s to the gate " + num(cfg_.mission.landing_gate_height_m) + " m over the pad");
    if (phase_ == Phase::Hold) enter(Phase::Landing, s, "landing plan ready", out);
  }
  if (lockstep_ && deferred_) {
    out.answer = desired_;
    deferred_.reset();
    deferred_state_.reset();
  } else if (!lockstep_) {
    out.answer = desired_;
  }
}

void MissionCore::maybe_replan(const PlantView& s, double wall_s, Output& out) {
  const auto& m = cfg_.mission;
  if (m.landing_replan_period_s <= 0.0 || !flown_ || desired_.mode != kTrajectory || waiting_for_plan() || search_ || after_source_) return;
  // Only from a state that tracks the flown plan (not the hold before a plan arrives).
  if (s.mode != kTrajectory || s.trajectory_request_id != flown_->request_id) return;
  if (s.sim_time_ns - last_replan_ns_ < s_to_ns(m.landing_replan_period_s)) return;
  const double lead = lockstep_ ? 0.0 : realtime_lead_s_;
  const std::int64_t start_ns = s.sim_time_ns + s_to_ns(lead);
  const std::int64_t arrival_ns = flown_start_ns_ + s_to_ns(flown_->times_s.back());
  const double remaining_s = ns_to_s(arrival_ns - start_ns);
  if (remaining_s < m.landing_replan_min_remaining_s) return;
  // A re-solve to the flown plan's arrival can be infeasible: a minimum-energy landing of this
  // drone brakes at full thrust at its end, so a state a little behind the plan cannot make it in
  // time. After failures the arrival may slip.
  const double slipped_s = ns_to_s(arrival_ns - first_arrival_ns_);
  const double horizon_s = remaining_s + std::clamp(m.landing_replan_max_slip_s - slipped_s, 0.0, replan_slip_s_);
  last_replan_ns_ = s.sim_time_ns;
  // Lockstep: from the live state, now (the plant holds this step). Real time: from the state
  // predicted `lead` ahead at constant velocity, when the re-solve will start.
  std::array<double, 16> x0 = s.x;
  x0[sx::X] += s.x[sx::VX] * lead, x0[sx::Y] += s.x[sx::VY] * lead, x0[sx::Z] += s.x[sx::VZ] * lead;
  Search sr{};
  sr.purpose = Purpose::Landing;
  sr.step = lockstep_ ? s.step : static_cast<std::uint64_t>(start_ns / step_ns_);
  sr.start_ns = start_ns;
  sr.x0 = admissible(x0, out);
  const long nodes = std::max(10L, std::lround(m.landing_replan_nodes_per_s * horizon_s));
  PlanRequest q = landing_request(sr, horizon_s, nodes);  // the same arrival time at the gate (or slipped)
  q.replan = true;
  q.warm_start_request_id = flown_->request_id;
  q.warm_start_offset_s = ns_to_s(start_ns - flown_start_ns_) + flown_->times_s.front();
  q.max_iterations = static_cast<std::uint32_t>(m.landing_replan_max_iterations);
  ++report_.replans.requested;
  send(q, wall_s, out);
  if (lockstep_) deferred_ = s.step, deferred_state_ = s;
}

void MissionCore::replan_done(const PlanRequest& req, const PlanReply* r, double wait_wall_s, const std::string& why, Output& out) {
  const auto& m = cfg_.mission;
  auto& st = report_.replans;
  if (r) {
    ++st.answered;
    st.wait_sum_wall_s += wait_wall_s;
    st.wait_max_wall_s = std::max(st.wait_max_wall_s, wait_wall_s);
  }
  // Late: in lockstep the plant held its step, so "late" is what real time would have made of it,
  // a reply slower than the deadline; in real time, a reply after the re-solve's start.
  const bool late = r && (lockstep_ ? wait_wall_s > m.landing_replan_deadline_s : last_state_ && last_state_->sim_time_ns >= req.sim_time_ns);
  const bool ok = r && r->status == PlanStatus::Ok && !r->times_s.empty();
  const std::uint64_t kept = flown_ ? flown_->request_id : 0;
  if (ok && !late && phase_ == Phase::Landing && desired_.mode == kTrajectory) {
    ++st.flown;
    replan_slip_s_ = 0.0;  // its end is the arrival from now on
    for (auto it = report_.plans.rbegin(); it != report_.plans.rend(); ++it)
      if (it->request.request_id == req.request_id) {
        it->flown = true;
        break;
      }
    flown_ = *r;
    flown_start_ns_ = req.sim_time_ns;
    const PlantView s = deferred_state_ ? *deferred_state_ : (last_state_ ? *last_state_ : PlantView{});
    desired_ = mode(lockstep_ ? s.step : req.step, req.sim_time_ns, kTrajectory, kPhaseLanding);
    desired_.trajectory_request_id = r->request_id;
    desired_.trajectory_start_time_ns = req.sim_time_ns;
  } else {
    std::string what;
    if (!r) what = "got no reply (" + why + ")";
    else if (!ok) what = "failed: " + std::string(to_string(r->status)) + " (" + r->reason + ")";
    else if (late) what = "came late: " + num(wait_wall_s, 3) + " s" + (lockstep_ ? " > mission.landing_replan_deadline_s = " + num(m.landing_replan_deadline_s, 3) + " s"
                                                                                 : std::string(" (sim) after its start"));
    else what = "came after the landing plan ended";
    (late && ok ? st.late : st.failed) += 1;
    if (!ok) replan_slip_s_ += m.landing_replan_slip_s;  // the total is capped where it is used
    out.events.push_back("re-solve " + std::to_string(req.request_id) + " " + what + "; the plant keeps tracking plan " + std::to_string(kept));
  }
  if (lockstep_ && deferred_) {
    // The held step's answer. With the old plan kept it is the same command (its id), so the
    // plant does not restart that plan.
    out.answer = desired_;
    out.answer->step = *deferred_;
    out.answer->sim_time_ns = deferred_state_ ? deferred_state_->sim_time_ns : out.answer->sim_time_ns;
    deferred_.reset();
    deferred_state_.reset();
  } else if (!lockstep_) {
    out.answer = desired_;
  }
}

MissionCore::Output MissionCore::on_reply(const PlanReply& r, double wall_s) {
  Output out;
  if (!outstanding_ || outstanding_->request.request_id != r.request_id) return out;  // not ours, or timed out already
  PlanRecord& rec = report_.plans[outstanding_->record];
  rec.status = r.status;
  rec.reason = r.reason;
  rec.energy_J = r.energy_J;
  rec.iterations = r.iterations;
  rec.solve_time_s = r.solve_time_s;
  rec.wait_wall_s = wall_s - outstanding_->sent_wall_s;
  rec.answered = true;
  report_.plan_wait_wall_s += rec.wait_wall_s;
  const PlanRequest req = outstanding_->request;
  const Outstanding o = *outstanding_;
  outstanding_.reset();
  out.events.push_back("reply " + std::to_string(r.request_id) + ": " + to_string(r.status) + " (" + r.reason + "), " + num(r.energy_J, 7) +
                       " J, " + std::to_string(r.iterations) + " iterations, solve " + num(r.solve_time_s, 3) + " s, waited " +
                       num(rec.wait_wall_s, 3) + " s");
  if (done_) return out;
  if (req.replan) {
    replan_done(req, &r, rec.wait_wall_s, "", out);
    return out;
  }
  if (r.status == PlanStatus::Busy) {  // the optimizer's state, not the request's fault: the same request later
    send_later(o, true, wall_s, "the optimizer is busy (" + r.reason + ")", out);
    return out;
  }
  optimizer_wait_since_.reset();
  if (req.warm_source && after_source_) {
    send_after_source(&r, wall_s, out);
    return out;
  }
  if (req.purpose == Purpose::Prediction) {
    finish_prediction(&r);
    if (r.status != PlanStatus::Ok) out.events.push_back("the prediction's landing plan failed; the prediction leaves the landing out");
    const PlantView s = deferred_state_ ? *deferred_state_ : *last_state_;
    start_search(Purpose::Takeoff, s, lockstep_ ? s.sim_time_ns : s.sim_time_ns + s_to_ns(realtime_lead_s_), s.x, wall_s, out);
    return out;
  }
  if (search_) search_reply(r, wall_s, out);
  out.done = done_;
  return out;
}

MissionCore::Output MissionCore::on_plant_ended(const std::string& why) {
  Output out;
  if (done_) return out;
  abort("the plant ended before the mission: " + why, out);
  return out;
}

void MissionCore::send_later(const Outstanding& o, bool busy, double wall_s, const std::string& why, Output& out) {
  if (!optimizer_wait_since_) {
    optimizer_wait_since_ = wall_s;
    busy_backoff_s_ = cfg_.mission.plan_busy_backoff_s;
  }
  const double at = busy ? wall_s + busy_backoff_s_ : wall_s;
  out.events.push_back("request " + std::to_string(o.request.request_id) + ": " + why + "; " +
                       (busy ? "re-sending it in " + num(busy_backoff_s_, 3) + " s" : std::string("re-sending it once an optimizer is back")) +
                       " (mission.optimizer_wait_s = " + num(cfg_.mission.optimizer_wait_s) + " s)");
  if (busy) busy_backoff_s_ = std::min(2.0 * busy_backoff_s_, kMaxBusyBackoffS);
  pending_ = Pending{o.request, o.attempt + 1, busy, at};
}

MissionCore::Outstanding MissionCore::close_outstanding_as_timeout(const std::string& reason, double wall_s) {
  PlanRecord& rec = report_.plans[outstanding_->record];
  rec.status = PlanStatus::Timeout;
  rec.reason = reason;
  rec.wait_wall_s = wall_s - outstanding_->sent_wall_s;
  report_.plan_wait_wall_s += rec.wait_wall_s;
  const Outstanding o = *outstanding_;
  outstanding_.reset();
  return o;
}

MissionCore::Output MissionCore::on_optimizer_lost(const std::string& why, double wall_s) {
  Output out;
  if (!outstanding_ || done_) return out;
  const Outstanding o = close_outstanding_as_timeout(why, wall_s);
  if (o.request.replan) {
    replan_done(o.request, nullptr, wall_s - o.sent_wall_s, why, out);  // a re-solve is never re-sent: the flown plan stays
    return out;
  }
  send_later(o, false, wall_s, why, out);
  return out;
}

MissionCore::Output MissionCore::on_optimizer_back(double wall_s) {
  Output out;
  if (!pending_ || pending_->busy || done_) return out;
  const Pending p = *pending_;
  pending_.reset();
  out.events.push_back("a trajectory optimizer is back after " + num(wall_s - optimizer_wait_since_.value_or(wall_s), 3) + " s");
  if (p.request.warm_start_request_id != 0 && !p.request.warm_source) {
    // The optimizer back may be a new instance, which holds no earlier solution: solving this
    // request cold would fly another (if nearby) optimum than the uninterrupted flight. So its warm
    // start's source goes first, unchanged (the same solution, bit for bit), then this request from it.
    for (const auto& rec : report_.plans)
      if (rec.request.request_id == p.request.warm_start_request_id) {
        PlanRequest src = rec.request;
        src.warm_source = true;
        after_source_ = p;
        out.events.push_back("request " + std::to_string(p.request.request_id) + " starts from request " + std::to_string(src.request_id) +
                             "'s solution: solving that again first");
        send(src, wall_s, out);
        return out;
      }
  }
  send(p.request, wall_s, out, p.attempt);
  return out;
}

void MissionCore::send_after_source(const PlanReply* source, double wall_s, Output& out) {
  Pending dep = *after_source_;
  after_source_.reset();
  const bool ok = source && source->status == PlanStatus::Ok;
  dep.request.warm_start_request_id = ok ? source->request_id : 0;
  if (!ok) out.events.push_back("the warm start's source failed again; request sent cold");
  send(dep.request, wall_s, out, dep.attempt);
}

MissionCore::Output MissionCore::on_wall_clock(double wall_s) {
  if (done_) return {};
  if (pending_) {
    Output out;
    if (wall_s - optimizer_wait_since_.value_or(wall_s) > cfg_.mission.optimizer_wait_s) {
      const Pending p = *pending_;
      pending_.reset();
      abort(std::string(p.busy ? "the trajectory optimizer stayed busy" : "no trajectory optimizer came back") + " for the " +
                to_string(p.request.purpose) + " request " + std::to_string(p.request.request_id) + " within mission.optimizer_wait_s = " +
                num(cfg_.mission.optimizer_wait_s) + " s",
            out);
    } else if (pending_->busy && wall_s >= pending_->resend_wall_s) {
      const Pending p = *pending_;
      pending_.reset();
      send(p.request, wall_s, out, p.attempt);
    }
    return out;
  }
  if (!outstanding_) return {};
  if (wall_s - outstanding_->sent_wall_s < cfg_.mission.plan_timeout_s) return {};
  return on_wall_clock_impl(wall_s, "no reply within " + num(cfg_.mission.plan_timeout_s) + " s");
}

MissionCore::Output MissionCore::on_wall_clock_impl(double wall_s, const std::string& reason) {
  Output out;
  const Outstanding o = close_outstanding_as_timeout(reason, wall_s);
  if (o.request.replan) {
    replan_done(o.request, nullptr, wall_s - o.sent_wall_s, reason, out);
    return out;
  }
  if (o.attempt < cfg_.mission.plan_retries) {
    out.events.push_back("request " + std::to_string(o.request.request_id) + " failed after " + num(wall_s - o.sent_wall_s, 3) + " s (" + reason +
                         "); retrying");
    send(o.request, wall_s, out, o.attempt + 1);
    return out;
  }
  const std::string why = "no reply from the trajectory optimizer to the " + std::string(to_string(o.request.purpose)) + " request " +
                          std::to_string(o.request.request_id) + " (" + reason + "; " + std::to_string(o.attempt + 1) + " attempts)";
  if (o.request.warm_source && after_source_) {
    out.events.push_back(why);
    send_after_source(nullptr, wall_s, out);
    return out;
  }
  if (o.request.purpose == Purpose::Prediction) {
    out.events.push_back(why + "; the prediction leaves the landing out");
    finish_prediction(nullptr);
    const PlantView s = deferred_state_ ? *deferred_state_ : *last_state_;
    start_search(Purpose::Takeoff, s, lockstep_ ? s.sim_time_ns : s.sim_time_ns + s_to_ns(realtime_lead_s_), s.x, wall_s, out);
    return out;
  }
  abort(why, out);
  return out;
}

MissionCore::Output MissionCore::on_energy(const EnergyView& e) {
  Output out;
  if (!energy_ || e.step >= energy_->step) energy_ = e;
  if (final_pending_ && deferred_ && e.step >= *deferred_) {
    final_pending_ = false;
    finish(out);
  }
  return out;
}

void MissionCore::abort(const std::string& why, Output& out) {
  const PlantView s = deferred_state_ ? *deferred_state_ : (last_state_ ? *last_state_ : PlantView{});
  search_.reset();
  outstanding_.reset();
  pending_.reset();
  desired_ = hold_or_idle(s);
  enter(Phase::Aborted, s, why, out);
  report_.end_phase = Phase::Aborted;
  report_.end_reason = why;
  aborted_code_ = exit_code::kMissionAborted;
  if (!report_.phases.empty()) close_phase(s);
  report_.final_step = s.step;
  report_.final_plant_energy_J = s.energy_cvode_eq28_J;
  if (energy_) report_.final_energy = energy_;
  done_ = true;
  out.done = true;
  if (deferred_) {
    out.answer = desired_;
    out.answer->step = s.step, out.answer->sim_time_ns = s.sim_time_ns;
    deferred_.reset();
    deferred_state_.reset();
  }
}

void MissionCore::finish(Output& out) {
  const PlantView& s = *last_state_;
  close_phase(s);
  report_.end_phase = Phase::Landed;
  report_.end_reason = report_.touchdown_within_limits
                            ? "landed"
                            : "landed outside the limits: " + num(report_.touchdown_position_error_m, 3) + " m from the pad, " +
                                  num(report_.touchdown_vertical_speed_mps, 3) + " m/s down" +
                                  (report_.first_impact_distance_m > cfg_.mission.touchdown_max_error_m
                                       ? ", first impact " + num(report_.first_impact_distance_m, 4) + " m from the pad"
                                       : std::string()) +
                                  " (mission.touchdown_max_error_m " +
                                  num(cfg_.mission.touchdown_max_error_m, 3) + " m, touchdown_max_vertical_speed_mps " +
                                  num(cfg_.mission.touchdown_max_vertical_speed_mps, 3) + " m/s)";
  report_.final_step = s.step;
  report_.final_plant_energy_J = s.energy_cvode_eq28_J;
  report_.final_energy = energy_;
  out.events.push_back("mission complete at step " + std::to_string(s.step) + " (t = " + num(ns_to_s(s.sim_time_ns), 6) +
                       " s): eq. 28 energy " + num(s.energy_cvode_eq28_J, 8) + " J (plant), " +
                       (energy_ ? num(energy_->energy_eq28_J, 8) : std::string("?")) + " J (monitor)");
  done_ = true;
  out.done = true;
  desired_.step = s.step, desired_.sim_time_ns = s.sim_time_ns;
  out.answer = desired_;
  deferred_.reset();
  deferred_state_.reset();
}

}  // namespace ecoflight::mission
