// The DDS graph as discovery reports it (participants, writers, readers), for ecoflight-topics and
// ecoflight-echo. Pure: the tools feed it from Fast DDS' discovery callbacks, tests feed it by
// hand. Nothing here knows which topics ecoflight has: a topic exists when an endpoint announces it.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ecoflight::tools {

/// The QoS policies an endpoint announces in discovery (the history depth is not announced).
struct EndpointQos {
  bool reliable = false;
  bool transient_local = false;  // durability TRANSIENT_LOCAL (or stronger)
  bool exclusive_ownership = false;
  std::string partitions;        // comma-separated, empty for the default partition
};
std::string describe(const EndpointQos& q);  // "reliable, transient local"

struct Endpoint {
  bool is_writer = false;
  std::string guid;               // text of the endpoint's GUID
  std::string participant_guid;   // text of its participant's GUID prefix
  std::string topic;
  std::string type;
  EndpointQos qos;
  bool type_information = false;  // announces XTypes TypeInformation (dds.type_information)
};

/// A topic and who uses it.
struct TopicInfo {
  std::string name;
  std::vector<std::string> types;  // normally one; more is a type conflict worth showing
  std::vector<const Endpoint*> writers, readers;
};

class Graph {
 public:
  /// Discovered or changed (discovery reports a QoS change as the same GUID again).
  void participant(const std::string& guid_prefix, const std::string& name);
  void participant_gone(const std::string& guid_prefix);
  void endpoint(const Endpoint& e);
  void endpoint_gone(const std::string& guid);

  /// Topics whose name starts with `prefix` + "ecoflight/" (every prefix when `any_prefix`),
  /// sorted by name. `own_participant` (the tool itself) is left out.
  std::vector<TopicInfo> topics(const std::string& prefix, bool any_prefix, const std::string& own_participant = {}) const;
  /// The participant's name, or its GUID prefix when discovery gave none (or it is gone).
  std::string participant_name(const std::string& guid_prefix) const;
  /// Writers of exactly this topic, other than the tool's own.
  std::vector<Endpoint> writers_of(const std::string& topic, const std::string& own_participant = {}) const;
  std::size_t endpoint_count() const { return endpoints_.size(); }

 private:
  std::map<std::string, std::string> participants_;  // guid prefix -> name
  std::map<std::string, Endpoint> endpoints_;        // guid -> endpoint
};

/// True for an ecoflight topic under `prefix` ("" = no prefix) or under any prefix.
bool is_ecoflight_topic(const std::string& name, const std::string& prefix, bool any_prefix);
/// The full topic name a user means: "plant/state", "ecoflight/plant/state" and
/// "<prefix>ecoflight/plant/state" all name <prefix>ecoflight/plant/state.
std::string resolve_topic(const std::string& arg, const std::string& prefix);

/// The reader QoS that matches a set of writers and gets the most from them: reliable only when
/// every writer is reliable (a reliable reader does not match a best-effort writer), transient
/// local when any writer keeps history for late joiners (a volatile writer still matches). The
/// partitions are reported, not applied (they are a subscriber's QoS; ecoflight uses none).
EndpointQos matching_reader_qos(const std::vector<Endpoint>& writers);

/// At most `rate_hz` accepted per second (0 = no limit), by the caller's clock.
class RateLimiter {
 public:
  explicit RateLimiter(double rate_hz) : rate_hz_(rate_hz) {}
  bool accept(std::chrono::steady_clock::time_point now);

 private:
  double rate_hz_;
  std::optional<std::chrono::steady_clock::time_point> next_;
};

}  // namespace ecoflight::tools
