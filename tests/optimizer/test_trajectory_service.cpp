// TrajectoryService (validation, solve -> reply) and RequestQueue (FIFO, one at a time, refusal,
// stop) without DDS.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "client_exit.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"

namespace {

using namespace ecoflight;
using namespace ecoflight::trajopt;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Config quiet_config() { return default_config(); }

/// A 5 m hop at 10 m altitude in 5 s, N = 30 (the ecoflight-plan CLI test's problem): fast.
ServiceRequest hop(std::uint64_t id, std::int64_t nodes = 30) {
  const double hover = Vehicle::from(default_config().params).d.hover_speed_radps;
  ServiceRequest r;
  r.vehicle_id = 7;
  r.sim_time_ns = 123;
  r.step = 4;
  r.request_id = id;
  r.x0.assign(16, 0.0);
  r.x0[sx::Z] = 10.0;
  for (int i = sx::W1; i <= sx::W4; ++i) r.x0[static_cast<std::size_t>(i)] = hover;
  r.xf.assign(16, 0.0);
  r.xf[sx::X] = 5.0;
  r.xf[sx::Z] = 10.0;
  r.xf_free.assign(16, true);
  for (int i : {sx::X, sx::Y, sx::Z, sx::VX, sx::VY, sx::VZ}) r.xf_free[static_cast<std::size_t>(i)] = false;
  r.tf_s = 5.0;
  r.nodes = nodes;
  return r;
}

struct Case {
  const char* what;
  std::function<void(ServiceRequest&)> edit;
  const char* reason_has;
};

TEST(TrajectoryService, ValidRequestPasses) {
  const TrajectoryService svc(quiet_config());
  EXPECT_EQ(svc.validate(hop(1)), std::nullopt);
  auto r = hop(1);
  r.xf[sx::Z] = kNaN;  // free entries are ignored, whatever they hold
  r.xf[sx::W1] = -kInf;
  r.xf_free[sx::Z] = r.xf_free[sx::W1] = true;
  EXPECT_EQ(svc.validate(r), std::nullopt);
  r.nodes = 3;
  EXPECT_EQ(svc.validate(r), std::nullopt);
  r.nodes = 20000;
  EXPECT_EQ(svc.validate(r), std::nullopt);
  r.x0[sx::PHI] = M_PI / 10;  // on the bound is inside
  EXPECT_EQ(svc.validate(r), std::nullopt);
}

TEST(TrajectoryService, EveryBadRequestClassIsRejectedWithAReason) {
  const TrajectoryService svc(quiet_config());
  const double w_max = svc.config().params.motor.max_speed_radps;
  const std::vector<Case> cases = {
      {"NaN in x0", [](ServiceRequest& r) { r.x0[sx::VX] = kNaN; }, "x0[3] (vx) is not finite"},
      {"inf in x0", [](ServiceRequest& r) { r.x0[sx::Z] = kInf; }, "x0[2] (z) is not finite"},
      {"NaN in fixed xf", [](ServiceRequest& r) { r.xf[sx::X] = kNaN; }, "xf[0] (x) is not finite"},
      {"inf in fixed xf", [](ServiceRequest& r) { r.xf[sx::VZ] = -kInf; }, "xf[5] (vz) is not finite"},
      {"NaN tf", [](ServiceRequest& r) { r.tf_s = kNaN; }, "tf_s is not finite"},
      {"inf tf", [](ServiceRequest& r) { r.tf_s = kInf; }, "tf_s is not finite"},
      {"NaN mass", [](ServiceRequest& r) { r.mass_override_kg = kNaN; }, "mass_override_kg is not finite"},
      {"NaN k", [](ServiceRequest& r) { r.incentive_decay_rate_pm2 = kNaN; }, "incentive_decay_rate_pm2 is not finite"},
      {"NaN destination with incentive", [](ServiceRequest& r) { r.landing_incentive = true, r.destination_m[1] = kNaN; },
       "destination_m[1] is not finite"},
      {"x0 too short", [](ServiceRequest& r) { r.x0.resize(15); }, "x0 has 15 entries, expected 16"},
      {"xf too long", [](ServiceRequest& r) { r.xf.resize(17); }, "xf has 17 entries, expected 16"},
      {"xf_free empty", [](ServiceRequest& r) { r.xf_free.clear(); }, "xf_free has 0 entries, expected 16"},
      {"tf = 0", [](ServiceRequest& r) { r.tf_s = 0.0; }, "tf_s must be > 0"},
      {"tf < 0", [](ServiceRequest& r) { r.tf_s = -3.0; }, "tf_s must be > 0, got -3"},
      {"N = 2", [](ServiceRequest& r) { r.nodes = 2; }, "nodes must be in [3, 20000], got 2"},
      {"N = 0", [](ServiceRequest& r) { r.nodes = 0; }, "nodes must be in [3, 20000], got 0"},
      {"N = 20001", [](ServiceRequest& r) { r.nodes = 20001; }, "nodes must be in [3, 20000], got 20001"},
      {"x0 motor above omega_max", [=](ServiceRequest& r) { r.x0[sx::W3] = w_max + 1.0; }, "x0: motor speed w3"},
      {"x0 motor negative", [](ServiceRequest& r) { r.x0[sx::W1] = -1.0; }, "x0: motor speed w1 = -1"},
      {"xf motor above omega_max", [=](ServiceRequest& r) { r.xf_free[sx::W4] = false, r.xf[sx::W4] = w_max * 1.01; },
       "xf: motor speed w4"},
      {"x0 phi beyond pi/10", [](ServiceRequest& r) { r.x0[sx::PHI] = 0.32; }, "x0: |phi| = 0.32 rad > max tilt"},
      {"x0 theta beyond -pi/10", [](ServiceRequest& r) { r.x0[sx::THETA] = -0.4; }, "x0: |theta| = 0.4 rad > max tilt"},
      {"xf theta beyond pi/10", [](ServiceRequest& r) { r.xf_free[sx::THETA] = false, r.xf[sx::THETA] = 0.5; },
       "xf: |theta| = 0.5 rad"},
      {"x0 below ground", [](ServiceRequest& r) { r.x0[sx::Z] = -0.1; }, "x0: z = -0.1 m is below the ground"},
      {"xf below ground", [](ServiceRequest& r) { r.xf[sx::Z] = -2.0; }, "xf: z = -2 m is below the ground"},
      {"mass leaves no body", [](ServiceRequest& r) { r.mass_override_kg = 0.1; }, "leaves no positive body mass"},
      {"negative warm offset", [](ServiceRequest& r) { r.warm_start_offset_s = -1.0; }, "warm_start_offset_s must be finite and >= 0"},
      {"NaN warm offset", [](ServiceRequest& r) { r.warm_start_offset_s = kNaN; }, "warm_start_offset_s must be finite and >= 0"},
      {"NaN wind", [](ServiceRequest& r) { r.wind_mps[1] = kNaN; }, "wind_mps[1] must be finite"},
      {"wind beyond 40 m/s", [](ServiceRequest& r) { r.wind_mps[0] = -41.0; }, "wind_mps[0] must be finite and within +-40 m/s, got -41"},
      {"NaN motor window", [](ServiceRequest& r) { r.motor_windows = {{1.0, kNaN, 5.0}}; }, "motor_speed_windows[0]: start, end and bound must be finite"},
      {"motor window ends before it starts", [](ServiceRequest& r) { r.motor_windows = {{0.5, 0.5, 1.0}, {2.0, 1.0, 5.0}}; },
       "motor_speed_windows[1]: needs 0 <= start <= end, got 2 .. 1"},
      {"negative motor window bound", [](ServiceRequest& r) { r.motor_windows = {{1.0, 2.0, -1.0}}; }, "the bound must be >= 0 rad/s, got -1"},
      {"nine motor windows", [](ServiceRequest& r) { r.motor_windows.assign(9, MotorSpeedWindow{1.0, 2.0, 5.0}); },
       "motor_speed_windows has 9 entries, at most 8"},
  };
  for (const auto& c : cases) {
    auto r = hop(42);
    c.edit(r);
    const auto why = svc.validate(r);
    ASSERT_TRUE(why.has_value()) << c.what << " was accepted";
    EXPECT_NE(why->find(c.reason_has), std::string::npos) << c.what << ": reason '" << *why << "' lacks '" << c.reason_has << "'";
    const ServiceReply rep = svc.handle(r);
    EXPECT_EQ(rep.status, ReplyStatus::InvalidRequest) << c.what;
    EXPECT_EQ(rep.reason, *why) << c.what;
    EXPECT_EQ(rep.request_id, 42u);
    EXPECT_EQ(rep.vehicle_id, 7u);
    EXPECT_TRUE(rep.node_times_s.empty() && rep.states.empty() && rep.controls.empty()) << c.what;
  }
}

TEST(TrajectoryService, SolvesAndFillsTheReplyLikeTheCore) {
  const TrajectoryService svc(quiet_config());
  std::vector<ServiceProgress> progress;
  const ServiceRequest req = hop(9, 30);
  const ServiceReply r = svc.handle(req, [&](const ServiceProgress& p) { progress.push_back(p); });
  ASSERT_EQ(r.status, ReplyStatus::Ok) << r.reason;
  EXPECT_EQ(r.reason, "Solve_Succeeded");
  EXPECT_EQ(r.request_id, 9u);
  EXPECT_EQ(r.vehicle_id, 7u);
  EXPECT_EQ(r.sim_time_ns, 123);
  EXPECT_EQ(r.step, 4u);
  ASSERT_EQ(r.node_times_s.size(), 30u);
  ASSERT_EQ(r.states.size(), 30u);
  ASSERT_EQ(r.controls.size(), 30u);
  EXPECT_DOUBLE_EQ(r.node_times_s.front(), 0.0);
  EXPECT_DOUBLE_EQ(r.node_times_s.back(), 5.0);
  EXPECT_NEAR(r.states.back()[sx::X], 5.0, 1e-6);
  EXPECT_GT(r.iterations, 0u);
  EXPECT_GT(r.solve_time_s, 0.0);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.front().request_id, 9u);
  EXPECT_EQ(progress.back().iteration, static_cast<int>(r.iterations));
  // The same problem through the core directly: identical result.
  const Config cfg = svc.config_of(req);
  const TrajectoryOptimizer opt(Vehicle::from(cfg.params), cfg.optimizer);
  const Solution s = opt.solve(svc.problem_of(req));
  ASSERT_TRUE(s.success);
  EXPECT_DOUBLE_EQ(r.energy_J, s.energy_J);
  EXPECT_EQ(r.iterations, static_cast<std::uint32_t>(s.iterations));
  EXPECT_GT(r.energy_J, 1000.0);  // 5 s of hovering is several kJ
  // to_solution + write_csv path sees the same numbers.
  const Solution back = to_solution(r);
  ASSERT_EQ(back.x.size(), 30u);
  EXPECT_EQ(back.x[10], s.x[10]);
  EXPECT_EQ(back.u[10], s.u[10]);
}

TEST(TrajectoryService, MassAndIncentiveOverridesReachTheProblem) {
  const TrajectoryService svc(quiet_config());
  auto r = hop(1);
  r.mass_override_kg = 1.631;
  r.incentive_decay_rate_pm2 = 5.0;
  r.landing_incentive = true;
  r.destination_m = {5.0, 0.0, 10.0};
  const Config c = svc.config_of(r);
  EXPECT_NEAR(Vehicle::from(c.params).d.mass_kg, 1.631, 1e-12);
  EXPECT_EQ(c.params.landing.incentive_decay_rate_pm2, 5.0);
  const Problem p = svc.problem_of(r);
  EXPECT_TRUE(p.landing_incentive);
  EXPECT_EQ(p.destination_m, Eigen::Vector3d(5.0, 0.0, 10.0));
  EXPECT_TRUE(std::isnan(p.xf[sx::PHI]));  // free
  EXPECT_EQ(p.xf[sx::X], 5.0);
  EXPECT_EQ(p.nodes, 30);
  // Unset overrides keep the config.
  const Config d = svc.config_of(hop(1));
  EXPECT_EQ(d.params.drone.body.mass_kg, svc.config().params.drone.body.mass_kg);
}

// The wind a request names reaches the dynamics: the hop into a 3 m/s headwind pitches into it and
// costs more than in calm air (drag on the air-relative velocity), and calm air is the paper's.
TEST(TrajectoryService, TheRequestsWindReachesTheDynamics) {
  const TrajectoryService svc(quiet_config());
  auto calm = hop(1), head = hop(2);
  head.wind_mps = {-3.0, 0.0, 0.0};
  EXPECT_EQ(svc.problem_of(calm).wind_mps, Eigen::Vector3d::Zero());
  EXPECT_EQ(svc.problem_of(head).wind_mps, Eigen::Vector3d(-3.0, 0.0, 0.0));
  const ServiceReply a = svc.handle(calm), b = svc.handle(head);
  ASSERT_EQ(a.status, ReplyStatus::Ok) << a.reason;
  ASSERT_EQ(b.status, ReplyStatus::Ok) << b.reason;
  EXPECT_GT(b.energy_J, a.energy_J);
  // Holding position at the end against the wind takes a pitch into it (theta > 0 pushes +x here).
  EXPECT_GT(b.states.back()[sx::THETA], a.states.back()[sx::THETA] + 0.005);
}

TEST(TrajectoryService, MotorWindowsAndMultiStartReachTheOptimizer) {
  const TrajectoryService svc(quiet_config());
  const double hover = Vehicle::from(default_config().params).d.hover_speed_radps;
  // A window at 80 % of the hover speed over 2-2.5 s of the hop: every node there obeys it.
  auto bounded = hop(3);
  bounded.motor_windows = {{2.0, 2.5, 0.8 * hover}};
  EXPECT_EQ(svc.problem_of(bounded).motor_windows.size(), 1u);
  const ServiceReply a = svc.handle(hop(1)), b = svc.handle(bounded);
  ASSERT_EQ(a.status, ReplyStatus::Ok) << a.reason;
  ASSERT_EQ(b.status, ReplyStatus::Ok) << b.reason;
  int inside = 0;
  for (std::size_t k = 0; k < b.node_times_s.size(); ++k)
    if (b.node_times_s[k] >= 2.0 && b.node_times_s[k] <= 2.5)
      for (int i = sx::W1; i <= sx::W4; ++i) {
        ++inside;
        EXPECT_LE(b.states[k][static_cast<std::size_t>(i)], 0.8 * hover + 1e-6) << "t = " << b.node_times_s[k];
      }
  EXPECT_GT(inside, 0);
  EXPECT_GT(b.energy_J, a.energy_J);
  // A window over t = 0, where x0's motors hover, is the request's fault, and the reply says so.
  auto at_start = hop(4);
  at_start.motor_windows = {{0.0, 1.0, 0.5 * hover}};
  const ServiceReply c = svc.handle(at_start);
  EXPECT_EQ(c.status, ReplyStatus::InvalidRequest);
  EXPECT_NE(c.reason.find("covers t = 0"), std::string::npos) << c.reason;
  // Multi-start: the hop is no descent, so three starts; the reply is the best of them and says so.
  auto multi = hop(5);
  multi.multi_start = true;
  const ServiceReply m = svc.handle(multi);
  ASSERT_EQ(m.status, ReplyStatus::Ok) << m.reason;
  ASSERT_EQ(m.starts.size(), 3u);
  EXPECT_EQ(m.starts[0].name, "coarse");
  ASSERT_GE(m.best_start, 0);
  double lowest = 1e18;
  int iterations = 0;
  for (const StartOutcome& o : m.starts) {
    if (o.success) lowest = std::min(lowest, o.energy_J);
    iterations += o.iterations;
  }
  EXPECT_EQ(m.energy_J, lowest);
  EXPECT_EQ(m.energy_J, m.starts[static_cast<std::size_t>(m.best_start)].energy_J);
  EXPECT_EQ(static_cast<int>(m.iterations), iterations);
  EXPECT_NE(m.reason.find("multi-start: best of 3 starts"), std::string::npos) << m.reason;
  EXPECT_TRUE(svc.handle(hop(6)).starts.empty());
}

TEST(TrajectoryService, AWarmStartFromAKeptSolutionConvergesToTheColdOptimumInFewerIterations) {
  const TrajectoryService svc(quiet_config());
  // The paper's landing: a probe on 100 nodes, then the full solve on 500 from it (the mission's
  // grids: mission.tf_search_nodes, optimizer.nodes), against the cold solve (its coarse start
  // on 125 nodes included).
  auto landing = [](std::uint64_t id, std::int64_t nodes) {
    const Problem p = paper_landing();
    ServiceRequest r;
    r.vehicle_id = 7;
    r.request_id = id;
    r.x0.assign(p.x0.data(), p.x0.data() + 16);
    r.xf_free.assign(16, false);
    r.xf.assign(16, 0.0);
    for (int i = 0; i < 16; ++i) {
      const auto k = static_cast<std::size_t>(i);
      r.xf_free[k] = std::isnan(p.xf[i]);
      r.xf[k] = r.xf_free[k] ? 0.0 : p.xf[i];
    }
    r.tf_s = p.tf_s;
    r.nodes = nodes;
    r.landing_incentive = true;
    r.destination_m = {p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]};  // eq. (17): the pad
    return r;
  };
  const ServiceReply probe = svc.handle(landing(1, 100));
  ASSERT_EQ(probe.status, ReplyStatus::Ok) << probe.reason;
  EXPECT_TRUE(svc.holds_solution(7, 1));
  EXPECT_FALSE(svc.holds_solution(8, 1));  // per vehicle
  const ServiceReply cold = svc.handle(landing(2, 500));
  ASSERT_EQ(cold.status, ReplyStatus::Ok) << cold.reason;
  auto w = landing(3, 500);
  w.warm_start_request_id = 1;
  const ServiceReply warm = svc.handle(w);
  ASSERT_EQ(warm.status, ReplyStatus::Ok) << warm.reason;
  EXPECT_EQ(warm.reason, "Solve_Succeeded (warm start from request 1 at +0 s)");
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_NEAR(warm.energy_J, cold.energy_J, 1e-6 * cold.energy_J);  // the same optimum, to Ipopt's tolerance
  // An id the service does not hold (never solved, another vehicle's, or lost with a restart) is a
  // cold solve, and the reason says so: the request is answered, not refused.
  auto unknown = landing(4, 500);
  unknown.warm_start_request_id = 999;
  const ServiceReply u = svc.handle(unknown);
  ASSERT_EQ(u.status, ReplyStatus::Ok);
  EXPECT_EQ(u.reason, "Solve_Succeeded (warm start from request 999 not held: solved cold)");
  EXPECT_EQ(u.iterations, cold.iterations);
  EXPECT_DOUBLE_EQ(u.energy_J, cold.energy_J);
}

TEST(TrajectoryService, AnIterationBudgetEndsTheSolveAndOnlySuccessfulSolutionsAreKept) {
  const TrajectoryService svc(quiet_config());
  auto r = hop(1, 30);
  r.max_iterations = 3;
  EXPECT_EQ(svc.config_of(r).optimizer.ipopt.max_iter, 3);
  const ServiceReply capped = svc.handle(r);
  EXPECT_EQ(capped.status, ReplyStatus::MaxIterations);
  EXPECT_EQ(capped.iterations, 3u);
  EXPECT_FALSE(svc.holds_solution(7, 1));
  r.max_iterations = 1u << 31;  // above the config's: the config's stays
  EXPECT_EQ(svc.config_of(r).optimizer.ipopt.max_iter, svc.config().optimizer.ipopt.max_iter);
  // The newest kWarmStartsKept successful solutions are held; older ones are forgotten.
  for (std::uint64_t id = 10; id < 10 + TrajectoryService::kWarmStartsKept + 1; ++id) ASSERT_EQ(svc.handle(hop(id, 10)).status, ReplyStatus::Ok);
  EXPECT_FALSE(svc.holds_solution(7, 10));
  for (std::uint64_t id = 11; id < 11 + TrajectoryService::kWarmStartsKept; ++id) EXPECT_TRUE(svc.holds_solution(7, id)) << id;
}

TEST(TrajectoryService, BadOptimizerConfigIsAConfigError) {
  Config c = default_config();
  c.optimizer.ipopt.options = "no_such_option=1";
  EXPECT_THROW(TrajectoryService{c}, ConfigError);
}

// ------------------------------------------------------------------------------------ queue

struct Recorder {
  std::mutex m;
  std::condition_variable cv;
  std::vector<ServiceReply> replies;
  std::vector<std::uint64_t> started;
  void add(const ServiceReply& r) {
    std::lock_guard l(m);
    replies.push_back(r);
    cv.notify_all();
  }
  bool wait(std::size_t n, double timeout_s) {
    std::unique_lock l(m);
    return cv.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return replies.size() >= n; });
  }
};

TEST(RequestQueue, SolvesInArrivalOrderOneAtATime) {
  const TrajectoryService svc(quiet_config());
  Recorder rec;
  std::atomic<int> active{0}, max_active{0};
  std::mutex pm;
  std::vector<std::uint64_t> progress_ids;  // request of every progress event, in order
  RequestQueue q(
      svc,
      [&](const ServiceReply& r) {
        rec.add(r);
        --active;
      },
      [&](const ServiceProgress& p) {
        std::lock_guard l(pm);
        progress_ids.push_back(p.request_id);
      },
      [&](const ServiceRequest* r, std::size_t) {
        if (!r) return;
        max_active = std::max(max_active.load(), ++active);
        std::lock_guard l(rec.m);
        rec.started.push_back(r->request_id);
      });
  auto bad = hop(2);
  bad.tf_s = -1.0;
  ASSERT_TRUE(q.submit(hop(1)));
  ASSERT_TRUE(q.submit(bad));
  ASSERT_TRUE(q.submit(hop(3, 25)));
  ASSERT_TRUE(rec.wait(3, 120)) << "3 replies within 120 s";
  ASSERT_TRUE(q.wait_idle(10));
  EXPECT_EQ(q.answered(), 3u);
  EXPECT_EQ(q.waiting(), 0u);
  ASSERT_EQ(rec.replies.size(), 3u);
  EXPECT_EQ(rec.replies[0].request_id, 1u);
  EXPECT_EQ(rec.replies[0].status, ReplyStatus::Ok) << rec.replies[0].reason;
  EXPECT_EQ(rec.replies[1].request_id, 2u);
  EXPECT_EQ(rec.replies[1].status, ReplyStatus::InvalidRequest);
  EXPECT_EQ(rec.replies[2].request_id, 3u);
  EXPECT_EQ(rec.replies[2].status, ReplyStatus::Ok) << rec.replies[2].reason;
  EXPECT_EQ(rec.replies[2].node_times_s.size(), 25u);
  EXPECT_EQ(rec.started, (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(max_active.load(), 1) << "two requests were solved at once";
  // Progress of request 3 never precedes progress of request 1.
  std::lock_guard l(pm);
  ASSERT_FALSE(progress_ids.empty());
  EXPECT_TRUE(std::is_sorted(progress_ids.begin(), progress_ids.end()));
  EXPECT_EQ(progress_ids.front(), 1u);
  EXPECT_EQ(progress_ids.back(), 3u);
}

TEST(RequestQueue, RefusesBeyondCapacityAndAnswersWaitingRequestsOnStop) {
  const TrajectoryService svc(quiet_config());
  Recorder rec;
  // The first request's first progress event blocks the worker until `release`, so the queue's
  // state is known exactly while the test submits.
  std::mutex gm;
  std::condition_variable gcv;
  bool in_solve = false, release = false;
  auto q = std::make_unique<RequestQueue>(
      svc, [&](const ServiceReply& r) { rec.add(r); },
      [&](const ServiceProgress& p) {
        if (p.request_id != 1) return;
        std::unique_lock l(gm);
        in_solve = true;
        gcv.notify_all();
        gcv.wait(l, [&] { return release; });
      },
      RequestQueue::StateFn{}, /*capacity=*/1);
  ASSERT_TRUE(q->submit(hop(1)));
  {
    std::unique_lock l(gm);
    ASSERT_TRUE(gcv.wait_for(l, std::chrono::seconds(30), [&] { return in_solve; })) << "request 1 did not start";
  }
  ASSERT_TRUE(q->submit(hop(2)));   // waits
  EXPECT_EQ(q->waiting(), 1u);
  EXPECT_FALSE(q->submit(hop(3)));  // queue full: answered at once
  ASSERT_TRUE(rec.wait(1, 1));
  EXPECT_EQ(rec.replies[0].request_id, 3u);
  EXPECT_EQ(rec.replies[0].status, ReplyStatus::Busy);  // the service's state, not the request's fault (issue 9)
  EXPECT_NE(rec.replies[0].reason.find("queue full"), std::string::npos) << rec.replies[0].reason;

  std::thread stopper([&] { q->stop(); });
  // Once stop() has begun, submissions are refused as "service stopping".
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  bool stopping = false;
  for (std::uint64_t id = 100; !stopping && std::chrono::steady_clock::now() < deadline; ++id) {
    EXPECT_FALSE(q->submit(hop(id)));
    std::lock_guard l(rec.m);
    stopping = rec.replies.back().reason == "service stopping";
    EXPECT_EQ(rec.replies.back().status, ReplyStatus::Busy) << rec.replies.back().reason;
    if (!stopping) std::this_thread::yield();
  }
  ASSERT_TRUE(stopping);
  {
    std::lock_guard l(gm);
    release = true;
  }
  gcv.notify_all();
  stopper.join();
  // Request 1 finished normally, request 2 (waiting) was answered, not dropped.
  std::lock_guard l(rec.m);
  ASSERT_GE(rec.replies.size(), 4u);
  const auto& r1 = rec.replies[rec.replies.size() - 2];
  const auto& r2 = rec.replies.back();
  EXPECT_EQ(r1.request_id, 1u);
  EXPECT_EQ(r1.status, ReplyStatus::Ok) << r1.reason;
  EXPECT_EQ(r2.request_id, 2u);
  EXPECT_EQ(r2.status, ReplyStatus::Busy);
  EXPECT_EQ(r2.reason, "service stopping");
}

TEST(TrajectoryService, ParseStateList) {
  QuadState<double> x;
  std::string err;
  EXPECT_TRUE(parse_state_list("1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,free", x, err)) << err;
  EXPECT_EQ(x[0], 1.0);
  EXPECT_TRUE(std::isnan(x[15]));
  EXPECT_FALSE(parse_state_list("1,2,3", x, err));
  EXPECT_NE(err.find("got 3"), std::string::npos);
  EXPECT_FALSE(parse_state_list("1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,abc", x, err));
  EXPECT_NE(err.find("abc"), std::string::npos);
}

// Issue 9: a client re-sends its request until acknowledged; the service solves each (client,
// request id) once. Two clients may use the same id; a BUSY refusal is not remembered (a re-send
// after the back-off is queued), and the oldest answers are forgotten beyond the limit.
TEST(RequestLedger, EachClientsRequestIdIsSolvedOnceReSendsAreRecognised) {
  RequestLedger ledger(2);
  auto req = [](std::uint8_t client, std::uint64_t id) {
    ServiceRequest r;
    r.request_id = id;
    r.has_correlation_token = true;
    r.correlation_token.fill(client);
    r.correlation_token[20] = static_cast<std::uint8_t>(id);  // the sequence number differs per sample: not part of the key
    return r;
  };
  auto answer = [](const ServiceRequest& r, ReplyStatus st) {
    ServiceReply out;
    out.request_id = r.request_id;
    out.correlation_token = r.correlation_token;
    out.has_correlation_token = true;
    out.status = st;
    out.energy_J = 42.0;
    return out;
  };
  using Seen = RequestLedger::Seen;
  const ServiceRequest a1 = req(1, 7);
  EXPECT_EQ(ledger.receive(a1), Seen::New);
  ServiceRequest a1_again = a1;
  a1_again.correlation_token[20] = 99;  // a re-send is a new sample of the same writer
  EXPECT_EQ(ledger.receive(a1_again), Seen::Pending);
  EXPECT_EQ(ledger.receive(req(2, 7)), Seen::New);  // another client, same id
  ledger.answered(answer(a1, ReplyStatus::Ok));
  EXPECT_EQ(ledger.receive(a1_again), Seen::Answered);
  ASSERT_TRUE(ledger.reply_of(a1_again).has_value());
  EXPECT_EQ(ledger.reply_of(a1_again)->energy_J, 42.0);
  // BUSY: forgotten, so that the retry is queued.
  const ServiceRequest b = req(3, 8);
  EXPECT_EQ(ledger.receive(b), Seen::New);
  ledger.answered(answer(b, ReplyStatus::Busy));
  EXPECT_EQ(ledger.receive(b), Seen::New);
  // Kept answers are bounded (2 here): the oldest goes first.
  ledger.answered(answer(b, ReplyStatus::Infeasible));
  ledger.answered(answer(req(2, 7), ReplyStatus::Ok));
  EXPECT_EQ(ledger.receive(a1), Seen::New);
  EXPECT_EQ(ledger.receive(b), Seen::Answered);
}

// Issue 9: ecoflight-plan-client's exit code says whose fault a refusal is. The request's (21) and
// the service's state (23, retry later) differ; a solve without success is 22.
TEST(PlanClient, ExitCodeOfEachReplyStatus) {
  EXPECT_EQ(client_exit_code(ReplyStatus::Ok), exit_code::kOk);
  EXPECT_EQ(client_exit_code(ReplyStatus::InvalidRequest), exit_code::kTrajectoryInvalid);
  EXPECT_EQ(client_exit_code(ReplyStatus::Busy), exit_code::kTrajectoryBusy);
  EXPECT_EQ(client_exit_code(ReplyStatus::MaxIterations), exit_code::kTrajectoryFailed);
  EXPECT_EQ(client_exit_code(ReplyStatus::Infeasible), exit_code::kTrajectoryFailed);
  EXPECT_EQ(client_exit_code(ReplyStatus::Error), exit_code::kTrajectoryFailed);
  EXPECT_EQ(client_exit_code(static_cast<ReplyStatus>(99)), exit_code::kTrajectoryFailed);  // a newer service's status
  EXPECT_STREQ(to_string(ReplyStatus::Busy), "BUSY");
}

}  // namespace
