// The Fast DDS floor under the lockstep (issue 11, docs/performance.md "Ping-pong floor"): two
// processes bounce one PlantState (the lockstep's largest per-step sample) back and forth with
// ecoflight's QoS classes, and the ping side reports the round trip. Each lever the lockstep could
// use is a flag, so every variant is measured on the same machine in the same run:
//   --qos telemetry|command     best effort (PlantState, EnergyState) or reliable (AirspeedCommand)
//   --data-sharing auto|off     Fast DDS data-sharing delivery (auto: Fast DDS' default)
//   --wait listener|waitset|spin
//       listener: the DataReaderListener notifies a condition variable the main thread waits on
//       (what the lockstep does: one thread hand-off per sample);
//       waitset: the main thread blocks in a WaitSet on the reader's data-available condition;
//       spin: the main thread polls take_next_sample() (no hand-off; one core busy).
//
//   ecoflight_bench_pingpong pong [flags]            # in one process
//   ecoflight_bench_pingpong ping [flags] -n 20000   # in another: prints the round trip
// scripts/bench_pingpong.sh runs every variant and Cyclone's ddsperf beside them.
#include <CLI/CLI.hpp>
#include <ecoflight.h>
#include <ecoflightPubSubTypes.h>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "ecoflight/dds/participant.hpp"

namespace {
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string role, qos = "telemetry", data_sharing = "auto", wait = "listener", prefix = "pingpong/";
  int domain = 97;
  long samples = 20000, warmup = 1000;
  double timeout_s = 60;
};

/// Notifies a condition variable on data (the lockstep's listener-to-main-thread hand-off).
class Notify : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader*) override {
    {
      std::lock_guard l(m);
      ++pending;
    }
    cv.notify_one();
  }
  std::mutex m;
  std::condition_variable cv;
  long pending = 0;
};

class Endpoint {
 public:
  explicit Endpoint(const Options& o) : o_(o) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos pq = factory->get_default_participant_qos();
    pq.name("ecoflight-pingpong-" + o.role);
    participant_ = factory->create_participant(o.domain, pq);
    if (!participant_) throw std::runtime_error("cannot create the participant");
    type_ = fdds::TypeSupport(new ecoflight::PlantStatePubSubType());
    type_.register_type(participant_);
    const auto cls = o.qos == "command" ? ecoflight::dds::QosClass::Command : ecoflight::dds::QosClass::Telemetry;
    auto* ping = participant_->create_topic(o.prefix + "ping", type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* pong = participant_->create_topic(o.prefix + "pong", type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    pub_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    sub_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    auto wq = ecoflight::dds::writer_qos(pub_->get_default_datawriter_qos(), cls, 32);
    auto rq = ecoflight::dds::reader_qos(sub_->get_default_datareader_qos(), cls, 32);
    if (o.data_sharing == "off") {
      wq.data_sharing().off();
      rq.data_sharing().off();
    }
    const bool is_ping = o.role == "ping";
    writer_ = pub_->create_datawriter(is_ping ? ping : pong, wq);
    reader_ = sub_->create_datareader(is_ping ? pong : ping, rq, o.wait == "listener" ? &notify_ : nullptr,
                                      o.wait == "listener" ? fdds::StatusMask::data_available() : fdds::StatusMask::none());
    if (!writer_ || !reader_) throw std::runtime_error("cannot create the writer or the reader");
    if (o.wait == "waitset") waitset_.attach_condition(reader_->get_statuscondition());
    reader_->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  }
  ~Endpoint() {
    if (participant_) {
      participant_->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }
  }
  bool matched() {
    fdds::PublicationMatchedStatus p;
    fdds::SubscriptionMatchedStatus s;
    writer_->get_publication_matched_status(p);
    reader_->get_subscription_matched_status(s);
    return p.current_count > 0 && s.current_count > 0;
  }
  void send(ecoflight::PlantState& s) { writer_->write(&s); }
  /// The next sample, waiting by the chosen method; false at the deadline.
  bool receive(ecoflight::PlantState& out, Clock::time_point deadline) {
    fdds::SampleInfo info;
    for (;;) {
      if (reader_->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) return true;
        continue;
      }
      if (Clock::now() > deadline) return false;
      if (o_.wait == "listener") {
        std::unique_lock l(notify_.m);
        notify_.cv.wait_until(l, std::min(deadline, Clock::now() + std::chrono::milliseconds(50)), [&] { return notify_.pending > 0; });
        notify_.pending = 0;
      } else if (o_.wait == "waitset") {
        fdds::ConditionSeq active;
        waitset_.wait(active, eprosima::fastrtps::Duration_t(0, 50'000'000));
      }  // spin: straight back to take
    }
  }

 private:
  const Options& o_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::TypeSupport type_;
  fdds::Publisher* pub_ = nullptr;
  fdds::Subscriber* sub_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  Notify notify_;
  fdds::WaitSet waitset_;
};
}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Fast DDS ping-pong with ecoflight's QoS: the floor under the lockstep."};
  app.add_option("role", o.role, "ping (measures) or pong (echoes)")->required()->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("--qos", o.qos, "telemetry (best effort) or command (reliable)")->check(CLI::IsMember({"telemetry", "command"}));
  app.add_option("--data-sharing", o.data_sharing, "auto (Fast DDS default) or off")->check(CLI::IsMember({"auto", "off"}));
  app.add_option("--wait", o.wait, "listener, waitset or spin")->check(CLI::IsMember({"listener", "waitset", "spin"}));
  app.add_option("--domain", o.domain, "DDS domain");
  app.add_option("--prefix", o.prefix, "topic prefix");
  app.add_option("-n,--samples", o.samples, "round trips measured (ping)");
  app.add_option("--warmup", o.warmup, "round trips before measuring (ping)");
  app.add_option("--timeout", o.timeout_s, "seconds before giving up");
  CLI11_PARSE(app, argc, argv);
  try {
    Endpoint ep(o);
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.timeout_s));
    while (!ep.matched()) {
      if (Clock::now() > deadline) {
        std::fprintf(stderr, "%s: no peer within %g s\n", o.role.c_str(), o.timeout_s);
        return 5;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ecoflight::PlantState s;
    s.vehicle_id(1);
    if (o.role == "pong") {
      // Echo until the ping's last round trip (step = -1 marks the end) or the timeout.
      while (ep.receive(s, deadline)) {
        ep.send(s);
        if (s.step() == static_cast<std::uint64_t>(-1)) return 0;
      }
      std::fprintf(stderr, "pong: timed out\n");
      return 1;
    }
    std::vector<double> rtt_us;
    rtt_us.reserve(static_cast<std::size_t>(o.samples));
    ecoflight::PlantState back;
    const auto t_start = Clock::now();
    Clock::time_point t_measure = t_start;
    for (long k = 0; k < o.warmup + o.samples; ++k) {
      if (k == o.warmup) t_measure = Clock::now();
      s.step(static_cast<std::uint64_t>(k));
      const auto t0 = Clock::now();
      ep.send(s);
      // A best-effort sample can be lost: re-send after 100 ms (counted).
      while (!ep.receive(back, std::min(deadline, Clock::now() + std::chrono::milliseconds(100))) || back.step() != s.step()) {
        if (Clock::now() > deadline) {
          std::fprintf(stderr, "ping: no answer to round trip %ld\n", k);
          return 1;
        }
        if (back.step() != s.step()) ep.send(s);
      }
      if (k >= o.warmup) rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t_measure).count();
    s.step(static_cast<std::uint64_t>(-1));
    ep.send(s);
    ep.receive(back, Clock::now() + std::chrono::seconds(1));
    std::sort(rtt_us.begin(), rtt_us.end());
    const auto q = [&](double p) { return rtt_us[static_cast<std::size_t>(p * static_cast<double>(rtt_us.size() - 1))]; };
    std::printf("qos %s, data-sharing %s, wait %s: %ld round trips, %.0f per second; round trip p50 %.1f us, p99 %.1f us, max %.1f us\n",
                o.qos.c_str(), o.data_sharing.c_str(), o.wait.c_str(), o.samples, static_cast<double>(o.samples) / wall, q(0.5), q(0.99),
                rtt_us.back());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", o.role.c_str(), e.what());
    return 10;
  }
}
