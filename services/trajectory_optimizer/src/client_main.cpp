// ecoflight-plan-client: builds a take-off / landing / custom request (the flags of ecoflight-plan),
// sends it to ecoflight-trajectory-optimizer over DDS, waits for the reply with its request id,
// prints the summary and writes the same CSV as ecoflight-plan (trajopt::write_csv).
#include <CLI/CLI.hpp>
#include <ecoflightPubSubTypes.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "client_exit.hpp"
#include "dds_convert.hpp"
#include "problem_flags.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/dds/plant_watch.hpp"
#include "ecoflight/lockstep.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"

namespace {
using namespace ecoflight;
using namespace ecoflight::trajopt;
namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;

int fail(int code, const std::string& msg) {
  std::cerr << "ecoflight-plan-client: " << msg << "\n";
  return code;
}

/// Waits until the request writer has matched at least one reader (the service), at most until `deadline`.
bool wait_matched(eprosima::fastdds::dds::DataWriter* w, Clock::time_point deadline) {
  for (;;) {
    eprosima::fastdds::dds::PublicationMatchedStatus st;
    if (w->get_publication_matched_status(st) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK && st.current_count > 0) return true;
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Request a minimum-energy trajectory from ecoflight-trajectory-optimizer over DDS and write it as CSV."};
  app.set_version_flag("--version", std::string("ecoflight-plan-client ") + ECOFLIGHT_VERSION);
  ProblemFlags flags;
  std::string config_file, out_csv;
  double timeout_s = 120.0, incentive_k = 0.0;
  std::uint64_t request_id = 0;
  bool quiet = false;
  add_problem_flags(app, flags);
  app.add_option("-c,--config", config_file, "ecoflight YAML config file (dds.* for the domain, optimizer.nodes, vehicle)");
  app.add_option("--incentive-k", incentive_k, "Incentive decay rate k [1/m^2] (0 = the service's config)")
      ->check(finite_at_least(0.0, false));
  app.add_option("-o,--output", out_csv, "Write the trajectory CSV here");
  app.add_option("--timeout", timeout_s, "Seconds to wait for the service and its reply")->check(finite_at_least(0.0, true));
  app.add_option("--request-id", request_id, "Request id, at least 1 (default: from the clock and pid)")
      ->check(CLI::Range(std::uint64_t{1}, std::numeric_limits<std::uint64_t>::max()));
  app.add_flag("-q,--quiet", quiet, "Print only the summary");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }

  Config cfg;
  edds::Settings settings;
  try {
    cfg = config_file.empty() ? default_config() : load_config_file(config_file);
    settings = edds::resolve_settings(cfg.cosim.dds);
  } catch (const ConfigError& e) {
    return fail(exit_code::kConfig, e.what());
  } catch (const edds::DdsError& e) {
    return fail(exit_code::kConfig, e.what());
  }

  Problem problem;
  if (std::string err; !make_problem(flags, cfg.optimizer.nodes, problem, err)) return fail(exit_code::kUsage, err);
  const double mass = flags.mass_kg;
  if (request_id == 0)
    request_id = (static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()) << 16) ^
                 static_cast<std::uint64_t>(::getpid());

  try {
    edds::Participant participant(settings, "ecoflight-plan-client");
    std::mutex m;
    std::condition_variable cv;
    // Replies carrying our request_id, with the identity of the request they answer. Ours is the
    // one whose related_sample_identity is our request sample's identity; a service that does not
    // set it (unknown identity) is matched by request_id alone.
    using eprosima::fastrtps::rtps::SampleIdentity;
    std::vector<std::pair<ServiceReply, SampleIdentity>> candidates;
    std::optional<SampleIdentity> sent;  // set once the request is written
    std::optional<ServiceReply> reply;
    bool by_identity = false;
    auto pick = [&] {
      if (!sent) return false;
      for (const auto& [rep, rel] : candidates)
        if (rel == *sent || rel == SampleIdentity::unknown()) {
          reply = rep;
          by_identity = rel == *sent;
          return true;
        }
      return false;
    };
    // Until the request is sent the watch waits without limit (--timeout bounds the discovery);
    // from then on, a live service's heartbeat (latched, 1 Hz) must arrive within sim.peer_timeout_s.
    lockstep::PeerWatch service_watch(
        "trajectory optimizer", lockstep::PeerWatch::Timing{cfg.cosim.sim.peer_timeout_s, std::numeric_limits<double>::infinity(), ""},
        Clock::now());
    edds::ReaderScope scope(participant);  // readers die before the state above
    participant.reader_with_info<ecoflight::TrajectoryReplyPubSubType>(
        edds::topic::kTrajectoryReply, edds::QosClass::Latched,
        [&](const ecoflight::TrajectoryReply& r, const eprosima::fastdds::dds::SampleInfo& info) {
          if (r.request_id() != request_id) return;  // another client's reply
          std::lock_guard lock(m);
          candidates.emplace_back(from_msg(r), info.related_sample_identity);
          cv.notify_all();
        });
    // The service's heartbeat: a service that dies while our request is outstanding (kill -9 says
    // no goodbye) is reported within sim.peer_timeout_s, exit code 24, instead of after --timeout.
    participant.reader_with_info<ecoflight::ServiceStatusPubSubType>(
        edds::topic::kStatus, edds::QosClass::Latched,
        [&](const ecoflight::ServiceStatus& st, const eprosima::fastdds::dds::SampleInfo& info) {
          if (st.service().to_string() != "trajectory_optimizer") return;
          std::lock_guard lock(m);
          service_watch.heartbeat(edds::writer_instance(info), edds::peer_state_of(static_cast<int>(st.state())), st.step(),
                                  st.detail().to_string(), Clock::now());
          cv.notify_all();
        },
        16);
    auto writer = participant.writer<ecoflight::TrajectoryRequestPubSubType>(edds::topic::kTrajectoryRequest, edds::QosClass::Command);
    const auto t0 = Clock::now();
    const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    if (!wait_matched(writer.raw(), deadline))
      return fail(exit_code::kTrajectoryTimeout, "no trajectory optimizer on domain " + std::to_string(settings.domain_id) +
                                                     ", topic '" + participant.topic_name(edds::topic::kTrajectoryRequest) +
                                                     "' within " + std::to_string(timeout_s) + " s");
    ecoflight::TrajectoryRequest msg = to_msg(problem, settings.vehicle_id, request_id, mass, incentive_k);
    if (!quiet)
      std::printf("# request %llu: %s, tf = %g s, N = %d, incentive %s, mass %s, vehicle %u, domain %d\n",
                  static_cast<unsigned long long>(request_id), flags.mode.c_str(), flags.tf_s, problem.nodes, problem.landing_incentive ? "on" : "off",
                  mass > 0 ? (std::to_string(mass) + " kg").c_str() : "service config", settings.vehicle_id, settings.domain_id);
    const auto t_send = Clock::now();
    eprosima::fastrtps::rtps::WriteParams params;
    if (!writer.write(msg, params)) return fail(exit_code::kDds, "DDS refused the request");
    {
      std::unique_lock lock(m);
      sent = params.sample_identity();
      service_watch.retime(
          lockstep::PeerWatch::Timing{cfg.cosim.sim.peer_timeout_s, cfg.cosim.sim.peer_timeout_s, "sim.peer_timeout_s after the request"},
          Clock::now());
      // A service that ended normally (SIGTERM) before replying is lost to this request as well.
      auto service_gone = [&] {
        const auto now = Clock::now();
        return service_watch.lost(now) || service_watch.ended_normally(now);
      };
      while (!pick()) {
        if (service_gone())
          return fail(exit_code::kTrajectoryServiceLost,
                      "request " + std::to_string(request_id) + ": " + service_watch.message(Clock::now()) + "; no reply will come");
        if (Clock::now() >= deadline)
          return fail(exit_code::kTrajectoryTimeout,
                      "no reply to request " + std::to_string(request_id) + " within " + std::to_string(timeout_s) + " s");
        cv.wait_until(lock, std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
      }
    }
    const double round_trip = std::chrono::duration<double>(Clock::now() - t_send).count();
    participant.delete_readers();
    const ServiceReply& r = *reply;
    std::printf("request_id: %llu\ncorrelated_by: %s\nstatus: %s\nreason: %s\niterations: %u\nenergy_J: %.6f\nsolve_time_s: %.3f\nround_trip_s: %.3f\nnodes: %zu\n",
                static_cast<unsigned long long>(r.request_id), by_identity ? "request_id+sample_identity" : "request_id",
                to_string(r.status), r.reason.c_str(), r.iterations, r.energy_J, r.solve_time_s, round_trip, r.node_times_s.size());
    if (!out_csv.empty() && !r.node_times_s.empty()) {
      Config c = cfg;
      if (mass > 0.0) {
        auto& d = c.params.drone;
        d.body.mass_kg = mass - d.battery.mass_kg - d.payload.mass_kg;
      }
      if (r.states.size() != r.node_times_s.size() || r.controls.size() != r.node_times_s.size())
        return fail(exit_code::kTrajectoryFailed, "reply arrays differ in size: " + std::to_string(r.node_times_s.size()) + " times, " +
                                                      std::to_string(r.states.size()) + " states, " + std::to_string(r.controls.size()) +
                                                      " controls");
      write_csv(out_csv, to_solution(r), MotorPowerModel::from(Vehicle::from(c.params)));
      std::printf("wrote %s\n", out_csv.c_str());
    }
    const int code = client_exit_code(r.status);
    if (code == exit_code::kOk) return code;
    if (code == exit_code::kTrajectoryInvalid) return fail(code, "request rejected: " + r.reason);
    if (code == exit_code::kTrajectoryBusy) return fail(code, "service busy, retry later: " + r.reason);
    return fail(code, std::string(to_string(r.status)) + ": " + r.reason);
  } catch (const ConfigError& e) {  // DDS-Security credentials (ECOFLIGHT_SECURITY_DIR)
    return fail(exit_code::kConfig, e.what());
  } catch (const edds::DdsError& e) {
    return fail(exit_code::kDds, e.what());
  } catch (const std::exception& e) {
    return fail(exit_code::kFailure, e.what());
  }
}
