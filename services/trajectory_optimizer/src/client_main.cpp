// ecoflight-plan-client: builds a take-off / landing / custom request (the flags of ecoflight-plan),
// sends it to ecoflight-trajectory-optimizer over DDS, waits for the reply with its request id,
// prints the summary and writes the same CSV as ecoflight-plan (trajopt::write_csv).
#include <CLI/CLI.hpp>
#include <ecoflightPubSubTypes.h>
#include <unistd.h>

#include <algorithm>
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
constexpr double kFirstResendS = 0.2;  // an unacknowledged request is re-sent after this, then 2x, 4x, ...
constexpr double kMaxResendS = 2.0;
constexpr double kMaxBackoffS = 30.0;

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
  bool quiet = false, multi_start = false;
  std::uint32_t retries = 0;
  double retry_backoff_s = 1.0;
  add_problem_flags(app, flags);
  app.add_option("-c,--config", config_file, "ecoflight YAML config file (dds.* for the domain, optimizer.nodes, vehicle)");
  app.add_option("--incentive-k", incentive_k, "Incentive decay rate k [1/m^2] (0 = the service's config)")
      ->check(finite_at_least(0.0, false));
  app.add_option("-o,--output", out_csv, "Write the trajectory CSV here");
  app.add_option("--timeout", timeout_s, "Seconds to wait for the service and its reply")->check(finite_at_least(0.0, true));
  app.add_option("--request-id", request_id, "Request id, at least 1 (default: from the clock and pid)")
      ->check(CLI::Range(std::uint64_t{1}, std::numeric_limits<std::uint64_t>::max()));
  app.add_option("--retries", retries,
                 "Retries after a retryable failure: the service busy (exit 23), lost (24; the retry waits for a live instance), "
                 "or no reply within --timeout (20); each attempt has its own --timeout")
      ->check(CLI::Range(0u, 1000u));
  app.add_option("--retry-backoff", retry_backoff_s, "Seconds before the first retry, doubled for every further one (at most 30 s)")
      ->check(finite_at_least(0.0, false));
  app.add_flag("--multi-start", multi_start, "Ask the service to solve from every start and keep the best (prints every start)");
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
    using eprosima::fastrtps::rtps::SampleIdentity;
    std::mutex m;
    std::condition_variable cv;
    // Replies and acknowledgements carrying our request_id, with the identity of the request sample
    // they answer. Ours answer one of the samples this attempt wrote (every re-send is a new sample
    // of the same request); a service that does not set the identity (unknown) is matched by
    // request_id alone.
    std::vector<std::pair<ServiceReply, SampleIdentity>> candidates;
    std::vector<SampleIdentity> acks;
    std::vector<SampleIdentity> sent;  // this attempt's request samples
    std::optional<ServiceReply> reply;
    bool by_identity = false;
    auto ours = [&](const SampleIdentity& rel) {
      return rel == SampleIdentity::unknown() || std::find(sent.begin(), sent.end(), rel) != sent.end();
    };
    auto pick = [&] {
      for (const auto& [rep, rel] : candidates)
        if (ours(rel)) {
          reply = rep;
          by_identity = rel != SampleIdentity::unknown();
          return true;
        }
      return false;
    };
    auto acknowledged = [&] { return std::any_of(acks.begin(), acks.end(), ours); };
    // The service's heartbeat (latched, 1 Hz): once heard, a silence of sim.peer_timeout_s means the
    // service is lost. One not heard yet is not called lost (--timeout bounds that wait): in a burst
    // of 50 clients, discovery of the status topic can lag the request topic's by more than that.
    // A new watch for every attempt: one that follows the instance that died would call any other
    // instance a restart, i.e. lost.
    const lockstep::PeerWatch::Timing watch_timing{cfg.cosim.sim.peer_timeout_s, std::numeric_limits<double>::infinity(), ""};
    // Once an instance acknowledged the request, only its heartbeats count, and one must be heard
    // within sim.peer_timeout_s of the acknowledgement (the acknowledgement means discovery is done).
    const double acked_startup_s = cfg.cosim.sim.peer_timeout_s;
    std::optional<std::uint64_t> acker, followed;
    std::optional<lockstep::PeerWatch> service_watch;
    service_watch.emplace("trajectory optimizer", watch_timing, Clock::now());
    edds::ReaderScope scope(participant);  // readers die before the state above
    participant.reader_with_info<ecoflight::TrajectoryReplyPubSubType>(
        edds::topic::kTrajectoryReply, edds::QosClass::Latched,
        [&](const ecoflight::TrajectoryReply& r, const eprosima::fastdds::dds::SampleInfo& info) {
          if (r.request_id() != request_id) return;  // another client's reply
          std::lock_guard lock(m);
          candidates.emplace_back(from_msg(r), info.related_sample_identity);
          cv.notify_all();
        },
        1, false, 64);  // deep: in a burst, other clients' replies must not push ours out before it is taken
    participant.reader_with_info<ecoflight::TrajectoryAcceptedPubSubType>(
        edds::topic::kTrajectoryAccepted, edds::QosClass::Command,
        [&](const ecoflight::TrajectoryAccepted& a, const eprosima::fastdds::dds::SampleInfo& info) {
          if (a.request_id() != request_id) return;
          std::lock_guard lock(m);
          if (!ours(info.related_sample_identity)) return;  // an earlier attempt's
          acks.push_back(info.related_sample_identity);
          const std::uint64_t inst = edds::writer_instance(info);
          if (!acker) {
            acker = inst;
            if (!quiet) {
              std::printf("# request %llu accepted by the service (%u queued)\n", static_cast<unsigned long long>(request_id), a.queued());
              std::fflush(stdout);
            }
            if (followed != inst) {  // follow the instance that has the request, not another one heard first
              followed.reset();
              service_watch.emplace("trajectory optimizer",
                                    lockstep::PeerWatch::Timing{cfg.cosim.sim.peer_timeout_s, acked_startup_s,
                                                                "sim.peer_timeout_s after its acknowledgement"},
                                    Clock::now());
            }
          }
          cv.notify_all();
        },
        1, false, 64);
    // A service that dies while our request is outstanding (kill -9 says no goodbye) is reported
    // within sim.peer_timeout_s, exit code 24 (or retried), instead of after --timeout.
    participant.reader_with_info<ecoflight::ServiceStatusPubSubType>(
        edds::topic::kStatus, edds::QosClass::Latched,
        [&](const ecoflight::ServiceStatus& st, const eprosima::fastdds::dds::SampleInfo& info) {
          if (st.service().to_string() != "trajectory_optimizer") return;
          std::lock_guard lock(m);
          const std::uint64_t inst = edds::writer_instance(info);
          if (acker && inst != *acker) return;
          if (!followed) followed = inst;
          service_watch->heartbeat(inst, edds::peer_state_of(static_cast<int>(st.state())), st.step(),
                                   st.detail().to_string(), Clock::now());
          cv.notify_all();
        },
        16);
    auto writer = participant.writer<ecoflight::TrajectoryRequestPubSubType>(edds::topic::kTrajectoryRequest, edds::QosClass::Command);
    ecoflight::TrajectoryRequest msg = to_msg(problem, settings.vehicle_id, request_id, mass, incentive_k);
    msg.multi_start(multi_start);
    if (!quiet)
      std::printf("# request %llu: %s, tf = %g s, N = %d, incentive %s, mass %s, vehicle %u, domain %d\n",
                  static_cast<unsigned long long>(request_id), flags.mode.c_str(), flags.tf_s, problem.nodes, problem.landing_incentive ? "on" : "off",
                  mass > 0 ? (std::to_string(mass) + " kg").c_str() : "service config", settings.vehicle_id, settings.domain_id);
    std::uint32_t attempt = 0;  // retries used
    double backoff_s = retry_backoff_s;
    std::uint32_t resends = 0;
    Clock::time_point t_send{}, t_first_send{};
    // A retryable failure: retried after the back-off while --retries allow, else the exit code.
    auto retry = [&](int code, const std::string& why) -> std::optional<int> {
      if (attempt >= retries) return fail(code, why + (retries ? " (" + std::to_string(retries) + " retries used)" : std::string()));
      ++attempt;
      std::cerr << "ecoflight-plan-client: " << why << "; retry " << attempt << " of " << retries << " in " << backoff_s << " s\n";
      std::this_thread::sleep_for(std::chrono::duration<double>(backoff_s));
      backoff_s = std::min(2.0 * backoff_s, kMaxBackoffS);
      return std::nullopt;
    };
    for (bool done = false; !done;) {
      const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
      {
        std::lock_guard lock(m);
        candidates.clear();
        acks.clear();
        sent.clear();
        if (attempt > 0) {
          service_watch.emplace("trajectory optimizer", watch_timing, Clock::now());
          acker.reset();
          followed.reset();
        }
      }
      // Discovery; a retry also waits for a live instance's heartbeat (the writer may still be
      // matched with the dead instance's reader until its lease ends).
      bool ready = wait_matched(writer.raw(), deadline);
      while (ready && attempt > 0) {
        {
          std::lock_guard lock(m);
          if (service_watch->verdict(Clock::now()) == lockstep::PeerWatch::Verdict::Alive) break;
        }
        if (Clock::now() >= deadline) ready = false;
        else std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (!ready) {
        if (auto code = retry(exit_code::kTrajectoryTimeout, "no trajectory optimizer on domain " + std::to_string(settings.domain_id) +
                                                                  ", topic '" + participant.topic_name(edds::topic::kTrajectoryRequest) +
                                                                  "' within " + std::to_string(timeout_s) + " s"))
          return *code;
        continue;
      }
      // Send, then re-send the same request (same id) until the service acknowledges it: a sample
      // written before the service's reader matched our writer is lost (volatile), a re-send is
      // not solved twice (the service keeps what it has by client and request id).
      t_send = Clock::now();
      if (attempt == 0) t_first_send = t_send;
      auto send_once = [&]() -> bool {
        eprosima::fastrtps::rtps::WriteParams params;
        if (!writer.write(msg, params)) return false;
        std::lock_guard lock(m);
        sent.push_back(params.sample_identity());
        return true;
      };
      if (!send_once()) return fail(exit_code::kDds, "DDS refused the request");
      auto last_send = t_send;
      double resend_s = kFirstResendS;
      std::unique_lock lock(m);
      // A service that ended normally (SIGTERM) before replying is lost to this request as well.
      auto service_gone = [&] {
        const auto now = Clock::now();
        return service_watch->lost(now) || service_watch->ended_normally(now);
      };
      std::optional<std::pair<int, std::string>> failure;
      while (!pick()) {
        const auto now = Clock::now();
        if (service_gone()) {
          failure.emplace(exit_code::kTrajectoryServiceLost,
                          "request " + std::to_string(request_id) + ": " + service_watch->message(now) + "; no reply will come");
          break;
        }
        if (now >= deadline) {
          failure.emplace(exit_code::kTrajectoryTimeout,
                          "no reply to request " + std::to_string(request_id) + " within " + std::to_string(timeout_s) + " s" +
                              (acknowledged() ? " (the service had acknowledged it)" : " (never acknowledged)"));
          break;
        }
        if (!acknowledged() && now - last_send >= std::chrono::duration<double>(resend_s)) {
          lock.unlock();
          const bool ok = send_once();
          lock.lock();
          if (!ok) return fail(exit_code::kDds, "DDS refused the request");
          ++resends;
          last_send = Clock::now();
          resend_s = std::min(2.0 * resend_s, kMaxResendS);
          continue;
        }
        cv.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(50)));
      }
      lock.unlock();
      if (!failure && reply->status == ReplyStatus::Busy) failure.emplace(exit_code::kTrajectoryBusy, "service busy: " + reply->reason);
      if (!failure) break;
      if (auto code = retry(failure->first, failure->second)) return *code;
    }
    const double round_trip = std::chrono::duration<double>(Clock::now() - t_send).count();
    const double total = std::chrono::duration<double>(Clock::now() - t_first_send).count();
    participant.delete_readers();
    const ServiceReply& r = *reply;
    std::printf("request_id: %llu\ncorrelated_by: %s\nstatus: %s\nreason: %s\niterations: %u\nenergy_J: %.17g\nsolve_time_s: %.3f\n"
                "round_trip_s: %.6f\nretries: %u\nresends: %u\ntotal_s: %.6f\nnodes: %zu\n",
                static_cast<unsigned long long>(r.request_id), by_identity ? "request_id+sample_identity" : "request_id",
                to_string(r.status), r.reason.c_str(), r.iterations, r.energy_J, r.solve_time_s, round_trip, attempt, resends, total,
                r.node_times_s.size());
    for (std::size_t i = 0; i < r.starts.size(); ++i) {
      const trajopt::StartOutcome& o = r.starts[i];
      std::printf("start: %-17s %-28s energy_J %.3f arrival_s %.3f iterations %d time_s %.3f%s%s\n", o.name.c_str(), o.status_text.c_str(),
                  o.energy_J, o.arrival_s, o.iterations, o.solve_time_s, o.candidate ? "" : " (bounded problem)",
                  static_cast<std::int32_t>(i) == r.best_start ? " <- best" : "");
    }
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
    return fail(code, std::string(to_string(r.status)) + ": " + r.reason);
  } catch (const ConfigError& e) {  // DDS-Security credentials (ECOFLIGHT_SECURITY_DIR)
    return fail(exit_code::kConfig, e.what());
  } catch (const edds::DdsError& e) {
    return fail(exit_code::kDds, e.what());
  } catch (const std::exception& e) {
    return fail(exit_code::kFailure, e.what());
  }
}
