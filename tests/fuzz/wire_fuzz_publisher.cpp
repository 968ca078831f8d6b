// The over-the-wire half of "Bad input, fuzzed" (issue 9 §3): a separate DDS process that sends
// malformed and extreme samples to the real ecoflight-trajectory-optimizer and ecoflight-plant and
// reports what came back. test_wire_fuzz.cpp starts the services and this program and asserts on
// its report (the "wire:" lines of its stdout).
//
//   wire_fuzz_publisher DOMAIN PREFIX REQUESTS COMMANDS SEED
//
// Protocol assumed (the IDL on main, December 2026): TrajectoryRequest on <prefix>trajectory/request
// (reliable, keep-last 16), one TrajectoryReply per request on <prefix>trajectory/reply with the
// request's request_id; a rejected request has status TRAJECTORY_INVALID_REQUEST and a reason.
// Requests go in batches of 8, each batch after the last one's replies (the writer's history is 16
// deep: a larger burst could overwrite unsent samples). The plant's commands are ModeCommand,
// AirspeedCommand, MotorCommand and, as trajectory references, TrajectoryReply samples with
// status OK (ids >= kReferenceIds, not counted as replies).
#include <ecoflightPubSubTypes.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "ecoflight/dds/participant.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"

namespace {

namespace edds = ::ecoflight::dds;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint64_t kReferenceIds = 1ULL << 40;
constexpr std::uint64_t kValidId = 1ULL << 41;

struct Reply {
  int status;
  std::string reason;
  std::size_t states;
  double energy_J;
};

struct Observed {
  std::mutex m;
  std::condition_variable cv;
  std::map<std::uint64_t, Reply> replies;
  std::size_t duplicate_replies = 0;
  std::map<std::string, int> state;  // service -> last ServiceState
  std::uint64_t plant_samples = 0, plant_last_step = 0, plant_nonfinite = 0, plant_not_hold = 0;
  double plant_max_offset_m = 0.0;
  std::optional<std::array<double, 3>> plant_start;
};

template <class Pred>
bool wait(Observed& o, double timeout_s, Pred pred) {
  std::unique_lock l(o.m);
  return o.cv.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return pred(); });
}

ecoflight::TrajectoryRequest landing(std::uint64_t id, std::uint32_t nodes) {
  const auto p = ecoflight::trajopt::paper_landing(22.0, true);
  ecoflight::TrajectoryRequest m;
  m.vehicle_id(1);
  m.request_id(id);
  for (int i = 0; i < 16; ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.x0()[k] = p.x0[i];
    m.xf()[k] = p.xf[i];
    m.xf_free()[k] = false;
  }
  m.tf_s(p.tf_s);
  m.nodes(nodes);
  m.landing_incentive(true);
  m.destination_m({p.xf[0], p.xf[1], p.xf[2]});
  return m;
}

/// A landing request with one or more defects, each enough for a rejection.
ecoflight::TrajectoryRequest malformed(std::uint64_t id, std::mt19937_64& rng, std::string& kind) {
  ecoflight::TrajectoryRequest m = landing(id, 50);
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const double bad_numbers[] = {kNaN, kInf, -kInf};
  const std::size_t defects = 1 + pick(3);
  kind.clear();
  for (std::size_t d = 0; d < defects; ++d) {
    switch (pick(13)) {
      case 0: m.x0()[pick(16)] = bad_numbers[pick(3)], kind += "x0-nonfinite "; break;
      case 1: {
        const auto k = pick(16);
        m.xf_free()[k] = false, m.xf()[k] = bad_numbers[pick(3)], kind += "xf-nonfinite ";
        break;
      }
      case 2: m.tf_s(std::array<double, 5>{kNaN, kInf, -kInf, 0.0, -22.0}[pick(5)]), kind += "tf "; break;
      case 3: m.nodes(std::array<std::uint32_t, 6>{0, 1, 2, 20001, 1u << 31, 0xFFFFFFFFu}[pick(6)]), kind += "nodes "; break;
      case 4: m.x0()[2] = -1.0 - static_cast<double>(pick(1000)), kind += "x0-below-ground "; break;
      case 5: m.xf()[12 + pick(4)] = std::array<double, 3>{-1.0, 1200.5, 1e300}[pick(3)], kind += "xf-motor-speed "; break;
      case 6: m.x0()[6 + pick(2)] = std::array<double, 3>{0.32, -1.0, 3.2}[pick(3)], kind += "x0-tilt "; break;
      case 7: m.mass_override_kg(std::array<double, 3>{0.01, kInf, kNaN}[pick(3)]), kind += "mass "; break;
      case 8: m.landing_incentive(true), m.destination_m()[pick(3)] = bad_numbers[pick(3)], kind += "destination "; break;
      case 9: m.incentive_decay_rate_pm2(bad_numbers[pick(3)]), kind += "incentive-k "; break;
      case 10: m.xf()[2] = -1e300, m.xf_free()[2] = false, kind += "xf-below-ground "; break;
      case 11:
        m.warm_start_offset_s(std::array<double, 4>{kNaN, kInf, -kInf, -1.0}[pick(4)]), m.warm_start_request_id(rng());
        kind += "warm-offset ";
        break;
      default: m.x0()[12 + pick(4)] = -std::abs(static_cast<double>(pick(5000))) - 1.0, kind += "x0-motor-speed "; break;
    }
  }
  // Extreme header fields the service must echo, not interpret.
  m.sim_time_ns(std::array<std::int64_t, 3>{std::numeric_limits<std::int64_t>::min(), -1, std::numeric_limits<std::int64_t>::max()}[pick(3)]);
  m.step(rng());
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: %s DOMAIN PREFIX REQUESTS COMMANDS SEED\n", argv[0]);
    return 2;
  }
  edds::Settings s;
  s.domain_id = std::stoi(argv[1]);
  s.topic_prefix = argv[2];
  const std::uint64_t n_requests = std::stoull(argv[3]), n_commands = std::stoull(argv[4]);
  std::mt19937_64 rng(std::stoull(argv[5]));
  Observed o;
  edds::Participant p(s, "ecoflight-test-wire-fuzz");
  p.reader<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched, [&](const ecoflight::TrajectoryReply& r) {
    if (r.request_id() >= kReferenceIds && r.request_id() < kValidId) return;  // our own references for the plant
    std::lock_guard l(o.m);
    if (o.replies.count(r.request_id())) ++o.duplicate_replies;
    o.replies[r.request_id()] = Reply{static_cast<int>(r.status()), r.reason(), r.states().size(), r.energy_J()};
    o.cv.notify_all();
  });
  p.reader<ecoflight::ServiceStatusPubSubType>(
      edds::topic::kStatus, edds::QosClass::Latched,
      [&](const ecoflight::ServiceStatus& st) {
        std::lock_guard l(o.m);
        o.state[st.service().to_string()] = static_cast<int>(st.state());
        o.cv.notify_all();
      },
      16);
  p.reader<ecoflight::PlantStatePubSubType>(edds::topic::kPlantState, edds::QosClass::Telemetry, [&](const ecoflight::PlantState& ps) {
    std::lock_guard l(o.m);
    ++o.plant_samples;
    o.plant_last_step = std::max<std::uint64_t>(o.plant_last_step, ps.step());
    bool finite = true;
    for (double v : ps.x()) finite = finite && std::isfinite(v);
    if (!finite) ++o.plant_nonfinite;
    if (ps.mode() != ecoflight::FLIGHT_MODE_HOLD) ++o.plant_not_hold;
    if (!o.plant_start) o.plant_start = std::array<double, 3>{ps.x()[0], ps.x()[1], ps.x()[2]};
    const double d = std::hypot(ps.x()[0] - (*o.plant_start)[0], ps.x()[1] - (*o.plant_start)[1], ps.x()[2] - (*o.plant_start)[2]);
    if (std::isfinite(d)) o.plant_max_offset_m = std::max(o.plant_max_offset_m, d);
    o.cv.notify_all();
  });
  auto requests = p.writer<ecoflight::TrajectoryRequestPubSubType>(edds::topic::kTrajectoryRequest, edds::QosClass::Command);
  auto modes = p.writer<ecoflight::ModeCommandPubSubType>(edds::topic::kModeCommand, edds::QosClass::Command);
  auto airspeeds = p.writer<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command);
  auto motors = p.writer<ecoflight::MotorCommandPubSubType>(edds::topic::kMotorCommand, edds::QosClass::Command);
  auto references = p.writer<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched);

  auto running = [&](const char* svc) { return o.state.count(svc) && o.state.at(svc) == ecoflight::SERVICE_RUNNING; };
  if (!wait(o, 60, [&] { return running("trajectory_optimizer") && running("plant") && o.plant_samples > 10; })) {
    std::printf("wire: error=the services did not report RUNNING (or the plant published no state) within 60 s\n");
    return 1;
  }
  auto matched = [](auto& w) {
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    for (;;) {
      eprosima::fastdds::dds::PublicationMatchedStatus st;
      w.raw()->get_publication_matched_status(st);
      if (st.current_count > 0) return true;
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a DDS status; no event for it here
    }
  };
  if (!matched(requests) || !matched(modes) || !matched(airspeeds) || !matched(motors) || !matched(references)) {
    std::printf("wire: error=a writer did not match its service's reader within 30 s\n");
    return 1;
  }
  const auto t0 = Clock::now();

  // --- requests: in batches of 8, each after the replies to the one before
  std::map<std::uint64_t, std::string> kinds;
  std::uint64_t sent = 0, not_written = 0;
  for (std::uint64_t id = 1; id <= n_requests;) {
    std::vector<std::uint64_t> batch;
    for (int b = 0; b < 8 && id <= n_requests; ++b, ++id) {
      std::string kind;
      auto m = malformed(id, rng, kind);
      kinds[id] = kind;
      if (requests.write(m)) ++sent, batch.push_back(id);
      else ++not_written;
    }
    wait(o, 20, [&] {
      for (auto b : batch)
        if (!o.replies.count(b)) return false;
      return true;
    });
  }
  const double requests_s = std::chrono::duration<double>(Clock::now() - t0).count();

  // --- plant commands: every topic, only samples the plant must refuse (it must stay in hold)
  std::uint64_t cmd_mode = 0, cmd_airspeed = 0, cmd_motor = 0, cmd_reference = 0, mode_enum_bad = 0, mode_values_bad_due = 0;
  std::uint64_t step_now = 0;
  {
    std::lock_guard l(o.m);
    step_now = o.plant_last_step;
  }
  for (std::uint64_t i = 0; i < n_commands; ++i) {
    auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
    const double bad[] = {kNaN, kInf, -kInf};
    switch (i % 4) {
      case 0: {  // out-of-range enums, or in range with non-finite set-points; stale, current and future steps
        ecoflight::ModeCommand c;
        c.vehicle_id(1);
        const std::uint64_t at = std::array<std::uint64_t, 4>{0, step_now, step_now + 50, std::numeric_limits<std::uint64_t>::max()}[pick(4)];
        c.step(at);
        c.sim_time_ns(static_cast<std::int64_t>(rng()));
        c.command_id(1000 + i);
        const bool enum_bad = pick(2) == 0;
        c.mode(static_cast<ecoflight::FlightMode>(enum_bad ? std::array<std::uint32_t, 3>{6, 1000, 0xFFFFFFFFu}[pick(3)] : pick(6)));
        c.phase(static_cast<ecoflight::FlightPhase>(enum_bad && pick(2) ? 4 + pick(100) : pick(4)));
        c.altitude_m(enum_bad ? 200.0 : bad[pick(3)]);
        c.heading_rad(pick(2) ? bad[pick(3)] : 0.0);
        c.airspeed_mps(pick(2) ? bad[pick(3)] : 1e300);
        c.target_x_m(1e300), c.target_y_m(kNaN);
        c.trajectory_request_id(rng());
        c.trajectory_start_time_ns(std::numeric_limits<std::int64_t>::min());
        modes.write(c), ++cmd_mode;
        if (enum_bad) ++mode_enum_bad;
        else if (at != std::numeric_limits<std::uint64_t>::max()) ++mode_values_bad_due;  // due within the 100 steps waited below
        break;
      }
      case 1: {
        ecoflight::AirspeedCommand c;
        c.vehicle_id(1);
        c.step(rng());
        c.sim_time_ns(std::array<std::int64_t, 3>{std::numeric_limits<std::int64_t>::min(), 0, std::numeric_limits<std::int64_t>::max()}[pick(3)]);
        c.airspeed_mps(std::array<double, 7>{kNaN, kInf, -kInf, -1.0, -1e300, 40.5, 1e300}[pick(7)]);
        c.regulator_active(true);
        airspeeds.write(c), ++cmd_airspeed;
        break;
      }
      case 2: {
        ecoflight::MotorCommand c;
        c.vehicle_id(1);
        c.step(rng());
        c.sim_time_ns(static_cast<std::int64_t>(rng()));
        c.motor_accel_radps2({0.0, 0.0, 0.0, 0.0});
        c.motor_accel_radps2()[pick(4)] = bad[pick(3)];
        motors.write(c), ++cmd_motor;
        break;
      }
      default: {  // references the plant must refuse: too short, sizes differ, times not increasing, non-finite
        ecoflight::TrajectoryReply r;
        r.vehicle_id(1);
        r.request_id(kReferenceIds + i);
        r.status(ecoflight::TRAJECTORY_OK);
        r.sim_time_ns(std::numeric_limits<std::int64_t>::min());
        const std::size_t n = 2 + pick(200);
        std::vector<double> t(n);
        std::vector<std::array<double, 16>> x(n);
        std::vector<std::array<double, 4>> u(n);
        for (std::size_t k = 0; k < n; ++k) t[k] = 0.1 * static_cast<double>(k), x[k].fill(0.0), u[k].fill(0.0);
        switch (pick(5)) {
          case 0: t.resize(1), x.resize(1), u.resize(1); break;
          case 1: u.pop_back(); break;
          case 2: t[n / 2] = -5.0; break;
          case 3: x[pick(n)][pick(16)] = bad[pick(3)]; break;
          default: t[pick(n)] = kNaN; break;
        }
        r.node_times_s(t), r.states(x), r.controls(u);
        references.write(r), ++cmd_reference;
        break;
      }
    }
    if (i % 16 == 15) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // pacing: keep-last 16 per writer
  }
  // The plant keeps stepping afterwards: 100 more steps.
  std::uint64_t step_after = 0;
  {
    std::lock_guard l(o.m);
    step_after = o.plant_last_step;
  }
  const bool plant_steps = wait(o, 30, [&] { return o.plant_last_step >= step_after + 100; });

  // --- a valid request afterwards
  auto valid = landing(kValidId, 50);
  requests.write(valid);
  const bool answered = wait(o, 120, [&] { return o.replies.count(kValidId) > 0; });

  std::lock_guard l(o.m);
  std::uint64_t replied = 0, invalid = 0, with_reason = 0, other = 0;
  for (std::uint64_t id = 1; id <= n_requests; ++id) {
    auto it = o.replies.find(id);
    if (it == o.replies.end()) {
      std::printf("wire: missing_reply id=%llu kind=%s\n", static_cast<unsigned long long>(id), kinds[id].c_str());
      continue;
    }
    ++replied;
    if (it->second.status == ecoflight::TRAJECTORY_INVALID_REQUEST) ++invalid;
    else {
      ++other;
      std::printf("wire: not_invalid id=%llu status=%d kind=%s reason=%s\n", static_cast<unsigned long long>(id), it->second.status,
                  kinds[id].c_str(), it->second.reason.c_str());
    }
    if (!it->second.reason.empty()) ++with_reason;
  }
  std::printf("wire: requests_sent=%llu not_written=%llu replied=%llu invalid_request=%llu with_reason=%llu other_status=%llu "
              "duplicate_replies=%zu seconds=%.2f\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(not_written), static_cast<unsigned long long>(replied),
              static_cast<unsigned long long>(invalid), static_cast<unsigned long long>(with_reason), static_cast<unsigned long long>(other),
              o.duplicate_replies, requests_s);
  std::printf("wire: commands mode=%llu airspeed=%llu motor=%llu reference=%llu mode_enum_bad=%llu mode_values_bad_due=%llu\n",
              static_cast<unsigned long long>(cmd_mode), static_cast<unsigned long long>(cmd_airspeed),
              static_cast<unsigned long long>(cmd_motor), static_cast<unsigned long long>(cmd_reference),
              static_cast<unsigned long long>(mode_enum_bad), static_cast<unsigned long long>(mode_values_bad_due));
  std::printf("wire: plant samples=%llu last_step=%llu stepped_100_after=%d nonfinite=%llu not_hold=%llu max_offset_m=%.4f\n",
              static_cast<unsigned long long>(o.plant_samples), static_cast<unsigned long long>(o.plant_last_step), plant_steps ? 1 : 0,
              static_cast<unsigned long long>(o.plant_nonfinite), static_cast<unsigned long long>(o.plant_not_hold), o.plant_max_offset_m);
  const bool svc_running = running("trajectory_optimizer"), plant_running = running("plant");
  std::printf("wire: running optimizer=%d plant=%d\n", svc_running ? 1 : 0, plant_running ? 1 : 0);
  if (answered) {
    const Reply& v = o.replies.at(kValidId);
    std::printf("wire: valid status=%d states=%zu energy_J=%.6f reason=%s\n", v.status, v.states, v.energy_J, v.reason.c_str());
  } else {
    std::printf("wire: valid status=none\n");
  }
  std::fflush(stdout);
  return 0;
}
