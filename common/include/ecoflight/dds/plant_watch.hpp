// Followers (monitor, regulator, recorder) end when the plant of their vehicle ends: this watches
// the plant's ServiceStatus (reliable, transient-local) for FINISHED, ERROR or STOPPED.
#pragma once

#include <ecoflightPubSubTypes.h>

#include <atomic>
#include <cstdint>
#include <string>

#include "ecoflight/dds/participant.hpp"

namespace ecoflight::dds {

class PlantWatch {
 public:
  explicit PlantWatch(Participant& p) {
    p.reader<ecoflight::ServiceStatusPubSubType>(
        topic::kStatus, QosClass::Latched,
        [this](const ecoflight::ServiceStatus& s) {
          if (s.service() != "plant") return;
          const auto st = s.state();
          if (st == ecoflight::SERVICE_FINISHED || st == ecoflight::SERVICE_ERROR || st == ecoflight::SERVICE_STOPPED) {
            final_step_ = s.step();
            state_ = static_cast<int>(st);
            ended_ = true;
          }
        },
        16);
  }
  bool ended() const { return ended_; }
  bool finished() const { return ended_ && state_ == ecoflight::SERVICE_FINISHED; }
  std::uint64_t final_step() const { return final_step_; }
  const char* state_name() const {
    switch (state_.load()) {
      case ecoflight::SERVICE_FINISHED: return "finished";
      case ecoflight::SERVICE_ERROR: return "error";
      case ecoflight::SERVICE_STOPPED: return "stopped";
      default: return "running";
    }
  }

 private:
  std::atomic<bool> ended_{false};
  std::atomic<std::uint64_t> final_step_{0};
  std::atomic<int> state_{0};
};

}  // namespace ecoflight::dds
