// DDS-Security (docs/security.md): the real service binaries with the secured profile
// (deploy/security/make-pki.sh makes the credentials into the build directory at test time), a
// hostile Fast DDS participant (ecoflight_intruder) and the Eclipse Cyclone DDS program of the
// interop tests as intruders, and the test's own participant as an authorised observer (it uses
// the recorder's identity, which may read telemetry and commands). Every claim is observed: the
// plant's set-point and mode in its own telemetry, the intruder's received samples and matched
// readers, the services' final log lines. Each case runs on a DDS domain of its own (225 + case:
// the other suites use 1..224) and a pid-unique topic prefix.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "text.hpp"

namespace ecoflight {
namespace {

namespace fs = std::filesystem;
using test_support::Process;
using test_support::read_file;
using test_support::set_yaml;
using test_support::tail;

constexpr double kIntruderAirspeed = 9.5;  // the plant's set-point is 12 m/s (fig7 config below)

/// The credentials, made once per test process by the real script.
const fs::path& pki() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(ECOFLIGHT_SECURITY_WORK_DIR) / ("pki-" + std::to_string(::getpid()));
    fs::remove_all(d);
    const std::string cmd = std::string(ECOFLIGHT_MAKE_PKI) + " " + d.string() + " > " + (d.string() + ".log") + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << read_file(d.string() + ".log");
    return d;
  }();
  return dir;
}

std::string fig7(bool realtime, int duration_s, double v0) {
  std::string text = read_file(ECOFLIGHT_FIG7_CONFIG);
  text = set_yaml(text, "initial_airspeed_mps", std::to_string(v0));
  text = set_yaml(text, "duration_s", std::to_string(duration_s));
  text = set_yaml(text, "startup_min_plant_readers", "1");  // no recorder in these runs
  if (realtime) {
    const auto pos = text.find("time_mode: lockstep");
    EXPECT_NE(pos, std::string::npos);
    text.replace(pos, 19, "time_mode: realtime");
  }
  return text;
}

/// The last line of `log` that contains `needle`, from `needle` on, "" when none.
std::string last_line(const std::string& log, const std::string& needle) {
  const auto lines = test_support::lines_with(log, needle);
  if (lines.empty()) return {};
  return lines.back().substr(lines.back().find(needle));
}

/// The test's participant: every PlantState of vehicle 1 (set-point, mode, step) as it arrives.
class Observer {
 public:
  struct Seen {
    std::uint64_t step;
    double setpoint_mps;
    int mode;
  };
  /// With `secured`, it joins as the recorder (ECOFLIGHT_SECURITY_* only while it is created, so
  /// that the child processes do not inherit them).
  Observer(const dds::Settings& s, bool secured) : p_(make(s, secured)) {
    p_->reader<ecoflight::PlantStatePubSubType>(
        dds::topic::kPlantState, dds::QosClass::Telemetry,
        [this](const ecoflight::PlantState& x) {
          std::lock_guard l(m_);
          seen_.push_back(Seen{x.step(), x.airspeed_setpoint_mps(), static_cast<int>(x.mode())});
          cv_.notify_all();
        },
        1, false, 256);
  }
  ~Observer() { p_->close(); }
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;
  template <class Pred>
  bool wait(double timeout_s, Pred pred) {
    std::unique_lock l(m_);
    return cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return pred(seen_); });
  }
  std::vector<Seen> seen() {
    std::lock_guard l(m_);
    return seen_;
  }

 private:
  static std::unique_ptr<dds::Participant> make(const dds::Settings& s, bool secured) {
    if (secured) {
      ::setenv("ECOFLIGHT_SECURITY_DIR", pki().c_str(), 1);
      ::setenv("ECOFLIGHT_SECURITY_IDENTITY", "recorder", 1);
    }
    std::unique_ptr<dds::Participant> p;
    try {
      p = std::make_unique<dds::Participant>(s, "ecoflight-test-observer");
    } catch (...) {
      ::unsetenv("ECOFLIGHT_SECURITY_DIR");
      ::unsetenv("ECOFLIGHT_SECURITY_IDENTITY");
      throw;
    }
    ::unsetenv("ECOFLIGHT_SECURITY_DIR");
    ::unsetenv("ECOFLIGHT_SECURITY_IDENTITY");
    return p;
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<Seen> seen_;
  std::unique_ptr<dds::Participant> p_;  // last: its callback uses the members above
};

constexpr const char* kCases[] = {"BadOrMissingCredentialsExit3NamingTheFile", "SecuredLockstepCruiseGivesTheSameTotalsAsUnsecured",
                                  "WithoutSecurityTheIntruderReadsTelemetryAndCommandsThePlant",
                                  "UnauthenticatedFastDdsAndCycloneIntrudersNeitherReadNorCommand",
                                  "AValidIdentityIsRefusedTheTopicsItHasNoPermissionFor"};

class Security : public ::testing::Test {
 protected:
  void SetUp() override {
    name_ = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    const auto it = std::find_if(std::begin(kCases), std::end(kCases), [&](const char* c) { return name_ == c; });
    ASSERT_NE(it, std::end(kCases)) << "add " << name_ << " to kCases";
    domain_ = 225 + static_cast<int>(it - std::begin(kCases));
    prefix_ = "sec" + std::to_string(::getpid()) + "_" + name_ + "/";
    dir_ = fs::path(ECOFLIGHT_SECURITY_WORK_DIR) / (name_ + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(fs::exists(pki() / "plant" / "cert.pem")) << "make-pki.sh made no credentials in " << pki();
    std::cout << "[ domain " << domain_ << ", prefix '" << prefix_ << "', logs in " << dir_.string() << " ]" << std::endl;
  }
  void TearDown() override {
    for (auto& [k, p] : procs_) p->kill_and_reap();
  }

  dds::Settings settings() const {
    dds::Settings s;
    s.domain_id = domain_;
    s.topic_prefix = prefix_;
    s.vehicle_id = 1;
    return s;
  }
  /// The environment of a child: the run's domain and prefix; `identity` non-empty: secured as it.
  std::map<std::string, std::string> env(const std::string& identity = {}) const {
    std::map<std::string, std::string> e{{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix_}};
    if (!identity.empty()) {
      e["ECOFLIGHT_SECURITY_DIR"] = pki().string();
      e["ECOFLIGHT_SECURITY_IDENTITY"] = identity;
    }
    return e;
  }
  fs::path write_config(const std::string& tag, const std::string& text) {
    const fs::path p = dir_ / (tag + ".yaml");
    std::ofstream(p) << text;
    return p;
  }
  Process& start(const std::string& key, std::vector<std::string> argv, const std::map<std::string, std::string>& e) {
    auto p = std::make_unique<Process>(key, argv, e, dir_ / (key + ".log"));
    auto& ref = *p;
    procs_[key] = std::move(p);
    return ref;
  }
  Process& service(const std::string& key, const char* bin, const fs::path& config, bool secured) {
    // The identity is the service's own (its participant name), as in a deployment.
    auto e = env();
    if (secured) e["ECOFLIGHT_SECURITY_DIR"] = pki().string();
    return start(key, {bin, "--config", config.string()}, e);
  }
  int wait_exit(Process& p, double timeout_s) {
    const auto c = p.wait_for(timeout_s);
    if (!c) p.kill_and_reap();
    EXPECT_TRUE(c.has_value()) << p.name() << " did not exit within " << timeout_s << " s; log:\n" << tail(p.log(), 3000);
    return c.value_or(-1);
  }

  std::string name_, prefix_;
  int domain_ = 0;
  fs::path dir_;
  std::map<std::string, std::unique_ptr<Process>> procs_;
};

struct IntruderReport {
  long plant_states = -1, statuses = -1, airspeed_readers = -1, mode_readers = -1;
};
IntruderReport parse_intruder(const std::string& out) {
  IntruderReport r;
  std::smatch m;
  if (std::regex_search(out, m, std::regex(R"(intruder: plant_states=(\d+) statuses=(\d+) airspeed_readers=(\d+) mode_readers=(\d+))"))) {
    r.plant_states = std::stol(m[1]);
    r.statuses = std::stol(m[2]);
    r.airspeed_readers = std::stol(m[3]);
    r.mode_readers = std::stol(m[4]);
  }
  return r;
}

bool commanded(const Observer::Seen& s) { return s.setpoint_mps == kIntruderAirspeed || s.mode == ecoflight::FLIGHT_MODE_LAND; }

// ------------------------------------------------------------------------------------ cases

TEST_F(Security, BadOrMissingCredentialsExit3NamingTheFile) {
  const auto config = write_config("fig7", fig7(true, 1, 12));
  const auto plant_with = [&](const std::string& key, const std::map<std::string, std::string>& extra) -> Process& {
    auto e = env();
    for (const auto& [k, v] : extra) e[k] = v;
    return start(key, {ECOFLIGHT_PLANT_BIN, "--config", config.string()}, e);
  };
  // Set but empty.
  auto& empty = plant_with("empty", {{"ECOFLIGHT_SECURITY_DIR", ""}});
  EXPECT_EQ(wait_exit(empty, 30), exit_code::kConfig) << empty.log();
  EXPECT_NE(empty.log().find("ECOFLIGHT_SECURITY_DIR is set but empty"), std::string::npos) << empty.log();
  // A directory without this identity: the first file it needs is named.
  const fs::path partial = dir_ / "partial";
  fs::create_directories(partial / "plant");
  fs::copy_file(pki() / "plant" / "identity_ca.pem", partial / "plant" / "identity_ca.pem");
  auto& missing = plant_with("missing", {{"ECOFLIGHT_SECURITY_DIR", partial.string()}});
  EXPECT_EQ(wait_exit(missing, 30), exit_code::kConfig) << missing.log();
  EXPECT_NE(missing.log().find("cannot read " + (partial / "plant" / "cert.pem").string()), std::string::npos) << missing.log();
  // Every file present, but the certificate and key come from another trust domain (a second
  // run of the script): Fast DDS refuses them when the participant is created.
  const fs::path foreign = dir_ / "foreign";
  ASSERT_EQ(std::system((std::string(ECOFLIGHT_MAKE_PKI) + " " + foreign.string() + " > /dev/null").c_str()), 0);
  const fs::path mixed = dir_ / "mixed";
  fs::create_directories(mixed);
  fs::copy(pki() / "plant", mixed / "plant");
  fs::copy_file(foreign / "plant" / "cert.pem", mixed / "plant" / "cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(foreign / "plant" / "key.pem", mixed / "plant" / "key.pem", fs::copy_options::overwrite_existing);
  auto& bad = plant_with("foreign", {{"ECOFLIGHT_SECURITY_DIR", mixed.string()}});
  EXPECT_EQ(wait_exit(bad, 30), exit_code::kConfig) << bad.log();
  EXPECT_NE(bad.log().find("Fast DDS refused the credentials in " + (mixed / "plant").string() + "/"), std::string::npos) << bad.log();
}

TEST_F(Security, SecuredLockstepCruiseGivesTheSameTotalsAsUnsecured) {
  // The Fig. 7 cruise (plant, energy monitor, cruise regulator; 3,000 lockstep steps) twice, on
  // the default transports: without and with DDS-Security. Lockstep is deterministic, so the final
  // lines agree to the last printed digit.
  const auto config = write_config("fig7", fig7(false, 30, 5));
  std::map<bool, std::pair<std::string, std::string>> totals;  // secured -> (plant, monitor)
  for (const bool secured : {false, true}) {
    const std::string tag = secured ? "secured-" : "plain-";
    auto& mon = service(tag + "energy_monitor", ECOFLIGHT_ENERGY_MONITOR_BIN, config, secured);
    auto& reg = service(tag + "cruise_regulator", ECOFLIGHT_CRUISE_REGULATOR_BIN, config, secured);
    auto& plant = service(tag + "plant", ECOFLIGHT_PLANT_BIN, config, secured);
    EXPECT_EQ(wait_exit(plant, 400), 0) << tail(plant.log());
    EXPECT_EQ(wait_exit(mon, 60), 0) << tail(mon.log());
    EXPECT_EQ(wait_exit(reg, 60), 0) << tail(reg.log());
    totals[secured] = {last_line(plant.log(), "finished at step"), last_line(mon.log(), "eq28 energy")};
    std::cout << (secured ? "secured:   " : "unsecured: ") << last_line(plant.log(), "throughput:") << "\n  " << totals[secured].first
              << "\n  " << totals[secured].second << std::endl;
    EXPECT_EQ(plant.log().find("DDS-Security on") != std::string::npos, secured) << "the plant's log does not say how it ran";
  }
  ASSERT_FALSE(totals[false].first.empty());
  ASSERT_FALSE(totals[false].second.empty());
  EXPECT_NE(totals[false].first.find("finished at step 3000"), std::string::npos) << totals[false].first;
  EXPECT_EQ(totals[true].first, totals[false].first);
  EXPECT_EQ(totals[true].second, totals[false].second);
}

TEST_F(Security, WithoutSecurityTheIntruderReadsTelemetryAndCommandsThePlant) {
  // The control of the next case: the same attack on the unsecured profile succeeds.
  const auto config = write_config("fig7", fig7(true, 0, 12));
  Observer obs(settings(), false);
  auto& plant = service("plant", ECOFLIGHT_PLANT_BIN, config, false);
  ASSERT_TRUE(obs.wait(30, [](const auto& s) { return !s.empty(); })) << "no plant state; plant log:\n" << tail(plant.log());
  auto& intruder = start("intruder", {ECOFLIGHT_INTRUDER_BIN, "6", std::to_string(kIntruderAirspeed)}, env());
  EXPECT_EQ(wait_exit(intruder, 60), 0) << intruder.log();
  const auto r = parse_intruder(intruder.log());
  std::cout << intruder.log();
  EXPECT_GT(r.plant_states, 0);
  EXPECT_GT(r.statuses, 0);
  EXPECT_GE(r.airspeed_readers, 1);
  EXPECT_GE(r.mode_readers, 1);
  EXPECT_TRUE(obs.wait(10, [](const auto& s) { return std::any_of(s.begin(), s.end(), commanded); }))
      << "the plant never took the intruder's commands";
  plant.signal(SIGTERM);
  EXPECT_EQ(wait_exit(plant, 30), 0) << tail(plant.log());
}

TEST_F(Security, UnauthenticatedFastDdsAndCycloneIntrudersNeitherReadNorCommand) {
  const auto config = write_config("fig7", fig7(true, 0, 12));
  Observer obs(settings(), true);  // authorised: as the recorder
  auto& plant = service("plant", ECOFLIGHT_PLANT_BIN, config, true);
  ASSERT_TRUE(obs.wait(60, [](const auto& s) { return !s.empty(); }))
      << "the authorised observer got no plant state; plant log:\n" << tail(plant.log());
  const std::size_t before = obs.seen().size();
  // First the Fast DDS participant without credentials, alone (so that the readers its writers
  // match can only be the plant's), reading and commanding for 6 s; then two Cyclone DDS programs
  // at once for 8 s, one reading PlantState/EnergyState/ServiceStatus/AirspeedCommand, one commanding.
  auto& fast = start("intruder", {ECOFLIGHT_INTRUDER_BIN, "6", std::to_string(kIntruderAirspeed)}, env());
  EXPECT_EQ(wait_exit(fast, 60), 0) << fast.log();
  auto& cyc_read = start("cyclone_read", {ECOFLIGHT_CYCLONE_READER, std::to_string(domain_), prefix_, "1", "8"}, env());
  auto& cyc_cmd =
      start("cyclone_command", {ECOFLIGHT_CYCLONE_READER, std::to_string(domain_), prefix_, "1", "8", std::to_string(kIntruderAirspeed)}, env());
  const int read_rc = wait_exit(cyc_read, 60), cmd_rc = wait_exit(cyc_cmd, 60);
  std::cout << fast.log() << "cyclone reader (exit " << read_rc << "):\n" << cyc_read.log() << "cyclone commander (exit " << cmd_rc
            << "):\n" << cyc_cmd.log();
  const auto r = parse_intruder(fast.log());
  EXPECT_EQ(r.plant_states, 0) << "the unauthenticated Fast DDS participant read telemetry";
  EXPECT_EQ(r.statuses, 0) << "the unauthenticated Fast DDS participant read heartbeats";
  EXPECT_EQ(r.airspeed_readers, 0) << "the plant matched the intruder's AirspeedCommand writer";
  EXPECT_EQ(r.mode_readers, 0) << "the plant matched the intruder's ModeCommand writer";
  EXPECT_EQ(read_rc, 1) << "the Cyclone reader read the secured topics";
  // (It may read the Cyclone commander's AirspeedCommand: the two intruders are not secured.)
  EXPECT_NE(cyc_read.log().find("received: plant 0, energy 0, status 0,"), std::string::npos) << cyc_read.log();
  EXPECT_EQ(cmd_rc, 1) << "the Cyclone commander saw its set-point in the plant's telemetry";
  // The plant kept flying as configured the whole time, and its telemetry kept coming.
  ASSERT_TRUE(obs.wait(10, [&](const auto& s) { return s.size() > before + 100; })) << tail(plant.log());
  const auto seen = obs.seen();
  EXPECT_EQ(std::count_if(seen.begin(), seen.end(), commanded), 0) << "the plant acted on an intruder's command";
  // Its own set-point throughout, in cruise, or in hover: with no regulator running, the plant's
  // command-loss fall-back (plant.command_timeout_s) is its own doing.
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](const auto& s) {
    return s.setpoint_mps == 12.0 && (s.mode == ecoflight::FLIGHT_MODE_CRUISE || s.mode == ecoflight::FLIGHT_MODE_HOLD);
  }));
  plant.signal(SIGTERM);
  EXPECT_EQ(wait_exit(plant, 30), 0) << tail(plant.log());
  std::cout << "observer: " << seen.size() << " plant states, set-point " << seen.back().setpoint_mps << " m/s, mode "
            << seen.back().mode << std::endl;
}

TEST_F(Security, AValidIdentityIsRefusedTheTopicsItHasNoPermissionFor) {
  // The "intruder" identity is signed by the identity CA, and its grant allows one thing: reading
  // heartbeats. Fast DDS' access control refuses the other entities when they are created.
  const auto config = write_config("fig7", fig7(true, 0, 12));
  Observer obs(settings(), true);
  auto& plant = service("plant", ECOFLIGHT_PLANT_BIN, config, true);
  ASSERT_TRUE(obs.wait(60, [](const auto& s) { return !s.empty(); })) << tail(plant.log());
  auto& intruder = start("intruder", {ECOFLIGHT_INTRUDER_BIN, "5", std::to_string(kIntruderAirspeed)}, env("intruder"));
  EXPECT_EQ(wait_exit(intruder, 60), 0) << intruder.log();
  const std::string out = intruder.log();
  std::cout << out;
  for (const char* t : {dds::topic::kPlantState, dds::topic::kAirspeedCommand, dds::topic::kModeCommand}) {
    EXPECT_NE(out.find(std::string("refused ") + t), std::string::npos) << "the " << t << " entity was created:\n" << out;
  }
  EXPECT_NE(out.find(std::string("created ") + dds::topic::kStatus), std::string::npos) << out;
  const auto r = parse_intruder(out);
  EXPECT_GT(r.statuses, 0) << "authenticated, permitted to read heartbeats, but got none";
  EXPECT_EQ(r.plant_states, 0);
  const auto seen = obs.seen();
  EXPECT_EQ(std::count_if(seen.begin(), seen.end(), commanded), 0);
  plant.signal(SIGTERM);
  EXPECT_EQ(wait_exit(plant, 30), 0) << tail(plant.log());
}

}  // namespace
}  // namespace ecoflight
