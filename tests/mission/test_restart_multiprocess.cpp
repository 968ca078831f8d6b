// Issue 9 §1: kill -9 the energy monitor, the cruise regulator or the recorder at a random step of
// the cruise, restart it, and the mission completes losing nothing. The real binaries, each its own
// process, on a test-unique DDS domain and prefix (UDP only: a restarted process must not reuse a
// dead one's shared-memory port, docs/reliability.md). The kill is synchronised on the plant's
// states and the mission's phase seen on DDS by this test, never on sleeps.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "ecoflight/dds/participant.hpp"
#include "recorder_files.hpp"
#include "text.hpp"

namespace ecoflight {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::Process;
using test_support::read_file;
using test_support::read_summary;
using test_support::steps_of;
using test_support::tail;

std::size_t data_rows(const fs::path& p) { return steps_of(p).size(); }

/// The whole default mission on a 1 km route (600 m of cruise), lockstep, the recorder waited for.
std::string config_text(bool realtime, bool wait_for_recorder) {
  std::string cfg = read_file(ECOFLIGHT_MISSION_CONFIG);
  cfg = std::regex_replace(cfg, std::regex("lockstep_wait_for: \"energy_monitor,cruise_regulator,mission\""),
                           std::string("lockstep_wait_for: \"energy_monitor,cruise_regulator,mission") + (wait_for_recorder ? ",recorder" : "") + "\"\n"
                           "  lockstep_timeout_s: 30             # a restarted process' start and discovery on a loaded machine");
  if (realtime) {
    cfg = std::regex_replace(cfg, std::regex("time_mode: lockstep"), "time_mode: realtime\n  speed_factor: 5");
    // A restarted monitor's start and discovery take seconds of wall time on a loaded machine, at 5x
    // tens of seconds of sim time: meanwhile the regulator has no energy state and the plant flies its last
    // airspeed command, up to plant.command_timeout_s (then it would hover; not the case under test).
    cfg = std::regex_replace(cfg, std::regex("  ground_contact: true"), "  ground_contact: true\n  command_timeout_s: 200");
  }
  cfg += "mission:\n  destination_x_m: 1000\n";
  return cfg;
}

struct Outcome {
  std::map<std::string, std::string> summary;
  std::uint64_t kill_step = 0;
  double restart_delay_s = 0.0;  // from the kill to the restarted process' start
  double wall_s = 0.0;
  fs::path dir;
};

struct Options {
  bool realtime = false;
  bool wait_for_recorder = true;     // `recorder` in sim.lockstep_wait_for
  bool restart_when_silent = false;  // restart only once the plant logged that the victim went silent
};

/// One mission; `victim` (empty: none) is killed with SIGKILL once the mission cruises and the
/// plant passed the cruise's first step + `offset` steps, and restarted at once (or once the plant
/// says it is silent).
Outcome fly(const std::string& name, int index, const std::string& victim, std::uint64_t offset, Options opt = {}) {
  Outcome out;
  const int domain = 100 + static_cast<int>(::getpid() % 60) * 2 + index % 2;
  const std::string prefix = "rs" + std::to_string(::getpid()) + "_" + name + "/";
  const fs::path dir = fs::path(ECOFLIGHT_MISSION_WORK_DIR) / (name + "-" + std::to_string(::getpid()));
  out.dir = dir;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "config.yaml";
  std::ofstream(config) << config_text(opt.realtime, opt.wait_for_recorder);
  std::cout << "[ " << name << ": domain " << domain << ", prefix '" << prefix << "', logs in " << dir.string() << " ]" << std::endl;
  const std::map<std::string, std::string> env{{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix}};
  std::map<std::string, std::unique_ptr<Process>> procs;
  const std::map<std::string, std::pair<std::string, std::vector<std::string>>> bins{
      {"trajectory_optimizer", {ECOFLIGHT_OPTIMIZER_BIN, {}}},
      {"energy_monitor", {ECOFLIGHT_MONITOR_BIN, {}}},
      {"cruise_regulator", {ECOFLIGHT_REGULATOR_BIN, {}}},
      {"recorder", {ECOFLIGHT_RECORDER_BIN, {"-o", (dir / "rec").string()}}},
      {"mission", {ECOFLIGHT_MISSION_BIN, {"--report-dir", (dir / "report").string()}}},
      {"plant", {ECOFLIGHT_PLANT_BIN, {}}}};
  int generation = 0;
  auto start = [&](const std::string& s) {
    std::vector<std::string> argv{bins.at(s).first, "-c", config.string()};
    argv.insert(argv.end(), bins.at(s).second.begin(), bins.at(s).second.end());
    const std::string tag = s + (generation ? "_restarted" : "");
    procs[s] = std::make_unique<Process>(s, argv, env, dir / (tag + ".out"), dir / (tag + ".log"));
  };
  // The test's own eyes on DDS: the plant's step and the mission's phase.
  dds::Settings st;
  st.domain_id = domain;
  st.topic_prefix = prefix;
  st.vehicle_id = 1;
  std::mutex m;
  std::uint64_t plant_step = 0;
  int phase = -1;
  dds::Participant obs(st, "restart-test");
  dds::ReaderScope scope(obs);
  obs.reader<ecoflight::PlantStatePubSubType>(dds::topic::kPlantState, dds::QosClass::Telemetry, [&](const ecoflight::PlantState& s) {
    std::lock_guard l(m);
    plant_step = std::max<std::uint64_t>(plant_step, s.step());
  });
  obs.reader<ecoflight::MissionStatePubSubType>(dds::topic::kMissionState, dds::QosClass::Latched, [&](const ecoflight::MissionState& s) {
    std::lock_guard l(m);
    phase = static_cast<int>(s.phase());
  });
  const auto t0 = Clock::now();
  for (const char* s : {"trajectory_optimizer", "energy_monitor", "cruise_regulator", "recorder", "mission"}) start(s);
  Process ready("ready", {ECOFLIGHT_STATUS_BIN, "-c", config.string(), "--wait", "trajectory_optimizer,energy_monitor,cruise_regulator,recorder,mission",
                          "--timeout", "60"},
                env, dir / "ready.log");
  const auto rc = ready.wait_for(90);
  EXPECT_TRUE(rc.has_value() && *rc == 0) << "services not up: " << read_file(dir / "ready.log");
  if (!rc || *rc != 0) return out;
  start("plant");
  if (!victim.empty()) {
    const auto deadline = Clock::now() + std::chrono::seconds(240);
    std::optional<std::uint64_t> cruise_from;
    for (;;) {
      {
        std::lock_guard l(m);
        if (!cruise_from && phase == ecoflight::MISSION_CRUISE) cruise_from = plant_step;
        if (cruise_from && plant_step >= *cruise_from + offset) {
          out.kill_step = plant_step;
          break;
        }
      }
      if (Clock::now() > deadline || procs.at("plant")->poll()) {
        ADD_FAILURE() << "the plant never reached the kill step (cruise from " << (cruise_from ? std::to_string(*cruise_from) : "never") << ")\n"
                      << tail(procs.at("plant")->err_log());
        return out;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    procs.at(victim)->signal(SIGKILL);
    const auto t_kill = Clock::now();
    const auto code = procs.at(victim)->wait_for(10);
    EXPECT_EQ(code.value_or(-1), 128 + SIGKILL);
    if (opt.restart_when_silent) {
      const auto until = Clock::now() + std::chrono::seconds(60);
      while (procs.at("plant")->err_log().find("waiting for " + victim + ": silent since") == std::string::npos) {
        if (Clock::now() > until || procs.at("plant")->poll()) {
          ADD_FAILURE() << "the plant never said " << victim << " was silent:\n" << tail(procs.at("plant")->err_log());
          return out;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::cout << name << ": the plant says: " << test_support::tail(procs.at("plant")->err_log().substr(
                                                        procs.at("plant")->err_log().find("waiting for " + victim + ": silent since")), 300)
                << std::endl;
    }
    generation = 1;
    start(victim);
    out.restart_delay_s = std::chrono::duration<double>(Clock::now() - t_kill).count();
    std::cout << name << ": killed " << victim << " at plant step " << out.kill_step << " (cruise from step " << *cruise_from << " + "
              << offset << "), restarted " << out.restart_delay_s << " s later" << std::endl;
  }
  const auto plant = procs.at("plant")->wait_for(300);
  EXPECT_EQ(plant.value_or(-1), 0) << tail(procs.at("plant")->err_log());
  for (const char* s : {"mission", "energy_monitor", "cruise_regulator", "recorder"}) {
    const auto c = procs.at(s)->wait_for(60);
    EXPECT_EQ(c.value_or(-1), 0) << s << ":\n" << tail(procs.at(s)->err_log());
  }
  out.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  procs.at("trajectory_optimizer")->signal(SIGTERM);
  EXPECT_EQ(procs.at("trajectory_optimizer")->wait_for(30).value_or(-1), 0);
  out.summary = read_summary(dir / "report" / "summary.csv");
  std::cout << name << ": " << out.wall_s << " s wall, outcome " << (out.summary.count("outcome") ? out.summary.at("outcome") : "?")
            << ", final step " << (out.summary.count("final_step") ? out.summary.at("final_step") : "?") << std::endl;
  return out;
}

const std::vector<const char*> kTotals{"plant_energy_eq28_J",       "monitor_energy_eq28_J",       "monitor_energy_phase0_eq28_J",
                                       "monitor_energy_phase1_eq28_J", "monitor_energy_phase2_eq28_J", "monitor_energy_phase3_eq28_J",
                                       "monitor_energy_cruise_epm_J"};

/// Every step 0..final once in the recorder's per-step files; no gap listed.
void expect_complete_recording(const Outcome& o) {
  const auto final_step = std::stoull(o.summary.at("final_step"));
  for (const char* f : {"plant_state.csv", "energy_state.csv"}) {
    const auto steps = steps_of(o.dir / "rec" / f);
    ASSERT_FALSE(steps.empty()) << f;
    std::uint64_t dup = 0, holes = 0;
    for (std::size_t i = 1; i < steps.size(); ++i) {
      if (steps[i] == steps[i - 1]) ++dup;
      if (steps[i] > steps[i - 1] + 1) ++holes;
    }
    EXPECT_EQ(steps.front(), 0u) << f;
    EXPECT_EQ(dup, 0u) << f << ": duplicate steps";
    EXPECT_EQ(holes, 0u) << f << ": holes";
    EXPECT_GE(steps.back() + 1, final_step) << f;
    std::cout << "  " << f << ": steps " << steps.front() << ".." << steps.back() << ", " << steps.size() << " rows, " << dup
              << " duplicates, " << holes << " holes" << std::endl;
  }
  EXPECT_EQ(data_rows(o.dir / "rec" / "gaps.csv"), 0u) << read_file(o.dir / "rec" / "gaps.csv");
}

class Restart : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    baseline_ = std::make_unique<Outcome>(fly("uninterrupted", 0, "", 0));
  }
  static void TearDownTestSuite() { baseline_.reset(); }

  void kill_and_restart(const std::string& victim, int index, Options opt = {}) {
    ASSERT_TRUE(baseline_ && baseline_->summary.count("outcome")) << "the uninterrupted run failed";
    ASSERT_EQ(baseline_->summary.at("outcome"), "landed");
    const char* env = std::getenv("ECOFLIGHT_RESTART_SEED");
    const unsigned seed = env ? static_cast<unsigned>(std::stoul(env)) : static_cast<unsigned>(std::random_device{}());
    std::mt19937 rng(seed);
    const std::uint64_t offset = std::uniform_int_distribution<std::uint64_t>(50, 3000)(rng);
    std::cout << victim << ": seed " << seed << " (ECOFLIGHT_RESTART_SEED=" << seed << " repeats it), kill at cruise + " << offset << " steps"
              << std::endl;
    const auto o = fly(std::string(opt.restart_when_silent ? "silent_" : "kill_") + victim, index, victim, offset, opt);
    ASSERT_TRUE(o.summary.count("outcome")) << "no mission report";
    EXPECT_EQ(o.summary.at("outcome"), "landed");
    EXPECT_EQ(o.summary.at("final_step"), baseline_->summary.at("final_step"));
    for (const char* k : kTotals) {
      const double a = std::stod(o.summary.at(k)), b = std::stod(baseline_->summary.at(k));
      const double rel = b != 0.0 ? std::abs(a - b) / std::abs(b) : std::abs(a - b);
      EXPECT_LE(rel, 1e-9) << k << ": " << o.summary.at(k) << " after the restart, " << baseline_->summary.at(k) << " uninterrupted";
      std::cout << "  " << k << ": restarted " << o.summary.at(k) << ", uninterrupted " << baseline_->summary.at(k) << ", relative difference "
                << rel << std::endl;
    }
    if (opt.wait_for_recorder) expect_complete_recording(o);
    const std::string restarted = read_file(o.dir / (victim + "_restarted.log"));
    if (victim != "recorder") {
      EXPECT_NE(restarted.find("resumed at step"), std::string::npos) << tail(restarted);
    }
    std::cout << "  restarted " << victim << "'s log:\n" << tail(restarted) << std::endl;
  }

  static std::unique_ptr<Outcome> baseline_;
};
std::unique_ptr<Outcome> Restart::baseline_;

TEST_F(Restart, EnergyMonitorKilledInCruiseResumesFromThePlantsSnapshotNothingLost) { kill_and_restart("energy_monitor", 1); }
TEST_F(Restart, CruiseRegulatorKilledInCruiseResumesItsPidStateNothingLost) { kill_and_restart("cruise_regulator", 2); }
TEST_F(Restart, RecorderKilledInCruiseAppendsTheLockstepWaitedForItNothingLost) { kill_and_restart("recorder", 3); }
// The plant waits for the monitor only at the regulator's ticks here (PlantState reliable, the
// recorder not waited for), so it runs ahead of a dead monitor; the restart comes only once the
// plant said it was silent: the restarted monitor replays the plant states it missed.
TEST_F(Restart, EnergyMonitorRestartedLateReplaysThePlantStatesItMissedNothingLost) {
  Options opt;
  opt.wait_for_recorder = false;
  opt.restart_when_silent = true;
  kill_and_restart("energy_monitor", 5, opt);
}

/// The monitor's total against the plant's eq. (28) integral.
double monitor_vs_plant(const Outcome& o) {
  const double mon = std::stod(o.summary.at("monitor_energy_eq28_J")), pl = std::stod(o.summary.at("plant_energy_eq28_J"));
  const double rel = std::abs(mon - pl) / pl;
  std::cout << "  monitor " << o.summary.at("monitor_energy_eq28_J") << " J, plant " << o.summary.at("plant_energy_eq28_J")
            << " J, relative difference " << rel << std::endl;
  return rel;
}

/// Real time at 5x: `victim` killed at a random step of the cruise and restarted at once; the plant
/// never waits, so the mission must land all the same. The steps the monitor missed (while it was
/// down, or before its reader matched: in real time the plant does not wait for it) are bridged by
/// the plant's CVODE integral, and a best-effort state lost on the way is integrated over as one
/// longer step, so the monitor agrees with the plant to 1e-5 here (5.6e-8 measured, the CVODE
/// error; a monitor that began at 0 J after missing the first steps on the pad was 2.9e-5 off,
/// docs/reliability.md "Measured"). Returns the restarted process' log, which must say `said`.
std::string realtime_kill(const std::string& victim, int index, const std::string& said, Outcome* out) {
  const char* env = std::getenv("ECOFLIGHT_RESTART_SEED");
  const unsigned seed = env ? static_cast<unsigned>(std::stoul(env)) : static_cast<unsigned>(std::random_device{}());
  std::mt19937 rng(seed);
  const std::uint64_t offset = std::uniform_int_distribution<std::uint64_t>(50, 3000)(rng);
  std::cout << "real time, " << victim << ": seed " << seed << " (ECOFLIGHT_RESTART_SEED=" << seed << " repeats it), kill at cruise + " << offset
            << " steps" << std::endl;
  Options opt;
  opt.realtime = true;
  *out = fly("realtime_kill_" + victim, index, victim, offset, opt);
  if (!out->summary.count("outcome")) {
    ADD_FAILURE() << "no mission report";
    return {};
  }
  EXPECT_EQ(out->summary.at("outcome"), "landed");
  EXPECT_LT(monitor_vs_plant(*out), 1e-5) << "the monitor's total is not the plant's";
  for (const auto& line : test_support::lines_with(read_file(out->dir / "energy_monitor.log"), "started after the plant"))
    std::cout << "  the first monitor: " << line.substr(line.find("started after")) << std::endl;
  const std::string restarted = read_file(out->dir / (victim + "_restarted.log"));
  EXPECT_NE(restarted.find(said), std::string::npos) << tail(restarted);
  std::cout << "  restarted " << victim << "'s log:\n" << tail(restarted) << std::endl;
  return restarted;
}

TEST(RestartRealTime, EnergyMonitorKilledInCruiseResumesTotalsBridgeTheHoleWithThePlantsIntegral) {
  Outcome o;
  realtime_kill("energy_monitor", 4, "resumed at step", &o);
}

// The regulator rejoins from the plant's snapshot of its PID state; meanwhile the plant flew its
// last command (plant.command_timeout_s is 200 s here). The commands after the kill are the
// restarted regulator's.
TEST(RestartRealTime, CruiseRegulatorKilledInCruiseResumesItsPidStateAndCommandsAgain) {
  Outcome o;
  realtime_kill("cruise_regulator", 6, "resumed at step", &o);
  const auto cmds = steps_of(o.dir / "rec" / "airspeed_command.csv");
  const auto after = std::count_if(cmds.begin(), cmds.end(), [&](std::uint64_t k) { return k > o.kill_step; });
  EXPECT_GT(after, 0) << "no airspeed command after the kill at step " << o.kill_step << ": the restarted regulator never commanded";
  std::cout << "  " << after << " airspeed commands after the kill at step " << o.kill_step << " (of " << cmds.size() << ")" << std::endl;
}

// In real time nothing waits for the recorder: the steps flown while it was down are lost to it.
// It must append (never truncate), write whole lines only, and list the hole in gaps.csv as
// `recorder_restart`: every step missing from the per-step files is a listed gap.
TEST(RestartRealTime, RecorderKilledInCruiseAppendsWholeLinesAndListsTheHole) {
  Outcome o;
  realtime_kill("recorder", 7, "resuming the recording", &o);
  ASSERT_TRUE(o.summary.count("outcome"));
  // Whole lines, strictly increasing steps, and exactly the missing steps listed in gaps.csv (a
  // `recorder_restart` gap among them): the recorder's own file checks (tests/support).
  const auto gaps = test_support::read_gaps(o.dir / "rec" / "gaps.csv");
  for (const char* topic : {"plant_state", "energy_state"}) {
    const fs::path file = o.dir / "rec" / (std::string(topic) + ".csv");
    const test_support::Csv c = test_support::read_csv(file);
    ASSERT_NO_FATAL_FAILURE(test_support::check_whole_rows(file, c));
    ASSERT_GE(c.steps.size(), 2u) << file;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> listed;
    std::string reasons;
    for (const auto& g : gaps)
      if (g.topic == topic && g.last <= c.steps.back()) listed.emplace_back(g.first, g.last), reasons += g.reason + " ";
    const auto missing = test_support::holes(c.steps, c.steps.back());
    EXPECT_EQ(listed, missing) << file << ": gaps.csv does not list exactly the missing steps";
    EXPECT_NE(reasons.find("recorder_restart"), std::string::npos) << topic << ": " << reasons;
    std::cout << "  " << topic << ": " << c.steps.size() << " rows, steps " << c.steps.front() << ".." << c.steps.back() << ", "
              << missing.size() << " holes, each listed in gaps.csv (" << reasons << ")" << std::endl;
  }
}

}  // namespace
}  // namespace ecoflight
