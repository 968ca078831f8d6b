// Recorder tests with the real binaries (plant, energy monitor, cruise regulator, recorder) on a
// test-unique DDS domain and topic prefix. The test process joins the domain and synchronises on
// DDS samples (ServiceStatus, PlantState) and process exits; every wait has a deadline.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "recorder_files.hpp"
#include "text.hpp"
#include "ecoflight/dds/participant.hpp"

namespace ecoflight {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::Process;
using test_support::read_file;
using test_support::add_sim;
using test_support::lines_with;
using test_support::set_yaml;
using test_support::tail;
using test_support::Csv;
using test_support::Gap;
using test_support::check_whole_rows;
using test_support::holes;
using test_support::read_csv;
using test_support::read_gaps;

/// deploy/config/cosim_fig7.yaml (lockstep) with another duration, real time at `speed` when > 0.
std::string config(int duration_s, double speed = 0) {
  std::string text = read_file(ECOFLIGHT_FIG7_CONFIG);
  EXPECT_NE(text.find("time_mode: lockstep"), std::string::npos) << ECOFLIGHT_FIG7_CONFIG;
  text = set_yaml(text, "duration_s", std::to_string(duration_s));
  text = set_yaml(text, "startup_min_plant_readers", "0");  // the recorder's completeness must not depend on it
  if (speed > 0) {
    text = set_yaml(text, "time_mode", "realtime");
    std::ostringstream s;
    s << speed;
    text = add_sim(text, "speed_factor", s.str());
  }
  return text;
}

/// The test's participant: every ServiceStatus, and the latest PlantState step of vehicle 1.
class Observer {
 public:
  struct Status {
    std::string service;
    int state;
    std::uint64_t step;
    std::string detail;
  };
  explicit Observer(const dds::Settings& settings) : p_(settings, "ecoflight-recorder-test") {
    p_.reader<ecoflight::ServiceStatusPubSubType>(
        dds::topic::kStatus, dds::QosClass::Latched,
        [this](const ecoflight::ServiceStatus& st) {
          std::lock_guard lock(m_);
          status_.push_back(Status{st.service().to_string(), static_cast<int>(st.state()), st.step(), st.detail().to_string()});
          cv_.notify_all();
        },
        16);
    p_.reader<ecoflight::PlantStatePubSubType>(
        dds::topic::kPlantState, dds::QosClass::Telemetry,
        [this](const ecoflight::PlantState& s) {
          std::lock_guard lock(m_);
          if (!plant_step_ || s.step() > *plant_step_) plant_step_ = s.step();
          cv_.notify_all();
        },
        1, false, 256);
  }
  ~Observer() { p_.close(); }
  template <class Pred>
  bool wait(double timeout_s, Pred pred) {
    std::unique_lock lock(m_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return pred(); });
  }
  /// Waits until `service` publishes a state in `states` (a sample with it, not only the latest).
  std::optional<Status> wait_state(const std::string& service, std::set<int> states, double timeout_s, const std::string& detail = {}) {
    std::optional<Status> found;
    wait(timeout_s, [&] {
      for (const auto& s : status_)
        if (s.service == service && states.count(s.state) && s.detail.find(detail) != std::string::npos) return found = s, true;
      return false;
    });
    return found;
  }
  std::optional<std::uint64_t> plant_step() {
    std::lock_guard lock(m_);
    return plant_step_;
  }
  /// Waits until the plant published step >= k.
  bool wait_plant_step(std::uint64_t k, double timeout_s) {
    return wait(timeout_s, [&] { return plant_step_ && *plant_step_ >= k; });
  }
  void forget_statuses(const std::string& service) {
    std::lock_guard lock(m_);
    status_.erase(std::remove_if(status_.begin(), status_.end(), [&](const Status& s) { return s.service == service; }), status_.end());
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<Status> status_;
  std::optional<std::uint64_t> plant_step_;
  dds::Participant p_;  // last: its callbacks use the members above
};

constexpr int kRunning = ecoflight::SERVICE_RUNNING, kWaiting = ecoflight::SERVICE_WAITING, kFinished = ecoflight::SERVICE_FINISHED;
constexpr int kError = ecoflight::SERVICE_ERROR, kStopped = ecoflight::SERVICE_STOPPED;

constexpr const char* kCases[] = {"KillAndRestart", "StopContinueRealtime", "LockstepComplete", "ForeignHeader", "LockstepCompleteEveryTick"};

class Recorder : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    const auto it = std::find(std::begin(kCases), std::end(kCases), name);
    ASSERT_NE(it, std::end(kCases)) << "add " << name << " to kCases";
    // Domains 1..228 like tests/cosim; the topic prefix keeps concurrent test processes apart.
    domain_ = 1 + 12 * static_cast<int>(::getpid() % 19) + 8 + static_cast<int>(it - std::begin(kCases)) % 4;
    prefix_ = "rec" + std::to_string(::getpid()) + "_" + name + "/";
    dir_ = fs::path(ECOFLIGHT_RECORDER_WORK_DIR) / (name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    out_ = dir_ / "rec";
    std::cout << "[ domain " << domain_ << ", topic prefix '" << prefix_ << "', logs in " << dir_.string() << " ]" << std::endl;
  }
  void TearDown() override {
    for (auto& [k, p] : procs_) p->kill_and_reap();
    obs_.reset();
  }

  void write_config(const std::string& text) { std::ofstream(dir_ / "config.yaml") << text; }
  void expect_complete_lockstep_recording(const std::map<std::string, std::string>& sim_extra, std::uint64_t period);
  void observe() {
    dds::Settings s;
    s.domain_id = domain_;
    s.topic_prefix = prefix_;
    s.vehicle_id = 1;
    obs_ = std::make_unique<Observer>(s);
  }
  Process& start(const std::string& key, const char* bin, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{bin, "--config", (dir_ / "config.yaml").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto p = std::make_unique<Process>(key, argv,
                                       std::map<std::string, std::string>{{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)},
                                                                          {"ECOFLIGHT_TOPIC_PREFIX", prefix_}},
                                       dir_ / (key + ".log"));
    auto& ref = *p;
    procs_[key] = std::move(p);
    return ref;
  }
  Process& start_recorder(const std::string& key) { return start(key, ECOFLIGHT_RECORDER_BIN, {"--output-dir", out_.string()}); }
  /// Recorder, monitor, regulator; waits until each is RUNNING.
  void start_followers() {
    start_recorder("recorder");
    start("energy_monitor", ECOFLIGHT_ENERGY_MONITOR_BIN);
    start("cruise_regulator", ECOFLIGHT_CRUISE_REGULATOR_BIN);
    for (const char* s : {"recorder", "energy_monitor", "cruise_regulator"})
      ASSERT_TRUE(obs_->wait_state(s, {kRunning, kWaiting}, 30)) << s << " not RUNNING within 30 s:\n" << tail(procs_.at(s)->log());
  }
  int wait_exit(const std::string& key, double timeout_s) {
    auto& p = *procs_.at(key);
    const auto c = p.wait_for(timeout_s);
    if (!c) p.kill_and_reap();
    EXPECT_TRUE(c.has_value()) << key << " did not exit within " << timeout_s << " s:\n" << tail(p.log());
    return c.value_or(-1);
  }
  /// Waits until `file` under the output dir has at least `rows` rows (the recorder writes every row at once).
  void wait_rows(const std::string& file, std::size_t rows, double timeout_s, Process& writer) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      const std::string text = read_file(out_ / file);
      if (static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) > rows) return;
      ASSERT_FALSE(writer.poll()) << writer.name() << " exited:\n" << tail(writer.log());
      ASSERT_LT(Clock::now(), deadline) << "fewer than " << rows << " rows in " << file << " within " << timeout_s << " s";
      obs_->wait_plant_step(obs_->plant_step().value_or(0) + 1, 0.2);  // paced by the plant's next state
    }
  }
  /// The plant finishes at `final_step`; every process exits 0.
  void finish(std::uint64_t final_step, const std::vector<std::string>& keys) {
    const auto fin = obs_->wait_state("plant", {kFinished, kError, kStopped}, 60);
    ASSERT_TRUE(fin) << "plant did not end within 60 s:\n" << tail(procs_.at("plant")->log());
    ASSERT_EQ(fin->state, kFinished) << fin->detail << "\n" << tail(procs_.at("plant")->log());
    EXPECT_EQ(fin->step, final_step);
    for (const auto& k : keys) {
      const int rc = wait_exit(k, 30);
      EXPECT_EQ(rc, 0) << k << ":\n" << tail(procs_.at(k)->log());
    }
  }
  /// gaps.csv agrees with the holes of plant_state.csv and energy_state.csv; returns the plant-state gaps.
  std::vector<Gap> check_gaps_match(std::uint64_t final_step) {
    const auto gaps = read_gaps(out_ / "gaps.csv");
    std::vector<Gap> plant_gaps;
    for (const char* topic : {"plant_state", "energy_state"}) {
      const Csv c = read_csv(out_ / (std::string(topic) + ".csv"));
      std::vector<std::pair<std::uint64_t, std::uint64_t>> listed;
      for (const auto& g : gaps)
        if (g.topic == topic) {
          listed.emplace_back(g.first, g.last);
          EXPECT_EQ(g.count, g.last - g.first + 1) << topic << " gap " << g.first << ".." << g.last;
          if (g.topic == std::string("plant_state")) plant_gaps.push_back(g);
        }
      EXPECT_EQ(listed, holes(c.steps, final_step)) << topic << ": gaps.csv does not list exactly the missing steps";
    }
    return plant_gaps;
  }

  int domain_ = 0;
  std::string prefix_;
  fs::path dir_, out_;
  std::unique_ptr<Observer> obs_;
  std::map<std::string, std::unique_ptr<Process>> procs_;
};

TEST_F(Recorder, KillAndRestart) {
  // Real time x2, 12 s of sim time (1200 steps, 6 s wall). kill -9 the recorder mid-run, leave a
  // torn row behind (what a kill in the middle of a buffered write left), restart it into the same
  // directory: the earlier rows stay byte for byte, the torn row is cut, the gap is logged and listed.
  write_config(config(12, 2));
  observe();
  ASSERT_NO_FATAL_FAILURE(start_followers());
  start("plant", ECOFLIGHT_PLANT_BIN);
  ASSERT_NO_FATAL_FAILURE(wait_rows("plant_state.csv", 100, 30, *procs_.at("recorder")));
  ASSERT_TRUE(obs_->wait_plant_step(300, 30)) << "plant not at step 300";
  procs_.at("recorder")->signal(SIGKILL);
  EXPECT_EQ(wait_exit("recorder", 10), 128 + SIGKILL);
  const fs::path plant_csv = out_ / "plant_state.csv";
  const std::string before = read_file(plant_csv);
  ASSERT_FALSE(before.empty());
  const std::string torn = "987654,12";
  std::ofstream(plant_csv, std::ios::app) << torn;
  const std::string before_energy = read_file(out_ / "energy_state.csv");
  const Csv b = read_csv(plant_csv);
  ASSERT_GE(b.steps.size(), 2u);
  const std::uint64_t last_before = b.steps[b.steps.size() - 2];  // the last whole row (the torn one is last)
  ASSERT_EQ(b.steps.back(), 987654u);
  obs_->forget_statuses("recorder");
  auto& rec2 = start_recorder("recorder2");
  ASSERT_TRUE(obs_->wait_state("recorder", {kRunning}, 30)) << "restarted recorder not RUNNING:\n" << tail(rec2.log());
  ASSERT_NO_FATAL_FAILURE(finish(1200, {"plant", "energy_monitor", "cruise_regulator", "recorder2"}));

  const std::string log = rec2.log();
  const Csv after = read_csv(plant_csv);
  ASSERT_NO_FATAL_FAILURE(check_whole_rows(plant_csv, after));
  ASSERT_NO_FATAL_FAILURE(check_whole_rows(out_ / "energy_state.csv", read_csv(out_ / "energy_state.csv")));
  EXPECT_EQ(after.text.compare(0, before.size(), before), 0) << "the rows written before the kill were not kept byte for byte";
  EXPECT_EQ(after.text.find(torn + "\n"), std::string::npos);
  EXPECT_EQ(read_file(out_ / "energy_state.csv").compare(0, before_energy.size(), before_energy), 0);
  EXPECT_EQ(lines_with(after.text, "step,sim_time_ns,").size(), 1u) << "a second header was written";
  EXPECT_FALSE(lines_with(log, "dropped " + std::to_string(torn.size()) + " bytes of a partial last line").empty()) << tail(log);
  EXPECT_GT(after.steps.back(), last_before) << "nothing recorded after the restart";
  const auto gaps = check_gaps_match(1200);
  const auto restart = std::find_if(gaps.begin(), gaps.end(), [](const Gap& g) { return g.reason == "recorder_restart"; });
  ASSERT_NE(restart, gaps.end()) << "no recorder_restart gap of plant_state in gaps.csv";
  EXPECT_EQ(restart->first, last_before + 1);
  const auto warn = lines_with(log, "gap in plant_state: steps " + std::to_string(restart->first) + ".." + std::to_string(restart->last));
  EXPECT_EQ(warn.size(), 1u) << tail(log);
  const auto summary = lines_with(log, "summary:");
  ASSERT_EQ(summary.size(), 1u) << tail(log);
  EXPECT_NE(summary[0].find("INCOMPLETE"), std::string::npos) << summary[0];
  std::uint64_t missing = 0;
  for (const auto& g : gaps) missing += g.count;
  std::cout << "kill -9 at plant step ~" << last_before << ": " << after.steps.size() << " plant rows, " << gaps.size()
            << " plant-state gaps, " << missing << " steps missing (restart gap " << restart->first << ".." << restart->last << ")\n"
            << summary[0] << std::endl;
}

TEST_F(Recorder, StopContinueRealtime) {
  // Real time x4, 24 s of sim time (2400 steps, 6 s wall): SIGSTOP the recorder for 400 plant
  // steps (1 s of wall time, measured on the test's own PlantState samples), then SIGCONT.
  write_config(config(24, 4));
  observe();
  ASSERT_NO_FATAL_FAILURE(start_followers());
  start("plant", ECOFLIGHT_PLANT_BIN);
  auto& rec = *procs_.at("recorder");
  ASSERT_NO_FATAL_FAILURE(wait_rows("plant_state.csv", 100, 30, rec));
  ASSERT_TRUE(obs_->wait_plant_step(100, 30)) << "the test participant has no plant state of step 100";
  rec.signal(SIGSTOP);
  const std::uint64_t at = obs_->plant_step().value_or(0);
  const bool advanced = obs_->wait_plant_step(at + 400, 30);
  rec.signal(SIGCONT);
  ASSERT_TRUE(advanced) << "the plant did not advance 400 steps while the recorder was stopped";
  ASSERT_NO_FATAL_FAILURE(finish(2400, {"plant", "energy_monitor", "cruise_regulator", "recorder"}));

  const std::string log = rec.log();
  const Csv c = read_csv(out_ / "plant_state.csv");
  ASSERT_NO_FATAL_FAILURE(check_whole_rows(out_ / "plant_state.csv", c));
  const auto gaps = check_gaps_match(2400);
  std::uint64_t missing = 0, largest = 0;
  for (const auto& g : gaps) {
    missing += g.count, largest = std::max(largest, g.count);
    EXPECT_EQ(lines_with(log, "gap in plant_state: steps " + std::to_string(g.first) + ".." + std::to_string(g.last)).size(), 1u)
        << "gap " << g.first << ".." << g.last << " not logged once";
  }
  // 400 steps at 4x are 1 s; DDS buffers hold some of them, not all of 400 steps of two topics.
  EXPECT_GE(largest, 50u) << "no gap after a stop of 400 steps";
  const auto summary = lines_with(log, "summary:");
  ASSERT_EQ(summary.size(), 1u) << tail(log);
  EXPECT_NE(summary[0].find("INCOMPLETE"), std::string::npos) << summary[0];
  std::cout << "SIGSTOP at plant step " << at << " for 400 steps: " << c.steps.size() << " plant rows of 2401, " << gaps.size()
            << " plant-state gaps, " << missing << " steps missing (largest " << largest << ")\n"
            << summary[0] << std::endl;
}

/// Lockstep with the recorder in sim.lockstep_wait_for (and no sim.startup_min_plant_readers):
/// every step 0..3000 of plant and energy state exactly once, every command of the regulator's
/// period, no gap, also across a SIGSTOP of the recorder (the plant waits for it meanwhile, at the
/// latest `period` steps later).
void Recorder::expect_complete_lockstep_recording(const std::map<std::string, std::string>& sim_extra, std::uint64_t period) {
  std::string text = add_sim(config(30), "lockstep_wait_for", "\"energy_monitor,cruise_regulator,recorder\"");
  for (const auto& [k, v] : sim_extra) text = add_sim(text, k, v);
  write_config(text);
  observe();
  ASSERT_NO_FATAL_FAILURE(start_followers());
  start("plant", ECOFLIGHT_PLANT_BIN);
  auto& rec = *procs_.at("recorder");
  ASSERT_TRUE(obs_->wait_plant_step(500, 60)) << "plant not at step 500:\n" << tail(procs_.at("plant")->log());
  obs_->forget_statuses("plant");  // only a WAITING from now on counts
  rec.signal(SIGSTOP);
  const auto waiting = obs_->wait_state("plant", {kWaiting}, 10, "waiting for recorder");
  const std::uint64_t held = obs_->plant_step().value_or(0);
  // The plant holds its step while the recorder is stopped (2 s, under sim.lockstep_timeout_s = 5 s).
  const bool moved = obs_->wait_plant_step(held + period + 1, 2.0);
  rec.signal(SIGCONT);
  ASSERT_TRUE(waiting) << "the plant did not say it waits for the recorder";
  EXPECT_FALSE(moved) << "the plant advanced from step " << held << " while the recorder was stopped";
  ASSERT_NO_FATAL_FAILURE(finish(3000, {"plant", "energy_monitor", "cruise_regulator", "recorder"}));

  std::vector<std::uint64_t> all(3001), cmds;
  for (std::uint64_t k = 0; k <= 3000; ++k) all[k] = k;
  for (std::uint64_t k = 0; k <= 3000; k += 5) cmds.push_back(k);
  for (const char* f : {"plant_state.csv", "energy_state.csv", "airspeed_command.csv"}) {
    const Csv c = read_csv(out_ / f);
    ASSERT_NO_FATAL_FAILURE(check_whole_rows(out_ / f, c));
    EXPECT_EQ(c.steps, std::string(f) == "airspeed_command.csv" ? cmds : all) << f << ": " << c.steps.size() << " rows, first "
                                                                              << (c.steps.empty() ? -1 : static_cast<long long>(c.steps.front()));
  }
  EXPECT_TRUE(read_gaps(out_ / "gaps.csv").empty()) << read_file(out_ / "gaps.csv");
  const std::string log = rec.log();
  EXPECT_TRUE(lines_with(log, "gap in").empty()) << tail(log);
  const auto summary = lines_with(log, "summary:");
  ASSERT_EQ(summary.size(), 1u) << tail(log);
  EXPECT_NE(summary[0].find("no gaps"), std::string::npos) << summary[0];
  std::cout << "lockstep (recorder waited for every " << period << " steps): held at step " << held << " during SIGSTOP; " << summary[0]
            << std::endl;
}

TEST_F(Recorder, LockstepComplete) { expect_complete_lockstep_recording({}, 1); }

// The recorder waited for only at the regulator's ticks (docs/performance.md): it reads plant and
// energy states reliably, so it still records every step.
TEST_F(Recorder, LockstepCompleteEveryTick) {
  expect_complete_lockstep_recording({{"plant_state_reliable", "true"}, {"recorder_wait_period_steps", "5"}}, 5);
}

TEST_F(Recorder, ForeignHeader) {
  // An output file with another header: the recorder refuses (one error line naming the file,
  // exit code 1) and changes nothing.
  write_config(config(1));
  fs::create_directories(out_);
  const std::string foreign = "step,sim_time_ns,something_else\n1,2,3\n";
  std::ofstream(out_ / "energy_state.csv") << foreign;
  auto& rec = start_recorder("recorder");
  const auto c = rec.wait_for(30);
  ASSERT_TRUE(c) << "recorder did not exit:\n" << rec.log();
  EXPECT_EQ(*c, 1) << rec.log();
  EXPECT_EQ(read_file(out_ / "energy_state.csv"), foreign);
  const auto err = lines_with(rec.log(), "refusing to append another format");
  ASSERT_EQ(err.size(), 1u) << rec.log();
  EXPECT_NE(err[0].find("energy_state.csv"), std::string::npos) << err[0];
  EXPECT_NE(err[0].find(" error "), std::string::npos) << err[0];
  std::cout << err[0] << std::endl;
}

}  // namespace
}  // namespace ecoflight
