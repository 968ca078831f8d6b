#include "ecoflight/lockstep.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

namespace ecoflight::lockstep {

namespace {
Clock::duration seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

std::string fmt_s(double v) {
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}
}  // namespace

// ------------------------------------------------------------------------------------- Master

void Master::heartbeat(const std::string& name, PeerState state, const std::string& detail, Clock::time_point now,
                       std::uint64_t instance) {
  Peer& p = peers_[name];
  // Another instance after one was heard: a restart, whose clock starts now.
  if (p.state != PeerState::Unknown && instance != p.instance) p.instance_since = now;
  p.instance = instance;
  p.state = state;
  p.detail = detail;
  p.seen = now;
}

void Master::begin(std::uint64_t k, Clock::time_point now) {
  k_ = k;
  wait_start_ = now;
  resend_interval_s_ = t_.resend_s;
  next_resend_ = now + seconds(resend_interval_s_);
  extras_since_.clear();
}

bool Master::busy(const std::string& name, Clock::time_point now) const {
  const auto it = peers_.find(name);
  return it != peers_.end() && it->second.state == PeerState::Busy &&
         std::chrono::duration<double>(now - it->second.seen).count() <= t_.liveliness_timeout_s;
}

Master::Decision Master::poll(Clock::time_point now, const std::vector<std::string>& extra_missing) {
  Decision d;
  // A participant that failed ends the run at once, whether or not it owes this step.
  for (const auto& p : gate_.participants()) {
    const auto it = peers_.find(p.name);
    if (it != peers_.end() && it->second.state == PeerState::Failed) {
      d.kind = Decision::Ended;
      d.message = p.name + " failed" + (it->second.detail.empty() ? std::string() : ": " + it->second.detail);
      return d;
    }
  }
  for (const auto& e : extra_missing) extras_since_.try_emplace(e, now);
  const auto gate_missing = gate_.missing(k_);
  for (const auto* p : gate_missing) d.missing.push_back(p->name);
  d.missing.insert(d.missing.end(), extra_missing.begin(), extra_missing.end());
  if (d.missing.empty()) {
    d.kind = Decision::Advance;
    return d;
  }
  // One that finished ends the run normally when it owes this step (the mission is complete), once
  // the others due at this step have answered it: the last step's outputs (the recorder's rows, the
  // monitor's state) are not left to a lost sample that nobody would re-send.
  std::string finished;
  bool others_due = !extra_missing.empty();
  for (const auto* p : gate_missing) {
    const auto it = peers_.find(p->name);
    if (it != peers_.end() && it->second.state == PeerState::Finished) {
      if (finished.empty()) finished = p->name + " finished" + (it->second.detail.empty() ? std::string() : ": " + it->second.detail);
    } else {
      others_due = true;
    }
  }
  if (!finished.empty() && !others_due) {
    d.kind = Decision::Ended;
    d.normal = true;
    d.message = finished;
    return d;
  }
  double timeout = k_ == 0 ? t_.startup_timeout_s : t_.step_timeout_s;
  bool any_busy = false;
  for (const auto* p : gate_missing)
    if (busy(p->name, now)) any_busy = true;
  if (any_busy) timeout = std::max(timeout, t_.busy_timeout_s);
  const auto age_s = [&](Clock::time_point t) { return std::chrono::duration<double>(now - t).count(); };
  // Silent: a participant of the gate (owing this step or not: the others may wait for it) heard
  // before whose heartbeat is stale. The plant waits for a restarted instance, up to rejoin_timeout_s.
  Clock::time_point rejoin_deadline = Clock::time_point::max();
  for (const auto& p : gate_.participants()) {
    const auto it = peers_.find(p.name);
    if (it == peers_.end() || it->second.state == PeerState::Unknown) continue;
    const double age = age_s(it->second.seen);
    if (age <= t_.liveliness_timeout_s) continue;
    const std::string since = p.seen ? std::to_string(p.last_step) : std::string("none");
    if (age > t_.rejoin_timeout_s) {
      d.kind = Decision::Timeout;
      d.message = "lockstep timeout at step " + std::to_string(k_) + ": " + p.name + " silent since step " + since +
                  ", no heartbeat from " + p.name + " for " + fmt_s(age) + " s and no restarted instance within sim.lockstep_rejoin_timeout_s = " +
                  fmt_s(t_.rejoin_timeout_s) + " s";
      return d;
    }
    d.silent += (d.silent.empty() ? "waiting for " : "; waiting for ") + p.name + ": silent since step " + since + " (last heartbeat " +
                fmt_s(age) + " s ago); waiting up to sim.lockstep_rejoin_timeout_s = " + fmt_s(t_.rejoin_timeout_s) +
                " s for a restarted instance";
    rejoin_deadline = std::min(rejoin_deadline, it->second.seen + seconds(t_.rejoin_timeout_s));
  }
  if (!d.silent.empty()) silent_until_ = now;
  const auto describe = [&] {
    std::string who;
    for (const auto* p : gate_missing)
      who += (who.empty() ? "" : ", ") + p->name + " (last step " + (p->seen ? std::to_string(p->last_step) : "none") + ")";
    for (const auto& e : extra_missing) who += (who.empty() ? "" : ", ") + e;
    return who;
  };
  // Nobody silent: the clock of the step runs from the wait's start, or from the moment a silent
  // participant was back. A missing participant that kept its heartbeat for longer than the timeout
  // without answering is hung; one never heard (or an extra) times out after the timeout.
  const Clock::time_point clock_start = std::max(wait_start_, silent_until_);
  // The earliest moment something missing can time out (the wake-up), each on its own clock.
  Clock::time_point deadline = Clock::time_point::max();
  if (d.silent.empty()) {
    bool late = false;
    for (const auto& e : extra_missing) {
      const auto start = std::max(clock_start, extras_since_.at(e));
      late = late || age_s(start) > timeout;
      deadline = std::min(deadline, start + seconds(timeout));
    }
    for (const auto* p : gate_missing) {
      const auto it = peers_.find(p->name);
      if (it == peers_.end() || it->second.state == PeerState::Unknown) {
        late = late || age_s(clock_start) > timeout;
        deadline = std::min(deadline, clock_start + seconds(timeout));
        continue;
      }
      const auto start = std::max(clock_start, it->second.instance_since);
      if (std::chrono::duration<double>(it->second.seen - start).count() > timeout) late = true;
      // A dead one's heartbeat goes stale: look again when it does.
      deadline = std::min(deadline, std::max(start + seconds(timeout), it->second.seen + seconds(t_.liveliness_timeout_s)));
    }
    if (late) {
      d.kind = Decision::Timeout;
      d.message = "lockstep timeout: no step-" + std::to_string(k_) + " input from " + describe() + " within " + fmt_s(timeout) + " s" +
                  (any_busy ? " (sim.busy_timeout_s: it said it was working)" : "");
      return d;
    }
  } else {
    deadline = rejoin_deadline;
  }
  if (now >= next_resend_) {
    resend_interval_s_ = std::max(resend_interval_s_, std::min(2.0 * resend_interval_s_, t_.resend_max_s));
    next_resend_ += seconds(resend_interval_s_);
    if (next_resend_ <= now) next_resend_ = now + seconds(resend_interval_s_);  // after a long sleep, do not burst
    d.kind = Decision::Resend;
    return d;
  }
  d.kind = Decision::Wait;
  // Wake for the next re-send or the deadline.
  d.wake = std::min(next_resend_, deadline);
  return d;
}

std::string Stats::waited_for_text() const {
  std::vector<std::pair<std::string, Waited>> v(waited_for.begin(), waited_for.end());
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second.wall_s > b.second.wall_s; });
  std::string out;
  for (const auto& [name, w] : v) {
    std::ostringstream o;
    o.precision(3);
    o << std::fixed << name << " " << w.steps << " steps " << w.wall_s << " s";
    out += (out.empty() ? "" : ", ") + o.str();
  }
  return out.empty() ? "none" : out;
}

// ------------------------------------------------------------------------------------- PeerWatch

void PeerWatch::heartbeat(std::uint64_t instance, PeerState state, std::uint64_t step, const std::string& detail,
                          Clock::time_point now) {
  if (!seen_) {
    seen_ = true, instance_ = instance;
  } else if (instance != instance_) {
    // Another instance: a twin while ours is alive (ignored; it refuses by itself), a restart after.
    const bool ours_alive = std::chrono::duration<double>(now - last_).count() <= std::min(t_.restart_silence_s, t_.silent_timeout_s) &&
                            state_ != PeerState::Finished && state_ != PeerState::Failed;
    if (ours_alive || restarted_) {
      ++ignored_;
      other_seen_ = true, other_last_ = now;
      return;
    }
    restarted_ = true;
    last_ = now;
    return;
  }
  if (restarted_) return;
  state_ = state, step_ = step, detail_ = detail, last_ = now;
}

PeerWatch::Verdict PeerWatch::verdict(Clock::time_point now) const {
  if (!seen_)
    return std::chrono::duration<double>(now - start_).count() > t_.startup_timeout_s ? Verdict::NeverSeen : Verdict::Waiting;
  if (state_ == PeerState::Finished) return Verdict::Ended;
  if (state_ == PeerState::Failed) return Verdict::Failed;
  if (restarted_) return Verdict::Restarted;
  // Another instance heard after ours last spoke, and ours silent past restart_silence_s since: a
  // restart, even when the new instance has gone again (it stops as soon as one follower refuses it,
  // so the others may never hear it after the silence).
  const double silent_s = std::chrono::duration<double>(now - last_).count();
  if (other_seen_ && other_last_ > last_ && silent_s > std::min(t_.restart_silence_s, t_.silent_timeout_s)) return Verdict::Restarted;
  if (std::chrono::duration<double>(now - last_).count() > t_.silent_timeout_s) return Verdict::Silent;
  return Verdict::Alive;
}

std::string PeerWatch::message(Clock::time_point now) const {
  const auto ago = [&](Clock::time_point t) { return fmt_s(std::chrono::duration<double>(now - t).count()); };
  const std::string at = " (its last heartbeat: step " + std::to_string(step_) + ", " + ago(last_) + " s ago)";
  switch (verdict(now)) {
    case Verdict::Waiting: return "waiting for the " + peer_ + " (" + ago(start_) + " s)";
    case Verdict::Alive: return peer_ + " alive at step " + std::to_string(step_);
    case Verdict::Ended: return peer_ + " ended at step " + std::to_string(step_);
    case Verdict::Failed: return peer_ + " reported an error at step " + std::to_string(step_) + (detail_.empty() ? "" : ": " + detail_);
    case Verdict::Silent:
      return peer_ + " lost: no heartbeat for more than sim.peer_timeout_s = " + fmt_s(t_.silent_timeout_s) + " s" + at;
    case Verdict::Restarted:
      return peer_ + " restarted (a new instance after the followed one went silent at step " + std::to_string(step_) +
             "): this run cannot be continued";
    case Verdict::NeverSeen:
      return "no " + peer_ + " heartbeat within " + t_.startup_key + " = " + fmt_s(t_.startup_timeout_s) + " s";
  }
  return {};
}

// ------------------------------------------------------------------------------------- TwinCheck

void TwinCheck::heartbeat(std::uint64_t instance, std::int64_t started_ns, PeerState state, Clock::time_point now) {
  if (instance == own_) return;
  others_[instance] = Other{started_ns, state, now};
}

std::string TwinCheck::must_refuse(Clock::time_point now) const {
  for (const auto& [id, o] : others_) {
    if (o.state == PeerState::Finished || o.state == PeerState::Failed) continue;
    if (std::chrono::duration<double>(now - o.seen).count() > liveliness_s_) continue;
    const bool older = o.started_ns < own_started_ns_ || (o.started_ns == own_started_ns_ && id < own_);
    if (older)
      return "another plant with this vehicle id is already running here (it started " +
             fmt_s(static_cast<double>(own_started_ns_ - o.started_ns) * 1e-9) + " s before this one): refusing to fly a twin";
  }
  return {};
}

// -------------------------------------------------------------------------------------- Pacer

Pacer::Pacer(std::int64_t step_ns, double speed_factor, double max_lag_s)
    : step_wall_s_(static_cast<double>(step_ns) * 1e-9 / speed_factor), max_lag_s_(max_lag_s) {}

void Pacer::start(Clock::time_point now, std::uint64_t step) {
  anchor_ = now;
  anchor_step_ = step;
}

Clock::time_point Pacer::due(std::uint64_t k) const {
  return anchor_ + seconds(static_cast<double>(k - anchor_step_) * step_wall_s_);
}

bool Pacer::check_lag(std::uint64_t k, Clock::time_point now) {
  const double lag = std::chrono::duration<double>(now - due(k)).count();
  if (max_lag_s_ <= 0.0 || lag <= max_lag_s_) return false;
  ++reanchors_;
  lag_lost_s_ += lag;
  start(now, k);
  return true;
}

// -------------------------------------------------------------------------------------- Stats

double Stats::quantile(const std::vector<double>& v, double q) { return percentile(v, q); }
double Stats::p50_us() const { return percentile(step_us, 0.5); }
double Stats::p99_us() const { return percentile(step_us, 0.99); }
double Stats::max_us() const { return step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end()); }

// ----------------------------------------------------------------------------------- StepLoop

StepLoop::StepLoop(Timing timing, bool lockstep, std::int64_t step_ns, double speed_factor, double realtime_max_lag_s, Hooks hooks)
    : master_(timing), lockstep_(lockstep), pacer_(step_ns, speed_factor, realtime_max_lag_s), hooks_(std::move(hooks)) {}

void StepLoop::add_participant(const std::string& name, std::uint64_t period_steps) { master_.gate().add(name, period_steps); }

void StepLoop::report(const std::string& name, std::uint64_t step) {
  locked([&] { master_.report(name, step); });
}

bool StepLoop::watches(const std::string& name) const {
  return master_.gate().contains(name) || std::find(end_with_.begin(), end_with_.end(), name) != end_with_.end();
}

void StepLoop::heartbeat(const std::string& name, PeerState state, const std::string& detail, std::uint64_t instance) {
  locked([&] {
    master_.heartbeat(name, state, detail, Clock::now(), instance);
    if (!end_ && std::find(end_with_.begin(), end_with_.end(), name) != end_with_.end() &&
        (state == PeerState::Finished || state == PeerState::Failed))
      end_ = Result{state == PeerState::Finished ? Result::Finished : Result::ParticipantFailed,
                    name + (state == PeerState::Finished ? " finished" : " failed") + (detail.empty() ? std::string() : ": " + detail), 0};
  });
}

StepLoop::Result StepLoop::run(std::uint64_t first_step, std::uint64_t final_step, const std::function<bool()>& stop) {
  const auto wall_start = Clock::now();
  auto step_start = wall_start;
  std::uint64_t k = first_step;
  stats_ = Stats{};
  constexpr std::size_t kMaxTimed = 10'000'000;  // timed steps kept per series: bounded for endless real-time runs
  const std::size_t expected = final_step ? std::min<std::uint64_t>(final_step, kMaxTimed) : 100'000;
  for (auto* v : {&stats_.step_us, &stats_.step_hook_us, &stats_.publish_hook_us}) v->reserve(expected);
  hooks_.publish();
  if (lockstep_) {
    std::lock_guard lock(mutex_);
    master_.begin(k, Clock::now());
  } else {
    pacer_.start(wall_start, k);
  }
  const auto finish = [&](Result::Kind kind, std::string msg) {
    stats_.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
    return Result{kind, std::move(msg), k};
  };
  for (;;) {
    bool waiting = false, silent_said = false;
    std::vector<std::string> last_missing;  // what the last poll that did not advance still missed
    {
      std::unique_lock lock(mutex_);
      if (lockstep_) {
        for (;;) {
          if (stop()) return finish(Result::Stopped, "");
          // Inputs are applied as they come (each names the step it is for: the core applies a
          // mode command at its step, a command answers a step <= k); extras after them.
          hooks_.apply_inputs();
          std::vector<std::string> extras;
          if (hooks_.extra_missing) extras = hooks_.extra_missing(k);
          const auto d = master_.poll(Clock::now(), extras);
          if (d.kind == Master::Decision::Advance) break;
          last_missing = d.missing;
          if (d.kind == Master::Decision::Timeout) return finish(Result::Timeout, d.message);
          if (d.kind == Master::Decision::Ended)
            return finish(d.normal ? Result::Finished : Result::ParticipantFailed, d.message);
          if (d.kind == Master::Decision::Resend) {
            std::string who;
            for (const auto& m : d.missing) who += (who.empty() ? "" : ", ") + m;
            lock.unlock();
            if (!waiting && hooks_.waiting) hooks_.waiting(true, "step " + std::to_string(k) + ": waiting for " + who);
            waiting = true;
            if (!d.silent.empty() && !silent_said) {
              silent_said = true;
              if (hooks_.silent) hooks_.silent(d.silent);
              if (hooks_.waiting) hooks_.waiting(true, "step " + std::to_string(k) + ": " + d.silent);
            }
            if (d.silent.empty()) silent_said = false;
            ++stats_.resends;
            hooks_.publish();  // best effort: repeat the state the others may have missed
            if (hooks_.resend) hooks_.resend(d.missing);
            lock.lock();
            continue;
          }
          if (spin_us_ > 0) {
            // A short spin before blocking: an input that comes within spin_us_ is taken without
            // the condition variable's sleep and wake-up (sim.lockstep_spin_us).
            const auto seen = wakes_.load(std::memory_order_acquire);
            const auto until = std::min(d.wake, Clock::now() + std::chrono::nanoseconds(static_cast<std::int64_t>(spin_us_ * 1e3)));
            lock.unlock();
            while (wakes_.load(std::memory_order_acquire) == seen && Clock::now() < until) {
#if defined(__x86_64__) || defined(__i386__)
              __builtin_ia32_pause();
#endif
            }
            lock.lock();
            if (wakes_.load(std::memory_order_acquire) != seen) continue;  // poll again, still under the lock
          }
          cv_.wait_until(lock, d.wake);
        }
      } else {
        if (stop()) return finish(Result::Stopped, "");
        hooks_.apply_inputs();
      }
      if (end_) return finish(end_->kind, end_->message);
    }
    if (waiting && hooks_.waiting) hooks_.waiting(false, "");
    const auto now = Clock::now();
    if (k > first_step && stats_.step_us.size() < kMaxTimed)
      stats_.step_us.push_back(std::chrono::duration<double, std::micro>(now - step_start).count());
    for (const auto& m : last_missing) {
      // "trajectory reply to request 7": one entry for all requests.
      auto& w = stats_.waited_for[m.rfind("trajectory reply", 0) == 0 ? std::string("trajectory reply") : m];
      ++w.steps;
      w.wall_s += std::chrono::duration<double>(now - step_start).count();
    }
    step_start = now;
    if (final_step && k >= final_step) return finish(Result::Finished, "");
    hooks_.step(k);
    const auto stepped = Clock::now();
    ++k;
    ++stats_.steps;
    hooks_.publish();
    if (stats_.step_hook_us.size() < kMaxTimed) {
      stats_.step_hook_us.push_back(std::chrono::duration<double, std::micro>(stepped - now).count());
      stats_.publish_hook_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - stepped).count());
    }
    if (lockstep_) {
      std::lock_guard lock(mutex_);
      master_.begin(k, Clock::now());
    } else {
      pacer_.check_lag(k, Clock::now());
      // Sleep in short slices so that a signal is noticed.
      const auto due = pacer_.due(k);
      while (Clock::now() < due && !stop()) std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
    }
  }
}

}  // namespace ecoflight::lockstep
