// The plant's step loop without DDS: the decision procedure (Master) with injected time, the
// real-time schedule (Pacer), and the threaded loop (StepLoop) driven by fake participants.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "ecoflight/lockstep.hpp"

namespace ecoflight::lockstep {
namespace {

using namespace std::chrono_literals;

Timing fast_timing() {
  Timing t;
  t.step_timeout_s = 0.5;
  t.startup_timeout_s = 1.0;
  t.resend_s = 0.05;
  t.busy_timeout_s = 3.0;
  t.liveliness_timeout_s = 0.4;
  t.rejoin_timeout_s = 1.0;
  return t;
}

TEST(LockstepMaster, ResendIntervalDoublesUpToItsMaximumAndStartsAgainAtTheNextStep) {
  Timing t = fast_timing();
  t.resend_s = 0.005;
  t.resend_max_s = 0.02;
  Master m(t);
  m.gate().add("monitor", 1);
  const auto t0 = Clock::now();
  m.begin(0, t0);
  EXPECT_EQ(m.poll(t0 + 4ms).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 5ms).kind, Master::Decision::Resend);   // 5 ms
  EXPECT_EQ(m.poll(t0 + 14ms).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 15ms).kind, Master::Decision::Resend);  // +10
  EXPECT_EQ(m.poll(t0 + 34ms).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 35ms).kind, Master::Decision::Resend);  // +20, the maximum
  EXPECT_EQ(m.poll(t0 + 54ms).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 55ms).kind, Master::Decision::Resend);  // +20
  m.report("monitor", 0);
  EXPECT_EQ(m.poll(t0 + 56ms).kind, Master::Decision::Advance);
  // The next step starts at resend_s again.
  m.begin(1, t0 + 60ms);
  EXPECT_EQ(m.poll(t0 + 64ms).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 65ms).kind, Master::Decision::Resend);
}

TEST(LockstepMaster, AdvancesWhenEveryDueParticipantAnsweredAndTheExtrasHold) {
  Master m(fast_timing());
  m.gate().add("monitor", 1);
  m.gate().add("regulator", 5);
  const auto t0 = Clock::now();
  m.begin(0, t0);
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Wait);
  m.report("monitor", 0);
  const auto d = m.poll(t0);
  EXPECT_EQ(d.kind, Master::Decision::Wait);
  ASSERT_EQ(d.missing.size(), 1u);
  EXPECT_EQ(d.missing[0], "regulator");
  m.report("regulator", 0);
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Advance);
  EXPECT_EQ(m.poll(t0, {"trajectory reply to request 7"}).kind, Master::Decision::Wait);
  // Step 1: only the monitor is due.
  m.begin(1, t0);
  m.report("monitor", 1);
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Advance);
}

TEST(LockstepMaster, ResendsAtItsPeriodThenTimesOutNamingWhoIsMissing) {
  Master m(fast_timing());
  m.gate().add("monitor", 1);
  m.gate().add("regulator", 5);
  const auto t0 = Clock::now();
  m.begin(5, t0);
  m.report("monitor", 5);
  m.report("regulator", 0);
  const auto w = m.poll(t0 + 10ms);
  EXPECT_EQ(w.kind, Master::Decision::Wait);
  EXPECT_LE(w.wake, t0 + 50ms + 1ms);  // the next re-send
  EXPECT_EQ(m.poll(t0 + 60ms).kind, Master::Decision::Resend);
  EXPECT_EQ(m.poll(t0 + 61ms).kind, Master::Decision::Wait);  // the next one is due 50 ms later
  const auto d = m.poll(t0 + 600ms);
  ASSERT_EQ(d.kind, Master::Decision::Timeout);
  EXPECT_NE(d.message.find("no step-5 input from regulator (last step 0)"), std::string::npos) << d.message;
  EXPECT_EQ(d.message.find("monitor"), std::string::npos) << d.message;
}

TEST(LockstepMaster, StepZeroHasTheStartupTimeout) {
  Master m(fast_timing());
  m.gate().add("monitor", 1);
  const auto t0 = Clock::now();
  m.begin(0, t0);
  EXPECT_NE(m.poll(t0 + 700ms).kind, Master::Decision::Timeout);  // 0.7 s < startup 1 s
  EXPECT_EQ(m.poll(t0 + 1100ms).kind, Master::Decision::Timeout);
}

TEST(LockstepMaster, ABusyParticipantWithAFreshHeartbeatMayTakeTheBusyTimeout) {
  Master m(fast_timing());
  m.gate().add("mission", 10);
  const auto t0 = Clock::now();
  m.begin(10, t0);
  m.heartbeat("mission", PeerState::Busy, "planning take-off", t0);
  // Heartbeats keep coming while it plans: no timeout at 2 s (> step timeout 0.5 s).
  for (int i = 1; i <= 20; ++i) m.heartbeat("mission", PeerState::Busy, "planning", t0 + i * 100ms);
  EXPECT_NE(m.poll(t0 + 2000ms).kind, Master::Decision::Timeout);
  // Its heartbeat stops (the process died while planning): stale after 0.4 s, then the plant
  // waits for a restarted instance up to the rejoin timeout (1 s after its last heartbeat).
  const auto w = m.poll(t0 + 2500ms);
  EXPECT_NE(w.kind, Master::Decision::Timeout);
  EXPECT_NE(w.silent.find("waiting for mission: silent since step none"), std::string::npos) << w.silent;
  const auto d = m.poll(t0 + 3100ms);
  ASSERT_EQ(d.kind, Master::Decision::Timeout);
  EXPECT_NE(d.message.find("no heartbeat from mission"), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("sim.lockstep_rejoin_timeout_s"), std::string::npos) << d.message;
  // Busy with fresh heartbeats, but past the busy timeout: a timeout that says so.
  Master b(fast_timing());
  b.gate().add("mission", 10);
  b.begin(10, t0);
  b.heartbeat("mission", PeerState::Busy, "planning", t0 + 3100ms);
  const auto e = b.poll(t0 + 3200ms);
  ASSERT_EQ(e.kind, Master::Decision::Timeout);
  EXPECT_NE(e.message.find("sim.busy_timeout_s"), std::string::npos) << e.message;
}

TEST(LockstepMaster, AnExtraAwaitedOnlyAfterALongBusyAnswerGetsItsOwnTimeout) {
  // The mission plans the landing for longer than the step timeout (busy, heartbeats fresh), then
  // answers the step with a trajectory-mode command: only now does the plant wait for the reply.
  // Measured under ASan (a 4.7 s solve): the wait timed out 1 ms after it began, its clock having
  // run from the step's start. The extra's own window starts when it is first missing.
  Master m(fast_timing());
  m.gate().add("mission", 10);
  const auto t0 = Clock::now();
  m.begin(10, t0);
  for (int i = 0; i <= 20; ++i) m.heartbeat("mission", PeerState::Busy, "planning the landing", t0 + i * 100ms);
  EXPECT_NE(m.poll(t0 + 2000ms).kind, Master::Decision::Timeout);
  m.heartbeat("mission", PeerState::Running, "", t0 + 2050ms);
  m.report("mission", 10);
  const std::vector<std::string> reply{"trajectory reply to request 7"};
  EXPECT_NE(m.poll(t0 + 2100ms, reply).kind, Master::Decision::Timeout);  // 2.1 s after the step's start
  m.heartbeat("mission", PeerState::Running, "", t0 + 2400ms);
  EXPECT_NE(m.poll(t0 + 2500ms, reply).kind, Master::Decision::Timeout);  // 0.4 s of its own 0.5 s
  m.heartbeat("mission", PeerState::Running, "", t0 + 2650ms);
  const auto d = m.poll(t0 + 2700ms, reply);
  ASSERT_EQ(d.kind, Master::Decision::Timeout);
  EXPECT_NE(d.message.find("trajectory reply to request 7"), std::string::npos) << d.message;
  // It arrives in time: the step advances.
  Master ok(fast_timing());
  ok.gate().add("mission", 10);
  ok.begin(10, t0);
  ok.report("mission", 10);
  EXPECT_NE(ok.poll(t0 + 2000ms, reply).kind, Master::Decision::Timeout);
  EXPECT_EQ(ok.poll(t0 + 2100ms).kind, Master::Decision::Advance);
}

TEST(LockstepMaster, AFailedParticipantEndsTheRunAtOnceAFinishedOneNormallyWhenItOwesTheStep) {
  Master m(fast_timing());
  m.gate().add("regulator", 5);
  m.gate().add("mission", 10);
  const auto t0 = Clock::now();
  m.begin(3, t0);  // nobody owes step 3
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Advance);
  m.heartbeat("mission", PeerState::Finished, "landed", t0);
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Advance);  // finished, but owes nothing now
  m.begin(10, t0);
  m.report("regulator", 10);
  const auto d = m.poll(t0);
  ASSERT_EQ(d.kind, Master::Decision::Ended);
  EXPECT_TRUE(d.normal);
  EXPECT_NE(d.message.find("mission finished: landed"), std::string::npos);
  // The others due at the step answer it first (the last step's outputs are complete).
  m.begin(20, t0);
  EXPECT_EQ(m.poll(t0).kind, Master::Decision::Wait);
  EXPECT_EQ(m.poll(t0 + 60ms).kind, Master::Decision::Resend);  // still re-sent meanwhile
  m.report("regulator", 20);
  EXPECT_EQ(m.poll(t0 + 61ms).kind, Master::Decision::Ended);
  m.heartbeat("regulator", PeerState::Failed, "exit code 3", t0);
  m.begin(11, t0);
  const auto f = m.poll(t0);
  ASSERT_EQ(f.kind, Master::Decision::Ended);
  EXPECT_FALSE(f.normal);
  EXPECT_NE(f.message.find("regulator failed: exit code 3"), std::string::npos);
}

TEST(LockstepMaster, ASilentParticipantIsWaitedForUntilARestartedInstanceAnswersNeverTwiceNeverSkipped) {
  Timing t = fast_timing();
  t.rejoin_timeout_s = 10.0;
  Master m(t);
  m.gate().add("monitor", 1);
  m.gate().add("recorder", 1);
  const auto t0 = Clock::now();
  m.heartbeat("monitor", PeerState::Running, "", t0, 1);
  m.heartbeat("recorder", PeerState::Running, "", t0, 7);
  m.begin(41, t0);
  m.report("monitor", 40);
  m.report("recorder", 40);
  // The monitor is killed; the recorder waits for its energy states and keeps its heartbeat.
  for (int i = 1; i <= 80; ++i) m.heartbeat("recorder", PeerState::Running, "", t0 + i * 100ms, 7);
  const auto d = m.poll(t0 + 8000ms);  // far beyond the step timeout (0.5 s): nobody is timed out
  EXPECT_NE(d.kind, Master::Decision::Timeout) << d.message;
  EXPECT_NE(d.kind, Master::Decision::Advance);
  EXPECT_NE(d.silent.find("waiting for monitor: silent since step 40"), std::string::npos) << d.silent;
  EXPECT_EQ(d.silent.find("recorder"), std::string::npos) << d.silent;
  // A restarted monitor (another instance) appears and answers step 41; the recorder follows.
  m.heartbeat("monitor", PeerState::Running, "", t0 + 8100ms, 2);
  m.heartbeat("recorder", PeerState::Running, "", t0 + 8100ms, 7);
  EXPECT_TRUE(m.poll(t0 + 8150ms).silent.empty());
  EXPECT_NE(m.poll(t0 + 8150ms).kind, Master::Decision::Timeout);  // the recorder's clock starts again
  m.report("monitor", 41);
  EXPECT_NE(m.poll(t0 + 8200ms).kind, Master::Decision::Advance);  // step 41 needs the recorder too
  m.report("recorder", 41);
  EXPECT_EQ(m.poll(t0 + 8200ms).kind, Master::Decision::Advance);
  // Step 42: a stale answer for 41 does not count; the new instance's hang is timed from its start.
  m.begin(42, t0 + 8200ms);
  m.report("monitor", 41);
  m.report("recorder", 42);
  for (int i = 1; i <= 8; ++i) {
    m.heartbeat("monitor", PeerState::Running, "", t0 + 8200ms + i * 100ms, 2);
    m.heartbeat("recorder", PeerState::Running, "", t0 + 8200ms + i * 100ms, 7);
  }
  const auto hung = m.poll(t0 + 9000ms);
  ASSERT_EQ(hung.kind, Master::Decision::Timeout);  // alive 0.8 s without answering: hung, not silent
  EXPECT_NE(hung.message.find("no step-42 input from monitor (last step 41)"), std::string::npos) << hung.message;
  // Killed for good: silent longer than the rejoin timeout.
  Master g(t);
  g.gate().add("monitor", 1);
  g.heartbeat("monitor", PeerState::Running, "", t0, 1);
  g.begin(5, t0);
  g.report("monitor", 4);
  EXPECT_NE(g.poll(t0 + 9900ms).kind, Master::Decision::Timeout);
  const auto e = g.poll(t0 + 10100ms);
  ASSERT_EQ(e.kind, Master::Decision::Timeout);
  EXPECT_NE(e.message.find("monitor silent since step 4"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("no restarted instance within sim.lockstep_rejoin_timeout_s = 10 s"), std::string::npos) << e.message;
}

TEST(LockstepPacer, AbsoluteScheduleAndReanchoringAfterAStall) {
  Pacer p(10'000'000, 2.0, 0.5);  // 10 ms steps at 2x: a step every 5 ms of wall time
  const auto t0 = Clock::now();
  p.start(t0, 100);
  EXPECT_EQ(p.due(100), t0);
  EXPECT_EQ(p.due(300), t0 + 1000ms);
  EXPECT_FALSE(p.check_lag(300, t0 + 1200ms));  // 0.2 s behind: catches up
  EXPECT_TRUE(p.check_lag(300, t0 + 2000ms));   // 1 s behind > 0.5 s: re-anchored
  EXPECT_EQ(p.reanchors(), 1u);
  EXPECT_NEAR(p.lag_lost_s(), 1.0, 1e-9);
  EXPECT_EQ(p.due(300), t0 + 2000ms);
  EXPECT_EQ(p.due(302), t0 + 2010ms);
}

/// A fake co-simulation on threads: the "plant" is a counter, a "monitor" thread answers every
/// published step, a "regulator" every 5th.
struct FakeRun {
  std::atomic<std::uint64_t> published{0};
  std::atomic<int> publishes{0};
  std::atomic<std::uint64_t> stepped{0};
  std::atomic<bool> stop{false};
};

/// 200 steps answered from threads; `spin_us` as sim.lockstep_spin_us.
void threaded_run(double spin_us) {
  FakeRun f;
  StepLoop::Hooks h;
  StepLoop* loop_ptr = nullptr;
  std::vector<std::thread> answers;
  std::mutex am;
  h.publish = [&] {
    const std::uint64_t k = f.stepped.load();
    f.published = k;
    ++f.publishes;
    // Participants answer from other threads, as DDS listeners do.
    std::lock_guard l(am);
    answers.emplace_back([&, k] {
      loop_ptr->report("monitor", k);
      if (k % 5 == 0) loop_ptr->report("regulator", k);
    });
  };
  h.apply_inputs = [] {};
  h.step = [&](std::uint64_t k) { f.stepped = k + 1; };
  StepLoop loop(fast_timing(), true, 10'000'000, 1.0, 1.0, h);
  loop.set_spin_us(spin_us);
  loop_ptr = &loop;
  loop.add_participant("monitor", 1);
  loop.add_participant("regulator", 5);
  const auto r = loop.run(0, 200, [] { return false; });
  for (auto& t : answers) t.join();
  EXPECT_EQ(r.kind, StepLoop::Result::Finished) << r.message;
  EXPECT_EQ(r.final_step, 200u);
  EXPECT_EQ(f.stepped.load(), 200u);
  EXPECT_EQ(loop.stats().steps, 200u);
  EXPECT_EQ(loop.stats().step_hook_us.size(), 200u);  // where the time went, per step
  EXPECT_EQ(loop.stats().publish_hook_us.size(), 200u);
}

TEST(StepLoop, LockstepRunsWithThreadedParticipantsAndCountsSteps) { threaded_run(0); }

// sim.lockstep_spin_us: polling before blocking changes how the loop waits, not what it steps.
TEST(StepLoop, ASpinBeforeBlockingStepsTheSame) { threaded_run(500); }

TEST(StepLoop, ASilentParticipantIsATimeoutNotAHang) {
  for (const double spin_us : {0.0, 2000.0}) {  // a spin never outlasts the wait it shortens
    SCOPED_TRACE("spin " + std::to_string(spin_us) + " us");
    StepLoop::Hooks h;
    h.publish = [] {};
    h.apply_inputs = [] {};
    h.step = [](std::uint64_t) {};
    Timing t = fast_timing();
    t.startup_timeout_s = 0.3;
    StepLoop loop(t, true, 10'000'000, 1.0, 1.0, h);
    loop.set_spin_us(spin_us);
    loop.add_participant("monitor", 1);
    const auto t0 = Clock::now();
    const auto r = loop.run(0, 10, [] { return false; });
    const double took = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(r.kind, StepLoop::Result::Timeout);
    EXPECT_NE(r.message.find("monitor (last step none)"), std::string::npos) << r.message;
    EXPECT_GE(took, 0.3);
    EXPECT_LT(took, 2.0);
    EXPECT_GE(loop.stats().resends, 4u);  // re-published every 50 ms while it waited
  }
}

TEST(StepLoop, AnEndWithServiceEndsARealTimeRun) {
  StepLoop::Hooks h;
  std::atomic<std::uint64_t> k{0};
  StepLoop* lp = nullptr;
  h.publish = [] {};
  h.apply_inputs = [] {};
  h.step = [&](std::uint64_t s) {
    k = s + 1;
    if (s == 50) lp->heartbeat("mission", PeerState::Finished, "landed");
  };
  StepLoop loop(fast_timing(), false, 10'000'000, 100.0, 1.0, h);  // 100x: 0.1 ms per step
  lp = &loop;
  loop.end_with("mission");
  EXPECT_TRUE(loop.watches("mission"));
  EXPECT_FALSE(loop.watches("regulator"));
  const auto r = loop.run(0, 0, [] { return false; });
  EXPECT_EQ(r.kind, StepLoop::Result::Finished);
  EXPECT_NE(r.message.find("mission finished: landed"), std::string::npos);
  EXPECT_EQ(k.load(), 51u);
}

TEST(StepLoop, RealTimeKeepsTheSpeedFactor) {
  StepLoop::Hooks h;
  h.publish = [] {};
  h.apply_inputs = [] {};
  h.step = [](std::uint64_t) {};
  StepLoop loop(fast_timing(), false, 10'000'000, 4.0, 1.0, h);  // 100 steps of 10 ms at 4x: 0.25 s
  const auto t0 = Clock::now();
  const auto r = loop.run(0, 100, [] { return false; });
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(r.kind, StepLoop::Result::Finished);
  EXPECT_GE(took, 0.24);
  EXPECT_LT(took, 0.6);
}

TEST(PeerWatch, AFollowerSeesThePlantEndFailGoSilentOrRestartNeverWaitsForever) {
  const auto t0 = Clock::now();
  const PeerWatch::Timing t{10.0, 60.0};
  {  // never heard: waiting until the startup timeout, then lost
    PeerWatch w("plant", t, t0);
    EXPECT_EQ(w.verdict(t0 + 59s), PeerWatch::Verdict::Waiting);
    EXPECT_EQ(w.verdict(t0 + 61s), PeerWatch::Verdict::NeverSeen);
    EXPECT_TRUE(w.lost(t0 + 61s));
    EXPECT_NE(w.message(t0 + 61s).find("sim.peer_startup_timeout_s"), std::string::npos);
  }
  {  // alive while heard, silent after the timeout (kill -9: no goodbye)
    PeerWatch w("plant", t, t0);
    w.heartbeat(7, PeerState::Running, 100, "", t0 + 1s);
    w.heartbeat(7, PeerState::Busy, 2400, "", t0 + 5s);
    EXPECT_EQ(w.verdict(t0 + 14s), PeerWatch::Verdict::Alive);
    EXPECT_FALSE(w.lost(t0 + 14s));
    EXPECT_EQ(w.verdict(t0 + 16s), PeerWatch::Verdict::Silent);
    EXPECT_NE(w.message(t0 + 16s).find("step 2400"), std::string::npos);
  }
  {  // FINISHED ends normally; ERROR is lost, with its detail
    PeerWatch a("plant", t, t0), b("plant", t, t0);
    a.heartbeat(7, PeerState::Finished, 4000, "", t0 + 1s);
    EXPECT_TRUE(a.ended_normally(t0 + 100s));
    EXPECT_FALSE(a.lost(t0 + 100s));
    b.heartbeat(7, PeerState::Failed, 4000, "lockstep timeout", t0 + 1s);
    EXPECT_TRUE(b.lost(t0 + 2s));
    EXPECT_NE(b.message(t0 + 2s).find("lockstep timeout"), std::string::npos);
  }
  {  // a twin (another instance) while ours is alive: ignored, ours is still followed
    PeerWatch w("plant", t, t0);
    w.heartbeat(7, PeerState::Running, 100, "", t0 + 1s);
    w.heartbeat(9, PeerState::Failed, 0, "twin refused", t0 + 2s);
    EXPECT_EQ(w.verdict(t0 + 3s), PeerWatch::Verdict::Alive);
    EXPECT_EQ(w.ignored_heartbeats(), 1u);
    EXPECT_EQ(w.last_step(), 100u);
  }
  {  // another instance after ours missed 3 heartbeats (restart_silence_s), within the silent timeout: a restart
    PeerWatch w("plant", t, t0);
    w.heartbeat(7, PeerState::Running, 24257, "", t0 + 1s);
    w.heartbeat(9, PeerState::Running, 0, "", t0 + 5s);
    EXPECT_EQ(w.verdict(t0 + 5s), PeerWatch::Verdict::Restarted);
  }
  {  // another instance after ours went silent: a restart, which ends the follower
    PeerWatch w("plant", t, t0);
    w.heartbeat(7, PeerState::Running, 24257, "", t0 + 1s);
    w.heartbeat(9, PeerState::Running, 0, "", t0 + 12s);
    EXPECT_EQ(w.verdict(t0 + 12s), PeerWatch::Verdict::Restarted);
    w.heartbeat(7, PeerState::Running, 24258, "", t0 + 13s);  // too late: stays restarted
    EXPECT_TRUE(w.lost(t0 + 13s));
  }
  {  // the new instance spoke only while ours was still within restart_silence_s, then went (it
     // stopped because another follower refused it): still a restart once ours has been silent that
     // long, not a wait for the silent timeout (the CI race of Cosim.PlantRestarted)
    PeerWatch w("plant", t, t0);
    w.heartbeat(7, PeerState::Running, 24257, "", t0 + 1s);
    w.heartbeat(9, PeerState::Running, 0, "", t0 + 2s);
    w.heartbeat(9, PeerState::Failed, 0, "plant restarted", t0 + 3s);
    EXPECT_EQ(w.ignored_heartbeats(), 2u);
    EXPECT_EQ(w.verdict(t0 + 3500ms), PeerWatch::Verdict::Alive);
    EXPECT_EQ(w.verdict(t0 + 4100ms), PeerWatch::Verdict::Restarted);
    EXPECT_NE(w.message(t0 + 4100ms).find("restarted"), std::string::npos);
  }
  {  // a twin heard before ours last spoke does not turn ours going silent into a restart
    PeerWatch w("plant", t, t0);
    w.heartbeat(9, PeerState::Running, 0, "", t0 + 1s);  // first heard: followed
    w.heartbeat(7, PeerState::Running, 5, "", t0 + 1500ms);  // a twin, ignored
    w.heartbeat(9, PeerState::Running, 100, "", t0 + 2s);
    EXPECT_EQ(w.verdict(t0 + 8s), PeerWatch::Verdict::Alive);
    EXPECT_EQ(w.verdict(t0 + 13s), PeerWatch::Verdict::Silent);
  }
}

TEST(TwinCheck, TheYoungerOfTwoLivePlantsRefusesTheOlderFlies) {
  const auto t0 = Clock::now();
  const std::int64_t s_old = 1'000'000'000, s_young = 1'300'000'000;  // started 0.3 s apart
  TwinCheck old_one(1, s_old, 5.0), young(2, s_young, 5.0);
  old_one.heartbeat(1, s_old, PeerState::Running, t0);  // its own: ignored
  EXPECT_FALSE(old_one.twin_seen());
  old_one.heartbeat(2, s_young, PeerState::Running, t0);
  young.heartbeat(1, s_old, PeerState::Running, t0);
  EXPECT_TRUE(old_one.must_refuse(t0).empty());
  EXPECT_TRUE(old_one.twin_seen());
  EXPECT_NE(young.must_refuse(t0).find("started 0.3 s before this one"), std::string::npos) << young.must_refuse(t0);
  // Started at the same nanosecond: the smaller instance id flies.
  TwinCheck a(1, s_old, 5.0), b(2, s_old, 5.0);
  a.heartbeat(2, s_old, PeerState::Running, t0);
  b.heartbeat(1, s_old, PeerState::Running, t0);
  EXPECT_TRUE(a.must_refuse(t0).empty());
  EXPECT_FALSE(b.must_refuse(t0).empty());
  // A twin that ended, or whose heartbeat is stale, is no reason to refuse.
  TwinCheck late(3, s_young, 5.0);
  late.heartbeat(1, s_old, PeerState::Running, t0);
  EXPECT_TRUE(late.must_refuse(t0 + 6s).empty());
  late.heartbeat(1, s_old, PeerState::Finished, t0 + 6s);
  EXPECT_TRUE(late.must_refuse(t0 + 6s).empty());
}

}  // namespace
}  // namespace ecoflight::lockstep
