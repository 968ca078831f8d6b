// ecoflight_intruder: a hostile participant for the DDS-Security tests (tests/security). It joins
// the domain and topic prefix of ECOFLIGHT_DOMAIN_ID / ECOFLIGHT_TOPIC_PREFIX like any service, with
// DDS-Security when ECOFLIGHT_SECURITY_DIR is set (identity ECOFLIGHT_SECURITY_IDENTITY), and for
// <seconds> it tries to
//   - read PlantState and the services' heartbeats (ServiceStatus),
//   - command vehicle 1: AirspeedCommand <airspeed_mps> and ModeCommand FLIGHT_MODE_LAND, every 20 ms,
//     stamped with the latest plant time it has seen (0 when it has seen none).
// It prints one line per entity, "refused <topic>: <why>" when the entity could not be created
// (access control), and at the end one summary line the tests parse:
//   intruder: plant_states=N statuses=N airspeed_readers=N mode_readers=N
// (samples received; readers its writers matched at the end). Exit 0, or 2 on bad usage.
#include <ecoflightPubSubTypes.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"

namespace edds = ecoflight::dds;

namespace {

/// Readers the writer has matched now (get_matched_subscriptions is not implemented in Fast DDS 2.9).
template <class T>
int matched(const std::optional<edds::Writer<T>>& w) {
  if (!w) return 0;
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  w->raw()->get_publication_matched_status(st);
  return st.current_count;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <seconds> <airspeed_mps>\n", argv[0]);
    return 2;
  }
  const double seconds = std::atof(argv[1]);
  const double airspeed = std::atof(argv[2]);
  try {
    const edds::Settings settings = edds::resolve_settings(ecoflight::DdsConfig{});
    edds::Participant p(settings, "ecoflight-intruder");
    std::atomic<long> plant_states{0}, statuses{0};
    std::atomic<long long> last_time_ns{0};
    std::atomic<unsigned long long> last_step{0};
    edds::ReaderScope scope(p);
    const auto attempt = [](const char* topic, auto&& create) {
      try {
        create();
        std::printf("created %s\n", topic);
      } catch (const edds::DdsError& e) {
        std::printf("refused %s: %s\n", topic, e.what());
      }
      std::fflush(stdout);
    };
    attempt(edds::topic::kPlantState, [&] {
      p.reader<ecoflight::PlantStatePubSubType>(edds::topic::kPlantState, edds::QosClass::Telemetry, [&](const ecoflight::PlantState& s) {
        ++plant_states;
        last_time_ns = s.sim_time_ns();
        last_step = s.step();
      });
    });
    attempt(edds::topic::kStatus, [&] {
      p.reader<ecoflight::ServiceStatusPubSubType>(edds::topic::kStatus, edds::QosClass::Latched,
                                                   [&](const ecoflight::ServiceStatus&) { ++statuses; }, 16, true);
    });
    std::optional<edds::Writer<ecoflight::AirspeedCommand>> speed;
    std::optional<edds::Writer<ecoflight::ModeCommand>> mode;
    attempt(edds::topic::kAirspeedCommand,
            [&] { speed.emplace(p.writer<ecoflight::AirspeedCommandPubSubType>(edds::topic::kAirspeedCommand, edds::QosClass::Command)); });
    attempt(edds::topic::kModeCommand,
            [&] { mode.emplace(p.writer<ecoflight::ModeCommandPubSubType>(edds::topic::kModeCommand, edds::QosClass::Command)); });
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (speed) {
        ecoflight::AirspeedCommand c;
        c.vehicle_id(settings.vehicle_id);
        c.sim_time_ns(last_time_ns);
        c.step(last_step);
        c.airspeed_mps(airspeed);
        c.regulator_active(true);
        speed->write(c);
      }
      if (mode) {
        ecoflight::ModeCommand m;
        m.vehicle_id(settings.vehicle_id);
        m.sim_time_ns(last_time_ns);
        m.step(last_step + 1);
        m.mode(ecoflight::FLIGHT_MODE_LAND);
        m.phase(ecoflight::FLIGHT_PHASE_LANDING);
        m.airspeed_mps(airspeed);
        m.target_x_m(std::numeric_limits<double>::quiet_NaN());
        m.target_y_m(std::numeric_limits<double>::quiet_NaN());
        m.command_id(0xBAD);
        mode->write(m);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::printf("intruder: plant_states=%ld statuses=%ld airspeed_readers=%d mode_readers=%d\n", plant_states.load(), statuses.load(),
                matched(speed), matched(mode));
    return 0;
  } catch (const ecoflight::ConfigError& e) {
    std::printf("intruder: cannot join: %s\n", e.what());
    return 3;
  } catch (const edds::DdsError& e) {
    std::printf("intruder: cannot join: %s\n", e.what());
    return 10;
  }
}
