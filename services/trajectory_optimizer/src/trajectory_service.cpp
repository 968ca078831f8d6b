#include "ecoflight/trajopt/trajectory_service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ecoflight::trajopt {

namespace {

constexpr const char* kStateNames[sx::kSize] = {"x",   "y",     "z",   "vx",      "vy",        "vz",      "phi", "theta",
                                                "psi", "phi_dot", "theta_dot", "psi_dot", "w1",  "w2",    "w3",  "w4"};

std::string num(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

ReplyStatus status_of(const Solution& s) {
  if (s.success) return ReplyStatus::Ok;
  if (s.status_text == "Maximum_Iterations_Exceeded" || s.status_text == "Maximum_CpuTime_Exceeded")
    return ReplyStatus::MaxIterations;
  if (s.status_text == "Infeasible_Problem_Detected") return ReplyStatus::Infeasible;
  return ReplyStatus::Error;
}

ServiceReply reply_header(const ServiceRequest& r) {
  ServiceReply out;
  out.vehicle_id = r.vehicle_id;
  out.sim_time_ns = r.sim_time_ns;
  out.step = r.step;
  out.request_id = r.request_id;
  out.correlation_token = r.correlation_token;
  out.has_correlation_token = r.has_correlation_token;
  return out;
}

}  // namespace

const char* to_string(ReplyStatus s) {
  switch (s) {
    case ReplyStatus::Ok: return "OK";
    case ReplyStatus::MaxIterations: return "MAX_ITERATIONS";
    case ReplyStatus::Infeasible: return "INFEASIBLE";
    case ReplyStatus::InvalidRequest: return "INVALID_REQUEST";
    case ReplyStatus::Error: return "ERROR";
    case ReplyStatus::Busy: return "BUSY";
  }
  return "?";
}

TrajectoryService::TrajectoryService(Config config) : config_(std::move(config)) {
  validate_config(config_);
}

void TrajectoryService::validate_config(const Config& c) {
  ecoflight::validate(c);
  // Fails early on a bad optimizer.ipopt.options string (ConfigError).
  const TrajectoryOptimizer probe(Vehicle::from(c.params), c.optimizer);
  (void)probe;
}

std::optional<std::string> TrajectoryService::validate(const ServiceRequest& r) const {
  auto sized = [](const char* name, std::size_t got) -> std::optional<std::string> {
    if (got == static_cast<std::size_t>(sx::kSize)) return std::nullopt;
    return std::string(name) + " has " + std::to_string(got) + " entries, expected 16";
  };
  if (auto e = sized("x0", r.x0.size())) return e;
  if (auto e = sized("xf", r.xf.size())) return e;
  if (auto e = sized("xf_free", r.xf_free.size())) return e;
  for (int i = 0; i < sx::kSize; ++i)
    if (!std::isfinite(r.x0[static_cast<std::size_t>(i)]))
      return "x0[" + std::to_string(i) + "] (" + kStateNames[i] + ") is not finite: " + num(r.x0[static_cast<std::size_t>(i)]);
  for (int i = 0; i < sx::kSize; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!r.xf_free[k] && !std::isfinite(r.xf[k]))
      return "xf[" + std::to_string(i) + "] (" + kStateNames[i] + ") is not finite: " + num(r.xf[k]) +
             " (set xf_free to leave it free)";
  }
  if (!std::isfinite(r.tf_s)) return "tf_s is not finite: " + num(r.tf_s);
  if (r.tf_s <= 0.0) return "tf_s must be > 0, got " + num(r.tf_s);
  if (r.nodes < kMinNodes || r.nodes > kMaxNodes)
    return "nodes must be in [" + std::to_string(kMinNodes) + ", " + std::to_string(kMaxNodes) + "], got " +
           std::to_string(r.nodes);
  if (!std::isfinite(r.incentive_decay_rate_pm2))
    return "incentive_decay_rate_pm2 is not finite: " + num(r.incentive_decay_rate_pm2);
  if (!std::isfinite(r.mass_override_kg)) return "mass_override_kg is not finite: " + num(r.mass_override_kg);
  if (!std::isfinite(r.warm_start_offset_s) || r.warm_start_offset_s < 0.0)
    return "warm_start_offset_s must be finite and >= 0, got " + num(r.warm_start_offset_s);
  for (int i = 0; i < 3; ++i) {
    const double w = r.wind_mps[static_cast<std::size_t>(i)];
    if (!std::isfinite(w) || std::abs(w) > kMaxAirspeed_mps)
      return "wind_mps[" + std::to_string(i) + "] must be finite and within +-" + num(kMaxAirspeed_mps) + " m/s, got " + num(w);
  }
  if (r.motor_windows.size() > kMaxMotorWindows)
    return "motor_speed_windows has " + std::to_string(r.motor_windows.size()) + " entries, at most " + std::to_string(kMaxMotorWindows);
  if (!r.motor_windows.empty()) {
    const Problem p = problem_of(r);  // x0, xf and tf are valid here
    for (std::size_t i = 0; i < p.motor_windows.size(); ++i)
      if (const auto e = motor_window_error(p.motor_windows[i], p)) return "motor_speed_windows[" + std::to_string(i) + "]: " + *e;
  }
  if (r.landing_incentive)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(r.destination_m[static_cast<std::size_t>(i)]))
        return "destination_m[" + std::to_string(i) + "] is not finite (needed by the landing incentive)";
  const Config cfg = config_of(r);
  if (r.mass_override_kg > 0.0 && !(cfg.params.drone.body.mass_kg > 0.0))
    return "mass_override_kg " + num(r.mass_override_kg) + " leaves no positive body mass (battery + payload " +
           num(r.mass_override_kg - cfg.params.drone.body.mass_kg) + " kg)";
  const double w_max = cfg.params.motor.max_speed_radps;
  const double tilt = cfg.optimizer.max_tilt_rad;
  const bool box = cfg.optimizer.tilt_constraint != "total_tilt";
  auto bounds = [&](const char* name, const std::vector<double>& x, const std::vector<bool>* free) -> std::optional<std::string> {
    auto fixed = [&](int i) { return !free || !(*free)[static_cast<std::size_t>(i)]; };
    auto at = [&](int i) { return x[static_cast<std::size_t>(i)]; };
    if (fixed(sx::Z) && at(sx::Z) < 0.0) return std::string(name) + ": z = " + num(at(sx::Z)) + " m is below the ground (z >= 0)";
    for (int i = sx::W1; i <= sx::W4; ++i)
      if (fixed(i) && (at(i) < 0.0 || at(i) > w_max))
        return std::string(name) + ": motor speed " + kStateNames[i] + " = " + num(at(i)) + " rad/s outside [0, " + num(w_max) +
               "] (omega_max)";
    if (box) {
      for (int i : {sx::PHI, sx::THETA})
        if (fixed(i) && std::abs(at(i)) > tilt + 1e-12)
          return std::string(name) + ": |" + kStateNames[i] + "| = " + num(std::abs(at(i))) + " rad > max tilt " + num(tilt) +
                 " rad (pi/10)";
    } else if (fixed(sx::PHI) && fixed(sx::THETA) &&
               std::cos(at(sx::PHI)) * std::cos(at(sx::THETA)) < std::cos(tilt) - 1e-12) {
      return std::string(name) + ": total tilt acos(cos phi cos theta) = " +
             num(std::acos(std::cos(at(sx::PHI)) * std::cos(at(sx::THETA)))) + " rad > max tilt " + num(tilt) + " rad";
    }
    return std::nullopt;
  };
  if (auto e = bounds("x0", r.x0, nullptr)) return e;
  if (auto e = bounds("xf", r.xf, &r.xf_free)) return e;
  return std::nullopt;
}

Config TrajectoryService::config_of(const ServiceRequest& r) const {
  Config c = config_;
  if (r.mass_override_kg > 0.0) {
    auto& d = c.params.drone;
    d.body.mass_kg = r.mass_override_kg - d.battery.mass_kg - d.payload.mass_kg;
  }
  if (r.incentive_decay_rate_pm2 > 0.0) c.params.landing.incentive_decay_rate_pm2 = r.incentive_decay_rate_pm2;
  if (r.max_iterations > 0)
    c.optimizer.ipopt.max_iter = std::min(c.optimizer.ipopt.max_iter, static_cast<int>(std::min<std::uint32_t>(r.max_iterations, 1u << 30)));
  return c;
}

std::shared_ptr<const Solution> TrajectoryService::kept_solution(std::uint32_t vehicle_id, std::uint64_t request_id) const {
  const std::lock_guard<std::mutex> lock(kept_mutex_);
  for (const auto& [key, sol] : kept_)
    if (key.first == vehicle_id && key.second == request_id) return sol;
  return nullptr;
}

bool TrajectoryService::holds_solution(std::uint32_t vehicle_id, std::uint64_t request_id) const {
  return kept_solution(vehicle_id, request_id) != nullptr;
}

void TrajectoryService::keep_solution(std::uint32_t vehicle_id, std::uint64_t request_id, Solution s) const {
  auto sol = std::make_shared<const Solution>(std::move(s));
  const std::lock_guard<std::mutex> lock(kept_mutex_);
  std::erase_if(kept_, [&](const auto& e) { return e.first.first == vehicle_id && e.first.second == request_id; });
  kept_.emplace_back(std::make_pair(vehicle_id, request_id), std::move(sol));
  while (kept_.size() > kWarmStartsKept) kept_.pop_front();
}

Problem TrajectoryService::problem_of(const ServiceRequest& r) const {
  Problem p;
  for (int i = 0; i < sx::kSize; ++i) {
    const auto k = static_cast<std::size_t>(i);
    p.x0[i] = r.x0.at(k);
    p.xf[i] = r.xf_free.at(k) ? std::numeric_limits<double>::quiet_NaN() : r.xf.at(k);
  }
  p.tf_s = r.tf_s;
  p.nodes = static_cast<int>(r.nodes);
  p.landing_incentive = r.landing_incentive;
  if (r.landing_incentive) p.destination_m = Eigen::Vector3d(r.destination_m[0], r.destination_m[1], r.destination_m[2]);
  p.wind_mps = Eigen::Vector3d(r.wind_mps[0], r.wind_mps[1], r.wind_mps[2]);
  p.motor_windows = r.motor_windows;
  return p;
}

ServiceReply TrajectoryService::handle(const ServiceRequest& r, const std::function<void(const ServiceProgress&)>& progress) const {
  ServiceReply out = reply_header(r);
  if (auto reason = validate(r)) {
    out.status = ReplyStatus::InvalidRequest;
    out.reason = *reason;
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const Config cfg = config_of(r);
    const TrajectoryOptimizer opt(Vehicle::from(cfg.params), cfg.optimizer);
    ProgressCallback cb;
    if (progress)
      cb = [&](const Progress& p) { progress(ServiceProgress{r.request_id, r.vehicle_id, p.iteration, p.objective, p.inf_pr, p.inf_du}); };
    const Problem problem = problem_of(r);
    WarmStart warm{};
    std::string start_note;
    std::shared_ptr<const Solution> previous;
    if (r.warm_start_request_id != 0) {
      previous = kept_solution(r.vehicle_id, r.warm_start_request_id);
      if (previous) {
        warm.previous = previous.get();
        warm.time_offset_s = r.warm_start_offset_s;
        // The earlier point is not optimal here (another grid, another x0): restart the barrier at
        // the coarse start's 1e-4. Measured on the mission's landing from its prediction (same grid,
        // x0 0.6 m and a cruise's speed apart): 1e-6 0.352 s, 1e-5 0.46 s, 1e-4 0.307 s, 1e-3 0.40 s.
        warm.mu_init = kCoarseStartMuInit;
        start_note = " (warm start from request " + std::to_string(r.warm_start_request_id) + " at +" + num(r.warm_start_offset_s) + " s)";
      } else {
        start_note = " (warm start from request " + std::to_string(r.warm_start_request_id) + " not held: solved cold)";
      }
    }
    Solution s;
    if (r.multi_start) {
      MultiStartResult ms = opt.solve_multi_start(problem, warm, cb);
      out.starts = ms.starts;
      out.best_start = ms.best_index;
      double time_s = 0.0;
      int iterations = 0;
      for (const StartOutcome& o : ms.starts) time_s += o.solve_time_s, iterations += o.iterations;
      s = std::move(ms.best);
      s.solve_time_s = time_s;  // the reply's time and iterations are those of all the starts
      s.iterations = iterations;
      start_note += ms.best_index >= 0 ? " (multi-start: best of " + std::to_string(ms.starts.size()) + " starts: " +
                                             ms.starts[static_cast<std::size_t>(ms.best_index)].name + ")"
                                       : " (multi-start: no start converged)";
    } else {
      s = opt.solve(problem, warm, cb);
    }
    out.status = status_of(s);
    out.energy_J = s.energy_J;
    out.iterations = static_cast<std::uint32_t>(std::max(s.iterations, 0));
    out.solve_time_s = s.solve_time_s;
    out.reason = s.status_text + start_note;
    if (!s.success)
      out.reason = "Ipopt: " + s.status_text + " after " + std::to_string(s.iterations) + " iterations (max defect " + num(s.max_defect) +
                   "; states are the last iterate)" + start_note;
    out.node_times_s = s.t_s;
    out.states.reserve(s.x.size());
    out.controls.reserve(s.u.size());
    for (const auto& x : s.x) {
      std::array<double, 16> a{};
      for (int i = 0; i < sx::kSize; ++i) a[static_cast<std::size_t>(i)] = x[i];
      out.states.push_back(a);
    }
    for (const auto& u : s.u) {
      std::array<double, 4> a{};
      for (int i = 0; i < 4; ++i) a[static_cast<std::size_t>(i)] = u[i];
      out.controls.push_back(a);
    }
    if (s.success && r.request_id != 0) keep_solution(r.vehicle_id, r.request_id, std::move(s));
  } catch (const std::invalid_argument& e) {
    out.status = ReplyStatus::InvalidRequest;
    out.reason = e.what();
  } catch (const std::exception& e) {
    out.status = ReplyStatus::Error;
    out.reason = std::string("solver failure: ") + e.what();
  } catch (...) {
    out.status = ReplyStatus::Error;
    out.reason = "solver failure: unknown exception";
  }
  if (out.solve_time_s == 0.0 && out.status != ReplyStatus::InvalidRequest)
    out.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// ------------------------------------------------------------------------------------ queue

RequestQueue::RequestQueue(const TrajectoryService& service, ReplyFn on_reply, ProgressFn on_progress, StateFn on_state,
                           std::size_t capacity)
    : service_(service),
      on_reply_(std::move(on_reply)),
      on_progress_(std::move(on_progress)),
      on_state_(std::move(on_state)),
      capacity_(capacity) {
  worker_ = std::thread([this] { run(); });
}

RequestQueue::~RequestQueue() { stop(); }

void RequestQueue::deliver(const ServiceReply& r) {
  {
    std::lock_guard lock(reply_mutex_);
    if (on_reply_) on_reply_(r);
  }
  std::lock_guard lock(mutex_);
  ++answered_;
  cv_.notify_all();
}

bool RequestQueue::submit(ServiceRequest r) {
  std::string refusal;
  {
    std::lock_guard lock(mutex_);
    if (stop_)
      refusal = "service stopping";
    else if (queue_.size() >= capacity_)
      refusal = "queue full (" + std::to_string(capacity_) + " requests waiting)";
    else {
      queue_.push_back(std::move(r));
      cv_.notify_all();
      return true;
    }
  }
  ServiceReply out = reply_header(r);
  out.status = ReplyStatus::Busy;  // the service's state, not the request's fault: retry later
  out.reason = refusal;
  deliver(out);
  return false;
}

std::size_t RequestQueue::waiting() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

std::size_t RequestQueue::answered() const {
  std::lock_guard lock(mutex_);
  return answered_;
}

bool RequestQueue::wait_idle(double timeout_s) const {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return queue_.empty() && !busy_; });
}

void RequestQueue::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stop_ && !worker_.joinable()) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void RequestQueue::run() {
  for (;;) {
    ServiceRequest r;
    std::size_t left = 0;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) break;
      r = std::move(queue_.front());
      queue_.pop_front();
      left = queue_.size();
      busy_ = true;
    }
    if (on_state_) on_state_(&r, left);
    const ServiceReply reply = service_.handle(r, on_progress_);
    deliver(reply);
    bool idle = false;
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
      idle = queue_.empty();
      cv_.notify_all();
    }
    if (idle && on_state_) on_state_(nullptr, 0);
  }
  // Stopping: whatever still waits gets an answer, not silence.
  std::deque<ServiceRequest> rest;
  {
    std::lock_guard lock(mutex_);
    rest.swap(queue_);
  }
  for (const auto& r : rest) {
    ServiceReply out = reply_header(r);
    out.status = ReplyStatus::Busy;
    out.reason = "service stopping";
    deliver(out);
  }
  std::lock_guard lock(mutex_);
  busy_ = false;
  cv_.notify_all();
}

// ------------------------------------------------------------------------------------ ledger

namespace {
std::array<std::uint8_t, 16> client_of(const std::array<std::uint8_t, 24>& token, bool has_token) {
  std::array<std::uint8_t, 16> c{};
  if (has_token) std::copy(token.begin(), token.begin() + 16, c.begin());
  return c;
}
}  // namespace

RequestLedger::Key RequestLedger::key_of(const ServiceRequest& r) {
  return {client_of(r.correlation_token, r.has_correlation_token), r.request_id};
}
RequestLedger::Key RequestLedger::key_of(const ServiceReply& r) {
  return {client_of(r.correlation_token, r.has_correlation_token), r.request_id};
}

RequestLedger::Seen RequestLedger::receive(const ServiceRequest& r) {
  std::lock_guard lock(mutex_);
  auto [it, inserted] = entries_.try_emplace(key_of(r));
  if (inserted) return Seen::New;
  return it->second ? Seen::Answered : Seen::Pending;
}

void RequestLedger::answered(const ServiceReply& r) {
  std::lock_guard lock(mutex_);
  const Key k = key_of(r);
  auto it = entries_.find(k);
  if (r.status == ReplyStatus::Busy) {
    if (it != entries_.end() && !it->second) entries_.erase(it);
    return;
  }
  if (it == entries_.end()) it = entries_.emplace(k, std::nullopt).first;
  if (!it->second) answered_order_.push_back(k);
  it->second = r;
  while (answered_order_.size() > kept_) {
    entries_.erase(answered_order_.front());
    answered_order_.pop_front();
  }
}

std::optional<ServiceReply> RequestLedger::reply_of(const ServiceRequest& r) const {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(key_of(r));
  if (it == entries_.end()) return std::nullopt;
  return it->second;
}

std::size_t RequestLedger::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

// ------------------------------------------------------------------------------------ helpers

bool parse_state_list(const std::string& text, QuadState<double>& x, std::string& err) {
  std::stringstream ss(text);
  std::string cell;
  int i = 0;
  while (std::getline(ss, cell, ',')) {
    if (i >= sx::kSize) {
      err = "more than 16 values";
      return false;
    }
    if (cell == "free" || cell == "nan") {
      x[i++] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    try {
      std::size_t used = 0;
      x[i] = std::stod(cell, &used);
      if (used != cell.size()) throw std::invalid_argument(cell);
    } catch (const std::exception&) {
      err = "not a number: '" + cell + "'";
      return false;
    }
    ++i;
  }
  if (i != sx::kSize) {
    err = "expected 16 comma-separated values, got " + std::to_string(i);
    return false;
  }
  return true;
}

Solution to_solution(const ServiceReply& r) {
  Solution s;
  s.success = r.status == ReplyStatus::Ok;
  s.status_text = r.reason;
  s.iterations = static_cast<int>(r.iterations);
  s.energy_J = r.energy_J;
  s.solve_time_s = r.solve_time_s;
  s.t_s = r.node_times_s;
  for (const auto& a : r.states) {
    QuadState<double> x;
    for (int i = 0; i < sx::kSize; ++i) x[i] = a[static_cast<std::size_t>(i)];
    s.x.push_back(x);
  }
  for (const auto& a : r.controls) {
    QuadInput<double> u;
    for (int i = 0; i < 4; ++i) u[i] = a[static_cast<std::size_t>(i)];
    s.u.push_back(u);
  }
  return s;
}

}  // namespace ecoflight::trajopt
