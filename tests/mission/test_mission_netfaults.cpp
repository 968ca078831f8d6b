// Issue 9, network faults: the WHOLE mission (pre-flight plans, take-off on the optimizer's plan,
// cruise, the landing plan, land mode, touchdown) in lockstep with 10 % of the user datagrams that
// every service receives lost (the optimizer too: its 84 KB trajectory replies travel as
// fragments, and their ACKNACK / NACK_FRAG repairs are faulted as well), flown at the same time as
// a fault-free reference of the same config. Lockstep must land the same flight: energy totals (plant
// and monitor, per phase), touchdown and the recorder's per-step files bit for bit, every step
// recorded once. The real binaries, each its own process, a test-unique domain and prefix per run;
// the plant starts once the others' heartbeats are up (ecoflight-status); every wait has a deadline.
#include <cstdlib>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "net_faults.hpp"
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

const std::vector<std::string> kFollowers{"trajectory_optimizer", "energy_monitor", "cruise_regulator", "recorder", "mission"};

/// The default mission on a short route: take-off 200 m out and up, 50 m of cruise, the landing
/// from 200 m before the pad; the recorder waited for at every step (a complete recording).
std::string config_text() {
  std::string cfg = read_file(ECOFLIGHT_MISSION_CONFIG);
  const std::string waits = "lockstep_wait_for: \"energy_monitor,cruise_regulator,mission\"";
  EXPECT_NE(cfg.find(waits), std::string::npos) << ECOFLIGHT_MISSION_CONFIG;
  cfg = std::regex_replace(cfg, std::regex(waits), "lockstep_wait_for: \"energy_monitor,cruise_regulator,mission,recorder\"");
  // A lost best-effort state costs one re-send interval: 5 ms (doubling to sim.lockstep_resend_max_s
  // = 50 ms) instead of the default 50 ms takes this run from 35 to 86 steps/s (194 s -> 80 s of
  // test, measured on a loaded machine; docs/reliability.md). Both runs use it.
  // ECOFLIGHT_TEST_LOCKSTEP_RESEND_S measures another value (the docs' 0.01 and 0.05 rows).
  const char* env = std::getenv("ECOFLIGHT_TEST_LOCKSTEP_RESEND_S");
  const std::string resend = std::string("lockstep_resend_s: ") + (env && *env ? env : "0.005");
  cfg = std::regex_replace(cfg, std::regex("\nsim:\n"), "\nsim:\n  " + resend + "\n");
  EXPECT_NE(cfg.find(resend), std::string::npos) << "no sim: section in " << ECOFLIGHT_MISSION_CONFIG;
  cfg += "mission:\n  destination_x_m: 450\n";
  return cfg;
}

/// One mission: the five services, then the plant, in `dir`, with `faults` in their environment.
class FaultedMission {
 public:
  FaultedMission(const std::string& name, int domain, std::map<std::string, std::string> faults) : faults_(std::move(faults)) {
    prefix_ = "mn" + std::to_string(::getpid()) + "_" + name + "/";
    dir_ = fs::path(ECOFLIGHT_MISSION_WORK_DIR) / ("netfaults-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "config.yaml") << config_text();
    base_env_ = {{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix_}};
    std::cout << "[ " << name << ": domain " << domain << ", prefix '" << prefix_ << "', logs in " << dir_.string() << " ]" << std::endl;
  }
  void start(const std::string& s) {
    static const std::map<std::string, std::string> bins{{"trajectory_optimizer", ECOFLIGHT_OPTIMIZER_BIN}, {"energy_monitor", ECOFLIGHT_MONITOR_BIN},
                                                         {"cruise_regulator", ECOFLIGHT_REGULATOR_BIN},  {"recorder", ECOFLIGHT_RECORDER_BIN},
                                                         {"mission", ECOFLIGHT_MISSION_BIN},             {"plant", ECOFLIGHT_PLANT_BIN}};
    std::vector<std::string> argv{bins.at(s), "-c", (dir_ / "config.yaml").string()};
    if (s == "recorder") argv.insert(argv.end(), {"-o", (dir_ / "rec").string()});
    if (s == "mission") argv.insert(argv.end(), {"--report-dir", (dir_ / "report").string()});
    auto env = base_env_;
    env.insert(faults_.begin(), faults_.end());
    procs_[s] = std::make_unique<Process>(s, argv, env, dir_ / (s + ".out"), dir_ / (s + ".log"));
  }
  /// The followers; returns the readiness check (ecoflight-status, itself fault-free) to wait on.
  std::unique_ptr<Process> start_followers() {
    t0_ = Clock::now();
    std::string list;
    for (const auto& s : kFollowers) start(s), list += (list.empty() ? "" : ",") + s;
    return std::make_unique<Process>("ready", std::vector<std::string>{ECOFLIGHT_STATUS_BIN, "-c", (dir_ / "config.yaml").string(), "--wait", list, "--timeout", "90"},
                                     base_env_, dir_ / "ready.log");
  }
  /// Waits for the plant (`timeout_s` from the followers' start), then the followers; each exits 0.
  double finish(double timeout_s) {
    const double left = timeout_s - std::chrono::duration<double>(Clock::now() - t0_).count();
    const auto plant = procs_.at("plant")->wait_for(std::max(left, 1.0));
    EXPECT_EQ(plant.value_or(-1), 0) << prefix_ << " plant did not end well within " << timeout_s << " s:\n" << tail(log("plant"));
    const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
    for (const char* s : {"mission", "energy_monitor", "cruise_regulator", "recorder"}) {
      const auto c = procs_.at(s)->wait_for(60);
      EXPECT_EQ(c.value_or(-1), 0) << prefix_ << s << ":\n" << tail(log(s));
    }
    procs_.at("trajectory_optimizer")->signal(SIGTERM);
    EXPECT_EQ(procs_.at("trajectory_optimizer")->wait_for(30).value_or(-1), 0) << tail(log("trajectory_optimizer"));
    return wall;
  }
  std::string log(const std::string& s) const { return procs_.at(s)->err_log(); }
  std::map<std::string, std::string> summary() const { return read_summary(dir_ / "report" / "summary.csv"); }
  fs::path rec(const std::string& f) const { return dir_ / "rec" / f; }

 private:
  std::map<std::string, std::string> faults_, base_env_;
  std::string prefix_;
  fs::path dir_;
  std::map<std::string, std::unique_ptr<Process>> procs_;
  Clock::time_point t0_;
};

/// A recorder CSV without its `trajectory_request_id` column, and the rows where that column
/// changes: request ids are drawn per run (they differ between two fault-free runs too), what they
/// name is compared through the flight.
std::pair<std::string, std::vector<std::size_t>> without_request_ids(const fs::path& p) {
  std::ifstream f(p);
  std::string line, out;
  std::getline(f, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    for (std::string x; std::getline(h, x, ',');) names.push_back(x);
  }
  const auto col = static_cast<std::size_t>(std::find(names.begin(), names.end(), "trajectory_request_id") - names.begin());
  EXPECT_LT(col, names.size()) << p << " has no trajectory_request_id column";
  std::vector<std::size_t> changes;
  std::string last_id;
  for (std::size_t row = 0; std::getline(f, line); ++row) {
    std::istringstream in(line);
    std::size_t i = 0;
    for (std::string x; std::getline(in, x, ','); ++i) {
      if (i == col) {
        if (x != last_id) changes.push_back(row), last_id = x;
        continue;
      }
      out += x + ',';
    }
    out += '\n';
  }
  return {out, changes};
}

std::string throughput(const std::string& plant_log) {
  const auto l = test_support::lines_with(plant_log, "throughput:");
  return l.empty() ? "no throughput line" : l.back().substr(l.back().find("throughput:"));
}

/// The whole mission with `faults` against a fault-free one flown at the same time; `drop_percent`
/// and `jitter_ms` are what every service's transport must have applied.
void expect_same_flight_under(const std::string& name, const std::map<std::string, std::string>& faults, double drop_percent, double jitter_ms,
                              double timeout_s) {
  const int domain = 1 + 2 * static_cast<int>(::getpid() % 115);
  FaultedMission clean("clean", domain, {});
  FaultedMission faulted(name, domain + 1, faults);
  auto ready_clean = clean.start_followers();
  auto ready_faulted = faulted.start_followers();
  const auto rc_clean = ready_clean->wait_for(120), rc_faulted = ready_faulted->wait_for(120);
  ASSERT_TRUE(rc_clean.has_value() && *rc_clean == 0) << "fault-free services not up: " << ready_clean->log();
  ASSERT_TRUE(rc_faulted.has_value() && *rc_faulted == 0) << "faulted services not up: " << ready_faulted->log();
  clean.start("plant");
  faulted.start("plant");
  const double t_clean = clean.finish(300), t_faulted = faulted.finish(timeout_s);
  ASSERT_FALSE(::testing::Test::HasFailure());

  const auto a = clean.summary(), b = faulted.summary();
  ASSERT_EQ(a.count("outcome"), 1u) << "no fault-free mission report";
  ASSERT_EQ(b.count("outcome"), 1u) << "no faulted mission report";
  ASSERT_EQ(a.at("outcome"), "landed");
  ASSERT_EQ(b.at("outcome"), "landed");
  // The flight, bit for bit (the summary prints 17 digits): plant and monitor totals, per phase,
  // the EPM model's cruise, the take-off horizon found, touchdown.
  for (const char* k : {"final_step", "takeoff_tf_s", "plant_energy_eq28_J", "monitor_energy_eq28_J", "monitor_energy_phase0_eq28_J",
                        "monitor_energy_phase1_eq28_J", "monitor_energy_phase2_eq28_J", "monitor_energy_phase3_eq28_J",
                        "monitor_energy_cruise_epm_J", "take_off_energy_eq28_J", "cruise_energy_eq28_J", "landing_energy_eq28_J",
                        "touchdown_position_error_m", "touchdown_vertical_speed_mps", "touchdown_horizontal_speed_mps", "touchdown_time_s"}) {
    ASSERT_EQ(a.count(k), 1u) << k << " not in the summary";
    EXPECT_EQ(b.at(k), a.at(k)) << k << " differs between the faulted and the fault-free mission";
    std::cout << "  " << k << ": " << b.at(k) << (b.at(k) == a.at(k) ? " (both)" : " (fault-free: " + a.at(k) + ")") << std::endl;
  }
  EXPECT_LE(std::stod(b.at("touchdown_position_error_m")), 0.5);
  // It flew every phase: the landing is reached through take-off and cruise.
  EXPECT_GT(std::stod(b.at("cruise_energy_eq28_J")), 0.0);
  // Every step 0..final once in the recorder's per-step files.
  const auto final_step = std::stoull(b.at("final_step"));
  for (const char* f : {"plant_state.csv", "energy_state.csv"}) {
    const auto steps = steps_of(faulted.rec(f));
    ASSERT_FALSE(steps.empty()) << f;
    ASSERT_GE(steps.back() + 1, final_step) << f;
    for (std::size_t i = 0; i < steps.size(); ++i) ASSERT_EQ(steps[i], i) << f << ": a hole or a duplicate at row " << i;
    std::cout << "  " << f << ": steps 0.." << steps.back() << " once each" << std::endl;
  }
  // The plant's states bit for bit (but for the per-run request ids, which must change at the same
  // steps), the monitor's as they are.
  const auto ps_clean = without_request_ids(clean.rec("plant_state.csv")), ps_faulted = without_request_ids(faulted.rec("plant_state.csv"));
  EXPECT_TRUE(ps_faulted.first == ps_clean.first) << "plant_state.csv differs between the faulted and the fault-free mission";
  EXPECT_EQ(ps_faulted.second, ps_clean.second) << "the plant tracked plans from other steps";
  EXPECT_GE(ps_clean.second.size(), 3u) << "no take-off and landing plans tracked";
  EXPECT_TRUE(read_file(faulted.rec("energy_state.csv")) == read_file(clean.rec("energy_state.csv")))
      << "energy_state.csv differs between the faulted and the fault-free mission";
  const std::string gaps = read_file(faulted.rec("gaps.csv"));
  EXPECT_EQ(std::count(gaps.begin(), gaps.end(), '\n'), 1) << "gaps listed:\n" << gaps;
  EXPECT_NE(faulted.log("recorder").find("no gaps: no step missing"), std::string::npos) << tail(faulted.log("recorder"));
  std::cout << "fault-free: " << t_clean << " s wall (followers' start to the plant's end), " << throughput(clean.log("plant"))
            << "\nfaulted:    " << t_faulted << " s wall, " << throughput(faulted.log("plant")) << std::endl;
  // Every service's transport lost its share, the optimizer's included (its requests, the
  // acknowledgements and fragment NACKs of its replies).
  for (const auto& s : kFollowers)
    test_support::expect_fault_applied(s, faulted.log(s), drop_percent, jitter_ms, s == "trajectory_optimizer" ? 100 : 1000);
  test_support::expect_fault_applied("plant", faulted.log("plant"), drop_percent, jitter_ms, 1000);
  for (const auto& s : kFollowers) EXPECT_EQ(clean.log(s).find("network faults injected"), std::string::npos) << s << " (fault-free run)";
}

TEST(MissionNetFaults, Loss10LockstepWholeMissionLandsAsWithoutFaults) {
  expect_same_flight_under("loss10", {{"ECOFLIGHT_NET_DROP_PERCENT", "10"}, {"ECOFLIGHT_NET_SEED", "7"}}, 10, 0, 1100);
}

// Every received user datagram of every service held U[0, 50] ms (reordering them): lockstep costs
// one delayed hop per exchange, so this flight takes minutes (the `extended` label,
// docs/reliability.md), and must land exactly as without the delays.
TEST(MissionNetFaults, Jitter50LockstepWholeMissionLandsAsWithoutFaults) {
  expect_same_flight_under("jitter50", {{"ECOFLIGHT_NET_JITTER_MS", "50"}, {"ECOFLIGHT_NET_SEED", "7"}}, 0, 50, 2400);
}

}  // namespace
}  // namespace ecoflight
