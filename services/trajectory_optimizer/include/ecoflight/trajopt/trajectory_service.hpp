// The on-demand trajectory-optimizer service (issue 4, "The service") without DDS: request
// validation, solving with TrajectoryOptimizer, the reply, and a FIFO queue served by one worker
// thread. services/trajectory_optimizer/src/service_main.cpp moves these structs to and from the
// IDL types TrajectoryRequest / TrajectoryReply.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"

namespace ecoflight::trajopt {

/// Mirrors ecoflight::TrajectoryRequest. The arrays are vectors so that a wrong size can be
/// represented (over DDS the IDL's fixed arrays make that impossible, but the core checks it).
struct ServiceRequest {
  std::uint32_t vehicle_id = 0;
  std::int64_t sim_time_ns = 0;
  std::uint64_t step = 0;
  std::uint64_t request_id = 0;
  /// Opaque to the core, copied into the reply: the transport's identity of the request sample
  /// (the DDS layer puts the SampleIdentity here and answers with related_sample_identity).
  std::array<std::uint8_t, 24> correlation_token{};
  bool has_correlation_token = false;
  std::vector<double> x0;         // 16 states, all fixed
  std::vector<double> xf;         // 16 states; entries with xf_free[i] are ignored
  std::vector<bool> xf_free;      // 16 flags
  double tf_s = 0.0;
  std::int64_t nodes = 0;         // N, must be in [kMinNodes, kMaxNodes]
  bool landing_incentive = false;
  double incentive_decay_rate_pm2 = 0.0;  // <= 0: the configured k
  std::array<double, 3> destination_m{};  // eq. (17) destination (used with the incentive)
  double mass_override_kg = 0.0;          // <= 0: the configured mass
  /// 0: cold start. Else an earlier request (same vehicle) whose solution is kept: its time
  /// `warm_start_offset_s` becomes t = 0 (a shifted re-solve, or a finer grid from a probe).
  std::uint64_t warm_start_request_id = 0;
  double warm_start_offset_s = 0.0;       // [s] >= 0
  std::uint32_t max_iterations = 0;       // 0: optimizer.ipopt.max_iter; else min(it, this)
  std::array<double, 3> wind_mps{};       // steady wind the plan assumes, earth frame [m/s]
  std::vector<MotorSpeedWindow> motor_windows;  // at most kMaxMotorWindows (the IDL's bound)
  bool multi_start = false;               // TrajectoryOptimizer::solve_multi_start, keep the best
};

/// = IDL TrajectoryStatus (same order; new values go last). InvalidRequest is the request's fault,
/// Busy the service's state (queue full, stopping): the same request may succeed later.
enum class ReplyStatus : int { Ok = 0, MaxIterations, Infeasible, InvalidRequest, Error, Busy };
const char* to_string(ReplyStatus s);

/// Mirrors ecoflight::TrajectoryReply.
struct ServiceReply {
  std::uint32_t vehicle_id = 0;
  std::int64_t sim_time_ns = 0;
  std::uint64_t step = 0;
  std::uint64_t request_id = 0;
  std::array<std::uint8_t, 24> correlation_token{};  // the request's, unchanged
  bool has_correlation_token = false;
  ReplyStatus status = ReplyStatus::Error;
  std::string reason;        // Ipopt's status text (and context), or the rejection reason
  double energy_J = 0.0;
  std::uint32_t iterations = 0;
  double solve_time_s = 0.0;
  std::vector<double> node_times_s;
  std::vector<std::array<double, 16>> states;
  std::vector<std::array<double, 4>> controls;
  std::vector<StartOutcome> starts;  // multi-start: every start (empty otherwise)
  std::int32_t best_start = -1;      // index into starts of the solution returned
};

/// Progress of the request being solved (one Ipopt iteration).
struct ServiceProgress {
  std::uint64_t request_id;
  std::uint32_t vehicle_id;
  int iteration;
  double objective_J;
  double inf_pr;
  double inf_du;
};

class TrajectoryService {
 public:
  static constexpr std::int64_t kMinNodes = 3;
  static constexpr std::int64_t kMaxNodes = 20000;
  static constexpr std::size_t kMaxMotorWindows = 8;  // IDL: sequence<MotorSpeedWindow, 8>

  /// `config`: vehicle parameters and the optimizer section (every request starts from them).
  /// Throws ConfigError if the optimizer section is invalid.
  explicit TrajectoryService(Config config);

  /// Empty when the request is valid, else a human-readable reason.
  std::optional<std::string> validate(const ServiceRequest& r) const;

  /// Validates, solves and fills the reply (synchronously, on the caller's thread). Never throws:
  /// a rejected request is InvalidRequest, a solver exception is Error, both with the reason.
  ServiceReply handle(const ServiceRequest& r, const std::function<void(const ServiceProgress&)>& progress = {}) const;

  /// The problem a valid request describes, and the config it is solved with (mass and k applied).
  Problem problem_of(const ServiceRequest& r) const;
  Config config_of(const ServiceRequest& r) const;

  const Config& config() const { return config_; }

  /// Successful solutions kept for warm starts (per service, the newest first out last).
  static constexpr std::size_t kWarmStartsKept = 8;
  /// Whether the solution of (vehicle, request id) is held for a warm start.
  bool holds_solution(std::uint32_t vehicle_id, std::uint64_t request_id) const;

 private:
  static void validate_config(const Config& c);
  std::shared_ptr<const Solution> kept_solution(std::uint32_t vehicle_id, std::uint64_t request_id) const;
  void keep_solution(std::uint32_t vehicle_id, std::uint64_t request_id, Solution s) const;

  Config config_;
  mutable std::mutex kept_mutex_;  // handle() may run on several threads
  mutable std::deque<std::pair<std::pair<std::uint32_t, std::uint64_t>, std::shared_ptr<const Solution>>> kept_;
};

/// A FIFO of requests solved one at a time by one worker thread. Callbacks run on the worker.
class RequestQueue {
 public:
  using ReplyFn = std::function<void(const ServiceReply&)>;
  using ProgressFn = std::function<void(const ServiceProgress&)>;
  /// Called on the worker when it starts a request (`queued` = requests still waiting) and when it
  /// becomes idle (`request` = nullptr).
  using StateFn = std::function<void(const ServiceRequest* request, std::size_t queued)>;

  /// `capacity`: waiting requests beyond it are answered at once with Busy ("queue full").
  RequestQueue(const TrajectoryService& service, ReplyFn on_reply, ProgressFn on_progress = {}, StateFn on_state = {},
               std::size_t capacity = 64);
  ~RequestQueue();  // stop()
  RequestQueue(const RequestQueue&) = delete;
  RequestQueue& operator=(const RequestQueue&) = delete;

  /// Queues `r` (thread-safe). Returns false if it was refused (queue full or stopped); the refusal
  /// reply has then been delivered through on_reply already, on the caller's thread.
  bool submit(ServiceRequest r);
  /// Requests waiting (not counting the one being solved).
  std::size_t waiting() const;
  /// Replies delivered so far.
  std::size_t answered() const;
  /// Blocks until the queue is empty and the worker idle, at most timeout_s. True if idle.
  bool wait_idle(double timeout_s) const;
  /// Finishes the request being solved, answers the waiting ones with Busy ("service stopping")
  /// and joins the worker.
  void stop();

 private:
  void run();
  void deliver(const ServiceReply& r);

  const TrajectoryService& service_;
  ReplyFn on_reply_;
  ProgressFn on_progress_;
  StateFn on_state_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::deque<ServiceRequest> queue_;
  bool busy_ = false;
  bool stop_ = false;
  std::size_t answered_ = 0;
  std::mutex reply_mutex_;  // on_reply_ is never run concurrently (worker vs. a refused submit)
  std::thread worker_;
};

/// What the service has of each (client, request id), so that a re-sent request (the client did
/// not see the acknowledgement yet) is acknowledged again instead of being solved twice. The client
/// is the request writer's GUID (the first 16 bytes of the correlation token). Thread-safe.
class RequestLedger {
 public:
  enum class Seen { New, Pending, Answered };
  using Key = std::pair<std::array<std::uint8_t, 16>, std::uint64_t>;
  static Key key_of(const ServiceRequest& r);
  static Key key_of(const ServiceReply& r);

  /// `answered_kept`: answered requests remembered (oldest forgotten first); a re-send of an older
  /// one is solved again.
  explicit RequestLedger(std::size_t answered_kept = 1024) : kept_(answered_kept) {}
  /// A request arrived: what the service already had of it (New: it is now Pending).
  Seen receive(const ServiceRequest& r);
  /// Its reply was delivered. A Busy refusal is forgotten (not solved: a later re-send is new),
  /// any other reply is kept for re-sends.
  void answered(const ServiceReply& r);
  /// The reply kept for a request the ledger says is Answered.
  std::optional<ServiceReply> reply_of(const ServiceRequest& r) const;
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::size_t kept_;
  std::map<Key, std::optional<ServiceReply>> entries_;  // nullopt: pending
  std::deque<Key> answered_order_;
};

/// "a,b,c,..." with 16 entries; "nan" or "free" gives NaN. False (and `err`) on bad input.
bool parse_state_list(const std::string& text, QuadState<double>& x, std::string& err);

/// A reply as a Solution (times, states, controls, status text, energy) for write_csv.
Solution to_solution(const ServiceReply& r);

}  // namespace ecoflight::trajopt
