#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "cruise_regulator_core.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/cruise.hpp"

namespace ecoflight {
namespace {

constexpr std::int64_t kStep = 10'000'000;

RegulatorInput at(std::uint64_t step, double v, double g, bool cruise = true) {
  return RegulatorInput{step, static_cast<std::int64_t>(step) * kStep, v, g, cruise};
}

TEST(CruiseRegulatorCore, RunsAtItsOwnRateAndCachesRepeats) {
  const Config c = default_config();  // 20 Hz on a 10 ms step: every 5th step
  CruiseRegulatorCore r(c.cosim.cruise_regulator, kStep);
  EXPECT_EQ(r.period_steps(), 5u);
  EXPECT_TRUE(r.update(at(0, 5.0, -10.0)));
  EXPECT_FALSE(r.update(at(1, 5.0, -10.0)));
  const auto a = r.update(at(5, 5.0, -10.0));
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->fresh);
  const auto again = r.update(at(5, 5.0, -10.0));
  ASSERT_TRUE(again);
  EXPECT_FALSE(again->fresh);
  EXPECT_EQ(again->out.airspeed_cmd_mps, a->out.airspeed_cmd_mps);
  EXPECT_FALSE(r.update(at(0, 5.0, -10.0)));  // older than answered
}

TEST(CruiseRegulatorCore, InactiveBeforeTriggerAndOutsideCruise) {
  const Config c = default_config();
  CruiseRegulatorCore r(c.cosim.cruise_regulator, kStep);
  for (std::uint64_t k = 0; k < 400; k += 5) {
    const auto o = r.update(at(k, 7.0 + 0.001 * static_cast<double>(k), -8.0));
    ASSERT_TRUE(o);
    EXPECT_FALSE(o->out.active);
    EXPECT_EQ(o->out.airspeed_cmd_mps, 7.0);  // the airspeed first seen
  }
  const auto on = r.update(at(400, 7.0, -8.0));
  EXPECT_TRUE(on->out.active);
  EXPECT_GT(on->out.airspeed_cmd_mps, 7.0);  // negative gradient: speed up
  const auto off = r.update(at(405, 6.5, -8.0, false));
  EXPECT_FALSE(off->out.active);
  EXPECT_EQ(off->out.airspeed_cmd_mps, 6.5);  // outside cruise: follows the vehicle
}

TEST(CruiseRegulatorCore, HandOverToCruiseStartsFromTheSpeedFlown) {
  // The mission: take-off (not cruise) until 40 s at up to 11 m/s, then cruise with the regulator on.
  Config c = default_config();
  c.cosim.cruise_regulator.trigger_time_s = 0.0;
  CruiseRegulatorCore r(c.cosim.cruise_regulator, kStep);
  for (std::uint64_t k = 0; k < 4000; k += 5) {
    const double v = 11.0 * static_cast<double>(k) / 4000.0;
    const auto o = r.update(at(k, v, -3.0, false));
    ASSERT_TRUE(o);
    EXPECT_FALSE(o->out.active);
    EXPECT_EQ(o->out.airspeed_cmd_mps, v);
  }
  const auto first = r.update(at(4000, 11.0, -3.0));
  ASSERT_TRUE(first && first->out.active);
  // Rate limit 2 m/s^2 over one 0.05 s period from the 10.99 m/s just commanded: no jump from 0.
  EXPECT_GT(first->out.airspeed_cmd_mps, 10.9);
  EXPECT_LE(first->out.airspeed_cmd_mps, 11.0 * 3995.0 / 4000.0 + 0.1 + 1e-12);
}

TEST(CruiseRegulatorCore, Eq9SignRateLimitAndBounds) {
  Config c = default_config();
  auto& rc = c.cosim.cruise_regulator;
  rc.trigger_time_s = 0.0;
  rc.kp = 0.01, rc.ki = 0.0, rc.kd = 0.0;
  rc.rate_limit_mps2 = 1.0;
  {
    CruiseRegulatorCore r(rc, kStep);
    const auto o = r.update(at(0, 12.0, 2.0));  // positive gradient: slow down, by kp g
    EXPECT_DOUBLE_EQ(o->out.airspeed_cmd_mps, 12.0 - 0.02);
    EXPECT_DOUBLE_EQ(o->out.p_term_mps, 0.02);
  }
  rc.kp = 10.0;
  {
    CruiseRegulatorCore r(rc, kStep);
    r.update(at(0, 12.0, 0.0));
    const auto o = r.update(at(5, 12.0, 2.0));  // wants 12 - 20: limited to 1 m/s^2 * 0.05 s
    EXPECT_NEAR(o->out.airspeed_cmd_mps, 12.0 - 0.05, 1e-12);
  }
  rc.rate_limit_mps2 = 1000.0;
  rc.min_airspeed_mps = 3.0, rc.max_airspeed_mps = 15.0;
  {
    CruiseRegulatorCore r(rc, kStep);
    EXPECT_EQ(r.update(at(0, 12.0, 2.0))->out.airspeed_cmd_mps, 3.0);
    EXPECT_EQ(r.update(at(5, 12.0, -2.0))->out.airspeed_cmd_mps, 15.0);
  }
  rc.min_airspeed_mps = 20.0;
  EXPECT_THROW(CruiseRegulatorCore(rc, kStep), std::invalid_argument);
}

TEST(CruiseRegulatorCore, AntiWindupBoundsAndFreezesTheIntegral) {
  Config c = default_config();
  auto& rc = c.cosim.cruise_regulator;
  rc.trigger_time_s = 0.0;
  rc.kp = 0.0, rc.kd = 0.0, rc.ki = 1.0;
  rc.integral_limit = 2.0;
  rc.rate_limit_mps2 = 1000.0;
  rc.max_airspeed_mps = 40.0;
  CruiseRegulatorCore r(rc, kStep);
  RegulatorOutput o;
  for (std::uint64_t k = 0; k <= 2000; k += 5) o = r.update(at(k, 10.0, -1.0))->out;  // 20 s of -1
  EXPECT_DOUBLE_EQ(o.i_term_mps, -2.0);  // bounded
  // Saturated at the upper limit: the integral must not keep growing into it.
  rc.max_airspeed_mps = 11.0;
  CruiseRegulatorCore s(rc, kStep);
  for (std::uint64_t k = 0; k <= 2000; k += 5) o = s.update(at(k, 10.0, -1.0))->out;
  EXPECT_EQ(o.airspeed_cmd_mps, 11.0);
  EXPECT_NEAR(o.i_term_mps, -1.0, 0.051);  // stopped where the limit was reached
}

/// Closed loop against Kirschstein's model with a first-order airspeed response: converges to the
/// Root optimum (NOTES: 11.93 m/s, 42.49 J/m) from below and above.
TEST(CruiseRegulatorCore, ClosedLoopConvergesToTheEpmOptimum) {
  const Config c = default_config();
  const Vehicle v = Vehicle::from(c.params);
  const double dv = c.cosim.energy_monitor.epm_dv_mps;
  const EpmOptimum opt = epm_minimum(v, Downwash::Root);
  EXPECT_NEAR(opt.airspeed_mps, 11.93, 0.005);
  for (double v0 : {5.0, 20.0}) {
    CruiseRegulatorCore r(c.cosim.cruise_regulator, kStep);
    double va = v0, cmd = v0;
    const double tau = 0.8;  // s, airspeed response of the plant
    for (std::uint64_t k = 0; k <= 4000; ++k) {
      const double g = (epm_Jpm(v, va + dv, Downwash::Root) - epm_Jpm(v, va, Downwash::Root)) / dv;
      if (auto o = r.update(at(k, va, g))) cmd = o->out.airspeed_cmd_mps;
      va += (cmd - va) * 0.01 / tau;
    }
    EXPECT_NEAR(va, 11.93, 0.1) << "from " << v0;
    EXPECT_NEAR(epm_Jpm(v, va, Downwash::Root), 42.49, 0.1) << "from " << v0;
  }
}


TEST(CruiseRegulatorCore, RestoredFromASnapshotMidRunItContinuesBitIdentically) {
  Config c = default_config();
  c.cosim.cruise_regulator.trigger_time_s = 1.0;
  // Cruise from step 50, a gradient that changes sign and saturates the rate limit now and then.
  const auto input = [](std::uint64_t k) {
    const double t = static_cast<double>(k) * 0.01;
    return at(k, 8.0 + 2.0 * std::sin(0.4 * t), -6.0 * std::cos(0.25 * t) + 0.5 * std::sin(3.0 * t), k >= 50 && k < 2600);
  };
  CruiseRegulatorCore whole(c.cosim.cruise_regulator, kStep);
  std::vector<RegulatorOutput> ref;
  for (std::uint64_t k = 0; k <= 3000; k += 5) ref.push_back(whole.update(input(k))->out);
  for (const std::uint64_t cut : {0u, 45u, 100u, 105u, 1500u, 2600u}) {
    CruiseRegulatorCore first(c.cosim.cruise_regulator, kStep);
    for (std::uint64_t k = 0; k <= cut; k += 5) first.update(input(k));
    CruiseRegulatorCore second(c.cosim.cruise_regulator, kStep);
    EXPECT_FALSE(second.started());
    second.restore(first.snapshot());
    EXPECT_TRUE(second.started());
    EXPECT_FALSE(second.update(input(cut))->fresh);  // the tick it answered last is a repeat
    for (std::uint64_t k = cut + 5; k <= 3000; k += 5) {
      const auto r = second.update(input(k));
      ASSERT_TRUE(r);
      const auto& e = ref[k / 5];
      EXPECT_EQ(r->out.airspeed_cmd_mps, e.airspeed_cmd_mps) << "cut " << cut << " step " << k;
      EXPECT_EQ(r->out.i_term_mps, e.i_term_mps) << "cut " << cut << " step " << k;
      EXPECT_EQ(r->out.d_term_mps, e.d_term_mps) << "cut " << cut << " step " << k;
      EXPECT_EQ(r->out.active, e.active);
    }
  }
  // Without the PID memory (a restart from zero) the commands differ: the test can fail.
  CruiseRegulatorCore fresh(c.cosim.cruise_regulator, kStep);
  bool differs = false;
  for (std::uint64_t k = 1500; k <= 3000; k += 5) differs = differs || fresh.update(input(k))->out.airspeed_cmd_mps != ref[k / 5].airspeed_cmd_mps;
  EXPECT_TRUE(differs);
}

TEST(CruiseRegulatorCore, RealTimeALostTickStateIsAnsweredAtTheNextStateOfItsPeriod) {
  const Config c = default_config();  // every 5th step
  CruiseRegulatorCore lockstep(c.cosim.cruise_regulator, kStep);
  CruiseRegulatorCore realtime(c.cosim.cruise_regulator, kStep, /*late_ticks=*/true);
  for (auto* r : {&lockstep, &realtime}) ASSERT_TRUE(r->update(at(0, 5.0, -10.0)));
  // The state of step 5 is lost; 7 arrives first. Lockstep waits for 5 (nothing); real time answers at 7.
  EXPECT_FALSE(lockstep.update(at(7, 5.0, -10.0)));
  const auto late = realtime.update(at(7, 5.0, -10.0));
  ASSERT_TRUE(late);
  EXPECT_TRUE(late->fresh);
  EXPECT_EQ(late->out.step, 7u);
  EXPECT_EQ(late->out.sim_time_ns, 7 * kStep);
  EXPECT_EQ(realtime.late_ticks_answered(), 1u);
  // The rest of that period is answered already: 8 and 9 are not ticks, nor is 5 arriving late.
  EXPECT_FALSE(realtime.update(at(8, 5.0, -10.0)));
  EXPECT_FALSE(realtime.update(at(5, 5.0, -10.0)));
  // The next tick is its own step again, and counts nothing late.
  const auto next = realtime.update(at(10, 5.0, -10.0));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->out.step, 10u);
  EXPECT_EQ(realtime.late_ticks_answered(), 1u);
  // Every state of 11..20 lost: 21 answers the tick of 20 (the period of 15 is gone for good: one
  // command per period, never two for one state).
  const auto after_hole = realtime.update(at(21, 5.0, -10.0));
  ASSERT_TRUE(after_hole);
  EXPECT_EQ(after_hole->out.step, 21u);
  EXPECT_EQ(realtime.late_ticks_answered(), 2u);
  // Off (the default), nothing but the ticks' own steps is answered.
  EXPECT_EQ(lockstep.late_ticks_answered(), 0u);
}

TEST(CruiseRegulatorCore, LateTicksKeepTheIntegralOnSimTime) {
  // The PID integrates over the sim time between answered states: a tick answered 2 steps late
  // integrates 0.07 s, and the next one the remaining 0.03 s, as one 0.10 s period would.
  Config c = default_config();
  c.cosim.cruise_regulator.trigger_time_s = 0.0;
  CruiseRegulatorCore on_time(c.cosim.cruise_regulator, kStep, true), late(c.cosim.cruise_regulator, kStep, true);
  // A gradient small enough that no limit acts (the anti-windup would freeze the integral).
  for (std::uint64_t k : {0u, 5u, 10u}) on_time.update(at(k, 8.0, -1e-3));
  for (std::uint64_t k : {0u, 7u}) late.update(at(k, 8.0, -1e-3));
  EXPECT_NEAR(late.snapshot().integral, -7e-5, 1e-15);  // answered at 7 (without late ticks: still 0)
  late.update(at(10, 8.0, -1e-3));
  EXPECT_NEAR(late.snapshot().integral, on_time.snapshot().integral, 1e-15);
  EXPECT_NEAR(late.snapshot().integral, -1e-4, 1e-15);
}

}  // namespace
}  // namespace ecoflight
