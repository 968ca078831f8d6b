#include <gtest/gtest.h>

#include "ecoflight/lockstep.hpp"
#include "ecoflight/sim_clock.hpp"

namespace ecoflight {
namespace {

using lockstep::LockstepGate;

TEST(SimClock, TimeIsStepTimesStepWithoutDrift) {
  SimClock c(10'000'000);
  for (int i = 0; i < 100000; ++i) c.advance();
  EXPECT_EQ(c.step(), 100000u);
  EXPECT_EQ(c.time_ns(), 1'000'000'000'000);  // exactly 1000 s; a double sum of 0.01 would drift
  EXPECT_DOUBLE_EQ(c.time_s(), 1000.0);
}

TEST(SimClock, StepsPerPeriodMustBeAWholeMultiple) {
  SimClock c(10'000'000);
  EXPECT_EQ(c.steps_per(0.05, "x"), 5u);
  EXPECT_EQ(c.steps_per(0.01, "x"), 1u);
  EXPECT_THROW(c.steps_per(0.015, "x"), std::invalid_argument);
  EXPECT_THROW(c.steps_per(0.001, "x"), std::invalid_argument);
  EXPECT_THROW(SimClock(0), std::invalid_argument);
}

TEST(LockstepGate, ReadyOnlyWhenEveryDueParticipantAnswered) {
  LockstepGate g;
  g.add("energy_monitor", 1);
  g.add("cruise_regulator", 5);
  EXPECT_FALSE(g.ready(0));
  g.report("energy_monitor", 0);
  EXPECT_FALSE(g.ready(0));
  ASSERT_EQ(g.missing(0).size(), 1u);
  EXPECT_EQ(g.missing(0)[0]->name, "cruise_regulator");
  g.report("cruise_regulator", 0);
  EXPECT_TRUE(g.ready(0));
  EXPECT_FALSE(g.ready(1));
  g.report("energy_monitor", 1);
  EXPECT_TRUE(g.ready(1));  // the regulator owes nothing at step 1
  g.report("energy_monitor", 5);
  EXPECT_FALSE(g.ready(5));  // ... but at step 5
  g.report("cruise_regulator", 5);
  EXPECT_TRUE(g.ready(5));
  g.report("energy_monitor", 3);  // late duplicates never move a participant back
  EXPECT_TRUE(g.ready(5));
  g.report("unknown", 99);
  EXPECT_EQ(g.participants().size(), 2u);
  EXPECT_THROW(g.add("bad", 0), std::invalid_argument);
}

TEST(LockstepGate, EmptyGateIsAlwaysReady) {
  LockstepGate g;
  EXPECT_TRUE(g.ready(0));
  EXPECT_TRUE(g.ready(12345));
}

TEST(SplitList, TrimsAndDropsEmptyItems) {
  EXPECT_EQ(split_list(" a, b ,,c "), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_TRUE(split_list("").empty());
  EXPECT_TRUE(split_list(" , ").empty());
}

TEST(TimeConversion, RoundsToNearestNanosecond) {
  EXPECT_EQ(s_to_ns(4.0), 4'000'000'000);
  EXPECT_EQ(s_to_ns(0.05), 50'000'000);
  EXPECT_EQ(s_to_ns(-0.5), -500'000'000);
  EXPECT_DOUBLE_EQ(ns_to_s(1'500'000'000), 1.5);
}

}  // namespace
}  // namespace ecoflight
