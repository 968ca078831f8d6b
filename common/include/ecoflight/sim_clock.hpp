// Simulation time in integer nanoseconds (no DDS here); the lockstep protocol is ecoflight/lockstep.hpp.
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
