// The co-simulation step loop of the plant (docs/cosimulation.md), without DDS.
//
// The plant is the master. For every step k it publishes its state, then waits until every
// participant due at k (LockstepGate) has answered k and every extra condition holds (a named
// trajectory reply, enough plant-state readers at step 0), applies the inputs and advances.
// While it waits it re-publishes the state after `resend_s`, the interval doubling up to
// `resend_max_s` with each re-send of the step (telemetry is best effort). A
// participant that keeps its heartbeat but does not answer is an error after `step_timeout_s`
// (step 0: `startup_timeout_s`, which includes discovery), never a hang; one whose heartbeat says it
// is working on the step (SERVICE_WAITING: the mission while a plan is computed) may take
// `busy_timeout_s`, as long as its heartbeat stays fresh (`liveliness_timeout_s`). One whose
// heartbeat went stale (killed) is waited for up to `rejoin_timeout_s` after its last heartbeat, so
// that a restarted instance can answer the pending step; meanwhile the others are not timed out
// (they may wait for it: the regulator for the monitor, the recorder for both), and their clocks
// start again when it is back. A participant that ends during the run ends
// it: normally when it FINISHED (the mission is complete), with an error otherwise.
//
// In real time the loop waits for nobody and advances on an absolute wall-clock schedule
// (step k at start + k step / speed_factor). After a stall longer than `realtime_max_lag_s` it
// re-anchors the schedule instead of catching up in a burst, and counts the steps it skipped.
//
// `Master` is the decision procedure (pure: time is passed in). `StepLoop` runs it on the calling
// thread with inputs delivered from other threads (DDS listeners) under its lock.
#pragma once

#include <chrono>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ecoflight::lockstep {

using Clock = std::chrono::steady_clock;

/// Which participants the plant waits for, each with the period (in steps) at which it answers.
/// A participant with period n owes an output for every step k with k % n == 0.
class LockstepGate {
 public:
  struct Participant {
    std::string name;
    std::uint64_t period_steps = 1;
    std::uint64_t last_step = 0;
    bool seen = false;
  };

  void add(std::string name, std::uint64_t period_steps) {
    if (period_steps == 0) throw std::invalid_argument("LockstepGate: period of '" + name + "' must be >= 1");
    parts_.push_back({std::move(name), period_steps, 0, false});
  }
  /// Records that `name` produced its output for `step`. Unknown names are ignored.
  void report(const std::string& name, std::uint64_t step) {
    for (auto& p : parts_)
      if (p.name == name && (!p.seen || step > p.last_step)) p.last_step = step, p.seen = true;
  }
  bool owes(const Participant& p, std::uint64_t step) const { return step % p.period_steps == 0; }
  bool has(const Participant& p, std::uint64_t step) const { return p.seen && p.last_step >= step; }
  /// True when every participant due at `step` has answered it.
  bool ready(std::uint64_t step) const {
    for (const auto& p : parts_)
      if (owes(p, step) && !has(p, step)) return false;
    return true;
  }
  /// The participants still owing `step` (for the timeout message).
  std::vector<const Participant*> missing(std::uint64_t step) const {
    std::vector<const Participant*> out;
    for (const auto& p : parts_)
      if (owes(p, step) && !has(p, step)) out.push_back(&p);
    return out;
  }
  bool contains(const std::string& name) const {
    for (const auto& p : parts_)
      if (p.name == name) return true;
    return false;
  }
  const std::vector<Participant>& participants() const { return parts_; }

 private:
  std::vector<Participant> parts_;
};

struct Timing {
  double step_timeout_s = 5.0;        // wall time for one step's inputs
  double startup_timeout_s = 20.0;    // the same for step 0 (includes discovery)
  double resend_s = 0.05;             // re-publish the state this often while waiting
  double busy_timeout_s = 300.0;      // a participant whose heartbeat says it is working
  double liveliness_timeout_s = 5.0;  // a heartbeat older than this does not count as working
  double rejoin_timeout_s = 60.0;     // a silent participant (stale heartbeat): wait this long for a restarted instance
  double resend_max_s = 0.0;          // > resend_s: each re-send of a step doubles the interval up to this (a lost
                                      // sample is repaired by the first, a long wait does not flood)
};

/// What a participant's heartbeat (ServiceStatus) last said.
enum class PeerState { Unknown, Running, Busy, Finished, Failed };

/// The lockstep decision procedure of one master (no threads, no clock of its own).
class Master {
 public:
  explicit Master(Timing timing) : t_(timing) {}
  LockstepGate& gate() { return gate_; }
  const LockstepGate& gate() const { return gate_; }
  const Timing& timing() const { return t_; }

  /// A participant's output for `step` (forwards to the gate).
  void report(const std::string& name, std::uint64_t step) { gate_.report(name, step); }
  /// A participant's heartbeat, received at `now`. `detail` is its text (for messages); `instance`
  /// identifies the process (0: unknown), so that a restarted one is told from the one that died.
  void heartbeat(const std::string& name, PeerState state, const std::string& detail, Clock::time_point now,
                 std::uint64_t instance = 0);

  /// Starts waiting for step `k`.
  void begin(std::uint64_t k, Clock::time_point now);

  struct Decision {
    enum Kind {
      Advance,  // everything for step k is here
      Wait,     // sleep until `wake` or the next input
      Resend,   // re-publish the state, then poll again
      Timeout,  // give up: `message` says who is missing
      Ended,    // a participant ended the run: `message`; `normal` when it FINISHED
    } kind = Wait;
    Clock::time_point wake{};
    std::string message;
    bool normal = false;
    std::vector<std::string> missing;  // what step k still waits for (gate + extras)
    std::string silent;                // Wait/Resend: who went silent and how long the plant waits for its restart
  };
  /// `extra_missing`: conditions beyond the gate that step k still waits for (names for messages).
  Decision poll(Clock::time_point now, const std::vector<std::string>& extra_missing = {});

  std::uint64_t step() const { return k_; }
  double waited_s(Clock::time_point now) const { return std::chrono::duration<double>(now - wait_start_).count(); }

 private:
  struct Peer {
    PeerState state = PeerState::Unknown;
    std::string detail;
    Clock::time_point seen{};
    std::uint64_t instance = 0;
    Clock::time_point instance_since{};  // when this instance replaced an earlier one (a restart), else epoch
  };
  bool busy(const std::string& name, Clock::time_point now) const;

  Timing t_;
  LockstepGate gate_;
  std::map<std::string, Peer> peers_;
  std::uint64_t k_ = 0;
  Clock::time_point wait_start_{}, next_resend_{};
  double resend_interval_s_ = 0.0;  // the current step's interval between re-sends
  Clock::time_point silent_until_{};  // the last poll of this wait that saw a silent participant
  // When each extra condition of this step was first seen missing: its timeout runs from then, not
  // from the step's start (a trajectory reply awaited only once the mission, busy solving it for
  // longer than the step timeout, has answered the step must get its own window).
  std::map<std::string, Clock::time_point> extras_since_;
};

/// Wall-clock schedule of the real-time mode.
class Pacer {
 public:
  /// `speed_factor`: sim seconds per wall second; `max_lag_s`: a stall longer than this re-anchors.
  Pacer(std::int64_t step_ns, double speed_factor, double max_lag_s);
  void start(Clock::time_point now, std::uint64_t step);
  /// When step `k` is due (after the last re-anchoring).
  Clock::time_point due(std::uint64_t k) const;
  /// Called before waiting for step `k`: re-anchors when `now` is more than max_lag behind.
  /// Returns true when it did (the steps between were flown late, not skipped in sim time).
  bool check_lag(std::uint64_t k, Clock::time_point now);
  std::uint64_t reanchors() const { return reanchors_; }
  double lag_lost_s() const { return lag_lost_s_; }

 private:
  double step_wall_s_;
  double max_lag_s_;
  Clock::time_point anchor_{};
  std::uint64_t anchor_step_ = 0;
  std::uint64_t reanchors_ = 0;
  double lag_lost_s_ = 0.0;
};

/// Step-latency and waiting statistics.
struct Stats {
  std::vector<double> step_us;  // wall time of every step (bounded)
  // Where a step's time goes (issue 11): the plant's own work, the rest is waiting for the others.
  std::vector<double> step_hook_us;     // hooks.step: the integration (CVODE) and the controller
  std::vector<double> publish_hook_us;  // hooks.publish: serialising and writing the new state
  static double quantile(const std::vector<double>& v, double q);
  std::uint64_t resends = 0;
  /// Lockstep: the steps that had to wait (a poll found something missing), by what was still
  /// missing at the last such poll, i.e. what the step waited for last: their count and wall time.
  struct Waited {
    std::uint64_t steps = 0;
    double wall_s = 0.0;
  };
  std::map<std::string, Waited> waited_for;
  /// "recorder 410 steps 12.3 s, energy_monitor ..." (the largest first), or "none".
  std::string waited_for_text() const;
  std::uint64_t steps = 0;
  double wall_s = 0.0;
  double p50_us() const;
  double p99_us() const;
  double max_us() const;
  double steps_per_s() const { return wall_s > 0 ? static_cast<double>(steps) / wall_s : 0.0; }
};

/// A follower's view of the one peer it follows (the plant), from that peer's heartbeats: alive,
/// ended, silent, or replaced by another instance. Pure: time is passed in.
///
/// The first instance heard is the one followed. Heartbeats of another instance (another writer)
/// are ignored while the followed one keeps its heartbeat: a second plant with the same vehicle id
/// refuses to start by itself (TwinCheck). Once the followed one has missed `restart_silence_s` of
/// heartbeats, another instance is a restart, which a follower cannot join half-way (its totals
/// belong to the first run).
class PeerWatch {
 public:
  struct Timing {
    double silent_timeout_s = 10.0;   // a followed peer silent this long is lost
    double startup_timeout_s = 600.0; // no heartbeat at all within this long after start: lost
    std::string startup_key = "sim.peer_startup_timeout_s";  // named in the message
    double restart_silence_s = 3.0;    // another instance after ours was silent this long: a restart (3 heartbeats)
  };
  enum class Verdict {
    Waiting,   // not heard yet, still within startup_timeout_s
    Alive,     // heard within silent_timeout_s
    Ended,     // said FINISHED or STOPPED: the run ended normally
    Failed,    // said ERROR
    Silent,    // no heartbeat for silent_timeout_s
    Restarted, // another instance after the followed one went silent
    NeverSeen, // no heartbeat within startup_timeout_s
  };
  PeerWatch(std::string peer, Timing t, Clock::time_point start) : peer_(std::move(peer)), t_(t), start_(start) {}

  /// A heartbeat of `instance` (any id unique per process: the writer's GUID) in `state`.
  void heartbeat(std::uint64_t instance, PeerState state, std::uint64_t step, const std::string& detail, Clock::time_point now);
  /// New timing, the startup timeout counted from `start` (what was heard is kept).
  void retime(Timing t, Clock::time_point start) { t_ = std::move(t), start_ = start; }
  Verdict verdict(Clock::time_point now) const;
  /// One line for the log: what happened, with the last step and how long ago.
  std::string message(Clock::time_point now) const;
  bool lost(Clock::time_point now) const {
    const auto v = verdict(now);
    return v == Verdict::Failed || v == Verdict::Silent || v == Verdict::Restarted || v == Verdict::NeverSeen;
  }
  bool ended_normally(Clock::time_point now) const { return verdict(now) == Verdict::Ended; }
  std::uint64_t last_step() const { return step_; }
  std::uint64_t ignored_heartbeats() const { return ignored_; }

 private:
  std::string peer_;
  Timing t_;
  Clock::time_point start_;
  bool seen_ = false;
  std::uint64_t instance_ = 0;
  PeerState state_ = PeerState::Unknown;
  std::uint64_t step_ = 0;
  std::string detail_;
  Clock::time_point last_{};
  bool restarted_ = false;
  bool other_seen_ = false;          // another instance was heard (and ignored) ...
  Clock::time_point other_last_{};   // ... last at this time
  std::uint64_t ignored_ = 0;
};

/// A plant's check for a twin: another live plant with the same vehicle id on the same domain and
/// topic prefix. The older one (started first, by the heartbeat's start time; then the smaller
/// instance id) keeps flying; the younger refuses to start (exit code 15) instead of being merged
/// into the other's telemetry.
class TwinCheck {
 public:
  TwinCheck(std::uint64_t own_instance, std::int64_t own_started_ns, double liveliness_timeout_s)
      : own_(own_instance), own_started_ns_(own_started_ns), liveliness_s_(liveliness_timeout_s) {}
  /// A heartbeat of a plant with our vehicle id that started at `started_ns` (system clock).
  void heartbeat(std::uint64_t instance, std::int64_t started_ns, PeerState state, Clock::time_point now);
  /// The message when we must refuse, empty otherwise.
  std::string must_refuse(Clock::time_point now) const;
  /// Another plant was seen (the older one logs it once).
  bool twin_seen() const { return !others_.empty(); }

 private:
  struct Other {
    std::int64_t started_ns = 0;
    PeerState state = PeerState::Unknown;
    Clock::time_point seen{};
  };
  std::uint64_t own_;
  std::int64_t own_started_ns_;
  double liveliness_s_;
  std::map<std::uint64_t, Other> others_;
};

/// The plant's loop: runs Master on the calling thread; inputs arrive on other threads through
/// `locked()` (the inbox is the caller's, protected by this loop's mutex) and `notify()`.
class StepLoop {
 public:
  struct Hooks {
    std::function<void()> publish;                                // the current state (step k); no lock held
    std::function<void()> apply_inputs;                           // under the lock: move inbox -> core
    std::function<std::vector<std::string>(std::uint64_t)> extra_missing;  // under the lock, after apply_inputs
    std::function<void(std::uint64_t)> step;                      // advance k -> k+1; no lock held (may throw)
    std::function<void(bool waiting, const std::string& detail)> waiting;  // heartbeat WAITING / RUNNING
    std::function<void(const std::vector<std::string>& missing)> resend;  // optional, after each re-publish; no lock held
    std::function<void(const std::string& silent)> silent;  // optional: once per wait when a participant went silent (log it)
  };
  struct Result {
    enum Kind { Finished, Stopped, Timeout, ParticipantFailed } kind = Finished;
    std::string message;
    std::uint64_t final_step = 0;
  };

  /// lockstep == false: real time with `speed_factor` (the gate is not used).
  StepLoop(Timing timing, bool lockstep, std::int64_t step_ns, double speed_factor, double realtime_max_lag_s, Hooks hooks);

  /// Registers a participant of the gate (before run()).
  void add_participant(const std::string& name, std::uint64_t period_steps);
  /// A service whose end ends the run in either time mode (the mission): FINISHED ends it
  /// normally at the next step, ERROR or STOPPED as a participant failure.
  void end_with(const std::string& name) { end_with_.push_back(name); }
  /// True when heartbeats of `name` matter to the loop (a gate participant or an end_with one).
  bool watches(const std::string& name) const;

  /// From any thread: an answer, a heartbeat. They take the lock and wake the loop.
  void report(const std::string& name, std::uint64_t step);
  void heartbeat(const std::string& name, PeerState state, const std::string& detail, std::uint64_t instance = 0);
  /// From any thread: run `f` under the loop's lock (to fill the caller's inbox), then wake the loop.
  template <class F>
  void locked(F&& f) {
    {
      std::lock_guard lock(mutex_);
      f();
      wakes_.fetch_add(1, std::memory_order_release);
    }
    cv_.notify_all();
  }
  void notify() {
    wakes_.fetch_add(1, std::memory_order_release);
    cv_.notify_all();
  }
  /// Lockstep: poll this long for an input before blocking on the condition variable (0: block).
  void set_spin_us(double us) { spin_us_ = us; }

  /// Steps from `first_step` until `final_step` (0: until stopped) or a failure. `stop` is polled
  /// (signals). Publishes the state of first_step before waiting for it.
  Result run(std::uint64_t first_step, std::uint64_t final_step, const std::function<bool()>& stop);

  const Stats& stats() const { return stats_; }
  const Pacer& pacer() const { return pacer_; }

 private:
  Master master_;
  std::vector<std::string> end_with_;
  std::optional<Result> end_;  // set by a heartbeat of an end_with service
  bool lockstep_;
  Pacer pacer_;
  Hooks hooks_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::atomic<std::uint64_t> wakes_{0};  // every locked() / notify(): what a spinning loop watches
  double spin_us_ = 0.0;
  Stats stats_;
};

}  // namespace ecoflight::lockstep
