// ecoflight-topics and ecoflight-echo against the real services (issue 10 §1, docs/tooling.md):
// a real-time cruise co-simulation, the trajectory service, and an empty domain, each on a
// test-unique DDS domain and topic prefix. The tests wait on DDS events (ecoflight-status --wait
// on the services' heartbeats, the tools' own discovery), never on bare sleeps; every child has
// a timeout.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "text.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using Child = ecoflight::test_support::Process;
using ecoflight::test_support::TerminateOnExit;
using ecoflight::test_support::read_file;
using ecoflight::test_support::tail;
using Clock = std::chrono::steady_clock;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

struct ToolRun {
  int code = -1;
  std::string out, err;
};

class ToolsMp : public ::testing::Test {
 public:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    domain_ = 140 + static_cast<int>(::getpid() % 20);
    prefix_ = "tools" + std::to_string(::getpid()) + "_" + name + "/";
    dir_ = fs::path(ECOFLIGHT_TOOLS_WORK_DIR) / (name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    env_ = {{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix_}, {"ECOFLIGHT_VEHICLE_ID", "1"}};
    std::cout << "[ domain " << domain_ << ", prefix '" << prefix_ << "', logs in " << dir_ << " ]" << std::endl;
  }
  /// Runs a tool to its end (at most timeout_s): stdout and stderr apart.
  ToolRun tool(const std::string& exe, const std::vector<std::string>& args, const std::string& tag, double timeout_s = 30) {
    std::vector<std::string> argv{exe};
    argv.insert(argv.end(), args.begin(), args.end());
    Child c(tag, argv, env_, dir_ / (tag + ".out"), dir_ / (tag + ".err"));
    const auto code = c.wait_for(timeout_s);
    c.kill_and_reap();
    return ToolRun{code ? *code : -1, c.log(), c.err_log()};
  }
  std::unique_ptr<Child> service(const std::string& exe, const std::string& name, const fs::path& config) {
    return std::make_unique<Child>(name, std::vector<std::string>{exe, "-c", config.string()}, env_, dir_ / (name + ".log"));
  }
  /// The Fig. 7 cruise in real time (plant, monitor, regulator), up (their heartbeats say so).
  struct Cruise {
    std::unique_ptr<Child> monitor, regulator, plant;
    ~Cruise() {
      for (auto* c : {plant.get(), monitor.get(), regulator.get()})
        if (c) c->signal(SIGTERM);
      for (auto* c : {plant.get(), monitor.get(), regulator.get()})
        if (c) {
          EXPECT_TRUE(c->wait_for(20)) << c->name() << " did not stop:\n" << tail(c->log());
        }
    }
  };
  void start_cruise(Cruise& c);
  /// ecoflight-foxglove-bridge on a free port, up; returns the port (0 after a failure).
  int start_bridge(std::unique_ptr<Child>& bridge, const std::vector<std::string>& args);
  /// Waits until a bridge (started by anyone) is up; its port, from its heartbeat (0 after a failure).
  int running_bridge_port(const fs::path& bridge_log);
  /// Waits on the services' heartbeats (DDS): every named one up.
  void wait_up(const std::string& services) {
    const ToolRun r = tool(ECOFLIGHT_STATUS_BIN, {"--wait", services, "--timeout", "30", "-q"}, "status_wait", 40);
    ASSERT_EQ(r.code, 0) << "not up within 30 s: " << services << "\n" << r.out << r.err;
  }

  int domain_ = 0;
  std::string prefix_;
  fs::path dir_;
  std::map<std::string, std::string> env_;
};

/// The Fig. 7 cruise in real time, long enough for the checks (the test stops it).
fs::path realtime_cruise_config(const fs::path& dir) {
  std::string text = read_file(ECOFLIGHT_FIG7_CONFIG);
  text = ecoflight::test_support::set_yaml(text, "time_mode", "realtime");
  text = ecoflight::test_support::set_yaml(text, "duration_s", "120");
  text = ecoflight::test_support::set_yaml(text, "startup_min_plant_readers", "1");
  const fs::path p = dir / "config.yaml";
  std::ofstream(p) << text;
  return p;
}

}  // namespace

void ToolsMp::start_cruise(Cruise& c) {
  const fs::path cfg = realtime_cruise_config(dir_);
  c.monitor = service(ECOFLIGHT_MONITOR_BIN, "energy_monitor", cfg);
  c.regulator = service(ECOFLIGHT_REGULATOR_BIN, "cruise_regulator", cfg);
  c.plant = service(ECOFLIGHT_PLANT_BIN, "plant", cfg);
  ASSERT_NO_FATAL_FAILURE(wait_up("plant,energy_monitor,cruise_regulator"));
}

TEST_F(ToolsMp, TopicsAndEchoShowARunningCosimFromDiscovery) {
  Cruise cruise;
  ASSERT_NO_FATAL_FAILURE(start_cruise(cruise));
  auto& plant = cruise.plant;

  {  // ecoflight-topics: what discovery announces, by participant name, with QoS
    const ToolRun r = tool(ECOFLIGHT_TOPICS_BIN, {"--format", "json", "--timeout", "5"}, "topics_json");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    std::map<std::string, json> by_topic;
    for (const auto& l : lines_of(r.out)) {
      const json j = json::parse(l);
      by_topic[j["topic"]] = j;
    }
    const auto topic = [&](const std::string& suffix) -> const json& {
      static const json none;
      const auto it = by_topic.find(prefix_ + suffix);
      return it == by_topic.end() ? none : it->second;
    };
    const auto participants = [](const json& list) {
      std::vector<std::string> v;
      for (const auto& e : list) v.push_back(e["participant"]);
      std::sort(v.begin(), v.end());
      return v;
    };
    const json& ps = topic("ecoflight/plant/state");
    ASSERT_FALSE(ps.is_null()) << r.out;
    EXPECT_EQ(ps["types"], json({"ecoflight::PlantState"}));
    EXPECT_EQ(participants(ps["writers"]), std::vector<std::string>{"ecoflight-plant"});
    EXPECT_EQ(participants(ps["readers"]), std::vector<std::string>{"ecoflight-energy_monitor"});
    EXPECT_EQ(ps["writers"][0]["reliable"], false);  // telemetry: best effort
    const json& cmd = topic("ecoflight/cmd/airspeed");
    ASSERT_FALSE(cmd.is_null()) << r.out;
    EXPECT_EQ(participants(cmd["writers"]), std::vector<std::string>{"ecoflight-cruise_regulator"});
    EXPECT_EQ(cmd["writers"][0]["reliable"], true);
    const json& st = topic("ecoflight/status");
    ASSERT_FALSE(st.is_null()) << r.out;
    EXPECT_EQ(participants(st["writers"]),
              (std::vector<std::string>{"ecoflight-cruise_regulator", "ecoflight-energy_monitor", "ecoflight-plant"}));
    EXPECT_EQ(st["writers"][0]["transient_local"], true);
    EXPECT_FALSE(topic("ecoflight/energy/state").is_null());
    for (const auto& [name, j] : by_topic) EXPECT_EQ(name.rfind(prefix_, 0), 0u) << "another prefix listed: " << name;
    std::cout << "ecoflight-topics: " << by_topic.size() << " topics" << std::endl;
  }
  {  // JSON lines with the IDL's field names, steps in order
    const ToolRun r = tool(ECOFLIGHT_ECHO_BIN, {"plant/state", "-n", "20"}, "echo_plant");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 20u) << r.out;
    std::uint64_t last = 0;
    for (const auto& l : lines) {
      const json j = json::parse(l);
      EXPECT_EQ(j["vehicle_id"], 1);
      EXPECT_EQ(j["x"].size(), 16u);
      EXPECT_EQ(j["mode"], "FLIGHT_MODE_CRUISE");
      const std::uint64_t step = j["step"];
      EXPECT_GT(step, last);
      EXPECT_EQ(j["sim_time_ns"].get<std::int64_t>(), static_cast<std::int64_t>(step) * 10'000'000);
      last = step;
    }
    EXPECT_NE(r.err.find("best effort, volatile reader, 1 writer"), std::string::npos) << r.err;
  }
  {  // CSV: a header from the IDL, then rows with as many cells
    const ToolRun r = tool(ECOFLIGHT_ECHO_BIN, {"ecoflight/energy/state", "--format", "csv", "-n", "5"}, "echo_energy_csv");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 6u) << r.out;
    EXPECT_EQ(lines[0].rfind("vehicle_id,sim_time_ns,step,mode,phase,airspeed_mps,motor_power_eq28_W[0],", 0), 0u) << lines[0];
    const auto cells = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
    for (std::size_t i = 1; i < lines.size(); ++i) EXPECT_EQ(cells(lines[i]), cells(lines[0])) << lines[i];
  }
  {  // --rate: at most 4 per second, so the commands printed are >= 0.25 s apart in real time
    const ToolRun r = tool(ECOFLIGHT_ECHO_BIN, {prefix_ + "ecoflight/cmd/airspeed", "--rate", "4", "-n", "3"}, "echo_rate");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 3u) << r.out;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const double dt = 1e-9 * static_cast<double>(json::parse(lines[i])["sim_time_ns"].get<std::int64_t>() -
                                                   json::parse(lines[i - 1])["sim_time_ns"].get<std::int64_t>());
      EXPECT_GE(dt, 0.2) << "the regulator commands every 0.05 s; --rate 4 printed two " << dt << " s apart";
    }
  }
  {  // --vehicle filters: nothing for vehicle 2 within --timeout is exit 5, saying so
    // (--timeout covers discovery too, which can wait for the services' next announcement, 3 s.)
    const ToolRun r = tool(ECOFLIGHT_ECHO_BIN, {"status", "--vehicle", "2", "--timeout", "6"}, "echo_vehicle2");
    EXPECT_EQ(r.code, 5) << r.out << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find("no sample on '" + prefix_ + "ecoflight/status' within 6 s ("), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("matched; vehicle 2)"), std::string::npos) << r.err;
  }
  {  // --watch -v: the text listing with every endpoint, then the plant's endpoints leaving when it stops
    Child w("topics_watch", {ECOFLIGHT_TOPICS_BIN, "--watch", "-v", "--timeout", "5"}, env_, dir_ / "topics_watch.out",
            dir_ / "topics_watch.err");
    const auto wait_output = [&](const std::string& needle, double timeout_s) {
      const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
      while (Clock::now() < until) {
        if (w.log().find(needle) != std::string::npos) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      return false;
    };
    ASSERT_TRUE(wait_output(prefix_ + "ecoflight/plant/state [ecoflight::PlantState]  1 writer, 1 reader\n    writer ecoflight-plant", 20))
        << w.log() << w.err_log();
    plant->signal(SIGTERM);
    EXPECT_TRUE(wait_output("- writer " + prefix_ + "ecoflight/plant/state [ecoflight::PlantState] ecoflight-plant", 20)) << w.log();
    w.signal(SIGINT);
    const auto code = w.wait_for(10);
    EXPECT_TRUE(code && *code == 0) << w.err_log();
  }
}

TEST_F(ToolsMp, EchoStartedAfterTheReplyStillGetsTheLatchedTrajectoryReply) {
  // The reply is transient local: an echo that matches the writer's durability gets it late.
  const fs::path cfg = dir_ / "config.yaml";
  std::ofstream(cfg) << "version: 1\n";
  auto svc = service(ECOFLIGHT_OPTIMIZER_BIN, "trajectory_optimizer", cfg);
  ASSERT_NO_FATAL_FAILURE(wait_up("trajectory_optimizer"));
  const ToolRun c = tool(ECOFLIGHT_PLAN_CLIENT_BIN, {"landing", "--request-id", "4242", "--timeout", "120", "-q"}, "plan_client", 150);
  ASSERT_EQ(c.code, 0) << c.out << c.err;
  const ToolRun r = tool(ECOFLIGHT_ECHO_BIN, {"trajectory/reply", "-n", "1", "--timeout", "15"}, "echo_reply");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const json j = json::parse(lines[0]);
  EXPECT_EQ(j["request_id"], 4242);
  EXPECT_EQ(j["status"], "TRAJECTORY_OK");
  EXPECT_EQ(j["states"].size(), 500u);  // the paper's N = 500 (optimizer.nodes default)
  EXPECT_EQ(j["controls"].size(), 500u);
  EXPECT_EQ(j["node_times_s"].size(), 500u);
  EXPECT_GT(j["energy_J"].get<double>(), 20e3);
  EXPECT_NE(r.err.find("reliable, transient local reader"), std::string::npos) << r.err;
  std::cout << "late echo of the 500-node reply: " << lines[0].size() << " bytes of JSON, energy " << j["energy_J"].get<double>()
            << " J" << std::endl;
  svc->signal(SIGTERM);
  EXPECT_TRUE(svc->wait_for(20));
}

TEST_F(ToolsMp, NothingOnTheDomainIsExit5WithAMessage) {
  const ToolRun t = tool(ECOFLIGHT_TOPICS_BIN, {"--timeout", "1"}, "topics_empty");
  EXPECT_EQ(t.code, 5) << t.out << t.err;
  EXPECT_NE(t.err.find("no ecoflight topic with prefix '" + prefix_ + "' on domain " + std::to_string(domain_) + " within 1 s"),
            std::string::npos)
      << t.err;
  const ToolRun e = tool(ECOFLIGHT_ECHO_BIN, {"plant/state", "--timeout", "1"}, "echo_empty");
  EXPECT_EQ(e.code, 5) << e.out << e.err;
  EXPECT_NE(e.err.find("no writer of '" + prefix_ + "ecoflight/plant/state' on domain " + std::to_string(domain_) + " within 1 s"),
            std::string::npos)
      << e.err;
  const ToolRun u = tool(ECOFLIGHT_ECHO_BIN, {"plant/state", "--format", "xml"}, "echo_usage");
  EXPECT_EQ(u.code, 2) << u.err;
}

namespace {
/// "key value..." lines of cyclone_peer's output.
std::map<std::string, std::string> key_values(const std::string& text) {
  std::map<std::string, std::string> kv;
  for (const auto& l : lines_of(text)) {
    const auto sp = l.find(' ');
    if (sp != std::string::npos) kv[l.substr(0, sp)] = l.substr(sp + 1);
  }
  return kv;
}
std::vector<double> doubles(const std::string& s) {
  std::vector<double> v;
  std::istringstream in(s);
  for (double d; in >> d;) v.push_back(d);
  return v;
}
}  // namespace

TEST_F(ToolsMp, ACycloneRequestIsAnsweredAndTheCycloneReaderGetsTheWhole500NodeReply) {
  // Another vendor on the request/reply pair: Cyclone DDS writes the paper's landing request and
  // reads the ~84 KB fragmented reply. The same reply read by Fast DDS (ecoflight-echo) is equal to
  // the last bit, and a Fast DDS client's request for the same problem gets the same solution.
  const fs::path cfg = dir_ / "config.yaml";
  std::ofstream(cfg) << "version: 1\n";
  auto svc = service(ECOFLIGHT_OPTIMIZER_BIN, "trajectory_optimizer", cfg);
  ASSERT_NO_FATAL_FAILURE(wait_up("trajectory_optimizer"));
  const ToolRun c = tool(ECOFLIGHT_CYCLONE_PEER_BIN, {"request", std::to_string(domain_), prefix_, "7001", "120"}, "cyclone_request", 150);
  ASSERT_EQ(c.code, 0) << c.out << c.err << "\nservice:\n" << tail(svc->log());
  auto kv = key_values(c.out);
  EXPECT_EQ(kv["status"], "0") << c.out;  // TRAJECTORY_OK
  EXPECT_GE(std::stoi(kv["accepted"]), 1) << "no TrajectoryAccepted reached the Cyclone reader:\n" << c.out;
  EXPECT_EQ(kv["states"], "500");
  EXPECT_EQ(kv["controls"], "500");
  EXPECT_EQ(kv["node_times"], "500");
  EXPECT_EQ(std::stod(kv["last_time_s"]), 22.0);
  const double energy = std::stod(kv["energy_J"]);
  const auto last = doubles(kv["last_state"]);
  ASSERT_EQ(last.size(), 16u) << c.out;
  EXPECT_NEAR(last[0], 6070.21, 1e-6);  // on the pad
  EXPECT_NEAR(last[2], 0.0, 1e-6);

  const ToolRun e = tool(ECOFLIGHT_ECHO_BIN, {"trajectory/reply", "-n", "1", "--timeout", "15"}, "echo_reply");
  ASSERT_EQ(e.code, 0) << e.err;
  const json j = json::parse(lines_of(e.out).at(0));
  EXPECT_EQ(j["request_id"], 7001);
  EXPECT_EQ(j["energy_J"].get<double>(), energy) << "Fast DDS and Cyclone decode the same sample differently";
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(j["states"][499][i].get<double>(), last[i]) << "state " << i;

  const ToolRun f = tool(ECOFLIGHT_PLAN_CLIENT_BIN, {"landing", "--request-id", "7002", "--timeout", "120", "-q"}, "plan_client", 150);
  ASSERT_EQ(f.code, 0) << f.out << f.err;
  const auto fkv = key_values(f.out);  // "energy_J: 32270.97..."
  const auto it = fkv.find("energy_J:");
  ASSERT_NE(it, fkv.end()) << f.out;
  EXPECT_NEAR(std::stod(it->second), energy, 1e-9 * energy);
  std::cout << "Cyclone request 7001: " << kv["states"] << " nodes, " << kv["energy_J"] << " J, sent " << kv["sent"] << " time(s) (" << kv["resent_after_reply"] << " after the reply), accepted " << kv["accepted"]
            << "; Fast DDS client 7002: " << it->second << " J" << std::endl;
  svc->signal(SIGTERM);
  EXPECT_TRUE(svc->wait_for(20));
}

TEST_F(ToolsMp, ACycloneModeCommandSwitchesThePlant) {
  // Cyclone DDS commands the Fast DDS plant: cruise -> hold (FLIGHT_MODE_HOLD = 0).
  Cruise cruise;
  ASSERT_NO_FATAL_FAILURE(start_cruise(cruise));
  auto& plant = cruise.plant;
  const ToolRun c = tool(ECOFLIGHT_CYCLONE_PEER_BIN, {"mode", std::to_string(domain_), prefix_, "0", "30"}, "cyclone_mode", 40);
  ASSERT_EQ(c.code, 0) << c.out << c.err << "\nplant:\n" << tail(plant->log());
  EXPECT_NE(c.out.find("mode 1 -> 0 at step"), std::string::npos) << c.out;  // from cruise (1)
  const ToolRun e = tool(ECOFLIGHT_ECHO_BIN, {"plant/state", "-n", "1"}, "echo_plant");
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(json::parse(lines_of(e.out).at(0))["mode"], "FLIGHT_MODE_HOLD") << e.out;
  std::cout << "Cyclone ModeCommand: " << c.out;
}

// ------------------------------------------------------------------ the Foxglove bridge (§4)
// ecoflight-foxglove-bridge against real services, read by the official @foxglove/ws-protocol
// client (tests/web/foxglove_client.mjs) and by the dashboard page in headless Chromium
// (tests/web/dashboard_screenshot.mjs). The bridge listens on a free port (--port 0), which its
// heartbeat names ("ws://0.0.0.0:PORT"): the test reads it with ecoflight-echo, a DDS event.

namespace {
/// The port in the bridge's RUNNING heartbeat detail, from `ecoflight-echo status` JSON lines.
int bridge_port_of(const std::string& echo_out) {
  for (const auto& l : lines_of(echo_out)) {
    const json j = json::parse(l, nullptr, false);
    if (j.is_discarded() || j.value("service", "") != "foxglove_bridge" || j.value("state", "") != "SERVICE_RUNNING") continue;
    const std::string d = j.value("detail", "");
    const auto colon = d.rfind(':');
    if (d.rfind("ws://", 0) == 0 && colon != std::string::npos) return std::stoi(d.substr(colon + 1));
  }
  return 0;
}
std::vector<std::string> node_script(const std::string& script, std::vector<std::string> args) {
  // node from PATH when the test runs: scripts/setup-web.sh may install it after CMake configured.
  std::vector<std::string> argv{"/usr/bin/env", "node", std::string(ECOFLIGHT_WEB_TESTS_DIR) + "/" + script};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}
}  // namespace

int ToolsMp::start_bridge(std::unique_ptr<Child>& bridge, const std::vector<std::string>& args) {
  std::vector<std::string> argv{ECOFLIGHT_BRIDGE_BIN, "--port", "0"};
  argv.insert(argv.end(), args.begin(), args.end());
  bridge = std::make_unique<Child>("foxglove_bridge", argv, env_, dir_ / "foxglove_bridge.log");
  return running_bridge_port(dir_ / "foxglove_bridge.log");
}

int ToolsMp::running_bridge_port(const fs::path& bridge_log) {
  wait_up("foxglove_bridge");
  if (HasFatalFailure()) return 0;
  // ecoflight-status has seen the bridge RUNNING; its port is in that heartbeat. Each echo is a
  // new participant, and under load Fast DDS 2.9 now and then leaves one of its endpoints
  // unmatched with some writers for longer than a round (CI, stop 21: the echo heard two of the
  // five services for 15 s, never the bridge). So, like ecoflight-launch's readiness probe, it
  // probes in rounds, each a new participant; a bridge that is really gone fails every round.
  std::string heard;
  for (int round = 1; round <= 4; ++round) {
    const ToolRun e = tool(ECOFLIGHT_ECHO_BIN, {"status", "--count", "30", "--timeout", "10"}, "echo_bridge_status_" + std::to_string(round), 20);
    if (const int port = bridge_port_of(e.out); port > 0) return port;
    heard += "round " + std::to_string(round) + " (exit " + std::to_string(e.code) + "):\n" + tail(e.out, 1500) + e.err;
    std::cout << "bridge port: echo round " << round << " heard no RUNNING heartbeat of the bridge; probing again" << std::endl;
  }
  ADD_FAILURE() << "no RUNNING heartbeat of the bridge with its port in 4 rounds:\n" << heard << "\nthe bridge's log (" << bridge_log
                << "):\n" << tail(read_file(bridge_log));
  return 0;
}

TEST_F(ToolsMp, TheOfficialFoxgloveClientDecodesPlantAndEnergyStatesFromTheBridge) {
  Cruise cruise;
  ASSERT_NO_FATAL_FAILURE(start_cruise(cruise));
  std::unique_ptr<Child> bridge;
  const int port = start_bridge(bridge, {"--max-rate", "0"});  // every sample
  ASSERT_GT(port, 0);
  const std::string url = "ws://127.0.0.1:" + std::to_string(port);
  const auto client = [&](const std::string& topic, int count, const std::string& tag, std::vector<std::string> extra = {}) {
    const fs::path out = dir_ / (tag + ".json");
    std::vector<std::string> args{"--url", url, "--topic", topic, "--count", std::to_string(count), "--timeout", "40", "--vehicle", "1",
                                  "--json-out", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Child c(tag, node_script("foxglove_client.mjs", args), env_, dir_ / (tag + ".out"), dir_ / (tag + ".err"));
    const auto code = c.wait_for(60);
    c.kill_and_reap();
    EXPECT_EQ(code.value_or(-1), 0) << tag << ":\n" << c.log() << c.err_log() << "\nbridge:\n" << tail(bridge->log());
    const json j = json::parse(read_file(out), nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << tag << ": no summary in " << out;
    return j.is_discarded() ? json::object() : j;  // a failed client fails the test, never throws
  };
  // 300 consecutive PlantStates at 100 Hz (every sample: --max-rate 0), with their schema checked
  // field by field, sim_time_ns = step x 10 ms, and no sample after the unsubscribe.
  const json ps = client("ecoflight/plant/state", 300, "client_plant", {"--step-ns", "10000000", "--unsubscribe-check"});
  ASSERT_TRUE(ps.value("ok", false)) << ps.dump();
  EXPECT_EQ(ps["messages"], 300);
  const auto first = ps["first"]["step"].get<std::uint64_t>(), last = ps["last"]["step"].get<std::uint64_t>();
  EXPECT_LE(last - first + 1, 303u) << "more than 1 % of the plant's samples lost between the plant and the client";
  EXPECT_NEAR(ps["rate_hz"].get<double>(), 100.0, 15.0) << "the real-time plant publishes at 100 Hz";
  EXPECT_GT(ps["last"]["airspeed_mps"].get<double>(), 1.0);
  EXPECT_EQ(ps["last"]["x"].size(), 16u);
  EXPECT_EQ(ps["last"]["mode"], "FLIGHT_MODE_CRUISE");
  const json es = client("ecoflight/energy/state", 50, "client_energy");
  ASSERT_TRUE(es.value("ok", false)) << es.dump();
  EXPECT_GT(es["last"]["energy_eq28_J"].get<double>(), es["first"]["energy_eq28_J"].get<double>());
  std::cout << "Foxglove client, plant/state: " << ps["messages"] << " samples at " << ps["rate_hz"] << " Hz, bridge-to-client latency "
            << ps["latency_ms"].dump() << " ms; energy/state: " << es["messages"] << " samples" << std::endl;
  bridge->signal(SIGTERM);
  const auto code = bridge->wait_for(20);
  EXPECT_EQ(code.value_or(-1), 0) << tail(bridge->log());
  const std::string log = bridge->log();
  EXPECT_NE(log.find("ecoflight/plant/state: "), std::string::npos) << tail(log);  // its per-topic summary
  std::cout << "bridge: " << tail(log, 900) << std::endl;
}

TEST_F(ToolsMp, TheDashboardDrawsTheWholeMissionLiveInHeadlessChromium) {
  // The whole delivery flight (ecoflight-launch, lockstep) with the bridge, watched by the page.
  // The flight waits for the page to connect (--bridge-wait-viewer): since issue 11's speed-ups it
  // takes some 12 s, and under the suite's load the page connected 20 s after the bridge started,
  // after the bridge had gone ("WebSocket connection ... refused").
  std::vector<std::string> argv{ECOFLIGHT_LAUNCH_BIN, "-b", ECOFLIGHT_BUILD_ROOT, "-o", (dir_ / "launch").string(), "--bridge", "0",
                                "--bridge-linger", "3", "--bridge-wait-viewer", "90"};
  Child launch("launch", argv, env_, dir_ / "launch.log");
  const TerminateOnExit stop_launch{launch};
  const int port = running_bridge_port(dir_ / "launch" / "logs" / "foxglove_bridge.log");
  ASSERT_GT(port, 0) << tail(launch.log());
  const fs::path shot = dir_ / "dashboard.png";
  Child page("dashboard",
             node_script("dashboard_screenshot.mjs", {"--url", "http://127.0.0.1:" + std::to_string(port) + "/", "--out", shot.string(),
                                                      "--min-points", "200", "--until-phase", "MISSION_LANDED", "--timeout", "150"}),
             env_, dir_ / "dashboard.out", dir_ / "dashboard.err");
  const auto page_code = page.wait_for(180);
  page.kill_and_reap();
  EXPECT_EQ(page_code.value_or(-1), 0) << page.log() << page.err_log() << "\nlaunch:\n" << tail(launch.log());
  const auto code = launch.wait_for(120);
  EXPECT_EQ(code.value_or(-1), 0) << tail(launch.log());
  EXPECT_TRUE(fs::exists(shot) && fs::file_size(shot) > 20'000) << shot;
  EXPECT_NE(launch.log().find("a viewer is connected"), std::string::npos) << tail(launch.log());
  std::cout << "dashboard: " << page.log() << "screenshot: " << shot << std::endl;
}

// ------------------------------------------------------------- Cyclone DDS, the rest (§2)

TEST_F(ToolsMp, ACycloneMotorCommandDrivesThePlantAndACycloneHeartbeatIsSeen) {
  // cmd/motor has no Fast DDS writer of ours (an external controller's topic): Cyclone writes it.
  // status the other way: ecoflight-status (Fast DDS) waits for a Cyclone service's heartbeat.
  Cruise cruise;
  ASSERT_NO_FATAL_FAILURE(start_cruise(cruise));
  Child hb("cyclone_heartbeat", {ECOFLIGHT_CYCLONE_PEER_BIN, "heartbeat", std::to_string(domain_), prefix_, "cyclone_probe", "40"}, env_,
           dir_ / "cyclone_heartbeat.log");
  const ToolRun st = tool(ECOFLIGHT_STATUS_BIN, {"--wait", "cyclone_probe", "--timeout", "20"}, "status_cyclone", 30);
  EXPECT_EQ(st.code, 0) << st.out << st.err;
  const ToolRun m = tool(ECOFLIGHT_CYCLONE_PEER_BIN, {"motor", std::to_string(domain_), prefix_, "-100", "30"}, "cyclone_motor", 40);
  ASSERT_EQ(m.code, 0) << m.out << m.err << "\nplant:\n" << tail(cruise.plant->log());
  EXPECT_NE(m.out.find("mode 1 -> 3 at step"), std::string::npos) << m.out;  // cruise -> motor
  EXPECT_NE(m.out.find("motor: rotor speeds"), std::string::npos) << m.out;
  const ToolRun e = tool(ECOFLIGHT_ECHO_BIN, {"plant/state", "-n", "1"}, "echo_plant");
  ASSERT_EQ(e.code, 0) << e.err;
  const json ps = json::parse(lines_of(e.out).at(0));
  EXPECT_EQ(ps["mode"], "FLIGHT_MODE_MOTOR") << e.out;
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(ps["last_input_radps2"][i].get<double>(), -100.0) << e.out;  // Cyclone's inputs
  std::cout << "Cyclone MotorCommand: " << m.out << "Cyclone heartbeat seen by ecoflight-status: " << st.out << std::endl;
}

TEST_F(ToolsMp, ACycloneReaderGetsEveryTopicOfTheWholeMission) {
  // The whole mission with the recorder in the lockstep gate (so recorder/progress is written),
  // and a Cyclone participant reading all 14 topics until the vehicle has landed.
  std::string text = read_file(ECOFLIGHT_MISSION_CONFIG);
  text = ecoflight::test_support::set_yaml(text, "lockstep_wait_for", "\"energy_monitor,cruise_regulator,mission,recorder\"");
  const fs::path cfg = dir_ / "mission.yaml";
  std::ofstream(cfg) << text;
  // Every topic but cmd/motor (no writer of ours) and the resume snapshots (written for a follower
  // that restarts: ACycloneReaderGetsTheResumeSnapshotsOfARestart).
  const std::string need =
      "ecoflight/plant/state,ecoflight/energy/state,ecoflight/status,ecoflight/cmd/airspeed,ecoflight/cmd/mode,"
      "ecoflight/trajectory/request,ecoflight/trajectory/accepted,ecoflight/trajectory/reply,ecoflight/mission/state,"
      "ecoflight/recorder/progress,ecoflight/wind/estimate";
  Child watch("cyclone_watch", {ECOFLIGHT_CYCLONE_PEER_BIN, "watch", std::to_string(domain_), prefix_, "4", "170", need}, env_,
              dir_ / "cyclone_watch.out", dir_ / "cyclone_watch.err");  // 4 = MISSION_LANDED
  Child launch("launch", {ECOFLIGHT_LAUNCH_BIN, "-c", cfg.string(), "-b", ECOFLIGHT_BUILD_ROOT, "-o", (dir_ / "launch").string(), "--record"},
               env_, dir_ / "launch.log");
  const TerminateOnExit stop_launch{launch};
  const auto wc = watch.wait_for(180);
  watch.kill_and_reap();
  EXPECT_EQ(wc.value_or(-1), 0) << watch.log() << watch.err_log() << "\nlaunch:\n" << tail(launch.log());
  const auto lc = launch.wait_for(120);
  EXPECT_EQ(lc.value_or(-1), 0) << tail(launch.log());
  std::map<std::string, long> got;
  for (const auto& l : lines_of(watch.log())) {
    std::istringstream in(l);
    std::string topic;
    long n = -1;
    in >> topic >> n;
    got[topic] = n;
  }
  for (const char* t : {"ecoflight/cmd/mode", "ecoflight/trajectory/request", "ecoflight/mission/state", "ecoflight/recorder/progress",
                        "ecoflight/trajectory/reply", "ecoflight/trajectory/accepted", "ecoflight/plant/state", "ecoflight/energy/state",
                        "ecoflight/wind/estimate"})
    EXPECT_GT(got[t], 0) << t << "\n" << watch.log();
  EXPECT_GE(got["ecoflight/trajectory/reply"], 2) << "the take-off and the landing plan at least";
  std::cout << "Cyclone reader, whole mission:\n" << watch.log() << std::endl;
}

TEST_F(ToolsMp, ACycloneReaderGetsTheResumeSnapshotsOfARestart) {
  // kill -9 the monitor and the regulator of a real-time cruise and start them again: the plant
  // hands each new instance its snapshot (docs/reliability.md, restart), and Cyclone reads both.
  Cruise cruise;
  ASSERT_NO_FATAL_FAILURE(start_cruise(cruise));
  const fs::path cfg = dir_ / "config.yaml";  // start_cruise's
  Child watch("cyclone_watch",
              {ECOFLIGHT_CYCLONE_PEER_BIN, "watch", std::to_string(domain_), prefix_, "-1", "40",
               "ecoflight/plant/resume/energy_monitor,ecoflight/plant/resume/cruise_regulator"},
              env_, dir_ / "cyclone_watch.out", dir_ / "cyclone_watch.err");
  cruise.monitor->signal(SIGKILL);
  cruise.regulator->signal(SIGKILL);
  EXPECT_TRUE(cruise.monitor->wait_for(10));
  EXPECT_TRUE(cruise.regulator->wait_for(10));
  cruise.monitor = service(ECOFLIGHT_MONITOR_BIN, "energy_monitor_again", cfg);
  cruise.regulator = service(ECOFLIGHT_REGULATOR_BIN, "cruise_regulator_again", cfg);
  const auto wc = watch.wait_for(50);
  watch.kill_and_reap();
  EXPECT_EQ(wc.value_or(-1), 0) << watch.log() << watch.err_log() << "\nplant:\n" << tail(cruise.plant->log());
  // The snapshot can reach Cyclone before the new monitor has taken it: its log says when it has.
  const auto until = Clock::now() + std::chrono::seconds(20);
  while (cruise.monitor->log().find("resumed at step") == std::string::npos && Clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NE(cruise.monitor->log().find("resumed at step"), std::string::npos) << tail(cruise.monitor->log());
  std::cout << "Cyclone reader, restart:\n" << watch.log() << std::endl;
}
