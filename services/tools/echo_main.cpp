// ecoflight-echo TOPIC: the samples on one ecoflight topic, printed as JSON lines or CSV with the
// field names of the IDL (like `ros2 topic echo`). The type is the one the topic's writers
// announce in discovery, and the reader's QoS matches theirs: reliable when they all are, and
// transient local when one keeps history, so a latched sample (a trajectory reply, a status) is
// seen by an echo started after it was written.
//
//   ecoflight-echo plant/state --count 5             # 5 PlantState samples as JSON lines
//   ecoflight-echo energy/state --format csv --rate 2 # at most 2 rows per second
//   ecoflight-echo trajectory/reply --count 1         # the latest reply, even if it came earlier
//   ecoflight-echo status --vehicle 1                 # heartbeats of vehicle 1 only
//
// TOPIC is the name without the prefix ("plant/state" or "ecoflight/plant/state") or the full
// name. Exit 0 after --count samples or on Ctrl-C; 5 (kNothingSeen) when no writer of the topic
// appears, or no sample arrives, within --timeout.
#include <CLI/CLI.hpp>
#include <ecoflight_reflect.h>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "discovery.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/dds/runtime.hpp"
#include "ecoflight/exit_codes.hpp"
#include "graph.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

/// Takes every sample, filters, throttles and prints it; stops the tool after `count`.
class Printer : public fdds::DataReaderListener {
 public:
  Printer(const reflect::TypeInfo& type, bool csv, std::optional<std::uint32_t> vehicle, std::uint64_t count, double rate_hz)
      : type_(type), csv_(csv), vehicle_(vehicle), count_(count), limiter_(rate_hz), sample_(type.create()) {}
  ~Printer() override { type_.destroy(sample_); }

  void on_data_available(fdds::DataReader* reader) override {
    std::lock_guard l(m_);
    fdds::SampleInfo info;
    while (reader->take_next_sample(sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || done()) continue;
      if (vehicle_ && type_.has_vehicle_id && type_.vehicle_id(sample_) != *vehicle_) continue;
      if (!limiter_.accept(Clock::now())) continue;
      line_.clear();
      if (csv_) {
        if (printed_ == 0) (line_ = type_.csv_header) += '\n';
        type_.csv_row(line_, sample_);
      } else {
        type_.to_json(line_, sample_);
      }
      line_ += '\n';
      std::fwrite(line_.data(), 1, line_.size(), stdout);
      std::fflush(stdout);
      ++printed_;
      if (done()) edds::request_shutdown();
    }
  }
  std::uint64_t printed() const {
    std::lock_guard l(m_);
    return printed_;
  }

 private:
  bool done() const { return count_ > 0 && printed_ >= count_; }
  const reflect::TypeInfo& type_;
  bool csv_;
  std::optional<std::uint32_t> vehicle_;
  std::uint64_t count_;
  tools::RateLimiter limiter_;
  void* sample_;
  std::string line_;
  std::uint64_t printed_ = 0;
  mutable std::mutex m_;
};

eprosima::fastrtps::Duration_t seconds(double s) {
  const auto sec = static_cast<std::int32_t>(s);
  return eprosima::fastrtps::Duration_t(sec, static_cast<std::uint32_t>((s - sec) * 1e9));
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Print the samples of one ecoflight topic as JSON lines or CSV (type and QoS from discovery)."};
  std::string topic_arg, format = "json", reliability = "auto", durability = "auto";
  std::optional<std::uint32_t> vehicle;
  std::uint64_t count = 0;
  double rate_hz = 0, timeout_s = 10.0;
  int depth = 100;
  app.add_option("topic", topic_arg, "Topic: plant/state, ecoflight/plant/state or the full name with its prefix")->required();
  app.add_option("--vehicle", vehicle, "Only samples of this vehicle id (default: every vehicle)");
  app.add_option("-n,--count", count, "Exit after this many samples (default: until Ctrl-C)");
  app.add_option("--rate", rate_hz, "Print at most this many samples per second; the others are dropped (default: all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--format", format, "json (one object per line) or csv (a header, then one row per sample)")
      ->check(CLI::IsMember({"json", "csv"}));
  app.add_option("--timeout", timeout_s, "Seconds to wait for a writer and then for the first sample (0: forever)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--reliability", reliability, "auto (as the writers), reliable or best-effort")
      ->check(CLI::IsMember({"auto", "reliable", "best-effort"}));
  app.add_option("--durability", durability, "auto (as the writers), volatile or transient-local")
      ->check(CLI::IsMember({"auto", "volatile", "transient-local"}));
  app.add_option("--depth", depth, "Reader history depth per instance")->check(CLI::PositiveNumber);
  edds::ToolSetup setup;
  if (const auto stop = edds::setup_tool(app, "ecoflight-echo", argc, argv, setup)) return *stop;
  const edds::Settings& settings = setup.settings;
  edds::install_signal_handlers();
  const std::string topic = tools::resolve_topic(topic_arg, settings.topic_prefix);
  const auto start = Clock::now();
  const auto timed_out = [&] { return timeout_s > 0 && std::chrono::duration<double>(Clock::now() - start).count() > timeout_s; };
  tools::DiscoveryListener listener;
  try {
    edds::Participant participant(settings, "ecoflight-echo", &listener);
    const std::string own = tools::DiscoveryListener::text(participant.raw()->guid().guidPrefix);
    // The writers of the topic, from discovery: their type and QoS decide the reader's.
    std::vector<tools::Endpoint> writers;
    while (!edds::shutdown_requested()) {
      writers = listener.with_graph([&](const tools::Graph& g) { return g.writers_of(topic, own); });
      if (!writers.empty() || timed_out()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (writers.empty()) {
      if (edds::shutdown_requested()) return exit_code::kOk;
      std::string seen;
      listener.with_graph([&](const tools::Graph& g) {
        for (const auto& t : g.topics(settings.topic_prefix, false, own)) seen += (seen.empty() ? "" : ", ") + t.name;
        return 0;
      });
      std::fprintf(stderr, "ecoflight-echo: no writer of '%s' on domain %d within %g s (ecoflight topics with writers or readers: %s)\n",
                   topic.c_str(), settings.domain_id, timeout_s, seen.empty() ? "none" : seen.c_str());
      return exit_code::kNothingSeen;
    }
    const reflect::TypeInfo* type = reflect::find_type(writers.front().type);
    if (!type) {
      std::fprintf(stderr, "ecoflight-echo: '%s' has type '%s', which is not an ecoflight type (idl/ecoflight.idl)\n", topic.c_str(),
                   writers.front().type.c_str());
      return exit_code::kFailure;
    }
    auto qos = tools::matching_reader_qos(writers);
    if (reliability != "auto") qos.reliable = reliability == "reliable";
    if (durability != "auto") qos.transient_local = durability == "transient-local";

    auto* t = participant.topic_of_type(topic, fdds::TypeSupport(type->make_pubsub()));
    fdds::DataReaderQos rq = tools::tool_reader_qos(participant.raw_subscriber()->get_default_datareader_qos(), qos, depth);
    if (qos.reliable) rq.reliable_reader_qos().times.heartbeatResponseDelay = seconds(settings.reliable.heartbeat_response_delay_s);

    Printer printer(*type, format == "csv", vehicle, count, rate_hz);
    auto* reader = participant.raw_subscriber()->create_datareader(t, rq, &printer);
    if (!reader) throw edds::DdsError("cannot create a DataReader on topic '" + topic + "'");
    std::fprintf(stderr, "ecoflight-echo: %s [%s], %s reader, %zu writer%s\n", topic.c_str(), type->type_name,
                 tools::describe(qos).c_str(), writers.size(), writers.size() == 1 ? "" : "s");
    while (!edds::shutdown_requested()) {
      if (printer.printed() == 0 && timed_out()) {
        participant.delete_readers();
        std::fprintf(stderr, "ecoflight-echo: no sample on '%s' within %g s (%zu writer%s matched%s)\n", topic.c_str(), timeout_s,
                     writers.size(), writers.size() == 1 ? "" : "s", vehicle ? ("; vehicle " + std::to_string(*vehicle)).c_str() : "");
        return exit_code::kNothingSeen;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    participant.delete_readers();
    return exit_code::kOk;
  } catch (const std::exception& e) {
    std::cerr << "ecoflight-echo: " << e.what() << "\n";
    return exit_code::kDds;
  }
}
