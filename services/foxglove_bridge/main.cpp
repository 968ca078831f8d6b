// ecoflight-foxglove-bridge: the ecoflight topics, live, over the Foxglove WebSocket protocol
// (JSON, with JSON Schemas generated from the IDL), plus the mission dashboard page on the same
// port. Foxglove Studio connects to ws://host:8765; a browser opens http://host:8765/.
//
// The topics come from DDS discovery, like ecoflight-topics: every ecoflight topic with a writer of
// an IDL type is advertised (--topics narrows it), with a reader whose QoS matches the writers'
// (so a transient-local status or reply is seen late too). Samples are forwarded at most
// --max-rate per second per topic and vehicle (0: all of them). docs/tooling.md has the walkthrough.
#include <CLI/CLI.hpp>
#include <ecoflight_reflect.h>
#include <spdlog/spdlog.h>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "bridge_core.hpp"
#include "discovery.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/sim_clock.hpp"  // split_list
#include "protocol.hpp"
#include "ws_server.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;
namespace fdds = eprosima::fastdds::dds;
namespace fg = ::ecoflight::foxglove;

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

/// One bridged topic: takes every sample, forwards the subscribed and not throttled ones as JSON.
class Forwarder : public fdds::DataReaderListener {
 public:
  Forwarder(const reflect::TypeInfo& type, fg::Server& server, double rate_hz)
      : type_(type), server_(server), throttle_(rate_hz), sample_(type.create()) {}
  ~Forwarder() override {
    type_.destroy(sample_);
    for (auto& [vehicle, h] : held_) type_.destroy(h.sample);
  }
  void set_channel(std::uint32_t c) { channel_ = c; }

  void on_data_available(fdds::DataReader* reader) override {
    std::lock_guard l(m_);
    fdds::SampleInfo info;
    while (reader->take_next_sample(sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++received_;
      const std::uint64_t now_ns = wall_ns();
      const std::int64_t sent_ns = info.source_timestamp.to_ns();
      if (sent_ns > 0) latency_.add(static_cast<double>(static_cast<std::int64_t>(now_ns) - sent_ns) * 1e-9);
      const std::uint32_t channel = channel_;
      if (channel == 0 || !server_.has_subscribers(channel)) continue;
      const std::uint32_t vehicle = type_.vehicle_id(sample_);
      if (!throttle_.accept(channel, vehicle, fg::Clock::now())) {
        // Kept as the newest of its vehicle (a buffer swap, no copy): flush() forwards it once
        // the limiter allows, unless a newer sample is forwarded first.
        ++throttled_;
        Held& h = held_[vehicle];
        if (!h.sample) h.sample = type_.create();
        std::swap(sample_, h.sample);
        h.received_ns = now_ns;
        throttle_.hold(channel, vehicle);
        continue;
      }
      json_.clear();
      type_.to_json(json_, sample_);
      server_.publish(channel, now_ns, json_);
      ++forwarded_;
    }
  }
  /// Forwards the held samples whose turn has come (the throttle's trailing edge).
  void flush() {
    std::lock_guard l(m_);
    const std::uint32_t channel = channel_;
    for (const auto& [ch, vehicle] : throttle_.due(fg::Clock::now())) {
      if (ch != channel || !server_.has_subscribers(channel)) continue;
      json_.clear();
      const Held& h = held_[vehicle];
      type_.to_json(json_, h.sample);
      server_.publish(channel, h.received_ns, json_);
      ++forwarded_;
      --throttled_;
    }
  }
  std::string summary() {
    std::lock_guard l(m_);
    return std::to_string(received_) + " received, " + std::to_string(forwarded_) + " forwarded, " + std::to_string(throttled_) +
           " throttled; DDS latency " + latency_.summary();
  }

 private:
  const reflect::TypeInfo& type_;
  fg::Server& server_;
  fg::Throttle throttle_;
  void* sample_;
  std::atomic<std::uint32_t> channel_{0};
  std::string json_;
  fg::LatencyStats latency_;
  std::uint64_t received_ = 0, forwarded_ = 0, throttled_ = 0;
  struct Held {
    void* sample = nullptr;  // the newest throttled sample of its vehicle
    std::uint64_t received_ns = 0;
  };
  std::map<std::uint32_t, Held> held_;  // by vehicle
  std::mutex m_;
};

struct Bridged {
  fdds::DataReader* reader = nullptr;
  std::unique_ptr<Forwarder> forwarder;
};

}  // namespace

int main(int argc, char** argv) {
  fg::ServerOptions opt;
  std::string topics_arg;
  double rate_hz = 50, gone_after_s = 10;
  if (const char* root = std::getenv("ECOFLIGHT_WEB_ROOT"); root && *root) opt.web_root = root;
  else opt.web_root = ECOFLIGHT_DEFAULT_WEB_ROOT;
  const auto add_options = [&](CLI::App& app) {
    app.add_option("--address", opt.address, "Address to listen on (0.0.0.0: every interface; 127.0.0.1: this host only)");
    app.add_option("--port", opt.port, "TCP port for WebSocket (Foxglove) and HTTP (dashboard); 0: any free port")->capture_default_str();
    app.add_option("--web-root", opt.web_root, "Directory of the dashboard page (env ECOFLIGHT_WEB_ROOT)")->capture_default_str();
    app.add_option("--max-rate", rate_hz, "Samples per second forwarded per topic and vehicle; 0: every sample")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--topics", topics_arg, "Only these topics, comma-separated (plant/state,energy/state); default: every ecoflight topic");
    app.add_option("--gone-after", gone_after_s, "Seconds without a writer before a topic is unadvertised")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
  };
  tools::DiscoveryListener listener;
  return edds::run_service(
      "foxglove_bridge", "Serve the ecoflight topics live over the Foxglove WebSocket protocol, and the mission dashboard.", argc, argv,
      add_options,
      [&](edds::ServiceContext& ctx) {
        const auto& settings = ctx.participant.settings();
        opt.metadata = {{"domain", std::to_string(settings.domain_id)}, {"topic_prefix", settings.topic_prefix},
                        {"version", ECOFLIGHT_VERSION}};
        std::unique_ptr<fg::Server> server;
        try {
          server = std::make_unique<fg::Server>(opt);
        } catch (const std::exception& e) {
          spdlog::error("{}", e.what());
          ctx.heartbeat.set(edds::Heartbeat::State::Error, e.what(), exit_code::kListenFailed);
          return exit_code::kListenFailed;
        }
        const std::string where = opt.address + ":" + std::to_string(server->port());
        spdlog::info("Foxglove WebSocket on ws://{} (subprotocol {}), dashboard on http://{}/ from {}; at most {} samples/s per topic and vehicle",
                     where, fg::kSubprotocol, where, opt.web_root.string(), rate_hz);
        ctx.heartbeat.set(edds::Heartbeat::State::Running, "ws://" + where);

        const std::string own = tools::DiscoveryListener::text(ctx.participant.raw()->guid().guidPrefix);
        fg::TopicSelector selector(settings.topic_prefix, split_list(topics_arg), gone_after_s);
        std::map<std::string, Bridged> bridged;
        const auto known = [](const std::string& type) { return reflect::find_type(type) != nullptr; };
        while (!edds::shutdown_requested()) {
          const auto topics = listener.with_graph([&](const tools::Graph& g) { return g.topics(settings.topic_prefix, false, own); });
          for (const auto& ch : selector.update(topics, fg::Clock::now(), known)) {
            if (!ch.added) {
              spdlog::info("{}: no writer for {} s, unadvertised", ch.topic, gone_after_s);
              server->unadvertise(ch.topic);
              continue;
            }
            const reflect::TypeInfo& type = *reflect::find_type(ch.type);
            auto& b = bridged[ch.topic];
            if (!b.reader) {
              auto* t = ctx.participant.topic_of_type(ch.topic, fdds::TypeSupport(type.make_pubsub()));
              const auto rq = tools::tool_reader_qos(ctx.participant.raw_subscriber()->get_default_datareader_qos(), ch.qos, 8);
              b.forwarder = std::make_unique<Forwarder>(type, *server, rate_hz);
              b.reader = ctx.participant.raw_subscriber()->create_datareader(t, rq, b.forwarder.get());
              if (!b.reader) throw edds::DdsError("cannot create a DataReader on topic '" + ch.topic + "'");
            }
            const auto id = server->advertise(ch.topic, type.type_name, type.json_schema);
            b.forwarder->set_channel(id);
            spdlog::info("{} [{}]: channel {}, {} reader", ch.topic, type.type_name, id, tools::describe(ch.qos));
          }
          // The throttle's trailing edge every 20 ms; the graph every 100 ms.
          for (int i = 0; i < 5 && !edds::shutdown_requested(); ++i) {
            for (auto& [topic, b] : bridged)
              if (b.forwarder) b.forwarder->flush();
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
        }
        for (auto& [topic, b] : bridged) {
          ctx.participant.raw_subscriber()->delete_datareader(b.reader);
          spdlog::info("{}: {}", topic, b.forwarder->summary());
        }
        const auto st = server->stats();
        spdlog::info("clients: {} connected in all; {} data frames sent ({} bytes), {} dropped for full client queues; {} HTTP requests",
                     st.clients_connected, st.frames_sent, st.bytes_sent, st.frames_dropped, st.http_requests);
        server->stop();
        return exit_code::kOk;
      },
      &listener);
}
