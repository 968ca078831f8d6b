#include "bridge_core.hpp"

#include <algorithm>
#include <cstdio>

namespace ecoflight::foxglove {

TopicSelector::TopicSelector(std::string prefix, std::vector<std::string> only, double gone_after_s)
    : prefix_(std::move(prefix)), gone_after_s_(gone_after_s) {
  for (auto& o : only) only_.push_back(tools::resolve_topic(o, prefix_));
}

bool TopicSelector::wanted(const std::string& topic) const {
  if (!tools::is_ecoflight_topic(topic, prefix_, false)) return false;
  return only_.empty() || std::find(only_.begin(), only_.end(), topic) != only_.end();
}

std::vector<TopicChange> TopicSelector::update(const std::vector<tools::TopicInfo>& topics, Clock::time_point now,
                                               const std::function<bool(const std::string&)>& known_type) {
  std::vector<TopicChange> out;
  for (const auto& t : topics) {
    if (!wanted(t.name) || t.writers.empty()) continue;
    // The writers' type: the first one the bridge knows (a type conflict is shown by ecoflight-topics).
    const std::string* type = nullptr;
    for (const auto* w : t.writers)
      if (known_type(w->type)) {
        type = &w->type;
        break;
      }
    if (!type) continue;
    auto [it, added] = bridged_.try_emplace(t.name, now);
    it->second = now;
    if (!added) continue;
    std::vector<tools::Endpoint> writers;
    for (const auto* w : t.writers)
      if (w->type == *type) writers.push_back(*w);
    out.push_back(TopicChange{true, t.name, *type, tools::matching_reader_qos(writers)});
  }
  for (auto it = bridged_.begin(); it != bridged_.end();) {
    if (std::chrono::duration<double>(now - it->second).count() > gone_after_s_) {
      out.push_back(TopicChange{false, it->first, {}, {}});
      it = bridged_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

bool Throttle::accept(std::uint32_t channel, std::uint32_t vehicle, Clock::time_point now) {
  if (rate_hz_ <= 0) return true;
  const bool ok = limiters_.try_emplace({channel, vehicle}, rate_hz_).first->second.accept(now);
  if (ok) held_.erase({channel, vehicle});
  return ok;
}

void Throttle::hold(std::uint32_t channel, std::uint32_t vehicle) { held_.insert({channel, vehicle}); }

std::vector<Throttle::Key> Throttle::due(Clock::time_point now) {
  std::vector<Key> out;
  for (auto it = held_.begin(); it != held_.end();) {
    if (limiters_.at(*it).accept(now)) {  // held only after accept() made its limiter
      out.push_back(*it);
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

void LatencyStats::add(double latency_s) {
  constexpr std::size_t kKeep = 100'000;
  ++count_;
  max_ = std::max(max_, latency_s);
  if (kept_.size() < kKeep) {
    kept_.push_back(latency_s);
  } else {
    kept_[count_ % kKeep] = latency_s;  // a ring: the oldest kept sample goes
  }
}

double LatencyStats::quantile(double q) const {
  if (kept_.empty()) return 0;
  std::vector<double> v = kept_;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string LatencyStats::summary() const {
  if (count_ == 0) return "no samples";
  char buf[160];
  std::snprintf(buf, sizeof buf, "p50 %.3f ms, p99 %.3f ms, max %.3f ms (n = %llu)", quantile(0.5) * 1e3, quantile(0.99) * 1e3, max_ * 1e3,
                static_cast<unsigned long long>(count_));
  return buf;
}

}  // namespace ecoflight::foxglove
