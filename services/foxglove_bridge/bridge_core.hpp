// What the bridge decides without DDS or sockets (unit-tested in tests/tools):
// - TopicSelector: which topics of the discovery graph to bridge, and when one is gone. A topic is
//   bridged while it has a writer of a known (IDL) type; it is unadvertised once it has had no
//   writer for `gone_after_s`, so a restarting service does not make clients resubscribe.
// - Throttle: at most `rate_hz` forwarded samples per second per topic and vehicle (0 = all), so a
//   lockstep run at 2,000 steps/s does not flood a browser.
// - LatencyStats: DDS delivery latency (the writer's source timestamp to the bridge): p50/p99 of
//   the newest 100,000 samples, max of all.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "graph.hpp"

namespace ecoflight::foxglove {

using Clock = std::chrono::steady_clock;

struct TopicChange {
  bool added = false;      // false: gone
  std::string topic;
  std::string type;        // DDS type name (added)
  tools::EndpointQos qos;  // the reader QoS that matches its writers (added)
};

class TopicSelector {
 public:
  /// `only`: topic suffixes to bridge ("plant/state", "ecoflight/energy/state"); empty = every
  /// ecoflight topic under `prefix`.
  TopicSelector(std::string prefix, std::vector<std::string> only, double gone_after_s);
  /// The changes since the last call, from the topics discovery shows now. `known_type` says
  /// whether a DDS type name is an ecoflight type the bridge can decode.
  std::vector<TopicChange> update(const std::vector<tools::TopicInfo>& topics, Clock::time_point now,
                                  const std::function<bool(const std::string&)>& known_type);
  bool wanted(const std::string& topic) const;

 private:
  std::string prefix_;
  std::vector<std::string> only_;
  double gone_after_s_;
  std::map<std::string, Clock::time_point> bridged_;  // topic -> last time it had a writer
};

class Throttle {
 public:
  explicit Throttle(double rate_hz) : rate_hz_(rate_hz) {}
  using Key = std::pair<std::uint32_t, std::uint32_t>;  // channel, vehicle
  /// True when the sample of `channel` and `vehicle` at `now` is forwarded (and any held one of
  /// theirs is then obsolete).
  bool accept(std::uint32_t channel, std::uint32_t vehicle, Clock::time_point now);
  /// The caller keeps the sample accept() just refused, as the newest of its channel and vehicle.
  void hold(std::uint32_t channel, std::uint32_t vehicle);
  /// The held samples the limiter lets go at `now` (each takes its slot and is no longer held):
  /// the trailing edge, so that the last sample of a topic, e.g. the mission's LANDED state, is
  /// forwarded even when nothing follows it.
  std::vector<Key> due(Clock::time_point now);

 private:
  double rate_hz_;
  std::map<Key, tools::RateLimiter> limiters_;
  std::set<Key> held_;
};

class LatencyStats {
 public:
  void add(double latency_s);
  std::uint64_t count() const { return count_; }
  /// "p50 0.21 ms, p99 1.3 ms, max 4.0 ms (n = 12000)", or "no samples".
  std::string summary() const;
  double quantile(double q) const;

 private:
  std::vector<double> kept_;  // the newest 100,000 samples (a ring once full); count_ and max_ cover all
  std::uint64_t count_ = 0;
  double max_ = 0;
};

}  // namespace ecoflight::foxglove
