// Network faults (issue 9 §2): the real services with the fault transport of
// common/src/dds/fault_transport.cpp (ECOFLIGHT_NET_* in their environment), each case against
// a fault-free reference run of the same config started at the same time (own topic prefix).
// Lockstep must give the same recorder files, bit for bit, and every step once; real time is
// measured and bounded. Each service's transport logs what it dropped and delayed at exit: the
// cases check those counts against the configured fault.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "ecoflight/dds/fault_transport.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "net_faults.hpp"
#include "text.hpp"

namespace ecoflight {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::add_sim;
using test_support::lines_with;
using test_support::Process;
using test_support::read_file;
using test_support::set_yaml;
using test_support::tail;

const std::vector<std::string> kServices{"recorder", "energy_monitor", "cruise_regulator", "plant"};

std::string binary(const std::string& service) {
  if (service == "plant") return ECOFLIGHT_PLANT_BIN;
  if (service == "energy_monitor") return ECOFLIGHT_ENERGY_MONITOR_BIN;
  if (service == "cruise_regulator") return ECOFLIGHT_CRUISE_REGULATOR_BIN;
  if (service == "recorder") return ECOFLIGHT_RECORDER_BIN;
  throw std::invalid_argument("unknown service " + service);
}

std::string fix(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

/// The Fig. 7 cruise from `v0` for `duration_s`, regulator on at `trigger_s`; in lockstep the plant
/// waits for the recorder too, so that its files can be compared step by step.
std::string scenario(double v0, int duration_s, int trigger_s, bool lockstep) {
  std::string text = read_file(ECOFLIGHT_FIG7_CONFIG);
  EXPECT_NE(text.find("time_mode: lockstep"), std::string::npos) << ECOFLIGHT_FIG7_CONFIG;
  text = set_yaml(text, "initial_airspeed_mps", fix(v0, 1));
  text = set_yaml(text, "duration_s", std::to_string(duration_s));
  text = set_yaml(text, "trigger_time_s", std::to_string(trigger_s));
  if (!lockstep) return std::regex_replace(text, std::regex("time_mode: lockstep"), "time_mode: realtime");
  return add_sim(text, "lockstep_wait_for", "\"energy_monitor,cruise_regulator,recorder\"");
}

/// The test's own (fault-free) participant on a run's domain and prefix: which services have said
/// RUNNING (or WAITING) in their heartbeat.
class StatusWatch {
 public:
  StatusWatch(int domain, const std::string& prefix) : p_(settings(domain, prefix), "ecoflight-test-netfaults") {
    p_.reader<ecoflight::ServiceStatusPubSubType>(
        dds::topic::kStatus, dds::QosClass::Latched,
        [this](const ecoflight::ServiceStatus& st) {
          if (st.state() != ecoflight::SERVICE_RUNNING && st.state() != ecoflight::SERVICE_WAITING) return;
          std::lock_guard lock(m_);
          running_.insert(st.service().to_string());
          cv_.notify_all();
        },
        16, true);
  }
  ~StatusWatch() { p_.close(); }  // the listener goes before what it writes into
  StatusWatch(const StatusWatch&) = delete;
  StatusWatch& operator=(const StatusWatch&) = delete;
  bool wait_running(const std::vector<std::string>& services, double timeout_s) {
    std::unique_lock lock(m_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
      return std::all_of(services.begin(), services.end(), [&](const std::string& s) { return running_.count(s) > 0; });
    });
  }

 private:
  static dds::Settings settings(int domain, const std::string& prefix) {
    dds::Settings s;
    s.domain_id = domain;
    s.topic_prefix = prefix;
    return s;
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::set<std::string> running_;
  dds::Participant p_;  // last: its callback uses the members above
};

/// One co-simulation (recorder, monitor, regulator, plant) in its own directory and topic prefix.
class FaultRun {
 public:
  FaultRun(int domain, std::string prefix, fs::path dir, const std::string& config, std::map<std::string, std::string> faults)
      : prefix_(std::move(prefix)), dir_(std::move(dir)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "config.yaml") << config;
    env_ = std::move(faults);
    env_["ECOFLIGHT_DOMAIN_ID"] = std::to_string(domain);
    env_["ECOFLIGHT_TOPIC_PREFIX"] = prefix_;
  }
  /// Starts every service (`plant_too`), or only the followers (then start_plant()).
  void start(bool plant_too = true) {
    t0_ = Clock::now();
    for (const auto& s : kServices) {
      if (s == "plant" && !plant_too) continue;
      std::vector<std::string> argv{binary(s), "--config", (dir_ / "config.yaml").string()};
      if (s == "recorder") argv.insert(argv.end(), {"--output-dir", (dir_ / "rec").string()});
      procs_[s] = std::make_unique<Process>(s, argv, env_, dir_ / (s + ".log"));
    }
  }
  void start_plant() {
    procs_["plant"] = std::make_unique<Process>("plant", std::vector<std::string>{binary("plant"), "--config", (dir_ / "config.yaml").string()},
                                                env_, dir_ / "plant.log");
  }
  /// Waits for every service to exit 0 (fails with its log otherwise); returns the wall time.
  double finish(double timeout_s) {
    const auto deadline = t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    for (const auto& s : kServices) {
      auto& p = *procs_.at(s);
      const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
      const auto rc = p.wait_for(std::max(left, 1.0));
      if (!rc) p.kill_and_reap();
      EXPECT_TRUE(rc.has_value()) << prefix_ << s << " did not exit within " << timeout_s << " s:\n" << tail(p.log());
      if (rc) {
        EXPECT_EQ(*rc, 0) << prefix_ << s << " exited " << *rc << ":\n" << tail(p.log());
      }
    }
    return std::chrono::duration<double>(Clock::now() - t0_).count();
  }
  std::string log(const std::string& s) const { return procs_.at(s)->log(); }
  std::string csv(const std::string& name) const { return read_file(dir_ / "rec" / name); }
  const std::string& prefix() const { return prefix_; }

 private:
  std::string prefix_;
  fs::path dir_;
  std::map<std::string, std::string> env_;
  std::map<std::string, std::unique_ptr<Process>> procs_;
  Clock::time_point t0_;
};

/// The data lines of a CSV (header dropped).
std::vector<std::string> rows(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string l;
  std::getline(in, l);
  while (std::getline(in, l))
    if (!l.empty()) out.push_back(l);
  return out;
}
std::string field(const std::string& header_and_rows, const std::string& column, std::size_t row_from_end = 0) {
  std::istringstream in(header_and_rows);
  std::string header;
  std::getline(in, header);
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::istringstream s(l);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    return f;
  };
  const auto names = split(header);
  const auto it = std::find(names.begin(), names.end(), column);
  if (it == names.end()) throw std::out_of_range("no CSV column " + column);
  const auto r = rows(header_and_rows);
  return split(r.at(r.size() - 1 - row_from_end)).at(static_cast<std::size_t>(it - names.begin()));
}

/// Steps 0..last, each exactly once, in the first column.
void expect_every_step(const std::string& csv, unsigned long long last, const std::string& what) {
  const auto r = rows(csv);
  ASSERT_EQ(r.size(), last + 1) << what << ": " << r.size() << " rows for steps 0.." << last;
  for (std::size_t i = 0; i < r.size(); ++i) ASSERT_EQ(r[i].substr(0, r[i].find(',')), std::to_string(i)) << what << ": a hole or duplicate";
}

/// Each service's transport applied the fault (test_support::expect_fault_applied).
void expect_faults_applied(const FaultRun& run, double drop_percent, double jitter_ms, unsigned long long min_datagrams = 1000) {
  for (const auto& s : kServices) test_support::expect_fault_applied(s, run.log(s), drop_percent, jitter_ms, min_datagrams);
}

std::string throughput(const std::string& plant_log) {
  const auto l = lines_with(plant_log, "throughput:");
  return l.empty() ? "no throughput line" : l.back().substr(l.back().find("throughput:"));
}

class NetFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    name_ = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    static constexpr const char* kCases[] = {"Loss10Lockstep", "Jitter50Lockstep", "LossAndJitterLockstep", "LossAndJitterRealtime",
                                             "BadValuesAreConfigErrors"};
    const auto it = std::find_if(std::begin(kCases), std::end(kCases), [&](const char* c) { return name_ == c; });
    ASSERT_NE(it, std::end(kCases)) << "add " << name_ << " to kCases";
    // 1 + 5 * (pid mod 46) + index <= 231: the topic prefix (with the pid) keeps the runs apart
    // from other test programs that happen to pick the same domain.
    domain_ = 1 + 5 * static_cast<int>(::getpid() % 46) + static_cast<int>(it - std::begin(kCases));
    dir_ = fs::path(ECOFLIGHT_COSIM_WORK_DIR) / ("netfaults-" + name_ + "-" + std::to_string(::getpid()));
    std::cout << "[ domain " << domain_ << ", runs in " << dir_.string() << " ]" << std::endl;
  }
  std::string prefix(const std::string& run) const { return "nf" + std::to_string(::getpid()) + "_" + name_ + "_" + run + "/"; }

  /// A faulted lockstep run and its fault-free reference at the same time: the recorder files are
  /// identical, every step is there once, and the transports did what they were told.
  void lockstep_case(const std::map<std::string, std::string>& faults, double drop_percent, double jitter_ms, int duration_s,
                     const std::map<std::string, std::string>& sim_keys = {}) {
    std::string config = scenario(5, duration_s, 1, true);
    for (const auto& [k, v] : sim_keys) config = add_sim(config, k, v);
    FaultRun clean(domain_, prefix("clean"), dir_ / "clean", config, {});
    FaultRun faulted(domain_, prefix("faulted"), dir_ / "faulted", config, faults);
    clean.start();
    faulted.start();
    const double t_clean = clean.finish(300);
    const double t_faulted = faulted.finish(500);
    ASSERT_FALSE(HasFailure());
    const unsigned long long last = static_cast<unsigned long long>(duration_s) * 100;  // 10 ms steps
    for (const auto* f : {"plant_state.csv", "energy_state.csv"}) {
      ASSERT_NO_FATAL_FAILURE(expect_every_step(faulted.csv(f), last, std::string("faulted ") + f));
      ASSERT_NO_FATAL_FAILURE(expect_every_step(clean.csv(f), last, std::string("clean ") + f));
    }
    // Bit for bit: every state, energy (per phase as well), command and mode of every step.
    for (const auto* f : {"plant_state.csv", "energy_state.csv", "airspeed_command.csv"})
      EXPECT_TRUE(faulted.csv(f) == clean.csv(f)) << f << " differs between the faulted and the fault-free run";
    EXPECT_NE(faulted.log("recorder").find("no gaps: no step missing"), std::string::npos) << tail(faulted.log("recorder"));
    EXPECT_NE(field(faulted.csv("airspeed_command.csv"), "regulator_active"), "0") << "the regulator never acted";
    std::cout << "fault-free: " << fix(t_clean, 2) << " s wall, " << throughput(clean.log("plant")) << "\nfaulted:    " << fix(t_faulted, 2)
              << " s wall, " << throughput(faulted.log("plant")) << "\nboth: energy_eq28_J " << field(faulted.csv("energy_state.csv"), "energy_eq28_J")
              << ", energy_cvode_eq28_J " << field(faulted.csv("plant_state.csv"), "energy_cvode_eq28_J") << ", x_m "
              << field(faulted.csv("plant_state.csv"), "x_m") << ", airspeed_mps " << field(faulted.csv("plant_state.csv"), "airspeed_mps")
              << " at step " << last << std::endl;
    expect_faults_applied(faulted, drop_percent, jitter_ms);
  }

  std::string name_;
  int domain_ = 0;
  fs::path dir_;
};

TEST_F(NetFaults, Loss10Lockstep) {
  // 10 % of every user datagram lost (best-effort telemetry and reliable commands and statuses alike).
  lockstep_case({{"ECOFLIGHT_NET_DROP_PERCENT", "10"}, {"ECOFLIGHT_NET_SEED", "7"}}, 10, 0, 6);
}

TEST_F(NetFaults, Jitter50Lockstep) {
  // Every user datagram delayed uniformly in [0, 50] ms (so they also arrive out of order).
  lockstep_case({{"ECOFLIGHT_NET_JITTER_MS", "50"}, {"ECOFLIGHT_NET_SEED", "7"}}, 0, 50, 3);
}

TEST_F(NetFaults, LossAndJitterLockstep) {
  // Both, with the liveness timeouts cut well below their defaults (5 s, 5 s, 10 s): a step waits
  // at most 2 s, a heartbeat (every dds.heartbeat_period_s = 1 s) may be 2 s old. The faults do
  // not come near them (the slowest step measured 0.63 s), so the defaults need no change.
  lockstep_case({{"ECOFLIGHT_NET_DROP_PERCENT", "10"}, {"ECOFLIGHT_NET_JITTER_MS", "50"}, {"ECOFLIGHT_NET_SEED", "7"}}, 10, 50, 3,
                {{"lockstep_timeout_s", "2"}, {"liveliness_timeout_s", "2"}, {"peer_timeout_s", "2"}});
}

TEST_F(NetFaults, LossAndJitterRealtime) {
  // Real time, 10 % loss and [0, 50] ms of delay on every hop, 10 s from 10 m/s with the regulator
  // on at 1 s: the run completes and the plant ends at the fault-free run's airspeed. Hover
  // fall-backs are counted, not forbidden (before late ticks, when the regulator answered only the
  // tick states it received, 3 faulted runs of 9 had a second without a command; on a loaded
  // machine a fault-free run had one too). The recorder's best-effort telemetry loses more than the
  // network does (late samples overtaken by newer ones are discarded too): measured and marked.
  const std::string config = scenario(10, 10, 1, false);
  FaultRun clean(domain_, prefix("clean"), dir_ / "clean", config, {});
  FaultRun faulted(domain_, prefix("faulted"), dir_ / "faulted", config,
              {{"ECOFLIGHT_NET_DROP_PERCENT", "10"}, {"ECOFLIGHT_NET_JITTER_MS", "50"}, {"ECOFLIGHT_NET_SEED", "7"}});
  // The plant does not wait in real time: it starts once the followers of both runs say RUNNING
  // (else a plant could hover for want of a regulator not yet discovered on a loaded machine).
  StatusWatch watch_clean(domain_, clean.prefix()), watch_faulted(domain_, faulted.prefix());
  clean.start(false);
  faulted.start(false);
  const std::vector<std::string> followers{"recorder", "energy_monitor", "cruise_regulator"};
  ASSERT_TRUE(watch_clean.wait_running(followers, 60)) << "the fault-free run's followers did not all say RUNNING within 60 s";
  ASSERT_TRUE(watch_faulted.wait_running(followers, 60)) << "the faulted run's followers did not all say RUNNING within 60 s";
  clean.start_plant();
  faulted.start_plant();
  const double t_clean = clean.finish(120), t_faulted = faulted.finish(120);
  ASSERT_FALSE(HasFailure());
  for (FaultRun* r : {&clean, &faulted}) {
    EXPECT_NE(r->log("plant").find("finished at step 1000"), std::string::npos) << r->prefix() << tail(r->log("plant"));
  }
  // The plant's own end: "finished at step N (t = ...): airspeed V m/s, plant eq28 energy E J".
  const auto plant_end = [](const FaultRun& r, int group) {
    static const std::regex re(R"(finished at step \d+ \(t = [^)]*\): airspeed ([0-9.]+) m/s, plant eq28 energy ([0-9.]+) J)");
    std::smatch m;
    const std::string log = r.log("plant");
    if (!std::regex_search(log, m, re)) throw std::runtime_error("no end line in the plant's log:\n" + tail(log));
    return std::stod(m[group]);
  };
  const double v_clean = plant_end(clean, 1), v_faulted = plant_end(faulted, 1);
  const double e_clean = plant_end(clean, 2), e_faulted = plant_end(faulted, 2);
  const auto rec_rows = [](const FaultRun& r) { return rows(r.csv("plant_state.csv")).size(); };
  const auto hovers = [](const FaultRun& r) { return lines_with(r.log("plant"), "falling back to hover").size(); };
  // The monitor's eq. (28) total over the plant states it received ("last energy step k: eq28 energy E J").
  const auto monitor_energy = [](const FaultRun& r) {
    static const std::regex re(R"(last energy step (\d+): eq28 energy ([0-9.]+) J)");
    std::smatch m;
    const std::string log = r.log("energy_monitor");
    if (!std::regex_search(log, m, re)) throw std::runtime_error("no end line in the monitor's log:\n" + tail(log));
    return std::pair{std::stoull(m[1]), std::stod(m[2])};
  };
  const auto [m_step_clean, m_clean] = monitor_energy(clean);
  const auto [m_step_faulted, m_faulted] = monitor_energy(faulted);
  const auto summary = [](const FaultRun& r) {
    const auto l = lines_with(r.log("recorder"), "summary:");
    return l.empty() ? std::string("no summary") : l.back().substr(l.back().find("summary:"));
  };
  std::cout << "fault-free: " << fix(t_clean, 2) << " s wall; " << throughput(clean.log("plant")) << "\n  recorder " << summary(clean)
            << "\nfaulted:    " << fix(t_faulted, 2) << " s wall; " << throughput(faulted.log("plant")) << "\n  recorder " << summary(faulted)
            << "\nplant at its end: airspeed " << fix(v_clean, 4) << " vs " << fix(v_faulted, 4) << " m/s; eq28 energy " << fix(e_clean, 3)
            << " vs " << fix(e_faulted, 3) << " J (relative " << std::scientific << std::setprecision(2) << (e_faulted - e_clean) / e_clean
            << std::defaultfloat << "); monitor eq28 energy " << fix(m_clean, 3) << " J at step " << m_step_clean << " vs " << fix(m_faulted, 3)
            << " J at step " << m_step_faulted << " (relative to its plant " << std::scientific << std::setprecision(2)
            << (m_faulted - e_faulted) / e_faulted << std::defaultfloat << "); plant states recorded " << rec_rows(clean) << " vs "
            << rec_rows(faulted) << " of 1001, airspeed commands " << rows(clean.csv("airspeed_command.csv")).size() << " vs "
            << rows(faulted.csv("airspeed_command.csv")).size() << ", hover fall-backs " << hovers(clean) << " vs " << hovers(faulted)
            << std::endl;
  // The monitor integrates the states that reach it, from the first one on: what it lacks is the
  // plant's energy before that (power about constant then). Measured: 5 % short when its first
  // state was step 53, 0.005 % off once that start is added. Only while the flight is smooth: a
  // hover fall-back and its return are power transients that fall into the gaps between the
  // states it received (one run: 4 steps of hover, +7.5 % plant energy, the monitor 6.6 % short).
  const std::string energy_csv = faulted.csv("energy_state.csv");
  const std::size_t first_row = rows(energy_csv).size() - 1;
  const double t_first = std::stod(field(energy_csv, "sim_time_ns", first_row)) * 1e-9;
  const double before_first = std::stod(field(energy_csv, "total_power_eq28_W", first_row)) * t_first -
                              std::stod(field(energy_csv, "energy_eq28_J", first_row));
  std::cout << "the faulted monitor's first recorded state: t = " << fix(t_first, 2) << " s; with the plant's energy before it ("
            << fix(before_first, 1) << " J) its total is " << fix(m_faulted + before_first, 3) << " J (relative to its plant "
            << std::scientific << std::setprecision(2) << (m_faulted + before_first - e_faulted) / e_faulted << std::defaultfloat << ")"
            << std::endl;
  if (hovers(faulted) == 0) {
    EXPECT_NEAR((m_faulted + before_first) / e_faulted, 1.0, 0.02);
  }
  // The regulator answers a tick whose own state never came at the next state of its period
  // (late ticks), so commands keep coming once it has started: 138-199 commands in 5 runs, 96-99 %
  // of the ticks after its first command (before late ticks: 54-80 of 201 in all). When it starts
  // is another matter: a regulator that misses the first states waits for the plant's resume
  // snapshot, which comes once the plant has heard its heartbeat (0.1-2.9 s under these faults),
  // so some runs still fall back to hover at the start; counted, not asserted.
  {
    const auto commands = rows(faulted.csv("airspeed_command.csv"));
    ASSERT_FALSE(commands.empty());
    const std::uint64_t first = std::stoull(field(faulted.csv("airspeed_command.csv"), "step", commands.size() - 1));
    const double ticks = static_cast<double>(1000 - first) / 5.0 + 1.0;
    std::cout << "faulted run: " << commands.size() << " airspeed commands from step " << first << " on (" << fix(100.0 * static_cast<double>(commands.size()) / ticks, 1)
              << " % of its ticks)" << std::endl;
    EXPECT_GE(static_cast<double>(commands.size()), 0.75 * ticks) << "airspeed commands recorded under faults after the first (step " << first << ")";
  }
  EXPECT_EQ(lines_with(faulted.log("cruise_regulator"), "tick(s) answered late").size(), 1u) << tail(faulted.log("cruise_regulator"));
  EXPECT_EQ(lines_with(faulted.log("cruise_regulator"), " 0 tick(s) answered late").size(), 0u) << "no tick was late: the faults did not reach the regulator";
  // The regulated airspeed ends near the fault-free run's (measured: 0.002-0.06 m/s apart; the
  // larger when a hover fall-back came late in the run).
  EXPECT_NEAR(v_faulted, v_clean, 0.25);
  // The recorder lost plant states (the faults reached it) but most arrived.
  // ... and marked what it lost.
  EXPECT_LT(rec_rows(faulted), 1001u);
  EXPECT_NE(faulted.log("recorder").find("INCOMPLETE"), std::string::npos) << tail(faulted.log("recorder"));
  EXPECT_FALSE(rows(faulted.csv("gaps.csv")).empty());
  expect_faults_applied(faulted, 10, 50, 500);
}

TEST_F(NetFaults, BadValuesAreConfigErrors) {
  // In process: each variable, empty or malformed or out of range, is an error naming it.
  struct Bad {
    const char* name;
    const char* value;
  };
  for (const Bad& b : {Bad{"ECOFLIGHT_NET_DROP_PERCENT", ""}, Bad{"ECOFLIGHT_NET_DROP_PERCENT", "101"},
                       Bad{"ECOFLIGHT_NET_DROP_PERCENT", "10%"}, Bad{"ECOFLIGHT_NET_DELAY_MS", "-1"}, Bad{"ECOFLIGHT_NET_DELAY_MS", "nan"},
                       Bad{"ECOFLIGHT_NET_JITTER_MS", "fast"}, Bad{"ECOFLIGHT_NET_JITTER_MS", "1e9"}, Bad{"ECOFLIGHT_NET_SEED", "-3"},
                       Bad{"ECOFLIGHT_NET_SEED", "1.5"}, Bad{"ECOFLIGHT_NET_TRAFFIC", "telemetry"}}) {
    ::setenv(b.name, b.value, 1);
    try {
      (void)dds::network_faults_from_env();
      ADD_FAILURE() << b.name << "='" << b.value << "' was accepted";
    } catch (const dds::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find(b.name), std::string::npos) << e.what();
    }
    EXPECT_THROW((void)dds::resolve_settings(DdsConfig{}), dds::DdsError) << b.name << "='" << b.value << "'";
    ::unsetenv(b.name);
  }
  ::setenv("ECOFLIGHT_NET_DROP_PERCENT", "2.5", 1);
  ::setenv("ECOFLIGHT_NET_TRAFFIC", "all", 1);
  const auto f = dds::network_faults_from_env();
  EXPECT_EQ(f.drop_percent, 2.5);
  EXPECT_TRUE(f.all_traffic);
  EXPECT_TRUE(f.active());
  ::unsetenv("ECOFLIGHT_NET_DROP_PERCENT");
  ::unsetenv("ECOFLIGHT_NET_TRAFFIC");
  EXPECT_FALSE(dds::network_faults_from_env().active());

  // A service: exit 3 with one line naming the variable, before it joins the domain.
  fs::create_directories(dir_);
  Process plant("plant", {ECOFLIGHT_PLANT_BIN},
                {{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix("bad")}, {"ECOFLIGHT_NET_JITTER_MS", "50ms"}},
                dir_ / "plant.log");
  const auto rc = plant.wait_for(60);
  ASSERT_TRUE(rc) << tail(plant.log());
  EXPECT_EQ(*rc, exit_code::kConfig) << tail(plant.log());
  EXPECT_EQ(lines_with(plant.log(), "ECOFLIGHT_NET_JITTER_MS='50ms'").size(), 1u) << plant.log();
}

// The classification of received datagrams: discovery (builtin entities) is not user traffic.
TEST(FaultTransport, TellsUserTrafficFromDiscovery) {
  std::vector<std::uint8_t> msg{'R', 'T', 'P', 'S', 2, 3, 1, 15, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  const auto with = [&](std::uint8_t id, std::vector<std::uint8_t> body) {
    auto m = msg;
    m.insert(m.end(), {id, 0x01, static_cast<std::uint8_t>(body.size()), 0});  // little endian length
    m.insert(m.end(), body.begin(), body.end());
    return m;
  };
  const std::vector<std::uint8_t> unknown{0, 0, 0, 0}, user_writer{0, 0, 1, 0x02}, user_reader{0, 0, 1, 0x07},
      spdp_writer{0, 1, 0, 0xC2}, sedp_reader{0, 0, 3, 0xC7};
  const auto cat = [](std::initializer_list<std::vector<std::uint8_t>> parts) {
    std::vector<std::uint8_t> out;
    for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
  };
  const std::vector<std::uint8_t> seq(8, 0), data_head{0, 0, 16, 0};
  // DATA from a user writer to every reader, and from the SPDP writer.
  auto d_user = with(0x15, cat({data_head, unknown, user_writer, seq}));
  auto d_spdp = with(0x15, cat({data_head, unknown, spdp_writer, seq}));
  EXPECT_TRUE(dds::carries_user_traffic(d_user.data(), static_cast<std::uint32_t>(d_user.size())));
  EXPECT_FALSE(dds::carries_user_traffic(d_spdp.data(), static_cast<std::uint32_t>(d_spdp.size())));
  // An ACKNACK of a user reader behind an INFO_DST; a SEDP HEARTBEAT.
  auto info_dst = with(0x0e, std::vector<std::uint8_t>(12, 1));
  auto ack = with(0x06, cat({user_reader, user_writer, seq}));
  info_dst.insert(info_dst.end(), ack.begin() + 20, ack.end());
  EXPECT_TRUE(dds::carries_user_traffic(info_dst.data(), static_cast<std::uint32_t>(info_dst.size())));
  auto hb = with(0x07, cat({sedp_reader, {0, 0, 3, 0xC2}, seq, seq}));
  EXPECT_FALSE(dds::carries_user_traffic(hb.data(), static_cast<std::uint32_t>(hb.size())));
  // Not RTPS, or cut short.
  const std::vector<std::uint8_t> junk(40, 0xAB);
  EXPECT_FALSE(dds::carries_user_traffic(junk.data(), static_cast<std::uint32_t>(junk.size())));
  EXPECT_FALSE(dds::carries_user_traffic(d_user.data(), 30));
}

}  // namespace
}  // namespace ecoflight
