// IDL <-> core structs of the trajectory service (used by the service main and the client).
#pragma once

#include <ecoflight.h>
#include <fastdds/rtps/common/SampleIdentity.h>

#include <algorithm>
#include <cstring>

#include "ecoflight/trajopt/trajectory_service.hpp"

namespace ecoflight::trajopt {

/// A DDS SampleIdentity (writer GUID, sequence number) as the core's opaque 24-byte token.
inline std::array<std::uint8_t, 24> to_token(const eprosima::fastrtps::rtps::SampleIdentity& id) {
  std::array<std::uint8_t, 24> t{};
  std::memcpy(t.data(), id.writer_guid().guidPrefix.value, 12);
  std::memcpy(t.data() + 12, id.writer_guid().entityId.value, 4);
  const std::int32_t high = id.sequence_number().high;
  const std::uint32_t low = id.sequence_number().low;
  std::memcpy(t.data() + 16, &high, 4);
  std::memcpy(t.data() + 20, &low, 4);
  return t;
}
inline eprosima::fastrtps::rtps::SampleIdentity from_token(const std::array<std::uint8_t, 24>& t) {
  eprosima::fastrtps::rtps::SampleIdentity id;
  std::memcpy(id.writer_guid().guidPrefix.value, t.data(), 12);
  std::memcpy(id.writer_guid().entityId.value, t.data() + 12, 4);
  std::int32_t high = 0;
  std::uint32_t low = 0;
  std::memcpy(&high, t.data() + 16, 4);
  std::memcpy(&low, t.data() + 20, 4);
  id.sequence_number().high = high;
  id.sequence_number().low = low;
  return id;
}

inline ServiceRequest from_msg(const ecoflight::TrajectoryRequest& m) {
  ServiceRequest r;
  r.vehicle_id = m.vehicle_id();
  r.sim_time_ns = m.sim_time_ns();
  r.step = m.step();
  r.request_id = m.request_id();
  r.x0.assign(m.x0().begin(), m.x0().end());
  r.xf.assign(m.xf().begin(), m.xf().end());
  r.xf_free.assign(m.xf_free().begin(), m.xf_free().end());
  r.tf_s = m.tf_s();
  r.nodes = m.nodes();
  r.landing_incentive = m.landing_incentive();
  r.incentive_decay_rate_pm2 = m.incentive_decay_rate_pm2();
  r.destination_m = m.destination_m();
  r.mass_override_kg = m.mass_override_kg();
  r.warm_start_request_id = m.warm_start_request_id();
  r.warm_start_offset_s = m.warm_start_offset_s();
  r.max_iterations = m.max_iterations();
  r.wind_mps = m.wind_mps();
  for (const auto& w : m.motor_speed_windows()) r.motor_windows.push_back(MotorSpeedWindow{w.start_s(), w.end_s(), w.max_speed_radps()});
  r.multi_start = m.multi_start();
  return r;
}

/// Problem (NaN xf entries = free) -> request message.
inline ecoflight::TrajectoryRequest to_msg(const Problem& p, std::uint32_t vehicle_id, std::uint64_t request_id, double mass_override_kg,
                                           double incentive_k) {
  ecoflight::TrajectoryRequest m;
  m.vehicle_id(vehicle_id);
  m.request_id(request_id);
  for (int i = 0; i < sx::kSize; ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.x0()[k] = p.x0[i];
    m.xf_free()[k] = std::isnan(p.xf[i]);
    m.xf()[k] = m.xf_free()[k] ? 0.0 : p.xf[i];
  }
  m.tf_s(p.tf_s);
  m.nodes(static_cast<std::uint32_t>(p.nodes));
  m.landing_incentive(p.landing_incentive);
  m.incentive_decay_rate_pm2(incentive_k);
  const Eigen::Vector3d d = p.destination_m.allFinite() ? p.destination_m : Eigen::Vector3d(p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]);
  m.destination_m({d.x(), d.y(), d.z()});
  m.mass_override_kg(mass_override_kg);
  m.wind_mps({p.wind_mps.x(), p.wind_mps.y(), p.wind_mps.z()});
  for (const MotorSpeedWindow& w : p.motor_windows) {
    ecoflight::MotorSpeedWindow mw;
    mw.start_s(w.start_s);
    mw.end_s(w.end_s);
    mw.max_speed_radps(w.max_speed_radps);
    m.motor_speed_windows().push_back(mw);
  }
  return m;
}

static_assert(static_cast<int>(ecoflight::TRAJECTORY_BUSY) == static_cast<int>(ReplyStatus::Busy),
              "ReplyStatus mirrors the IDL's TrajectoryStatus");

inline ecoflight::TrajectoryReply to_msg(const ServiceReply& r) {
  ecoflight::TrajectoryReply m;
  m.vehicle_id(r.vehicle_id);
  m.sim_time_ns(r.sim_time_ns);
  m.step(r.step);
  m.request_id(r.request_id);
  m.status(static_cast<ecoflight::TrajectoryStatus>(static_cast<int>(r.status)));
  m.reason(r.reason);
  m.energy_J(r.energy_J);
  m.iterations(r.iterations);
  m.solve_time_s(r.solve_time_s);
  m.node_times_s(r.node_times_s);
  m.states(r.states);
  m.controls(r.controls);
  for (const StartOutcome& o : r.starts) {
    ecoflight::StartOutcome mo;
    mo.name(o.name.substr(0, 24));
    mo.candidate(o.candidate);
    mo.success(o.success);
    mo.status(o.status_text.substr(0, 48));
    mo.energy_J(o.energy_J);
    mo.iterations(static_cast<std::uint32_t>(std::max(o.iterations, 0)));
    mo.solve_time_s(o.solve_time_s);
    mo.arrival_s(o.arrival_s);
    m.starts().push_back(mo);
  }
  m.best_start(r.best_start);
  return m;
}

inline ServiceReply from_msg(const ecoflight::TrajectoryReply& m) {
  ServiceReply r;
  r.vehicle_id = m.vehicle_id();
  r.sim_time_ns = m.sim_time_ns();
  r.step = m.step();
  r.request_id = m.request_id();
  r.status = static_cast<ReplyStatus>(static_cast<int>(m.status()));
  r.reason = m.reason();
  r.energy_J = m.energy_J();
  r.iterations = m.iterations();
  r.solve_time_s = m.solve_time_s();
  r.node_times_s = m.node_times_s();
  r.states = m.states();
  r.controls = m.controls();
  for (const auto& mo : m.starts()) {
    StartOutcome o;
    o.name = mo.name();
    o.candidate = mo.candidate();
    o.success = mo.success();
    o.status_text = mo.status();
    o.energy_J = mo.energy_J();
    o.iterations = static_cast<int>(mo.iterations());
    o.solve_time_s = mo.solve_time_s();
    o.arrival_s = mo.arrival_s();
    r.starts.push_back(o);
  }
  r.best_start = m.best_start();
  return r;
}

}  // namespace ecoflight::trajopt
