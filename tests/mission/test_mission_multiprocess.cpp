// The whole delivery flight with the real service binaries, each its own process, on a test-unique
// DDS domain and topic prefix: the optimizer, energy monitor, cruise regulator and mission start,
// the test waits for their heartbeats (ecoflight-status), then starts the plant. Every wait has a
// deadline. The lockstep run is compared with the in-process run (offline_mission.hpp) bit for bit.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "text.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "offline_mission.hpp"

namespace ecoflight {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::Process;
using test_support::read_file;
using test_support::read_summary;
using test_support::tail;

/// One mission: its directory, config, DDS domain and prefix, and the service processes.
class MissionRun {
 public:
  MissionRun(const std::string& name, int index, const std::string& config_text) {
    domain_ = 100 + static_cast<int>(::getpid() % 60) * 2 + index;  // 100..221; the prefix separates the rest
    prefix_ = "ms" + std::to_string(::getpid()) + "_" + name + "/";
    dir_ = fs::path(ECOFLIGHT_MISSION_WORK_DIR) / (name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = dir_ / "config.yaml";
    std::ofstream(config_) << config_text;
    std::cout << "[ domain " << domain_ << ", prefix '" << prefix_ << "', logs in " << dir_.string() << " ]" << std::endl;
  }
  std::map<std::string, std::string> env() const {
    return {{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix_}};
  }
  Process& start(const std::string& service, const std::string& bin, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{bin, "-c", config_.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto p = std::make_unique<Process>(service, argv, env(), dir_ / (service + ".out"), dir_ / (service + ".log"));
    auto& ref = *p;
    procs_[service] = std::move(p);
    return ref;
  }
  Process& proc(const std::string& s) { return *procs_.at(s); }
  /// The four services the plant waits for, then (once their heartbeats are up) the plant.
  void start_all(bool with_optimizer = true) {
    if (with_optimizer) start("trajectory_optimizer", ECOFLIGHT_OPTIMIZER_BIN);
    start("energy_monitor", ECOFLIGHT_MONITOR_BIN);
    start("cruise_regulator", ECOFLIGHT_REGULATOR_BIN);
    start("mission", ECOFLIGHT_MISSION_BIN, {"--report-dir", (dir_ / "report").string()});
    Process ready("ready", {ECOFLIGHT_STATUS_BIN, "-c", config_.string(), "--wait", "trajectory_optimizer,energy_monitor,cruise_regulator,mission",
                            "--timeout", "60"},
                  env(), dir_ / "ready.log");
    const auto rc = ready.wait_for(90);
    ASSERT_TRUE(rc.has_value() && *rc == 0) << "services not up: " << read_file(dir_ / "ready.log");
    start("plant", ECOFLIGHT_PLANT_BIN);
  }
  int wait_exit(const std::string& s, double timeout_s) {
    const auto c = procs_.at(s)->wait_for(timeout_s);
    EXPECT_TRUE(c.has_value()) << s << " did not exit within " << timeout_s << " s; log:\n" << tail(procs_.at(s)->err_log());
    return c.value_or(-1);
  }
  const fs::path& dir() const { return dir_; }
  const fs::path& config() const { return config_; }
  dds::Settings settings() const {
    dds::Settings s;
    s.domain_id = domain_;
    s.topic_prefix = prefix_;
    s.vehicle_id = 1;
    return s;
  }
  ~MissionRun() {
    for (auto& [k, p] : procs_) p->kill_and_reap();
  }

 private:
  int domain_ = 0;
  std::string prefix_;
  fs::path dir_, config_;
  std::map<std::string, std::unique_ptr<Process>> procs_;
};

/// Flies the lockstep mission once; returns its summary.
std::map<std::string, std::string> fly(const std::string& name, int index) {
  MissionRun r(name, index, read_file(ECOFLIGHT_MISSION_CONFIG));
  const auto t0 = Clock::now();
  r.start_all();
  if (::testing::Test::HasFatalFailure()) return {};
  const int plant = r.wait_exit("plant", 240);
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(plant, 0) << tail(r.proc("plant").err_log());
  for (const char* s : {"mission", "energy_monitor", "cruise_regulator"}) EXPECT_EQ(r.wait_exit(s, 30), 0) << s << ":\n" << tail(r.proc(s).err_log());
  r.proc("trajectory_optimizer").signal(SIGTERM);
  EXPECT_EQ(r.wait_exit("trajectory_optimizer", 30), 0);
  auto s = read_summary(r.dir() / "report" / "summary.csv");
  std::cout << name << ": " << took << " s wall; the mission printed:\n" << read_file(r.dir() / "mission.out") << std::endl;
  return s;
}

TEST(MissionMultiprocess, LockstepFlightLandsOnThePadTwiceBitIdenticalAndAsInOneProcess) {
  const auto a = fly("lockstep_a", 0);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.at("outcome"), "landed");
  // The targets (docs/mission.md): on the pad within 0.5 m, at 0.5 m/s or less.
  EXPECT_LE(std::stod(a.at("touchdown_position_error_m")), 0.5);
  EXPECT_LE(std::stod(a.at("touchdown_vertical_speed_mps")), 0.5);
  EXPECT_LE(std::stod(a.at("take_off_tracking_rms_m")), 1.0);
  // Monitor (exact integral of eq. 28 per step) and plant (CVODE) within 1e-6.
  const double mon = std::stod(a.at("monitor_energy_eq28_J")), pl = std::stod(a.at("plant_energy_eq28_J"));
  EXPECT_LT(std::abs(mon - pl) / pl, 1e-6) << mon << " vs " << pl;
  // Per-phase energies (eq. 28, plant): take-off 84.2 kJ (the shortest feasible horizon, ~36.8 s),
  // cruise ~1.05 MJ, landing ~43 kJ (docs/mission.md); 3 % bands.
  EXPECT_NEAR(std::stod(a.at("take_off_energy_eq28_J")), 84156.0, 0.03 * 84156.0);
  EXPECT_NEAR(std::stod(a.at("cruise_energy_eq28_J")), 1053342.0, 0.03 * 1053342.0);
  EXPECT_NEAR(std::stod(a.at("landing_energy_eq28_J")), 42937.0, 0.03 * 42937.0);
  EXPECT_NEAR(std::stod(a.at("takeoff_tf_s")), 36.84, 0.5);
  EXPECT_NEAR(std::stod(a.at("monitor_energy_cruise_epm_J")), 240940.0, 0.03 * 240940.0);

  const auto b = fly("lockstep_b", 1);
  ASSERT_FALSE(b.empty());
  for (const char* k : {"final_step", "plant_energy_eq28_J", "monitor_energy_eq28_J", "monitor_energy_cruise_epm_J",
                        "touchdown_position_error_m", "touchdown_vertical_speed_mps", "take_off_energy_eq28_J", "landing_energy_eq28_J"})
    EXPECT_EQ(a.at(k), b.at(k)) << k << " differs between two lockstep runs";

  // The same flight in one process (no DDS): identical to the last bit.
  const auto off = test_support::run_offline_mission(load_config_file(ECOFLIGHT_MISSION_CONFIG));
  std::ostringstream e;
  e.precision(17);
  e << off.report.final_plant_energy_J;
  EXPECT_EQ(a.at("plant_energy_eq28_J"), e.str()) << "the services differ from the in-process run";
  EXPECT_EQ(std::stoull(a.at("final_step")), off.report.final_step);
}

TEST(MissionMultiprocess, AnOptimizerKilledDuringCruiseAndNeverBackAbortsTheMissionAndStopsThePlantNoHang) {
  std::string cfg = read_file(ECOFLIGHT_MISSION_CONFIG);
  // The take-off's solves must fit on a loaded machine; the landing request then waits 15 s for an
  // optimizer to come back, and none does.
  cfg += "mission:\n  plan_timeout_s: 10\n  plan_retries: 1\n  optimizer_wait_s: 5\n";
  MissionRun r("optimizer_killed", 2, cfg);
  // The test watches the mission's phase on DDS.
  std::mutex m;
  int phase = -1;
  dds::Participant obs(r.settings(), "mission-test");
  dds::ReaderScope scope(obs);
  obs.reader<ecoflight::MissionStatePubSubType>(dds::topic::kMissionState, dds::QosClass::Latched, [&](const ecoflight::MissionState& s) {
    std::lock_guard l(m);
    phase = static_cast<int>(s.phase());
  });
  r.start_all();
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  for (;;) {
    {
      std::lock_guard l(m);
      if (phase == ecoflight::MISSION_CRUISE) break;
    }
    ASSERT_LT(Clock::now(), deadline) << "the mission never reached cruise";
    ASSERT_FALSE(r.proc("plant").poll().has_value()) << tail(r.proc("plant").err_log());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.proc("trajectory_optimizer").signal(SIGKILL);  // no goodbye heartbeat: its silence tells
  const auto t_kill = Clock::now();
  const int mission = r.wait_exit("mission", 120);
  const int plant = r.wait_exit("plant", 30);
  const double took = std::chrono::duration<double>(Clock::now() - t_kill).count();
  EXPECT_EQ(mission, exit_code::kMissionAborted) << tail(r.proc("mission").err_log());
  EXPECT_EQ(plant, exit_code::kParticipantFailed) << tail(r.proc("plant").err_log());
  // The plant ended with an error: its followers say so with their own code, not 0.
  EXPECT_EQ(r.wait_exit("energy_monitor", 30), exit_code::kPlantLost);
  EXPECT_EQ(r.wait_exit("cruise_regulator", 30), exit_code::kPlantLost);
  const std::string mlog = r.proc("mission").err_log();
  EXPECT_NE(mlog.find("re-sending it once an optimizer is back"), std::string::npos) << tail(mlog);
  EXPECT_NE(mlog.find("no trajectory optimizer came back for the landing request"), std::string::npos) << tail(mlog);
  EXPECT_NE(mlog.find("mission.optimizer_wait_s = 5 s"), std::string::npos) << tail(mlog);
  EXPECT_NE(r.proc("plant").err_log().find("mission failed"), std::string::npos) << tail(r.proc("plant").err_log());
  const auto s = read_summary(r.dir() / "report" / "summary.csv");
  EXPECT_EQ(s.at("outcome"), "aborted");
  std::cout << "killed during cruise, never back: mission exit " << mission << ", plant exit " << plant << ", " << took << " s after the kill"
            << std::endl;
}

TEST(MissionMultiprocess, AnOptimizerKilledDuringTheLandingRequestAndRestartedLandsAsUninterrupted) {
  // kill -9 the optimizer while it solves one of the mission's landing requests and start a new
  // one at once (a container restart): the mission learns of the loss from the heartbeat's silence,
  // re-sends the request to the new instance, and lands. In lockstep nothing moves meanwhile, and
  // the optimizer is deterministic, so the flight is the uninterrupted one to the last bit.
  std::string cfg = read_file(ECOFLIGHT_MISSION_CONFIG);
  cfg += "mission:\n  plan_timeout_s: 120\n  optimizer_wait_s: 120\n";  // the loss, not a timeout, must tell
  MissionRun r("optimizer_restarted", 4, cfg);
  r.start_all();
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  // The mission's landing request at the landing start ("request N: landing, tf ...", the full
  // 500-node solve after the probe), then the optimizer solving it.
  const std::regex landing_request("request ([0-9]+): landing, tf");
  std::string id;
  const auto deadline = Clock::now() + std::chrono::seconds(300);
  while (id.empty()) {
    std::smatch mm;
    const std::string mlog = r.proc("mission").err_log();
    if (std::regex_search(mlog, mm, landing_request)) id = mm[1];
    ASSERT_LT(Clock::now(), deadline) << "no landing request:\n" << tail(mlog);
    ASSERT_FALSE(r.proc("plant").poll().has_value()) << tail(r.proc("plant").err_log());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  while (r.proc("trajectory_optimizer").err_log().find("solving request " + id) == std::string::npos) {
    ASSERT_LT(Clock::now(), deadline) << "the optimizer never solved request " << id << ":\n" << tail(r.proc("trajectory_optimizer").err_log());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  r.proc("trajectory_optimizer").signal(SIGKILL);
  ASSERT_TRUE(r.proc("trajectory_optimizer").wait_for(10).has_value());
  const auto t_kill = Clock::now();
  r.start("trajectory_optimizer", ECOFLIGHT_OPTIMIZER_BIN);  // the restart: a new instance
  const int plant = r.wait_exit("plant", 400);
  EXPECT_EQ(plant, 0) << tail(r.proc("plant").err_log());
  EXPECT_EQ(r.wait_exit("mission", 30), 0) << tail(r.proc("mission").err_log());
  for (const char* s : {"energy_monitor", "cruise_regulator"}) EXPECT_EQ(r.wait_exit(s, 30), 0) << s << ":\n" << tail(r.proc(s).err_log());
  r.proc("trajectory_optimizer").signal(SIGTERM);
  EXPECT_EQ(r.wait_exit("trajectory_optimizer", 30), 0);
  const std::string mlog = r.proc("mission").err_log();
  // Killed mid-solve (not after its reply): the mission saw the loss with this request out.
  EXPECT_NE(mlog.find("request " + id + ": trajectory optimizer "), std::string::npos) << tail(mlog);
  EXPECT_NE(mlog.find("a trajectory optimizer is back"), std::string::npos) << tail(mlog);
  const auto s = read_summary(r.dir() / "report" / "summary.csv");
  ASSERT_EQ(s.at("outcome"), "landed");
  // The uninterrupted flight: the same mission in one process (the lockstep test shows the services
  // give it bit for bit).
  const auto off = test_support::run_offline_mission(load_config_file(ECOFLIGHT_MISSION_CONFIG));
  auto digits = [](double v) {
    std::ostringstream e;
    e.precision(17);
    e << v;
    return e.str();
  };
  EXPECT_EQ(s.at("plant_energy_eq28_J"), digits(off.report.final_plant_energy_J)) << "the restart changed the flight";
  EXPECT_EQ(std::stoull(s.at("final_step")), off.report.final_step);
  EXPECT_EQ(s.at("touchdown_position_error_m"), digits(off.report.touchdown_position_error_m));
  const double e = std::stod(s.at("plant_energy_eq28_J"));
  EXPECT_LT(std::abs(e - off.report.final_plant_energy_J) / off.report.final_plant_energy_J, 1e-9);
  std::cout << "optimizer killed during landing request " << id << " and restarted: landed, plant energy " << s.at("plant_energy_eq28_J")
            << " J (uninterrupted " << digits(off.report.final_plant_energy_J) << " J), touchdown " << s.at("touchdown_position_error_m")
            << " m; the flight ended " << std::chrono::duration<double>(Clock::now() - t_kill).count() << " s after the kill" << std::endl;
}

TEST(MissionMultiprocess, RealTimeFlightOnAShortRouteLands) {
  // Real time at 20x on a 1 km route (600 m of cruise): the plant never waits; plans are requested
  // for a start ahead, and the report counts the ones that came late.
  std::string cfg = read_file(ECOFLIGHT_MISSION_CONFIG);
  cfg = std::regex_replace(cfg, std::regex("time_mode: lockstep"), "time_mode: realtime\n  speed_factor: 20");
  cfg += "mission:\n  destination_x_m: 1000\n";
  // At 20x, 1 s of sim time is 50 ms of wall time: while the optimizer computes the landing on one of
  // the 2 cores, the regulator's commands can be later than that. 20 s of sim time is 1 s of wall time.
  cfg = std::regex_replace(cfg, std::regex("  ground_contact: true"), "  ground_contact: true\n  command_timeout_s: 20");
  MissionRun r("realtime", 3, cfg);
  r.start_all();
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  EXPECT_EQ(r.wait_exit("plant", 240), 0) << tail(r.proc("plant").err_log());
  EXPECT_EQ(r.wait_exit("mission", 30), 0) << tail(r.proc("mission").err_log());
  r.proc("trajectory_optimizer").signal(SIGTERM);
  const auto s = read_summary(r.dir() / "report" / "summary.csv");
  ASSERT_EQ(s.at("outcome"), "landed");
  EXPECT_LE(std::stod(s.at("touchdown_position_error_m")), 0.5);
  EXPECT_LE(std::stod(s.at("touchdown_vertical_speed_mps")), 0.5);
  std::cout << "real time: plans waited " << s.at("plan_wait_wall_s") << " s; " << read_file(r.dir() / "mission.out") << std::endl;
}

}  // namespace
}  // namespace ecoflight
