#include "ecoflight/dds/runtime.hpp"

#include <ecoflightPubSubTypes.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>

namespace ecoflight::dds {

namespace {
volatile std::sig_atomic_t g_signal = 0;
std::atomic<bool> g_shutdown{false};

extern "C" void on_signal(int sig) { g_signal = sig; }
}  // namespace

void setup_logging(const std::string& service, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(service);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%-5l%$ [%n] %v");
  const auto parsed = spdlog::level::from_str(level);
  spdlog::set_level(parsed);
  if (parsed == spdlog::level::off && level != "off") {  // not reached: config and env are checked before
    spdlog::set_level(spdlog::level::info);
    spdlog::warn("unknown log level '{}', using info", level);
  }
  spdlog::flush_on(spdlog::level::warn);
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool shutdown_requested() { return g_signal != 0 || g_shutdown.load(); }
int received_signal() { return static_cast<int>(g_signal); }
void request_shutdown() { g_shutdown = true; }

Heartbeat::Heartbeat(Participant& participant, std::string service, double period_s)
    : writer_(participant.writer<ecoflight::ServiceStatusPubSubType>(topic::kStatus, QosClass::Latched, 16)),
      service_(std::move(service)),
      vehicle_id_(participant.settings().vehicle_id),
      period_s_(period_s),
      started_ns_(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count()) {
  {
    std::lock_guard lock(mutex_);
    publish_locked();
  }
  thread_ = std::thread([this] { run(); });
}

Heartbeat::~Heartbeat() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Heartbeat::progress(std::uint64_t step, std::int64_t sim_time_ns) {
  std::lock_guard lock(mutex_);
  step_ = step;
  sim_time_ns_ = sim_time_ns;
}

void Heartbeat::set(State state, const std::string& detail, int exit_code) {
  std::lock_guard lock(mutex_);
  state_ = state;
  detail_ = detail;
  exit_code_ = exit_code;
  publish_locked();
}

void Heartbeat::finish(State state, const std::string& detail, int exit_code, double timeout_s) {
  {
    std::lock_guard lock(mutex_);
    // A service that already reported this final state with its reason (the plant's lockstep
    // timeout or integration failure) keeps that reason in the final, latched sample, which is the
    // only one a late reader gets; run_service's generic "exit code N" would replace it.
    const bool keep_reason = state == state_ && exit_code == exit_code_ && !detail_.empty();
    state_ = state;
    if (!keep_reason) detail_ = detail;
    exit_code_ = exit_code;
    publish_locked();
  }
  writer_.wait_for_acks(timeout_s);
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Heartbeat::publish_locked() {
  ServiceStatus s;
  s.vehicle_id(vehicle_id_);
  s.service(service_.substr(0, 64));
  s.sim_time_ns(sim_time_ns_);
  s.step(step_);
  s.state(static_cast<ServiceState>(static_cast<int>(state_)));
  s.detail(detail_.substr(0, 256));
  s.wall_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  s.heartbeat_count(++count_);
  s.started_wall_time_ns(started_ns_);
  s.exit_code(exit_code_);
  if (!writer_.write(s)) spdlog::warn("status: DDS refused the heartbeat sample");
}

void Heartbeat::run() {
  std::unique_lock lock(mutex_);
  const auto period = std::chrono::duration<double>(period_s_);
  while (!stop_) {
    if (cv_.wait_for(lock, period, [this] { return stop_; })) break;
    publish_locked();
  }
}

}  // namespace ecoflight::dds
