#include "graph.hpp"

#include <algorithm>

namespace ecoflight::tools {

namespace {
constexpr const char* kRoot = "ecoflight/";
}

std::string describe(const EndpointQos& q) {
  std::string s = q.reliable ? "reliable" : "best effort";
  s += q.transient_local ? ", transient local" : ", volatile";
  if (q.exclusive_ownership) s += ", exclusive ownership";
  if (!q.partitions.empty()) s += ", partitions " + q.partitions;
  return s;
}

void Graph::participant(const std::string& guid_prefix, const std::string& name) { participants_[guid_prefix] = name; }

void Graph::participant_gone(const std::string& guid_prefix) {
  participants_.erase(guid_prefix);
  // Its endpoints go with it (discovery does not always report them one by one).
  for (auto it = endpoints_.begin(); it != endpoints_.end();)
    it = it->second.participant_guid == guid_prefix ? endpoints_.erase(it) : std::next(it);
}

void Graph::endpoint(const Endpoint& e) { endpoints_[e.guid] = e; }

void Graph::endpoint_gone(const std::string& guid) { endpoints_.erase(guid); }

std::string Graph::participant_name(const std::string& guid_prefix) const {
  const auto it = participants_.find(guid_prefix);
  return it == participants_.end() || it->second.empty() ? guid_prefix : it->second;
}

bool is_ecoflight_topic(const std::string& name, const std::string& prefix, bool any_prefix) {
  if (any_prefix) return name.find(kRoot) != std::string::npos;
  return name.rfind(prefix + kRoot, 0) == 0;
}

std::vector<TopicInfo> Graph::topics(const std::string& prefix, bool any_prefix, const std::string& own_participant) const {
  std::map<std::string, TopicInfo> by_name;
  for (const auto& [guid, e] : endpoints_) {
    if (!own_participant.empty() && e.participant_guid == own_participant) continue;
    if (!is_ecoflight_topic(e.topic, prefix, any_prefix)) continue;
    auto& t = by_name[e.topic];
    t.name = e.topic;
    if (std::find(t.types.begin(), t.types.end(), e.type) == t.types.end()) t.types.push_back(e.type);
    (e.is_writer ? t.writers : t.readers).push_back(&e);
  }
  std::vector<TopicInfo> out;
  for (auto& [name, t] : by_name) {
    std::sort(t.types.begin(), t.types.end());
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<Endpoint> Graph::writers_of(const std::string& topic, const std::string& own_participant) const {
  std::vector<Endpoint> out;
  for (const auto& [guid, e] : endpoints_)
    if (e.is_writer && e.topic == topic && (own_participant.empty() || e.participant_guid != own_participant)) out.push_back(e);
  return out;
}

std::string resolve_topic(const std::string& arg, const std::string& prefix) {
  if (!prefix.empty() && arg.rfind(prefix + kRoot, 0) == 0) return arg;
  if (arg.rfind(kRoot, 0) == 0) return prefix + arg;
  return prefix + kRoot + (arg.rfind('/', 0) == 0 ? arg.substr(1) : arg);
}

EndpointQos matching_reader_qos(const std::vector<Endpoint>& writers) {
  EndpointQos q;
  q.reliable = !writers.empty() && std::all_of(writers.begin(), writers.end(), [](const Endpoint& w) { return w.qos.reliable; });
  q.transient_local = std::any_of(writers.begin(), writers.end(), [](const Endpoint& w) { return w.qos.transient_local; });
  if (!writers.empty()) q.partitions = writers.front().qos.partitions;
  return q;
}

bool RateLimiter::accept(std::chrono::steady_clock::time_point now) {
  if (rate_hz_ <= 0) return true;
  if (next_ && now < *next_) return false;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate_hz_));
  // From the previous slot while keeping up, from now after a pause (no burst to catch up).
  next_ = (next_ && now - *next_ < period) ? *next_ + period : now + period;
  return true;
}

}  // namespace ecoflight::tools
