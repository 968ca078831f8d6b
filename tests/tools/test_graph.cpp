// The subscriber tools' discovery graph and helpers, without DDS (services/tools/graph.hpp).
#include <gtest/gtest.h>

#include "graph.hpp"

using namespace ecoflight::tools;
using namespace std::chrono_literals;

namespace {
Endpoint ep(bool writer, const std::string& guid, const std::string& part, const std::string& topic, const std::string& type,
            bool reliable = false, bool transient = false) {
  Endpoint e;
  e.is_writer = writer, e.guid = guid, e.participant_guid = part, e.topic = topic, e.type = type;
  e.qos.reliable = reliable, e.qos.transient_local = transient;
  return e;
}
}  // namespace

TEST(ToolsGraph, TopicsComeFromAnnouncedEndpointsOnlyUnderThePrefixWithParticipantNames) {
  Graph g;
  g.participant("p1", "ecoflight-plant");
  g.participant("p2", "ecoflight-energy_monitor");
  g.participant("me", "ecoflight-topics");
  g.endpoint(ep(true, "w1", "p1", "a/ecoflight/plant/state", "ecoflight::PlantState"));
  g.endpoint(ep(false, "r1", "p2", "a/ecoflight/plant/state", "ecoflight::PlantState"));
  g.endpoint(ep(true, "w2", "p2", "a/ecoflight/energy/state", "ecoflight::EnergyState"));
  g.endpoint(ep(true, "w3", "p1", "b/ecoflight/plant/state", "ecoflight::PlantState"));  // another prefix
  g.endpoint(ep(true, "w4", "p1", "rt/chatter", "std_msgs::String"));                    // not ours
  g.endpoint(ep(false, "r9", "me", "a/ecoflight/plant/state", "ecoflight::PlantState"));  // the tool itself
  const auto t = g.topics("a/", false, "me");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].name, "a/ecoflight/energy/state");
  EXPECT_EQ(t[1].name, "a/ecoflight/plant/state");
  ASSERT_EQ(t[1].writers.size(), 1u);
  ASSERT_EQ(t[1].readers.size(), 1u);  // not the tool's own reader
  EXPECT_EQ(g.participant_name(t[1].writers[0]->participant_guid), "ecoflight-plant");
  EXPECT_EQ(g.topics("", true, "me").size(), 3u);  // every prefix, still not rt/chatter
  EXPECT_EQ(g.topics("", false).size(), 0u);       // no topic without a prefix
  EXPECT_EQ(g.participant_name("unknown"), "unknown");
}

TEST(ToolsGraph, GoneEndpointsAndParticipantsLeaveAndATypeConflictIsShown) {
  Graph g;
  g.participant("p1", "x");
  g.endpoint(ep(true, "w1", "p1", "ecoflight/status", "ecoflight::ServiceStatus"));
  g.endpoint(ep(true, "w2", "p2", "ecoflight/status", "other::Status"));
  auto t = g.topics("", false);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].types, (std::vector<std::string>{"ecoflight::ServiceStatus", "other::Status"}));
  g.endpoint_gone("w2");
  EXPECT_EQ(g.topics("", false)[0].types.size(), 1u);
  g.participant_gone("p1");  // takes its endpoints along
  EXPECT_TRUE(g.topics("", false).empty());
  EXPECT_EQ(g.endpoint_count(), 0u);
}

TEST(ToolsGraph, ResolveTopicAcceptsShortLongAndFullNames) {
  EXPECT_EQ(resolve_topic("plant/state", ""), "ecoflight/plant/state");
  EXPECT_EQ(resolve_topic("/plant/state", ""), "ecoflight/plant/state");
  EXPECT_EQ(resolve_topic("ecoflight/plant/state", ""), "ecoflight/plant/state");
  EXPECT_EQ(resolve_topic("plant/state", "v7/"), "v7/ecoflight/plant/state");
  EXPECT_EQ(resolve_topic("ecoflight/plant/state", "v7/"), "v7/ecoflight/plant/state");
  EXPECT_EQ(resolve_topic("v7/ecoflight/plant/state", "v7/"), "v7/ecoflight/plant/state");
}

TEST(ToolsGraph, ReaderQosMatchesTheWriters) {
  // Reliable only if every writer is (a reliable reader would not match a best-effort writer);
  // transient local if any writer keeps history (a late echo then gets it).
  EXPECT_FALSE(matching_reader_qos({}).reliable);
  const auto rel_tl = ep(true, "a", "p", "t", "T", true, true), rel_vol = ep(true, "b", "p", "t", "T", true, false),
             be = ep(true, "c", "p", "t", "T", false, false);
  auto q = matching_reader_qos({rel_tl});
  EXPECT_TRUE(q.reliable);
  EXPECT_TRUE(q.transient_local);
  q = matching_reader_qos({rel_vol, rel_tl});
  EXPECT_TRUE(q.reliable);
  EXPECT_TRUE(q.transient_local);
  q = matching_reader_qos({rel_vol, be});
  EXPECT_FALSE(q.reliable);
  EXPECT_FALSE(q.transient_local);
  EXPECT_EQ(describe(matching_reader_qos({rel_tl})), "reliable, transient local");
  EXPECT_EQ(describe(matching_reader_qos({be})), "best effort, volatile");
}

TEST(ToolsGraph, RateLimiterKeepsTheRateWithoutBurstingAfterAPause) {
  using C = std::chrono::steady_clock;
  const C::time_point t0{};
  RateLimiter all(0);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(all.accept(t0));
  RateLimiter r(10);  // one per 100 ms
  int accepted = 0;
  for (int ms = 0; ms < 1000; ++ms) accepted += r.accept(t0 + std::chrono::milliseconds(ms));
  EXPECT_EQ(accepted, 10);
  // After a 5 s pause: one, then the rate again (no catching up).
  EXPECT_TRUE(r.accept(t0 + 6s));
  EXPECT_FALSE(r.accept(t0 + 6s + 50ms));
  EXPECT_TRUE(r.accept(t0 + 6s + 100ms));
}
