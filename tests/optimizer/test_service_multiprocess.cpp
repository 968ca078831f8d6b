// The real ecoflight-trajectory-optimizer on a test-unique DDS domain and topic prefix. The test
// joins the domain itself (ecoflight::edds::Participant), waits for the service's RUNNING status,
// then sends requests as a DDS participant and through ecoflight-plan-client, and synchronises on
// the replies (by request id). Every wait has a deadline; the service is killed on teardown (and
// dies with the test via PR_SET_PDEATHSIG).
#include <ecoflightPubSubTypes.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"

namespace {

namespace fs = std::filesystem;
using namespace ecoflight;
using Clock = std::chrono::steady_clock;
namespace edds = ::ecoflight::dds;

using Child = test_support::Process;

int g_participants = 0;  // Peers created in this process

/// The test's participant: keeps replies by request id and the service's statuses.
class Peer {
 public:
  explicit Peer(const edds::Settings& s) : p_(s, "ecoflight-test-trajectory-peer") {
    ++g_participants;
    p_.reader<ecoflight::TrajectoryReplyPubSubType>(edds::topic::kTrajectoryReply, edds::QosClass::Latched,
                                                    [this](const ecoflight::TrajectoryReply& r) {
                                                      std::lock_guard l(m_);
                                                      replies_[r.request_id()] = r;
                                                      cv_.notify_all();
                                                    });
    p_.reader<ecoflight::ServiceStatusPubSubType>(
        edds::topic::kStatus, edds::QosClass::Latched,
        [this](const ecoflight::ServiceStatus& st) {
          if (st.service().to_string() != "trajectory_optimizer") return;
          std::lock_guard l(m_);
          status_.push_back({static_cast<int>(st.state()), st.detail().to_string()});
          cv_.notify_all();
        },
        16);
    writer_.emplace(p_.writer<ecoflight::TrajectoryRequestPubSubType>(edds::topic::kTrajectoryRequest, edds::QosClass::Command));
  }
  ~Peer() { p_.close(); }

  bool wait_running(double timeout_s) {
    std::unique_lock l(m_);
    return cv_.wait_for(l, std::chrono::duration<double>(timeout_s),
                        [&] { return !status_.empty() && status_.back().first == ecoflight::SERVICE_RUNNING; });
  }
  /// Waits until the service's request reader matched our writer, then writes.
  bool send(ecoflight::TrajectoryRequest& r, double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    for (;;) {
      eprosima::fastdds::dds::PublicationMatchedStatus st;
      writer_->raw()->get_publication_matched_status(st);
      if (st.current_count > 0) break;
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return writer_->write(r);
  }
  std::optional<ecoflight::TrajectoryReply> wait_reply(std::uint64_t id, double timeout_s) {
    std::unique_lock l(m_);
    if (!cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return replies_.count(id) > 0; })) return std::nullopt;
    return replies_.at(id);
  }
  std::vector<std::string> details() {
    std::lock_guard l(m_);
    std::vector<std::string> d;
    for (const auto& s : status_) d.push_back(s.second);
    return d;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::uint64_t, ecoflight::TrajectoryReply> replies_;
  std::vector<std::pair<int, std::string>> status_;
  std::optional<edds::Writer<ecoflight::TrajectoryRequest>> writer_;
  edds::Participant p_;  // last: its callbacks use the members above
};

ecoflight::TrajectoryRequest request_of(const trajopt::Problem& p, std::uint64_t id, double mass = 0.0) {
  ecoflight::TrajectoryRequest m;
  m.vehicle_id(1);
  m.request_id(id);
  for (int i = 0; i < sx::kSize; ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.x0()[k] = p.x0[i];
    m.xf_free()[k] = std::isnan(p.xf[i]);
    m.xf()[k] = m.xf_free()[k] ? 0.0 : p.xf[i];
  }
  m.tf_s(p.tf_s);
  m.nodes(static_cast<std::uint32_t>(p.nodes));
  m.landing_incentive(p.landing_incentive);
  m.destination_m({p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]});
  m.mass_override_kg(mass);
  return m;
}

/// The same problem solved in this process with the library (the offline reference).
trajopt::Solution offline(const trajopt::Problem& p, double mass = 0.0) {
  Config cfg = default_config();
  if (mass > 0) {
    auto& d = cfg.params.drone;
    d.body.mass_kg = mass - d.battery.mass_kg - d.payload.mass_kg;
  }
  const trajopt::TrajectoryOptimizer opt(Vehicle::from(cfg.params), cfg.optimizer);
  return opt.solve(p);
}

struct ClientRun {
  int code = -1;
  std::string out;
  double wall_s = 0;
};

constexpr double kEnergyRelTol = 1e-9;  // same library, same inputs: the DDS path must not change the result

class TrajectoryServiceMp : public ::testing::Test {
 public:
  void SetUp() override {
    domain_ = 200 + static_cast<int>(::getpid() % 30);
    prefix_ = "opt" + std::to_string(::getpid()) + "/";
    dir_ = fs::path(ECOFLIGHT_OPT_WORK_DIR) /
           (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    env_ = {{"ECOFLIGHT_DOMAIN_ID", std::to_string(domain_)}, {"ECOFLIGHT_TOPIC_PREFIX", prefix_}, {"ECOFLIGHT_VEHICLE_ID", "1"}};
    std::cout << "[ domain " << domain_ << ", prefix '" << prefix_ << "', logs in " << dir_ << " ]" << std::endl;
  }
  ClientRun client(const std::vector<std::string>& args, const std::string& tag, double timeout_s = 60) {
    std::vector<std::string> argv{ECOFLIGHT_PLAN_CLIENT_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto t0 = Clock::now();
    Child c(tag, argv, env_, dir_ / (tag + ".log"));
    const auto code = c.wait_for(timeout_s);
    ClientRun r;
    r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
    r.code = code ? *code : -1;
    c.kill_and_reap();
    r.out = c.log();
    return r;
  }

 public:
  int domain_ = 0;
  std::string prefix_;
  fs::path dir_;
  std::map<std::string, std::string> env_;
};

TEST_F(TrajectoryServiceMp, MalformedLandingTakeoffInfeasible) {
  edds::Settings s;
  s.domain_id = domain_;
  s.topic_prefix = prefix_;
  s.vehicle_id = 1;
  Peer peer(s);
  // Heartbeats (and so progress details) every 50 ms, so that even these short solves report progress.
  const fs::path cfg = dir_ / "service.yaml";
  std::ofstream(cfg) << "version: 1\ndds:\n  heartbeat_period_s: 0.05\n";
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--config", cfg.string()}, env_, dir_ / "service.log");
  ASSERT_TRUE(peer.wait_running(30)) << "no RUNNING status within 30 s:\n" << svc.log();

  // 1. Malformed: NaN in x0 and tf < 0 -> INVALID_REQUEST with the reason; the service keeps serving.
  {
    auto bad = request_of(trajopt::paper_landing(22.0, true), 1001);
    bad.x0()[2] = std::numeric_limits<double>::quiet_NaN();
    bad.nodes(60);
    ASSERT_TRUE(peer.send(bad, 30)) << "the service's request reader did not match within 30 s";
    const auto r = peer.wait_reply(1001, 30);
    ASSERT_TRUE(r) << "no reply to the malformed request:\n" << svc.log();
    EXPECT_EQ(r->status(), ecoflight::TRAJECTORY_INVALID_REQUEST);
    EXPECT_NE(r->reason().find("x0[2] (z) is not finite"), std::string::npos) << r->reason();
    EXPECT_TRUE(r->node_times_s().empty());
    auto bad2 = request_of(trajopt::paper_landing(-1.0, true), 1002);
    bad2.nodes(60);
    ASSERT_TRUE(peer.send(bad2, 5));
    const auto r2 = peer.wait_reply(1002, 30);
    ASSERT_TRUE(r2);
    EXPECT_EQ(r2->status(), ecoflight::TRAJECTORY_INVALID_REQUEST);
    EXPECT_NE(r2->reason().find("tf_s must be > 0"), std::string::npos) << r2->reason();
    EXPECT_FALSE(svc.poll()) << "the service exited after a malformed request:\n" << svc.log();
  }

  // 2. Landing, N = 60, via this participant; energy against the offline solve.
  {
    trajopt::Problem p = trajopt::paper_landing(22.0, true);
    p.nodes = 60;
    auto req = request_of(p, 2001);
    const auto t0 = Clock::now();
    ASSERT_TRUE(peer.send(req, 5));
    const auto r = peer.wait_reply(2001, 60);
    ASSERT_TRUE(r) << "no landing reply within 60 s:\n" << svc.log();
    const double rt = std::chrono::duration<double>(Clock::now() - t0).count();
    const trajopt::Solution ref = offline(p);
    ASSERT_TRUE(ref.success) << ref.status_text;
    EXPECT_EQ(r->status(), ecoflight::TRAJECTORY_OK) << r->reason();
    EXPECT_EQ(r->request_id(), 2001u);
    EXPECT_EQ(r->vehicle_id(), 1u);
    ASSERT_EQ(r->node_times_s().size(), 60u);
    ASSERT_EQ(r->states().size(), 60u);
    ASSERT_EQ(r->controls().size(), 60u);
    EXPECT_DOUBLE_EQ(r->node_times_s().back(), 22.0);
    EXPECT_NEAR(r->energy_J(), ref.energy_J, kEnergyRelTol * ref.energy_J);
    EXPECT_EQ(r->iterations(), static_cast<std::uint32_t>(ref.iterations));
    EXPECT_NEAR(r->states().back()[0], 6070.21, 1e-6);
    std::cout << "landing N=60: request->reply " << rt << " s, solve " << r->solve_time_s() << " s, " << r->iterations()
              << " iterations, energy " << r->energy_J() << " J (offline " << ref.energy_J << " J)" << std::endl;
  }

  // 3. Take-off with the light drone (1.631 kg), N = 60, through the client binary started now
  //    (after the service): exit 0, summary and the CSV.
  {
    trajopt::Problem p = trajopt::paper_takeoff(22.0);
    p.nodes = 60;
    const fs::path csv = dir_ / "takeoff.csv";
    const ClientRun c = client({"takeoff", "--tf", "22", "-N", "60", "--mass", "1.631", "--request-id", "3001", "--timeout", "60", "-o",
                          csv.string()},
                         "client_takeoff", 90);
    ASSERT_EQ(c.code, 0) << c.out << "\nservice:\n" << svc.log();
    EXPECT_NE(c.out.find("status: OK"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("request_id: 3001"), std::string::npos) << c.out;
    // The reply's related_sample_identity is the request sample's identity.
    EXPECT_NE(c.out.find("correlated_by: request_id+sample_identity"), std::string::npos) << c.out;
    const trajopt::Solution ref = offline(p, 1.631);
    ASSERT_TRUE(ref.success) << ref.status_text;
    const auto pos = c.out.find("energy_J: ");
    ASSERT_NE(pos, std::string::npos) << c.out;
    const double e = std::stod(c.out.substr(pos + 10));
    EXPECT_NEAR(e, ref.energy_J, 1e-6 * ref.energy_J);  // printed with 6 decimals
    const trajopt::Solution back = trajopt::read_csv(csv.string());
    ASSERT_EQ(back.t_s.size(), 60u);
    EXPECT_EQ(back.x.back()[sx::X], ref.x.back()[sx::X]);  // 17 digits round-trip exactly
    EXPECT_EQ(back.u[30], ref.u[30]);
    std::ifstream in(csv);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "t_s,x,y,z,vx,vy,vz,phi,theta,psi,phi_dot,theta_dot,psi_dot,w1,w2,w3,w4,a1,a2,a3,a4,power_W");
    std::cout << "take-off 1.631 kg N=60 via client: " << c.wall_s << " s wall, energy " << e << " J (offline " << ref.energy_J
              << " J)" << std::endl;
  }

  // 3b. Multi-start over DDS (issue 13): the landing at N = 60 from every start; the client prints
  //     each start the reply carries and marks the best. And a forced free fall: the window
  //     travels in the request and the motors obey it in the reply's CSV.
  {
    const ClientRun c = client({"landing", "-N", "60", "--multi-start", "--request-id", "3101", "--timeout", "60", "-q"}, "client_multi", 90);
    ASSERT_EQ(c.code, 0) << c.out << "\nservice:\n" << svc.log();
    for (const char* start : {"start: coarse", "start: hover", "start: linear", "start: free_fall_forced", "start: free_fall ", "start: free_fall_mult"})
      EXPECT_NE(c.out.find(start), std::string::npos) << start << " missing:\n" << c.out;
    EXPECT_NE(c.out.find("<- best"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("multi-start: best of 6 starts"), std::string::npos) << c.out;
    const fs::path csv = dir_ / "free_fall.csv";
    const ClientRun f = client({"landing", "-N", "60", "--free-fall", "--request-id", "3102", "--timeout", "60", "-q", "-o", csv.string()},
                               "client_free_fall", 90);
    ASSERT_EQ(f.code, 0) << f.out << "\nservice:\n" << svc.log();
    const trajopt::Solution back = trajopt::read_csv(csv.string());
    int inside = 0;
    for (std::size_t k = 0; k < back.t_s.size(); ++k)
      if (back.t_s[k] >= 0.3 && back.t_s[k] <= 2.0) {
        ++inside;
        EXPECT_LE(back.x[k].segment<4>(sx::W1).maxCoeff(), 5.0 + 1e-6) << "t = " << back.t_s[k];
      }
    EXPECT_GT(inside, 3);
  }

  // 4. Take-off as printed (2.57 kg), tf = 22 s, N = 30: infeasible, with Ipopt's status as reason.
  //    Once as a DDS participant, once through the client (exit code 22).
  {
    trajopt::Problem p = trajopt::paper_takeoff(22.0);
    p.nodes = 30;
    auto req = request_of(p, 4001);
    ASSERT_TRUE(peer.send(req, 5));
    const auto r = peer.wait_reply(4001, 60);
    ASSERT_TRUE(r) << "no reply to the infeasible take-off:\n" << svc.log();
    EXPECT_EQ(r->status(), ecoflight::TRAJECTORY_INFEASIBLE) << r->reason();
    EXPECT_NE(r->reason().find("Infeasible_Problem_Detected"), std::string::npos) << r->reason();
    EXPECT_EQ(r->request_id(), 4001u);
    const ClientRun c = client({"takeoff", "--tf", "22", "-N", "30", "--request-id", "4002", "--timeout", "60", "-q"}, "client_infeasible", 90);
    EXPECT_EQ(c.code, 22) << c.out;
    EXPECT_NE(c.out.find("status: INFEASIBLE"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("Infeasible_Problem_Detected"), std::string::npos) << c.out;
    std::cout << "infeasible take-off: " << r->reason() << std::endl;
  }

  // 5. A client whose request the service rejects: exit code 21 with the reason. (-N 2 no longer
  //    gets that far: the client rejects it as a usage error, exit 2, like ecoflight-plan.)
  {
    const ClientRun c = client({"landing", "--mass", "0.5", "--request-id", "5001", "--timeout", "30", "-q"}, "client_invalid", 60);
    EXPECT_EQ(c.code, 21) << c.out;
    EXPECT_NE(c.out.find("leaves no positive body mass"), std::string::npos) << c.out;
    const ClientRun u = client({"landing", "-N", "2", "--request-id", "5002", "--timeout", "30", "-q"}, "client_usage", 60);
    EXPECT_EQ(u.code, 2) << u.out;
    EXPECT_NE(u.out.find("--nodes"), std::string::npos) << u.out;
  }

  // 6. The same request id again (3001, whose take-off reply is still latched on the reply topic):
  //    the sample identity tells the two apart, so this client gets its own N = 20 landing.
  {
    const ClientRun c = client({"landing", "-N", "20", "--request-id", "3001", "--timeout", "60", "-q"}, "client_same_id", 90);
    EXPECT_EQ(c.code, 0) << c.out;
    EXPECT_NE(c.out.find("nodes: 20"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("correlated_by: request_id+sample_identity"), std::string::npos) << c.out;
  }

  // Progress reached the status topic, and SIGTERM stops the service cleanly.
  // e.g. "solving request 2001 (vehicle 1): iteration 12, objective 3.4e+04 J, inf_pr 1.2e-03, inf_du ..."
  bool progress_seen = false;
  for (const auto& d : peer.details())
    progress_seen |= d.find("solving request") != std::string::npos && d.find(": iteration ") != std::string::npos &&
                     d.find("objective") != std::string::npos && d.find("inf_pr") != std::string::npos;
  EXPECT_TRUE(progress_seen) << "no ServiceStatus detail with iteration, objective and inf_pr";
  svc.signal(SIGTERM);
  const auto code = svc.wait_for(30);
  ASSERT_TRUE(code) << "service did not stop within 30 s";
  EXPECT_EQ(*code, 0) << svc.log();
}

TEST_F(TrajectoryServiceMp, ClientLearnsTheServiceDiedMidSolve) {
  // kill -9 the service while it solves our request: the client reports it from the service's
  // heartbeat within sim.peer_timeout_s (2 s here), exit code 24, not after its --timeout (120 s).
  const fs::path cfg = dir_ / "config.yaml";
  std::ofstream(cfg) << "version: 1\nsim:\n  peer_timeout_s: 2\n";
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--config", cfg.string()}, env_, dir_ / "service.log");
  std::vector<std::string> argv{ECOFLIGHT_PLAN_CLIENT_EXE, "--config", cfg.string(), "takeoff", "--tf", "22", "-N", "500", "--timeout", "120"};
  Child cl("client", argv, env_, dir_ / "client.log");
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  // Killed once the client knows the service has the request (its acknowledgement arrived): a
  // client whose readers have not matched the service yet has nothing to watch, and only its
  // --timeout bounds the wait (docs/reliability.md).
  while (svc.log().find("solving") == std::string::npos || cl.log().find("accepted by the service") == std::string::npos) {
    ASSERT_LT(Clock::now(), deadline) << "the service never started solving:\n" << svc.log() << "\nclient:\n" << cl.log();
    ASSERT_FALSE(cl.poll().has_value()) << "the client ended before the solve:\n" << cl.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  svc.signal(SIGKILL);
  const auto t_kill = Clock::now();
  const auto code = cl.wait_for(30);
  const double took = std::chrono::duration<double>(Clock::now() - t_kill).count();
  ASSERT_TRUE(code.has_value()) << "the client still waits 30 s after the service died:\n" << cl.log();
  EXPECT_EQ(*code, ecoflight::exit_code::kTrajectoryServiceLost) << cl.log();
  EXPECT_NE(cl.log().find("no reply will come"), std::string::npos) << cl.log();
  EXPECT_LT(took, 2.0 + 5.0);
  std::cout << "service killed mid-solve: the client exited " << *code << " after " << took << " s" << std::endl;
}

/// "key: value" of a client's summary (empty when absent).
std::string summary_value(const std::string& out, const std::string& key) {
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ": ", 0) == 0) return line.substr(key.size() + 2);
  return {};
}

/// Wall time (seconds of the day) of the first service log line containing `text`; -1 if none.
double log_time_s(const std::string& log, const std::string& text) {
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find(text) == std::string::npos || line.size() < 23) continue;
    // 2026-12-15T03:13:06.463 info ...
    return std::stod(line.substr(11, 2)) * 3600 + std::stod(line.substr(14, 2)) * 60 + std::stod(line.substr(17, 6));
  }
  return -1;
}

TEST_F(TrajectoryServiceMp, FiftyConcurrentClientsEachGetTheirOwnCorrectReply) {
  // Issue 9, "a burst": 50 ecoflight-plan-client processes started at once, landing with N = 50 at
  // five horizons. Each must get its own reply (its request id) with the energy and iteration count
  // of the same problem solved in this process. Requests written before the service's reader
  // matched are re-sent until acknowledged, and never solved twice.
  constexpr int kClients = 50;
  std::map<int, trajopt::Solution> ref;
  for (int tf = 20; tf <= 24; ++tf) {
    trajopt::Problem p = trajopt::paper_landing(tf, true);
    p.nodes = 50;
    ref[tf] = offline(p);
    ASSERT_TRUE(ref[tf].success) << tf << ": " << ref[tf].status_text;
  }
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE}, env_, dir_ / "service.log");
  std::vector<std::unique_ptr<Child>> clients;
  const auto t0 = Clock::now();
  for (int i = 0; i < kClients; ++i) {
    const int tf = 20 + i % 5;
    clients.push_back(std::make_unique<Child>(
        "client" + std::to_string(i),
        std::vector<std::string>{ECOFLIGHT_PLAN_CLIENT_EXE, "landing", "-N", "50", "--tf", std::to_string(tf), "--request-id",
                                 std::to_string(7000 + i), "--timeout", "400", "-q"},
        env_, dir_ / ("client" + std::to_string(i) + ".log")));
  }
  int correct = 0;
  unsigned resends = 0;
  double max_round_trip = 0, max_wall = 0;
  for (int i = 0; i < kClients; ++i) {
    auto& c = *clients[static_cast<std::size_t>(i)];
    const auto code = c.wait_for(500);
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string out = c.log();
    ASSERT_TRUE(code.has_value()) << "client " << i << " still runs after 500 s:\n" << out;
    EXPECT_EQ(*code, 0) << "client " << i << ":\n" << out;
    if (*code != 0) continue;
    const trajopt::Solution& r = ref[20 + i % 5];
    EXPECT_EQ(summary_value(out, "request_id"), std::to_string(7000 + i)) << out;
    EXPECT_EQ(summary_value(out, "status"), "OK") << out;
    const double e = std::stod(summary_value(out, "energy_J"));
    EXPECT_NEAR(e, r.energy_J, kEnergyRelTol * r.energy_J) << "client " << i << " got another problem's reply?\n" << out;
    EXPECT_EQ(summary_value(out, "iterations"), std::to_string(r.iterations)) << out;
    EXPECT_EQ(summary_value(out, "nodes"), "50") << out;
    if (std::abs(e - r.energy_J) <= kEnergyRelTol * r.energy_J && summary_value(out, "request_id") == std::to_string(7000 + i)) ++correct;
    resends += static_cast<unsigned>(std::stoul(summary_value(out, "resends")));
    max_round_trip = std::max(max_round_trip, std::stod(summary_value(out, "round_trip_s")));
    max_wall = std::max(max_wall, wall);
  }
  // Each request solved once: 50 solves, whatever the re-sends.
  std::istringstream log(svc.log());
  int solves = 0;
  for (std::string line; std::getline(log, line);) solves += line.find("] solving request") != std::string::npos;
  EXPECT_EQ(solves, kClients) << "a request was solved twice or not at all";
  std::cout << "burst: " << correct << " of " << kClients << " clients got their own correct reply; " << solves << " solves, " << resends
            << " re-sends; slowest request->reply " << max_round_trip << " s, all done " << max_wall << " s after the start" << std::endl;
}

TEST_F(TrajectoryServiceMp, AClientKilledMidSolveDelaysNoLaterReply) {
  // kill -9 a client while its N = 500 request is solved, with a second client's request queued:
  // the second solve starts right after the first reply is written. (With the old wait for every
  // reader's acknowledgement it started 5 s later: the dead client never acknowledged.)
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE}, env_, dir_ / "service.log");
  Child a("client_a", {ECOFLIGHT_PLAN_CLIENT_EXE, "takeoff", "--tf", "22", "-N", "500", "--request-id", "8001", "--timeout", "300", "-q"},
          env_, dir_ / "client_a.log");
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (svc.log().find("solving request 8001") == std::string::npos) {
    ASSERT_LT(Clock::now(), deadline) << "the service never started solving:\n" << svc.log() << "\nclient:\n" << a.log();
    ASSERT_FALSE(a.poll().has_value()) << a.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const ClientRun b0 = [&] {
    Child b("client_b", {ECOFLIGHT_PLAN_CLIENT_EXE, "landing", "-N", "50", "--request-id", "8002", "--timeout", "300", "-q"}, env_,
            dir_ / "client_b.log");
    while (svc.log().find("received request 8002") == std::string::npos) {
      EXPECT_LT(Clock::now(), deadline) << "request 8002 never arrived:\n" << svc.log() << "\n" << b.log();
      if (Clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    a.signal(SIGKILL);  // mid-solve of 8001, with 8002 waiting
    ClientRun r;
    const auto code = b.wait_for(300);
    r.code = code.value_or(-1);
    r.out = b.log();
    return r;
  }();
  ASSERT_EQ(b0.code, 0) << b0.out << "\nservice:\n" << svc.log();
  EXPECT_EQ(summary_value(b0.out, "request_id"), "8002");
  const std::string log = svc.log();
  const double replied_a = log_time_s(log, "request 8001 (vehicle 1): ");
  const double started_b = log_time_s(log, "solving request 8002");
  ASSERT_GE(replied_a, 0) << log;
  ASSERT_GE(started_b, 0) << log;
  const double gap = started_b - replied_a;
  EXPECT_LT(gap, 1.0) << "the reply to the dead client held up the next request:\n" << log;
  std::cout << "client killed mid-solve: the next solve started " << gap << " s after the dead client's reply; the next client's "
            << "request->reply " << summary_value(b0.out, "round_trip_s") << " s" << std::endl;
}

TEST_F(TrajectoryServiceMp, ClientRetriesOnARestartedService) {
  // kill -9 the service mid-solve and start another: a client with --retries learns of the death
  // from the heartbeat (sim.peer_timeout_s = 2 s), waits for the new instance's heartbeat and
  // re-sends; the reply is the one the library gives for the problem.
  const fs::path cfg = dir_ / "config.yaml";
  std::ofstream(cfg) << "version: 1\nsim:\n  peer_timeout_s: 2\n";
  trajopt::Problem p = trajopt::paper_landing(22.0, true);
  p.nodes = 300;
  const trajopt::Solution ref = offline(p);
  ASSERT_TRUE(ref.success) << ref.status_text;
  // The kill must land mid-solve: N = 300 solves in about 0.3 s, so when the test saw the "solving"
  // line too late (a loaded machine) and the first service answered anyway, the case is run again
  // with a new request id (at most 3 tries); it says so.
  for (int run = 0; run < 3; ++run) {
    const std::string id = std::to_string(9001 + run);
    const fs::path rdir = dir_ / ("try" + std::to_string(run));
    fs::create_directories(rdir);
    auto svc = std::make_unique<Child>("service1", std::vector<std::string>{ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--config", cfg.string()},
                                       env_, rdir / "service1.log");
    Child cl("client",
             {ECOFLIGHT_PLAN_CLIENT_EXE, "--config", cfg.string(), "landing", "--tf", "22", "-N", "300", "--request-id", id, "--timeout",
              "120", "--retries", "3", "--retry-backoff", "0.5", "-q"},
             env_, rdir / "client.log");
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    while (svc->log().find("solving request " + id) == std::string::npos) {
      ASSERT_LT(Clock::now(), deadline) << "the service never started solving:\n" << svc->log() << "\nclient:\n" << cl.log();
      ASSERT_FALSE(cl.poll().has_value()) << cl.log();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    svc->signal(SIGKILL);
    ASSERT_TRUE(svc->wait_for(10).has_value());
    const auto t_kill = Clock::now();
    Child svc2("service2", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--config", cfg.string()}, env_, rdir / "service2.log");
    const auto code = cl.wait_for(240);
    const double took = std::chrono::duration<double>(Clock::now() - t_kill).count();
    ASSERT_TRUE(code.has_value()) << cl.log();
    const std::string out = cl.log();
    ASSERT_EQ(*code, 0) << out << "\nservice 2:\n" << svc2.log();
    if (summary_value(out, "retries") == "0" && svc2.log().find("solving request " + id) == std::string::npos) {
      std::cout << "try " << run + 1 << ": the first service answered before the kill landed; again" << std::endl;
      continue;
    }
    // Two correct ways for the request to reach the new instance: the client saw the first one
    // die (heartbeat) and retried, or it had no acknowledgement yet and its idempotent re-send
    // (same id) was taken by the new instance before the death was noticed.
    if (summary_value(out, "retries") == "0") {
      EXPECT_NE(summary_value(out, "resends"), "0") << out;
      std::cout << "the re-send of the unacknowledged request reached the new instance first" << std::endl;
    } else {
      // lost: its heartbeat stopped, or none came within sim.peer_timeout_s of its acknowledgement
      EXPECT_NE(out.find("no reply will come; retry 1 of 3"), std::string::npos) << out;
      EXPECT_EQ(summary_value(out, "retries"), "1") << out;
    }
    EXPECT_EQ(summary_value(out, "request_id"), id) << out;
    const double e = std::stod(summary_value(out, "energy_J"));
    EXPECT_NEAR(e, ref.energy_J, kEnergyRelTol * ref.energy_J) << out;
    EXPECT_NE(svc2.log().find("solving request " + id), std::string::npos) << svc2.log();
    std::cout << "service killed mid-solve and restarted: the client's retry got the reply " << took << " s after the kill (energy " << e
              << " J, library " << ref.energy_J << " J)" << std::endl;
    return;
  }
  FAIL() << "in 3 tries the kill never landed mid-solve";
}

TEST_F(TrajectoryServiceMp, ClientRetriesWhenBusy) {
  // --queue-capacity 1: one request solved, one waiting, a third is refused BUSY. Without --retries
  // that is exit 23; with them the client backs off and is served once the queue has room.
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE, "--queue-capacity", "1"}, env_, dir_ / "service.log");
  // A long first solve (the infeasible 2.57 kg take-off in 22 s on 500 nodes: seconds of Ipopt
  // iterations, exit 22), so that the queue is still full when the last two clients ask.
  Child a("client_a", {ECOFLIGHT_PLAN_CLIENT_EXE, "takeoff", "--tf", "22", "-N", "500", "--request-id", "9101", "--timeout", "300", "-q"},
          env_, dir_ / "client_a.log");
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  auto wait_log = [&](const std::string& text) {
    while (svc.log().find(text) == std::string::npos) {
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  };
  ASSERT_TRUE(wait_log("solving request 9101")) << svc.log();
  // The queued one is as long (it keeps the queue full while the last two clients discover the
  // service; with a short one the queue was sometimes empty again by then and the case skipped).
  Child b("client_b", {ECOFLIGHT_PLAN_CLIENT_EXE, "takeoff", "--tf", "22", "-N", "500", "--request-id", "9102", "--timeout", "300", "-q"},
          env_, dir_ / "client_b.log");
  ASSERT_TRUE(wait_log("received request 9102")) << svc.log();
  Child busy_c("client_busy", {ECOFLIGHT_PLAN_CLIENT_EXE, "landing", "-N", "50", "--request-id", "9103", "--timeout", "60", "-q"}, env_,
               dir_ / "client_busy.log");
  Child retry_c("client_retry",
                {ECOFLIGHT_PLAN_CLIENT_EXE, "landing", "-N", "50", "--request-id", "9104", "--timeout", "60", "--retries", "10",
                 "--retry-backoff", "0.5", "-q"},
                env_, dir_ / "client_retry.log");
  ClientRun busy, c;
  busy.code = busy_c.wait_for(120).value_or(-1);
  busy.out = busy_c.log();
  c.code = retry_c.wait_for(300).value_or(-1);
  c.out = retry_c.log();
  if (svc.log().find("request 9104 (vehicle 1) refused, retryable") == std::string::npos ||
      svc.log().find("request 9103 (vehicle 1) refused, retryable") == std::string::npos)
    GTEST_SKIP() << "the first solves ended before the last clients asked: no full queue to be refused by:\n" << svc.log();
  EXPECT_EQ(busy.code, ecoflight::exit_code::kTrajectoryBusy) << busy.out;
  EXPECT_NE(busy.out.find("service busy"), std::string::npos) << busy.out;
  ASSERT_EQ(c.code, 0) << c.out << "\nservice:\n" << svc.log();
  EXPECT_NE(c.out.find("service busy"), std::string::npos) << c.out;
  EXPECT_GE(std::stoi(summary_value(c.out, "retries")), 1) << c.out;
  EXPECT_EQ(summary_value(c.out, "request_id"), "9104");
  EXPECT_EQ(a.wait_for(300).value_or(-1), ecoflight::exit_code::kTrajectoryFailed) << a.log();
  EXPECT_EQ(b.wait_for(300).value_or(-1), ecoflight::exit_code::kTrajectoryFailed) << b.log();
  std::cout << "busy: exit " << busy.code << " without --retries; with them served after " << summary_value(c.out, "retries")
            << " retries, " << summary_value(c.out, "total_s") << " s" << std::endl;
}

TEST_F(TrajectoryServiceMp, ClientTimesOutWithoutService) {
  const ClientRun c = client({"landing", "-N", "60", "--timeout", "1", "-q"}, "client_alone", 30);
  EXPECT_EQ(c.code, 20) << c.out;
  EXPECT_NE(c.out.find("no trajectory optimizer"), std::string::npos) << c.out;
}

/// A 500-node reply (the paper's N: 500 x 21 doubles, about 84 KB of payload, more than one UDP
/// datagram) reaches both the test participant and the client. `udp`: UDPv4-only profile (Fast DDS
/// fragments the sample), else the default transports (shared memory between local processes).
void large_reply(TrajectoryServiceMp& t, bool udp) {
  if (udp) ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", ECOFLIGHT_UDP_PROFILE, 1);
  struct Unset {
    bool on;
    ~Unset() {
      if (on) ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    }
  } unset{udp};
  edds::Settings s;
  s.domain_id = t.domain_;
  s.topic_prefix = t.prefix_;
  s.vehicle_id = 1;
  Peer peer(s);
  Child svc("service", {ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE}, t.env_, t.dir_ / "service.log");
  ASSERT_TRUE(peer.wait_running(30)) << "no RUNNING status within 30 s:\n" << svc.log();
  const std::string h = "1145.0746";  // hover speed of the 2.57 kg drone
  const fs::path csv = t.dir_ / "hop500.csv";
  const ClientRun c = t.client({"custom", "--x0", "0,0,10,0,0,0,0,0,0,0,0,0," + h + "," + h + "," + h + "," + h, "--xf",
                                "5,0,10,0,0,0,free,free,free,free,free,free,free,free,free,free", "--tf", "5", "-N", "500",
                                "--request-id", "6001", "--timeout", "60", "-q", "-o", csv.string()},
                               udp ? "client_udp" : "client_shm", 90);
  ASSERT_EQ(c.code, 0) << c.out << "\nservice:\n" << svc.log();
  EXPECT_NE(c.out.find("nodes: 500"), std::string::npos) << c.out;
  const trajopt::Solution back = trajopt::read_csv(csv.string());
  ASSERT_EQ(back.t_s.size(), 500u);
  EXPECT_DOUBLE_EQ(back.t_s.back(), 5.0);
  EXPECT_NEAR(back.x.back()[sx::X], 5.0, 1e-6);
  const auto r = peer.wait_reply(6001, 10);  // the test participant got the same 84 KB sample
  ASSERT_TRUE(r) << "the test participant did not receive the 500-node reply";
  ASSERT_EQ(r->states().size(), 500u);
  ASSERT_EQ(r->controls().size(), 500u);
  EXPECT_EQ(r->states()[250][0], back.x[250][sx::X]);
  std::cout << (udp ? "UDP" : "shared memory") << ": 500-node reply via client in " << c.wall_s << " s wall (solve "
            << r->solve_time_s() << " s, " << r->iterations() << " iterations)" << std::endl;
  svc.signal(SIGTERM);
  const auto code = svc.wait_for(30);
  ASSERT_TRUE(code) << "service did not stop within 30 s";
  EXPECT_EQ(*code, 0) << svc.log();
}

TEST_F(TrajectoryServiceMp, LargeReplySharedMemory) { large_reply(*this, false); }
// Fast DDS reads FASTRTPS_DEFAULT_PROFILES_FILE once per process: this case needs to create the
// process' first participant, which it does under ctest (one process per case).
TEST_F(TrajectoryServiceMp, LargeReplyUdpFragmented) {
  if (g_participants > 0) GTEST_SKIP() << "needs its own process (run it alone, as ctest does)";
  large_reply(*this, true);
}

}  // namespace
