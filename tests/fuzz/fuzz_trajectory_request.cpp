// Fuzz target: the trajectory service's request validation and problem set-up, from bytes to the
// fields of a TrajectoryRequest (as dds_convert.hpp's from_msg fills them, plus wrong array sizes,
// which only the core can see), without DDS.
// Invariants:
//  - validate() accepts exactly the requests an independent check here accepts (sizes 16, finite
//    fixed states, tf > 0, N in range, z >= 0, motor speeds in [0, omega_max], tilt, finite
//    mass/k/destination); a rejection has a reason;
//  - handle() of a rejected request answers InvalidRequest with that reason and the request's ids,
//    without solving;
//  - an accepted request gives a problem equal to the request (free xf entries NaN) and a config
//    that passes the schema; when it is small (N <= 8) it is solved with a 2-iteration cap, and the
//    solver never calls it invalid (validation is complete) nor returns states of another size.
#include <cmath>
#include <memory>

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace ecoflight;
using namespace ecoflight::trajopt;

const TrajectoryService& service() {
  static const std::unique_ptr<TrajectoryService> s = [] {
    Config c = default_config();
    c.optimizer.ipopt.max_iter = 2;  // the set-up, not the solve, is under test
    c.optimizer.coarse_nodes = 0;
    return std::make_unique<TrajectoryService>(c);
  }();
  return *s;
}

/// The paper's landing request (eqs. 32-33): the typical values the fuzzer perturbs.
ServiceRequest landing() {
  const Problem p = paper_landing(22.0, true);
  ServiceRequest r;
  for (int i = 0; i < sx::kSize; ++i) {
    r.x0.push_back(p.x0[i]);
    r.xf.push_back(p.xf[i]);
    r.xf_free.push_back(false);
  }
  r.tf_s = p.tf_s;
  r.nodes = 50;
  r.landing_incentive = true;
  r.destination_m = {p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]};
  return r;
}

std::size_t array_size(fuzz::Bytes& in) {
  const std::uint8_t b = in.u8();
  return b < 240 ? 16 : static_cast<std::size_t>(b - 240) * 3;  // mostly 16; else 0, 3, ..., 45
}

ServiceRequest request_from(fuzz::Bytes& in) {
  const ServiceRequest base = landing();
  ServiceRequest r;
  r.vehicle_id = in.raw<std::uint32_t>();
  r.sim_time_ns = in.integer(1'000'000'000);
  r.step = in.raw<std::uint64_t>();
  r.request_id = in.raw<std::uint64_t>();
  const std::size_t n0 = array_size(in), nf = array_size(in), nfree = array_size(in);
  for (std::size_t i = 0; i < n0; ++i) r.x0.push_back(in.number(base.x0[i % 16]));
  for (std::size_t i = 0; i < nf; ++i) r.xf.push_back(in.number(base.xf[i % 16]));
  for (std::size_t i = 0; i < nfree; ++i) r.xf_free.push_back((in.u8() & 7) == 0);
  r.tf_s = in.number(base.tf_s);
  // nodes is an unsigned long on the wire: from_msg widens it, so it is in [0, 2^32).
  r.nodes = (in.u8() & 3) == 0 ? static_cast<std::int64_t>(in.raw<std::uint32_t>()) : in.in_range(0, 40);
  r.landing_incentive = in.flag();
  r.incentive_decay_rate_pm2 = (in.u8() & 1) ? in.number(3.0) : 0.0;
  for (std::size_t i = 0; i < 3; ++i) r.destination_m[i] = in.number(base.destination_m[i]);
  r.mass_override_kg = (in.u8() & 1) ? in.number(2.0) : 0.0;
  // Warm starts from small ids reach the kept solutions of earlier inputs (the service is shared).
  r.warm_start_request_id = (in.u8() & 1) ? in.raw<std::uint64_t>() % 8 : 0;
  r.warm_start_offset_s = (in.u8() & 1) ? in.number(1.0) : 0.0;
  r.max_iterations = (in.u8() & 1) ? in.raw<std::uint32_t>() : 0;
  if (in.u8() & 1)
    for (std::size_t i = 0; i < 3; ++i) r.wind_mps[i] = in.number(3.0);
  if ((in.u8() & 3) == 0) {
    const auto n = static_cast<std::size_t>(in.in_range(0, 10));
    for (std::size_t i = 0; i < n; ++i) {
      MotorSpeedWindow w;
      w.start_s = (in.u8() & 3) == 0 ? 0.0 : in.number(1.0);
      w.end_s = (in.u8() & 3) == 0 ? r.tf_s : in.number(2.0);
      w.max_speed_radps = in.number(500.0);
      r.motor_windows.push_back(w);
    }
  }
  r.multi_start = (in.u8() & 7) == 0;
  return r;
}

/// The rules of the request as the service documents them, checked independently.
bool acceptable(const ServiceRequest& r, const Config& base) {
  if (r.x0.size() != 16 || r.xf.size() != 16 || r.xf_free.size() != 16) return false;
  if (!(std::isfinite(r.tf_s) && r.tf_s > 0.0)) return false;
  if (r.nodes < TrajectoryService::kMinNodes || r.nodes > TrajectoryService::kMaxNodes) return false;
  if (!std::isfinite(r.incentive_decay_rate_pm2) || !std::isfinite(r.mass_override_kg)) return false;
  if (!(std::isfinite(r.warm_start_offset_s) && r.warm_start_offset_s >= 0.0)) return false;
  for (double w : r.wind_mps)
    if (!(std::isfinite(w) && std::abs(w) <= 40.0)) return false;
  if (r.motor_windows.size() > 8) return false;
  for (const MotorSpeedWindow& w : r.motor_windows) {
    if (!(std::isfinite(w.start_s) && std::isfinite(w.end_s) && std::isfinite(w.max_speed_radps))) return false;
    if (!(w.start_s >= 0.0 && w.end_s >= w.start_s && w.max_speed_radps >= 0.0)) return false;
    for (int i = sx::W1; i <= sx::W4; ++i) {  // a window over an end where that end's motors are faster
      const auto k = static_cast<std::size_t>(i);
      if (w.start_s <= 0.0 && r.x0[k] > w.max_speed_radps) return false;
      if (w.end_s >= r.tf_s && !r.xf_free[k] && r.xf[k] > w.max_speed_radps) return false;
    }
  }
  if (r.landing_incentive)
    for (double d : r.destination_m)
      if (!std::isfinite(d)) return false;
  const auto& drone = base.params.drone;
  if (r.mass_override_kg > 0.0 && !(r.mass_override_kg - drone.battery.mass_kg - drone.payload.mass_kg > 0.0)) return false;
  const double w_max = base.params.motor.max_speed_radps, tilt = base.optimizer.max_tilt_rad;
  for (int pass = 0; pass < 2; ++pass) {
    const auto& x = pass == 0 ? r.x0 : r.xf;
    auto fixed = [&](int i) { return pass == 0 || !r.xf_free[static_cast<std::size_t>(i)]; };
    for (int i = 0; i < 16; ++i)
      if (fixed(i) && !std::isfinite(x[static_cast<std::size_t>(i)])) return false;
    if (fixed(sx::Z) && x[sx::Z] < 0.0) return false;
    for (int i = sx::W1; i <= sx::W4; ++i)
      if (fixed(i) && (x[static_cast<std::size_t>(i)] < 0.0 || x[static_cast<std::size_t>(i)] > w_max)) return false;
    for (int i : {sx::PHI, sx::THETA})  // the default tilt constraint, euler_box
      if (fixed(i) && std::abs(x[static_cast<std::size_t>(i)]) > tilt + 1e-12) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const TrajectoryService& svc = service();
  const ServiceRequest r = request_from(in);
  const auto reason = svc.validate(r);
  const bool expected = acceptable(r, svc.config());
  FUZZ_CHECK(reason.has_value() != expected, "validate() %s a request the documented rules %s (reason: '%s')",
             reason ? "rejects" : "accepts", expected ? "accept" : "reject", reason ? reason->c_str() : "");
  if (reason) {
    FUZZ_CHECK(!reason->empty(), "a rejection without a reason");
    const ServiceReply reply = svc.handle(r);
    FUZZ_CHECK(reply.status == ReplyStatus::InvalidRequest, "rejected request answered with status %s", to_string(reply.status));
    FUZZ_CHECK(reply.reason == *reason, "reply reason '%s' is not validate()'s '%s'", reply.reason.c_str(), reason->c_str());
    FUZZ_CHECK(reply.request_id == r.request_id && reply.vehicle_id == r.vehicle_id && reply.step == r.step &&
                   reply.sim_time_ns == r.sim_time_ns,
               "the rejection does not echo the request's ids");
    FUZZ_CHECK(reply.states.empty() && reply.controls.empty() && reply.iterations == 0, "a rejected request was solved");
    return 0;
  }
  const Problem p = svc.problem_of(r);
  for (int i = 0; i < sx::kSize; ++i) {
    const auto k = static_cast<std::size_t>(i);
    FUZZ_CHECK(p.x0[i] == r.x0[k], "problem x0[%d] %g != request %g", i, p.x0[i], r.x0[k]);
    if (r.xf_free[k])
      FUZZ_CHECK(std::isnan(p.xf[i]), "free xf[%d] is %g in the problem, not NaN", i, p.xf[i]);
    else
      FUZZ_CHECK(p.xf[i] == r.xf[k], "problem xf[%d] %g != request %g", i, p.xf[i], r.xf[k]);
  }
  FUZZ_CHECK(p.tf_s == r.tf_s && p.nodes == r.nodes && p.landing_incentive == r.landing_incentive, "problem header differs");
  const Config cfg = svc.config_of(r);
  try {
    validate(cfg);
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "an accepted request gives a config outside the schema: %s", e.what());
  }
  if (r.nodes > 8) return 0;  // solving larger ones costs the fuzzer its speed
  const ServiceReply reply = svc.handle(r);
  FUZZ_CHECK(reply.status != ReplyStatus::InvalidRequest, "validate() accepted, the solver set-up rejected: '%s'", reply.reason.c_str());
  FUZZ_CHECK(reply.status != ReplyStatus::Busy, "handle() answered Busy");
  FUZZ_CHECK(!reply.reason.empty(), "a solved reply without a status text");
  if (reply.status != ReplyStatus::Error) {
    FUZZ_CHECK(reply.states.size() == static_cast<std::size_t>(r.nodes) && reply.node_times_s.size() == reply.states.size() &&
                   reply.controls.size() == reply.states.size(),
               "reply has %zu states, %zu times, %zu controls for N = %lld", reply.states.size(), reply.node_times_s.size(),
               reply.controls.size(), static_cast<long long>(r.nodes));
  }
  return 0;
}
