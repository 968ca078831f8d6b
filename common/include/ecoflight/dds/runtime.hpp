// Process plumbing shared by the services: logging, signals, heartbeat.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"

namespace ecoflight {
class ServiceStatus;
}

namespace ecoflight::dds {

/// spdlog default logger named `service` at `level` (Settings::log_level: the config's, or env
/// ECOFLIGHT_LOG_LEVEL's, both checked by resolve_settings).
void setup_logging(const std::string& service, const std::string& level);

/// SIGINT/SIGTERM set a flag (async-signal-safe); waiters poll shutdown_requested().
void install_signal_handlers();
bool shutdown_requested();
int received_signal();  // 0 when none
/// For tests and for services that decide to stop themselves.
void request_shutdown();

/// Publishes ServiceStatus on <prefix>ecoflight/status (reliable, transient-local) every period
/// (wall clock) and immediately on every state change.
class Heartbeat {
 public:
  enum class State : int { Starting = 0, Running, Waiting, Finished, Error, Stopped };  // = IDL ServiceState

  Heartbeat(Participant& participant, std::string service, double period_s);
  ~Heartbeat();
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

  /// When this process's heartbeat started (system clock, ns since the Unix epoch): the older of
  /// two twins is the one that started first (lockstep::TwinCheck).
  std::int64_t started_wall_time_ns() const { return started_ns_; }
  /// Progress, published with the next heartbeat.
  void progress(std::uint64_t step, std::int64_t sim_time_ns);
  /// State change, published now.
  void set(State state, const std::string& detail, int exit_code = 0);
  /// Final state: publishes it, waits (at most timeout_s) until readers acknowledged, stops the thread.
  /// When the service already set this state and exit code with a detail, that detail is kept.
  void finish(State state, const std::string& detail, int exit_code, double timeout_s = 2.0);

 private:
  void publish_locked();
  void run();

  Writer<ServiceStatus> writer_;
  std::string service_;
  std::uint32_t vehicle_id_;
  double period_s_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  State state_ = State::Starting;
  std::string detail_;
  int exit_code_ = 0;
  std::uint64_t step_ = 0;
  std::int64_t sim_time_ns_ = 0;
  std::uint32_t count_ = 0;
  std::int64_t started_ns_ = 0;
  std::thread thread_;
};

}  // namespace ecoflight::dds
