// The Foxglove bridge's protocol and decisions, without DDS or sockets
// (services/foxglove_bridge/protocol.hpp, bridge_core.hpp). The real bridge is driven by the
// official @foxglove/ws-protocol client and by a browser in test_bridge_multiprocess.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "bridge_core.hpp"
#include "protocol.hpp"

using namespace ecoflight::foxglove;
using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(FoxgloveProtocol, ServerInfoAndAdvertiseCarryWhatTheSpecAsks) {
  const json info = json::parse(server_info_json("br", "123", {{"domain", "7"}}));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "br");
  EXPECT_EQ(info["sessionId"], "123");
  EXPECT_TRUE(info["capabilities"].is_array());
  EXPECT_EQ(info["metadata"]["domain"], "7");
  const json adv = json::parse(advertise_json({Channel{3, "x/ecoflight/plant/state", "ecoflight::PlantState", "{\"type\":\"object\"}"}}));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 1u);
  const auto& c = adv["channels"][0];
  EXPECT_EQ(c["id"], 3);
  EXPECT_EQ(c["topic"], "x/ecoflight/plant/state");
  EXPECT_EQ(c["encoding"], "json");
  EXPECT_EQ(c["schemaName"], "ecoflight::PlantState");
  EXPECT_EQ(c["schemaEncoding"], "jsonschema");
  EXPECT_EQ(json::parse(c["schema"].get<std::string>())["type"], "object");
  EXPECT_EQ(json::parse(advertise_json({}))["channels"].size(), 0u);  // sent on connect even when empty
  const json un = json::parse(unadvertise_json({3, 4}));
  EXPECT_EQ(un["channelIds"], json({3, 4}));
}

TEST(FoxgloveProtocol, MessageDataFrameIsOpcodeSubscriptionTimeThenPayloadLittleEndian) {
  const std::string f = message_data(0x01020304u, 0x1122334455667788ull, "{\"a\":1}");
  ASSERT_EQ(f.size(), 1u + 4u + 8u + 7u);
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(f[i]); };
  EXPECT_EQ(b(0), 0x01);
  EXPECT_EQ(b(1), 0x04);
  EXPECT_EQ(b(4), 0x01);
  EXPECT_EQ(b(5), 0x88);
  EXPECT_EQ(b(12), 0x11);
  EXPECT_EQ(f.substr(13), "{\"a\":1}");
}

TEST(FoxgloveProtocol, SubscribeAndUnsubscribeFollowTheSpecAndEveryBadRequestGetsAStatusWithItsReason) {
  ClientSubscriptions s;
  const auto exists = [](std::uint32_t id) { return id == 1 || id == 2; };
  EXPECT_TRUE(s.on_text(R"({"op":"subscribe","subscriptions":[{"id":10,"channelId":1},{"id":11,"channelId":2}]})", exists).empty());
  EXPECT_EQ(s.subscription(1), 10u);
  EXPECT_EQ(s.subscription(2), 11u);
  const auto reason = [&](const std::string& text) {
    const auto r = s.on_text(text, exists);
    if (r.size() != 1) return std::string("<") + std::to_string(r.size()) + " replies>";
    const json j = json::parse(r[0]);
    EXPECT_EQ(j["op"], "status");
    EXPECT_EQ(j["level"], 2);
    return j["message"].get<std::string>();
  };
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":10,"channelId":2}]})").find("already in use"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":12,"channelId":9}]})").find("not advertised"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":12,"channelId":1}]})").find("already has subscription 10"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})").find("unsigned 32-bit"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})").find("unsigned 32-bit"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe"})").find("must be an array"), std::string::npos);
  EXPECT_NE(reason("not json").find("not a JSON object"), std::string::npos);
  EXPECT_NE(reason("[1,2]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(reason(R"({"op":5})").find("string 'op'"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"getParameters","parameterNames":[]})").find("unsupported operation 'getParameters'"), std::string::npos);
  EXPECT_NE(reason(std::string("{\"op\":\"\xff\xfe\"}")).find("not a JSON object"), std::string::npos);  // not UTF-8
  EXPECT_EQ(s.size(), 2u);  // nothing above changed the subscriptions
  EXPECT_TRUE(s.on_text(R"({"op":"unsubscribe","subscriptionIds":[10]})", exists).empty());
  EXPECT_FALSE(s.subscription(1));
  EXPECT_NE(reason(R"({"op":"unsubscribe","subscriptionIds":[10]})").find("no subscription 10"), std::string::npos);
  // The id is free again after unsubscribing.
  EXPECT_TRUE(s.on_text(R"({"op":"subscribe","subscriptions":[{"id":10,"channelId":1}]})", exists).empty());
  s.channel_removed(1);
  EXPECT_FALSE(s.subscription(1));
  EXPECT_EQ(s.size(), 1u);
}

TEST(FoxgloveProtocol, ChannelIdsAreStableAndReusedOnlyForTheSameTopicAndSchema) {
  ChannelRegistry r;
  bool added = false;
  const auto a = r.add("ecoflight/plant/state", "ecoflight::PlantState", "S1", &added).id;
  EXPECT_TRUE(added);
  EXPECT_EQ(r.add("ecoflight/plant/state", "ecoflight::PlantState", "S1", &added).id, a);
  EXPECT_FALSE(added);
  const auto b = r.add("ecoflight/energy/state", "ecoflight::EnergyState", "S2").id;
  EXPECT_NE(a, b);
  EXPECT_EQ(r.remove("ecoflight/plant/state"), a);
  EXPECT_EQ(r.find(a), nullptr);
  EXPECT_FALSE(r.remove("ecoflight/plant/state"));
  EXPECT_EQ(r.add("ecoflight/plant/state", "ecoflight::PlantState", "S1").id, a);  // back, same schema: same id
  r.remove("ecoflight/energy/state");
  EXPECT_NE(r.add("ecoflight/energy/state", "ecoflight::EnergyState", "S2-changed").id, b);  // another schema: a new id
  EXPECT_EQ(r.all().size(), 2u);
}

TEST(FoxgloveProtocol, StaticFilesStayInsideTheWebRoot) {
  const fs::path base = fs::temp_directory_path() / ("ecoflight_static_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(base);
  fs::create_directories(base / "root" / "sub");
  std::ofstream(base / "root" / "index.html") << "i";
  std::ofstream(base / "root" / "sub" / "a b.js") << "a";
  std::ofstream(base / "secret.txt") << "s";
  fs::create_symlink(base / "secret.txt", base / "root" / "link.txt");
  const fs::path root = base / "root";
  const auto canon = [](const fs::path& p) { return fs::weakly_canonical(p); };
  EXPECT_EQ(static_file(root, "/"), canon(root / "index.html"));
  EXPECT_EQ(static_file(root, "/index.html?x=1#y"), canon(root / "index.html"));
  EXPECT_EQ(static_file(root, "/sub/a%20b.js"), canon(root / "sub" / "a b.js"));
  EXPECT_FALSE(static_file(root, "/../secret.txt"));
  EXPECT_FALSE(static_file(root, "/sub/%2e%2e/%2e%2e/secret.txt"));
  EXPECT_FALSE(static_file(root, "/link.txt"));  // a symlink out of the root
  EXPECT_FALSE(static_file(root, "/missing.js"));
  EXPECT_FALSE(static_file(root, "/sub"));        // a directory
  EXPECT_FALSE(static_file(root, "/bad%zz"));
  EXPECT_FALSE(static_file(root, "/bad%2"));
  EXPECT_FALSE(static_file(root, "/nul%00.js"));
  EXPECT_FALSE(static_file(root, "relative.html"));
  EXPECT_EQ(content_type("a.js"), "application/javascript; charset=utf-8");
  EXPECT_EQ(content_type("a.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type("a.bin"), "application/octet-stream");
  fs::remove_all(base);
}

namespace {
ecoflight::tools::Endpoint writer(const std::string& guid, const std::string& topic, const std::string& type, bool reliable) {
  ecoflight::tools::Endpoint e;
  e.is_writer = true, e.guid = guid, e.participant_guid = "p", e.topic = topic, e.type = type, e.qos.reliable = reliable;
  return e;
}
ecoflight::tools::TopicInfo topic(const std::string& name, const std::vector<const ecoflight::tools::Endpoint*>& writers) {
  ecoflight::tools::TopicInfo t;
  t.name = name;
  t.writers = writers;
  return t;
}
}  // namespace

TEST(FoxgloveBridge, TopicsWithAKnownWriterAreBridgedAndUnadvertisedOnlyAfterTheGracePeriod) {
  TopicSelector sel("p/", {}, 10.0);
  const auto known = [](const std::string& t) { return t.rfind("ecoflight::", 0) == 0; };
  const auto w1 = writer("w1", "p/ecoflight/plant/state", "ecoflight::PlantState", false);
  const auto w2 = writer("w2", "p/ecoflight/status", "ecoflight::ServiceStatus", true);
  const auto foreign = writer("w3", "p/ecoflight/other", "vendor::Thing", true);
  const auto t0 = Clock::now();
  auto ch = sel.update({topic("p/ecoflight/plant/state", {&w1}), topic("p/ecoflight/status", {&w2}), topic("p/ecoflight/other", {&foreign}),
                        topic("p/ecoflight/energy/state", {})},  // readers only
                       t0, known);
  ASSERT_EQ(ch.size(), 2u);
  EXPECT_TRUE(ch[0].added);
  EXPECT_EQ(ch[0].topic, "p/ecoflight/plant/state");
  EXPECT_EQ(ch[0].type, "ecoflight::PlantState");
  EXPECT_FALSE(ch[0].qos.reliable);
  EXPECT_TRUE(ch[1].qos.reliable);
  EXPECT_TRUE(sel.update({topic("p/ecoflight/plant/state", {&w1}), topic("p/ecoflight/status", {&w2})}, t0 + 1s, known).empty());
  // The status writer goes (a service restarts): still advertised within the grace period.
  EXPECT_TRUE(sel.update({topic("p/ecoflight/plant/state", {&w1})}, t0 + 9s, known).empty());
  ch = sel.update({topic("p/ecoflight/plant/state", {&w1})}, t0 + 12s, known);
  ASSERT_EQ(ch.size(), 1u);
  EXPECT_FALSE(ch[0].added);
  EXPECT_EQ(ch[0].topic, "p/ecoflight/status");
  ch = sel.update({topic("p/ecoflight/plant/state", {&w1}), topic("p/ecoflight/status", {&w2})}, t0 + 13s, known);  // back
  ASSERT_EQ(ch.size(), 1u);
  EXPECT_TRUE(ch[0].added);
  // Another prefix and a --topics filter.
  TopicSelector only("p/", {"plant/state"}, 10.0);
  EXPECT_TRUE(only.wanted("p/ecoflight/plant/state"));
  EXPECT_FALSE(only.wanted("p/ecoflight/status"));
  EXPECT_FALSE(only.wanted("q/ecoflight/plant/state"));
}

TEST(FoxgloveBridge, ThrottleLimitsEachTopicAndVehicleOnItsOwn) {
  Throttle t(10.0);  // 10 Hz
  const auto t0 = Clock::now();
  int a = 0, b = 0;
  for (int i = 0; i < 1000; ++i) {  // 1 s at 1 kHz, two vehicles on one channel
    const auto now = t0 + std::chrono::milliseconds(i);
    a += t.accept(1, 1, now);
    b += t.accept(1, 2, now);
  }
  EXPECT_NEAR(a, 10, 1);
  EXPECT_NEAR(b, 10, 1);
  Throttle all(0.0);
  int n = 0;
  for (int i = 0; i < 100; ++i) n += all.accept(1, 1, t0);
  EXPECT_EQ(n, 100);
}

// The trailing edge: the last sample of a burst is held and goes once its slot comes, so a final
// state (the mission's LANDED) is not lost because nothing followed it; a newer forwarded sample
// makes the held one obsolete.
TEST(FoxgloveBridge, AThrottledLastSampleIsForwardedWhenItsSlotComes) {
  Throttle t(10.0);
  const auto t0 = Clock::now();
  ASSERT_TRUE(t.accept(1, 1, t0));
  ASSERT_FALSE(t.accept(1, 1, t0 + std::chrono::milliseconds(10)));
  t.hold(1, 1);
  EXPECT_TRUE(t.due(t0 + std::chrono::milliseconds(50)).empty());  // its slot has not come
  const auto d = t.due(t0 + std::chrono::milliseconds(101));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0], Throttle::Key(1, 1));
  EXPECT_TRUE(t.due(t0 + std::chrono::milliseconds(500)).empty());  // sent once
  // Held, then overtaken by a forwarded newer sample: nothing left to flush.
  ASSERT_FALSE(t.accept(1, 1, t0 + std::chrono::milliseconds(150)));
  t.hold(1, 1);
  ASSERT_TRUE(t.accept(1, 1, t0 + std::chrono::milliseconds(301)));
  EXPECT_TRUE(t.due(t0 + std::chrono::milliseconds(1000)).empty());
}

TEST(FoxgloveBridge, LatencyQuantiles) {
  LatencyStats s;
  EXPECT_EQ(s.summary(), "no samples");
  for (int i = 1; i <= 1000; ++i) s.add(i * 1e-6);
  EXPECT_NEAR(s.quantile(0.5), 500e-6, 2e-6);
  EXPECT_NEAR(s.quantile(0.99), 990e-6, 2e-6);
  EXPECT_NE(s.summary().find("max 1.000 ms (n = 1000)"), std::string::npos) << s.summary();
}
