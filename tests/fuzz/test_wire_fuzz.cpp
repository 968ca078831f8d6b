// Over the wire (issue 9 §3): the real ecoflight-trajectory-optimizer and ecoflight-plant on a
// test-unique domain and prefix, and wire_fuzz_publisher, a separate process, sending them
// REQUESTS malformed TrajectoryRequests and COMMANDS malformed command samples (ModeCommand,
// AirspeedCommand, MotorCommand, trajectory references). Asserts: no crash (both alive, then exit
// 0 on SIGTERM), an INVALID_REQUEST reply with a reason for every request (by request id), both
// heartbeats RUNNING, the plant still stepping in hold with a finite state, never moved by a
// command, every kind of command refused in its log, and a valid request answered afterwards
// with the offline solution's energy.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "child_process.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "text.hpp"

namespace {

namespace fs = std::filesystem;
using ecoflight::test_support::Process;

constexpr int kRequests = 1000;
constexpr int kCommands = 1200;

/// "wire: a=1 b=2 ..." lines of the publisher as key -> value ("<line>.<key>" for repeats).
std::map<std::string, std::string> report(const std::string& out, const std::string& line_key) {
  std::map<std::string, std::string> kv;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("wire: " + line_key, 0) != 0) continue;
    static const std::regex pair(R"(([A-Za-z_0-9]+)=([^ ]*))");
    for (std::sregex_iterator it(line.begin(), line.end(), pair), end; it != end; ++it) kv[(*it)[1]] = (*it)[2];
  }
  return kv;
}

long num(const std::map<std::string, std::string>& kv, const std::string& k) {
  auto it = kv.find(k);
  return it == kv.end() ? -1 : std::stol(it->second);
}

TEST(WireFuzz, MalformedRequestsAndCommandsAreRefusedAndTheServicesKeepServing) {
  const int domain = 230;
  const std::string prefix = "wire" + std::to_string(::getpid()) + "/";
  const fs::path dir = fs::path(ECOFLIGHT_WIRE_WORK_DIR) / std::to_string(::getpid());
  fs::create_directories(dir);
  const fs::path cfg = dir / "config.yaml";
  {
    std::ofstream f(cfg);
    f << "version: 1\nsim:\n  time_mode: realtime\n  duration_s: 0\nplant:\n  initial_mode: hold\n  ground_contact: true\n";
  }
  const std::map<std::string, std::string> env{{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix},
                                               {"ECOFLIGHT_VEHICLE_ID", "1"}};
  std::cout << "[ domain " << domain << ", prefix '" << prefix << "', logs in " << dir << " ]" << std::endl;
  Process svc("optimizer", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--config", cfg.string()}, env, dir / "optimizer.log");
  Process plant("plant", {ECOFLIGHT_PLANT_EXE, "--config", cfg.string()}, env, dir / "plant.log");
  Process pub("publisher",
              {ECOFLIGHT_WIRE_PUBLISHER_EXE, std::to_string(domain), prefix, std::to_string(kRequests), std::to_string(kCommands), "9"}, env,
              dir / "publisher.log", dir / "publisher.err");
  const auto code = pub.wait_for(500);
  ASSERT_TRUE(code.has_value()) << "the publisher did not finish in 500 s\n" << ecoflight::test_support::tail(pub.log());
  const std::string out = pub.log();
  std::cout << ecoflight::test_support::tail(out, 4000) << std::endl;
  ASSERT_EQ(*code, 0) << out << pub.err_log();

  // 0 crashes: both still run, and stop cleanly when asked.
  EXPECT_FALSE(svc.poll().has_value()) << "optimizer exited " << *svc.poll() << "\n" << ecoflight::test_support::tail(svc.log());
  EXPECT_FALSE(plant.poll().has_value()) << "plant exited " << *plant.poll() << "\n" << ecoflight::test_support::tail(plant.log());

  const auto req = report(out, "requests_sent");
  EXPECT_EQ(num(req, "requests_sent"), kRequests);
  EXPECT_EQ(num(req, "replied"), kRequests) << "requests without a reply (by request id)";
  EXPECT_EQ(num(req, "invalid_request"), kRequests) << "every malformed request is INVALID_REQUEST";
  EXPECT_EQ(num(req, "with_reason"), kRequests);
  EXPECT_EQ(num(req, "duplicate_replies"), 0);
  const auto cmd = report(out, "commands");
  EXPECT_GE(num(cmd, "mode") + num(cmd, "airspeed") + num(cmd, "motor") + num(cmd, "reference"), kCommands);
  const auto pl = report(out, "plant");
  EXPECT_EQ(num(pl, "stepped_100_after"), 1) << "the plant stopped stepping";
  EXPECT_EQ(num(pl, "nonfinite"), 0);
  EXPECT_EQ(num(pl, "not_hold"), 0) << "a malformed command changed the plant's mode";
  EXPECT_LT(std::stod(pl.at("max_offset_m")), 0.05) << "a malformed command moved the plant";
  const auto run = report(out, "running");
  EXPECT_EQ(num(run, "optimizer"), 1);
  EXPECT_EQ(num(run, "plant"), 1);

  // The valid request afterwards: answered, and as the library solves it offline.
  const auto valid = report(out, "valid");
  ASSERT_EQ(num(valid, "status"), 0) << out;
  EXPECT_EQ(num(valid, "states"), 50);
  ecoflight::trajopt::Problem p = ecoflight::trajopt::paper_landing(22.0, true);
  p.nodes = 50;
  const ecoflight::Config c = ecoflight::default_config();
  const auto sol = ecoflight::trajopt::TrajectoryOptimizer(ecoflight::Vehicle::from(c.params), c.optimizer).solve(p);
  EXPECT_NEAR(std::stod(valid.at("energy_J")), sol.energy_J, 1e-6 * sol.energy_J);

  // Every kind of plant command was refused, and said so.
  const std::string plog = plant.log();
  for (const char* said : {"ignoring mode command with mode", "ignoring mode command with non-finite", "ignoring airspeed command",
                           "ignoring motor command", "ignoring trajectory reference"})
    EXPECT_FALSE(ecoflight::test_support::lines_with(plog, said).empty()) << "the plant never logged '" << said << "'";
  // Each mode command is refused once: out-of-range enums on arrival (main.cpp), non-finite
  // set-points when due (the core; those for step 2^64-1 never are). Before the fix one command
  // for a far-future step at the front of the queue blocked the rest.
  EXPECT_EQ(static_cast<long>(ecoflight::test_support::lines_with(plog, "ignoring mode command with mode").size()), num(cmd, "mode_enum_bad"));
  EXPECT_EQ(static_cast<long>(ecoflight::test_support::lines_with(plog, "ignoring mode command with non-finite").size()),
            num(cmd, "mode_values_bad_due"));
  std::cout << "[ plant refusals logged: " << ecoflight::test_support::lines_with(plog, "ignoring").size() << " ]" << std::endl;

  svc.signal(SIGTERM);
  plant.signal(SIGTERM);
  const auto svc_code = svc.wait_for(60), plant_code = plant.wait_for(60);
  ASSERT_TRUE(svc_code && plant_code) << "a service did not stop on SIGTERM";
  EXPECT_EQ(*svc_code, ecoflight::exit_code::kOk) << ecoflight::test_support::tail(svc.log());
  EXPECT_EQ(*plant_code, ecoflight::exit_code::kOk) << ecoflight::test_support::tail(plant.log());
}

}  // namespace
