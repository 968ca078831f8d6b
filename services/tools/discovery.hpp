// Fast DDS discovery into a tools::Graph: the participant listener of ecoflight-topics and
// ecoflight-echo. Every discovered participant, writer and reader of the domain is recorded, with
// the QoS its announcement carries; an optional callback sees each change as it happens (--watch).
#pragma once

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include <algorithm>
#include <functional>
#include <mutex>
#include <sstream>
#include <string>

#include "graph.hpp"

namespace ecoflight::tools {

/// What happened, for --watch: "+" discovered, "-" removed, "~" QoS changed.
struct GraphEvent {
  char what = '+';
  bool is_participant = false;
  Endpoint endpoint;             // for an endpoint
  std::string participant_name;  // of the participant (or the endpoint's)
};

/// The DataReader QoS of a tool (ecoflight-echo, the Foxglove bridge) that reads a topic whose
/// writers announced `q` (matching_reader_qos): their reliability and durability, keep last
/// `depth` per instance, and room for every vehicle and service instance (ServiceStatus is keyed
/// by both), so no small instance limit drops samples.
inline eprosima::fastdds::dds::DataReaderQos tool_reader_qos(eprosima::fastdds::dds::DataReaderQos rq, const EndpointQos& q, int depth) {
  namespace fdds = eprosima::fastdds::dds;
  rq.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  rq.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  rq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  rq.history().depth = depth;
  rq.resource_limits().max_instances = 4096;
  rq.resource_limits().max_samples_per_instance = depth;
  rq.resource_limits().max_samples = 4096 * depth;
  rq.resource_limits().allocated_samples = std::min(depth, 64);
  return rq;
}

class DiscoveryListener : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  using OnEvent = std::function<void(const GraphEvent&)>;
  explicit DiscoveryListener(OnEvent on_event = {}) : on_event_(std::move(on_event)) {}

  template <class F>
  auto with_graph(F&& f) const {
    std::lock_guard l(m_);
    return f(graph_);
  }

  template <class G>
  static std::string text(const G& guid_or_prefix) {
    std::ostringstream o;
    o << guid_or_prefix;
    return o.str();
  }

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const std::string prefix = text(info.info.m_guid.guidPrefix), name = info.info.m_participantName.to_string();
    GraphEvent ev;
    ev.is_participant = true;
    ev.participant_name = name.empty() ? prefix : name;
    {
      std::lock_guard l(m_);
      if (info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT) {
        graph_.participant_gone(prefix);
        ev.what = '-';
      } else {
        graph_.participant(prefix, name);
        ev.what = info.status == S::CHANGED_QOS_PARTICIPANT ? '~' : '+';
      }
    }
    if (on_event_) on_event_(ev);
  }

  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    endpoint_event(true, info.info, info.status == S::REMOVED_WRITER ? '-' : info.status == S::CHANGED_QOS_WRITER ? '~' : '+');
  }

  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    endpoint_event(false, info.info, info.status == S::REMOVED_READER ? '-' : info.status == S::CHANGED_QOS_READER ? '~' : '+');
  }

 private:
  /// A writer's or reader's announcement (WriterProxyData, ReaderProxyData) as an Endpoint.
  template <class ProxyData>
  static Endpoint make(bool writer, const ProxyData& d) {
    Endpoint e;
    e.is_writer = writer, e.guid = text(d.guid()), e.participant_guid = text(d.guid().guidPrefix);
    e.topic = d.topicName().to_string(), e.type = d.typeName().to_string();
    const auto& q = d.m_qos;
    e.qos.reliable = q.m_reliability.kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
    e.qos.transient_local = q.m_durability.kind != eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
    e.qos.exclusive_ownership = q.m_ownership.kind == eprosima::fastdds::dds::EXCLUSIVE_OWNERSHIP_QOS;
    for (const auto& p : q.m_partition) e.qos.partitions += (e.qos.partitions.empty() ? "" : ",") + std::string(p.name());
    e.type_information = d.has_type_information() && d.type_information().assigned();
    return e;
  }
  template <class ProxyData>
  void endpoint_event(bool writer, const ProxyData& d, char what) {
    endpoint_event(what, make(writer, d));
  }
  void endpoint_event(char what, Endpoint e) {
    GraphEvent ev;
    ev.what = what;
    {
      std::lock_guard l(m_);
      if (what == '-') graph_.endpoint_gone(e.guid);
      else graph_.endpoint(e);
      ev.participant_name = graph_.participant_name(e.participant_guid);
    }
    ev.endpoint = std::move(e);
    if (on_event_) on_event_(ev);
  }

  mutable std::mutex m_;
  Graph graph_;
  OnEvent on_event_;
};

}  // namespace ecoflight::tools
