// ecoflight-status: the services' heartbeats (ServiceStatus on <prefix>ecoflight/status) of one
// vehicle, from the shell. Used by the launchers and as the container readiness probe.
//
//   ecoflight-status                         # list what reports within --timeout (default 2 s)
//   ecoflight-status --wait plant,mission    # exit 0 once every named service is up, 4 on timeout
//   ecoflight-status --wait plant --state finished   # ... once it reports FINISHED
//
// "Up" is RUNNING or WAITING with a heartbeat younger than --max-age. Domain, prefix and vehicle
// come from the config and the environment, like the services (ECOFLIGHT_DOMAIN_ID, ...).
#include <CLI/CLI.hpp>
#include <ecoflightPubSubTypes.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "ecoflight/config.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/sim_clock.hpp"

namespace {
using namespace ecoflight;
namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;

const char* state_name(ecoflight::ServiceState s) {
  switch (s) {
    case ecoflight::SERVICE_STARTING: return "starting";
    case ecoflight::SERVICE_RUNNING: return "running";
    case ecoflight::SERVICE_WAITING: return "waiting";
    case ecoflight::SERVICE_FINISHED: return "finished";
    case ecoflight::SERVICE_ERROR: return "error";
    case ecoflight::SERVICE_STOPPED: return "stopped";
  }
  return "?";
}

struct Seen {
  ecoflight::ServiceStatus status;
  Clock::time_point at;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Show the ecoflight services' heartbeats of one vehicle, or wait until the named ones are up."};
  std::string wait_list, want_state = "up";
  double timeout_s = 2.0, max_age_s = 5.0;
  bool quiet = false;
  app.add_option("--wait", wait_list, "Comma-separated services to wait for (exit 0 when all are in --state)");
  app.add_option("--state", want_state, "With --wait: up (running or waiting), finished, or ended (finished, error or stopped)")
      ->check(CLI::IsMember({"up", "finished", "ended"}));
  app.add_option("--timeout", timeout_s, "Seconds to listen (list) or wait (--wait)")->check(CLI::PositiveNumber);
  app.add_option("--max-age", max_age_s, "A heartbeat older than this is not up [s]")->check(CLI::PositiveNumber);
  app.add_flag("-q,--quiet", quiet, "With --wait: print nothing on success");
  edds::ToolSetup setup;
  if (const auto stop = edds::setup_tool(app, "ecoflight-status", argc, argv, setup)) return *stop;
  const edds::Settings& settings = setup.settings;
  const auto wanted = split_list(wait_list);
  std::mutex m;
  std::map<std::string, Seen> seen;
  try {
    edds::Participant participant(settings, "ecoflight-status");
    edds::ReaderScope scope(participant);
    participant.reader<ecoflight::ServiceStatusPubSubType>(
        edds::topic::kStatus, edds::QosClass::Latched,
        [&](const ecoflight::ServiceStatus& s) {
          std::lock_guard l(m);
          seen[s.service().to_string()] = Seen{s, Clock::now()};
        },
        16);
    const auto satisfied = [&](const Seen& x) {
      const auto st = x.status.state();
      const double age = std::chrono::duration<double>(Clock::now() - x.at).count();
      const bool ended = st == ecoflight::SERVICE_FINISHED || st == ecoflight::SERVICE_ERROR || st == ecoflight::SERVICE_STOPPED;
      if (want_state == "finished") return st == ecoflight::SERVICE_FINISHED;
      if (want_state == "ended") return ended;
      // A latched heartbeat is delivered at once; "up" also needs it to be recent (the service
      // publishes every dds.heartbeat_period_s), which a sample received just now is.
      return (st == ecoflight::SERVICE_RUNNING || st == ecoflight::SERVICE_WAITING) && age <= max_age_s;
    };
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    if (!wanted.empty()) {
      std::string missing;
      for (;;) {
        missing.clear();
        {
          std::lock_guard l(m);
          for (const auto& w : wanted) {
            const auto it = seen.find(w);
            if (it == seen.end()) missing += (missing.empty() ? "" : ", ") + w + " (no heartbeat)";
            else if (!satisfied(it->second))
              missing += (missing.empty() ? "" : ", ") + w + " (" + state_name(it->second.status.state()) +
                         (it->second.status.detail().size() ? ": " + it->second.status.detail().to_string() : std::string()) + ")";
          }
        }
        if (missing.empty()) {
          if (!quiet) std::printf("ready: %s (%s)\n", wait_list.c_str(), want_state.c_str());
          participant.delete_readers();
          return exit_code::kOk;
        }
        if (Clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      participant.delete_readers();
      std::fprintf(stderr, "ecoflight-status: not %s within %g s on domain %d, prefix '%s', vehicle %u: %s\n", want_state.c_str(), timeout_s,
                   settings.domain_id, settings.topic_prefix.c_str(), settings.vehicle_id, missing.c_str());
      return exit_code::kNotReady;
    }
    std::this_thread::sleep_until(deadline);
    participant.delete_readers();
    std::lock_guard l(m);
    std::printf("%-22s %-9s %12s %12s %8s  %s\n", "service", "state", "step", "sim_time_s", "exit", "detail");
    for (const auto& [name, x] : seen) {
      if (x.status.vehicle_id() != settings.vehicle_id) continue;
      std::printf("%-22s %-9s %12llu %12.3f %8d  %s\n", name.c_str(), state_name(x.status.state()),
                  static_cast<unsigned long long>(x.status.step()), ns_to_s(x.status.sim_time_ns()), static_cast<int>(x.status.exit_code()),
                  x.status.detail().c_str());
    }
    return seen.empty() ? exit_code::kNotReady : exit_code::kOk;
  } catch (const ConfigError& e) {  // DDS-Security credentials (ECOFLIGHT_SECURITY_DIR)
    std::cerr << "ecoflight-status: " << e.what() << "\n";
    return exit_code::kConfig;
  } catch (const edds::DdsError& e) {
    std::cerr << "ecoflight-status: " << e.what() << "\n";
    return exit_code::kDds;
  }
}
