// ecoflight-trajectory-optimizer: TrajectoryRequest in, TrajectoryReply out (issue 4, "The service").
// TrajectoryService validates and solves; RequestQueue solves one request at a time on its worker.
// This file only moves samples and turns solver progress into ServiceStatus heartbeats.
#include <ecoflightPubSubTypes.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include "dds_convert.hpp"
#include "ecoflight/dds/service.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"

namespace {
using namespace ecoflight;
using namespace ecoflight::trajopt;
namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;

std::size_t g_queue_capacity = 64;
double g_ack_timeout_s = 5.0;

std::string describe(const ServiceRequest& r) {
  return fmt::format("request {} (vehicle {}, tf {} s, N {}, incentive {}, mass {})", r.request_id, r.vehicle_id, r.tf_s, r.nodes,
                     r.landing_incentive ? "on" : "off", r.mass_override_kg > 0 ? fmt::format("{} kg", r.mass_override_kg) : "config");
}

int run(edds::ServiceContext& ctx) {
  const TrajectoryService service(ctx.config);  // ConfigError -> exit code 3
  auto writer = ctx.participant.writer<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched);
  const double period_s = ctx.config.cosim.dds.heartbeat_period_s;
  std::mutex progress_mutex;
  Clock::time_point last_progress{};
  std::atomic<std::uint64_t> served{0};

  auto on_reply = [&](const ServiceReply& r) {
    ecoflight::TrajectoryReply msg = to_msg(r);
    if (r.status == ReplyStatus::InvalidRequest)
      spdlog::warn("request {} (vehicle {}) rejected: {}", r.request_id, r.vehicle_id, r.reason);
    else if (r.status == ReplyStatus::Busy)
      spdlog::warn("request {} (vehicle {}) refused, retryable: {}", r.request_id, r.vehicle_id, r.reason);
    else
      spdlog::info("request {} (vehicle {}): {} ({}), energy {:.3f} J, {} iterations, solve {:.3f} s, {} nodes", r.request_id,
                   r.vehicle_id, to_string(r.status), r.reason, r.energy_J, r.iterations, r.solve_time_s, r.node_times_s.size());
    // Correlated by request_id and, for DDS clients, by sample identity: the reply's
    // related_sample_identity is the request sample's identity.
    eprosima::fastrtps::rtps::WriteParams params;
    if (r.has_correlation_token) params.related_sample_identity(from_token(r.correlation_token));
    if (!writer.write(msg, params)) {
      spdlog::error("DDS refused the reply to request {} ({} nodes)", r.request_id, r.node_times_s.size());
      return;
    }
    // Keep-last-1 per vehicle: wait until matched readers have the reply before the next one can
    // replace it in the writer's history.
    if (!writer.wait_for_acks(g_ack_timeout_s))
      spdlog::warn("reply to request {} not acknowledged by every reader within {} s", r.request_id, g_ack_timeout_s);
    ++served;
  };
  auto on_progress = [&](const ServiceProgress& p) {
    std::lock_guard lock(progress_mutex);
    const auto now = Clock::now();
    if (now - last_progress < std::chrono::duration<double>(period_s)) return;
    last_progress = now;
    ctx.heartbeat.set(edds::Heartbeat::State::Running,
                      fmt::format("solving request {} (vehicle {}): iteration {}, objective {:.6g} J, inf_pr {:.3e}, inf_du {:.3e}",
                                  p.request_id, p.vehicle_id, p.iteration, p.objective_J, p.inf_pr, p.inf_du));
  };
  auto on_state = [&](const ServiceRequest* r, std::size_t queued) {
    if (r) {
      spdlog::info("solving {}; {} waiting", describe(*r), queued);
      {
        std::lock_guard lock(progress_mutex);
        last_progress = Clock::now();
      }
      ctx.heartbeat.set(edds::Heartbeat::State::Running,
                        fmt::format("solving request {} (vehicle {}); {} waiting", r->request_id, r->vehicle_id, queued));
    } else {
      ctx.heartbeat.set(edds::Heartbeat::State::Running, fmt::format("idle; {} requests answered", served.load()));
    }
  };
  RequestQueue queue(service, on_reply, on_progress, on_state, g_queue_capacity);

  edds::ReaderScope reader_scope(ctx.participant);  // the reader goes before the queue it feeds
  ctx.participant.reader_with_info<ecoflight::TrajectoryRequestPubSubType>(
      edds::topic::kTrajectoryRequest, edds::QosClass::Command,
      [&](const ecoflight::TrajectoryRequest& m, const eprosima::fastdds::dds::SampleInfo& info) {
        try {
          ServiceRequest r = from_msg(m);
          r.correlation_token = to_token(info.sample_identity);
          r.has_correlation_token = true;
          spdlog::info("received {}", describe(r));
          queue.submit(std::move(r));
        } catch (const std::exception& e) {  // never let a bad sample take the service down
          spdlog::error("request {} (vehicle {}) dropped: {}", m.request_id(), m.vehicle_id(), e.what());
        }
      });
  ctx.heartbeat.set(edds::Heartbeat::State::Running, "idle; waiting for trajectory requests");
  spdlog::info("serving {} -> {} (vehicle {}); N in [{}, {}], default config N {}, queue capacity {}",
               ctx.participant.topic_name(edds::topic::kTrajectoryRequest), ctx.participant.topic_name(edds::topic::kTrajectoryReply),
               ctx.participant.settings().vehicle_id, TrajectoryService::kMinNodes, TrajectoryService::kMaxNodes,
               ctx.config.optimizer.nodes, g_queue_capacity);
  edds::wait_until([] { return false; }, 0.1);  // until SIGINT/SIGTERM
  ctx.participant.delete_readers();
  queue.stop();  // finishes the current solve, answers the waiting requests with "service stopping"
  spdlog::info("{} requests answered", served.load());
  return exit_code::kOk;
}
}  // namespace

int main(int argc, char** argv) {
  return ecoflight::dds::run_service(
      "trajectory_optimizer", "ecoflight trajectory optimizer: minimum-energy trajectories (paper eq. 29) on request over DDS", argc,
      argv,
      [](CLI::App& app) {
        app.add_option("--queue-capacity", g_queue_capacity, "Requests that may wait; more are answered with TRAJECTORY_BUSY")
            ->check(CLI::Range(1, 100000));
        app.add_option("--ack-timeout", g_ack_timeout_s, "Seconds to wait for readers to acknowledge a reply")
            ->check(CLI::Range(0.0, 600.0));
      },
      run);
}
