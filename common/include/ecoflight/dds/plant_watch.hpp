// Followers (monitor, regulator, recorder, mission) end when the plant of their vehicle ends, and
// never wait forever for a plant that is gone. This watches the plant's ServiceStatus (reliable,
// transient-local) with lockstep::PeerWatch: FINISHED or STOPPED ends a follower normally (exit 0);
// ERROR, a heartbeat silent for sim.peer_timeout_s, a restarted plant (another instance after the
// followed one went silent), or no plant at all within sim.peer_startup_timeout_s end it with
// exit code 14 (kPlantLost) and one line that says which.
#pragma once

#include <ecoflightPubSubTypes.h>

#include <cstdint>
#include <mutex>
#include <string>

#include "ecoflight/cosim_config.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/lockstep.hpp"

namespace ecoflight::dds {

/// What a ServiceStatus state says about its service. STOPPED (a signal) is a normal end for the
/// plant's followers, but a failure for a participant the plant's lockstep waits for (it left the
/// run early): `stopped_is_failure` decides.
inline lockstep::PeerState peer_state_of(int service_state, bool stopped_is_failure = false) {
  switch (service_state) {
    case ecoflight::SERVICE_WAITING: return lockstep::PeerState::Busy;
    case ecoflight::SERVICE_FINISHED: return lockstep::PeerState::Finished;
    case ecoflight::SERVICE_STOPPED: return stopped_is_failure ? lockstep::PeerState::Failed : lockstep::PeerState::Finished;
    case ecoflight::SERVICE_ERROR: return lockstep::PeerState::Failed;
    default: return lockstep::PeerState::Running;  // STARTING, RUNNING
  }
}

class PlantWatch {
 public:
  explicit PlantWatch(Participant& p, const SimConfig& sim = SimConfig{}, double heartbeat_period_s = 1.0)
      : watch_("plant", lockstep::PeerWatch::Timing{sim.peer_timeout_s, sim.peer_startup_timeout_s, "sim.peer_startup_timeout_s",
                                                   3.0 * heartbeat_period_s}, lockstep::Clock::now()) {
    p.reader_with_info<ecoflight::ServiceStatusPubSubType>(
        topic::kStatus, QosClass::Latched,
        [this](const ecoflight::ServiceStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
          if (s.service() != "plant") return;
          std::lock_guard l(m_);
          watch_.heartbeat(writer_instance(info), peer_state_of(static_cast<int>(s.state())), s.step(), s.detail().to_string(), lockstep::Clock::now());
          if (s.state() == ecoflight::SERVICE_STOPPED) stopped_ = true;
        },
        16);
  }
  /// The run is over for this follower: the plant ended, failed or is lost.
  bool ended() const {
    std::lock_guard l(m_);
    const auto now = lockstep::Clock::now();
    return watch_.ended_normally(now) || watch_.lost(now);
  }
  bool finished() const {
    std::lock_guard l(m_);
    return watch_.ended_normally(lockstep::Clock::now());
  }
  /// 0 when the plant ended normally, kPlantLost when it failed or is gone.
  int exit_code() const {
    std::lock_guard l(m_);
    return watch_.lost(lockstep::Clock::now()) ? exit_code::kPlantLost : exit_code::kOk;
  }
  std::string message() const {
    std::lock_guard l(m_);
    return watch_.message(lockstep::Clock::now());
  }
  std::uint64_t final_step() const {
    std::lock_guard l(m_);
    return watch_.last_step();
  }
  const char* state_name() const {
    std::lock_guard l(m_);
    switch (watch_.verdict(lockstep::Clock::now())) {
      case lockstep::PeerWatch::Verdict::Ended: return stopped_ ? "stopped" : "finished";
      case lockstep::PeerWatch::Verdict::Failed: return "error";
      case lockstep::PeerWatch::Verdict::Silent: return "silent";
      case lockstep::PeerWatch::Verdict::Restarted: return "restarted";
      case lockstep::PeerWatch::Verdict::NeverSeen: return "never seen";
      default: return "running";
    }
  }

 private:
  mutable std::mutex m_;
  lockstep::PeerWatch watch_;
  bool stopped_ = false;
};

}  // namespace ecoflight::dds
