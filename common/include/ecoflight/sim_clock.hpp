// Simulation time in integer nanoseconds and the lockstep bookkeeping (no DDS here).
//
// Time is step * step_ns, never a running sum, so it cannot drift (libcosim's lesson).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ecoflight {

inline constexpr std::int64_t kNsPerS = 1'000'000'000;

inline double ns_to_s(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
/// Rounds to the nearest nanosecond.
inline std::int64_t s_to_ns(double s) {
  return static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

class SimClock {
 public:
  explicit SimClock(std::int64_t step_ns) : step_ns_(step_ns) {
    if (step_ns <= 0) throw std::invalid_argument("SimClock: step must be positive");
  }
  std::int64_t step_ns() const { return step_ns_; }
  std::uint64_t step() const { return step_; }
  std::int64_t time_ns() const { return static_cast<std::int64_t>(step_) * step_ns_; }
  double time_s() const { return ns_to_s(time_ns()); }
  std::int64_t time_ns_at(std::uint64_t step) const { return static_cast<std::int64_t>(step) * step_ns_; }
  void advance() { ++step_; }
  /// Number of steps in `period_s`; throws unless period_s is a whole multiple of the step.
  std::uint64_t steps_per(double period_s, const std::string& what) const {
    const std::int64_t period_ns = s_to_ns(period_s);
    if (period_ns < step_ns_ || period_ns % step_ns_ != 0)
      throw std::invalid_argument(what + ": period " + std::to_string(period_ns) + " ns is not a positive multiple of the " +
                                  std::to_string(step_ns_) + " ns step");
    return static_cast<std::uint64_t>(period_ns / step_ns_);
  }

 private:
  std::int64_t step_ns_;
  std::uint64_t step_ = 0;
};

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
  /// Names of the participants still owing `step` (for the timeout message).
  std::vector<const Participant*> missing(std::uint64_t step) const {
    std::vector<const Participant*> out;
    for (const auto& p : parts_)
      if (owes(p, step) && !has(p, step)) out.push_back(&p);
    return out;
  }
  const std::vector<Participant>& participants() const { return parts_; }

 private:
  std::vector<Participant> parts_;
};

/// Splits "a, b,c" into {"a","b","c"} (empty items dropped).
inline std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    const auto b = cur.find_first_not_of(" \t");
    const auto e = cur.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(cur.substr(b, e - b + 1));
    cur.clear();
  };
  for (char c : text) {
    if (c == ',') flush();
    else cur += c;
  }
  flush();
  return out;
}

}  // namespace ecoflight
