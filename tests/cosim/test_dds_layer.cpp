// The DDS layer in one process: typed writer/reader, vehicle filtering, raised instance limits,
// heartbeat. Runs on a domain derived from the pid and a unique topic prefix.
#include <ecoflightPubSubTypes.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "ecoflight/dds/participant.hpp"
#include "ecoflight/dds/runtime.hpp"

namespace ecoflight {
namespace {

dds::Settings test_settings(std::uint32_t vehicle) {
  dds::Settings s;
  s.domain_id = 150 + static_cast<int>(::getpid() % 80);
  s.vehicle_id = vehicle;
  s.topic_prefix = "unit" + std::to_string(::getpid()) + "/";
  s.max_vehicles = 32;
  return s;
}

struct Collected {
  std::mutex m;
  std::condition_variable cv;
  std::set<std::uint32_t> vehicles;
  std::size_t count = 0;
  template <class Pred>
  bool wait(Pred p) {
    std::unique_lock lock(m);
    return cv.wait_for(lock, std::chrono::seconds(10), p);
  }
};

TEST(DdsLayer, ReaderSeesOnlyItsVehicle) {
  dds::Participant pub(test_settings(1), "test-pub");
  dds::Participant sub(test_settings(2), "test-sub");
  Collected got;
  dds::ReaderScope scope(sub);
  sub.reader<ecoflight::AirspeedCommandPubSubType>(dds::topic::kAirspeedCommand, dds::QosClass::Command,
                                                  [&](const ecoflight::AirspeedCommand& c) {
    std::lock_guard lock(got.m);
    got.vehicles.insert(c.vehicle_id());
    ++got.count;
    got.cv.notify_all();
  });
  auto w = pub.writer<ecoflight::AirspeedCommandPubSubType>(dds::topic::kAirspeedCommand, dds::QosClass::Command);
  // Wait for the match before writing (reliable, volatile: earlier samples would be lost).
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  for (int i = 0; i < 200 && (w.raw()->get_publication_matched_status(st), st.current_count == 0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  ASSERT_GT(st.current_count, 0);
  for (std::uint32_t v : {1u, 2u, 3u, 2u}) {
    ecoflight::AirspeedCommand c;
    c.vehicle_id(v);
    c.airspeed_mps(10.0 + v);
    ASSERT_TRUE(w.write(c));
  }
  ASSERT_TRUE(got.wait([&] { return got.count >= 2; }));
  EXPECT_TRUE(w.wait_for_acks(5.0));
  std::lock_guard lock(got.m);
  EXPECT_EQ(got.count, 2u);  // vehicle 2's samples only
  EXPECT_EQ(got.vehicles, std::set<std::uint32_t>{2u});
}

// The mission's recovery from a mid-run reader that never gets data, or a writer that never
// matches (docs/security.md): the endpoint is deleted and made again. The deleted reader's callback
// runs no more; the new reader gets samples, and so does it from a writer made again. With
// dds.data_sharing off (issue 11) on both sides, samples still arrive.
TEST(DdsLayer, AReaderDeletedAndMadeAgainReceivesAndTheOldOneStops) {
  auto s1 = test_settings(1), s2 = test_settings(1);
  s1.topic_prefix += "remake/", s2.topic_prefix += "remake/";
  s1.data_sharing = s2.data_sharing = false;
  dds::Participant pub(s1, "test-remake-pub");
  dds::Participant sub(s2, "test-remake-sub");
  auto w = pub.writer<ecoflight::PlantStatePubSubType>(dds::topic::kPlantState, dds::QosClass::Telemetry);
  Collected first, second;
  const auto count_into = [](Collected& c) {
    return [&c](const ecoflight::PlantState&) {
      std::lock_guard lock(c.m);
      ++c.count;
      c.cv.notify_all();
    };
  };
  dds::ReaderScope scope(sub);
  auto* r = sub.reader<ecoflight::PlantStatePubSubType>(dds::topic::kPlantState, dds::QosClass::Telemetry, count_into(first));
  ASSERT_NE(r, nullptr);
  ecoflight::PlantState st;
  st.vehicle_id(1);
  // Best effort: write until the reader has one (it matches after discovery), 10 s at most.
  const auto write_until = [&](Collected& c) {
    for (int i = 0; i < 400; ++i) {
      w.write(st);
      std::unique_lock lock(c.m);
      if (c.cv.wait_for(lock, std::chrono::milliseconds(25), [&] { return c.count > 0; })) return true;
    }
    return false;
  };
  ASSERT_TRUE(write_until(first)) << "no sample reached the first reader";
  const auto reader_handle = r->get_instance_handle();
  ASSERT_TRUE(sub.raw()->contains_entity(reader_handle));
  sub.delete_reader(r);
  EXPECT_FALSE(sub.raw()->contains_entity(reader_handle)) << "delete_reader left the reader";
  const std::size_t before = [&] {
    std::lock_guard lock(first.m);
    return first.count;
  }();
  sub.reader<ecoflight::PlantStatePubSubType>(dds::topic::kPlantState, dds::QosClass::Telemetry, count_into(second));
  EXPECT_TRUE(write_until(second)) << "no sample reached the reader made again";
  {
    std::lock_guard lock(first.m);
    EXPECT_EQ(first.count, before) << "the deleted reader's callback still ran";
  }
  const auto writer_handle = w.raw()->get_instance_handle();
  ASSERT_TRUE(pub.raw()->contains_entity(writer_handle));
  pub.delete_writer(w.raw());
  EXPECT_FALSE(pub.raw()->contains_entity(writer_handle)) << "delete_writer left the writer";
  w = pub.writer<ecoflight::PlantStatePubSubType>(dds::topic::kPlantState, dds::QosClass::Telemetry);
  {
    std::lock_guard lock(second.m);
    second.count = 0;
  }
  EXPECT_TRUE(write_until(second)) << "no sample from the writer made again";
}

TEST(DdsLayer, LatchedStatusOfManyVehiclesReachesALateReader) {
  // More vehicles than Fast DDS' default instance limit (10): all must arrive.
  constexpr std::uint32_t kVehicles = 24;
  std::vector<std::unique_ptr<dds::Participant>> parts;
  std::vector<std::unique_ptr<dds::Heartbeat>> beats;
  auto s = test_settings(0);
  s.topic_prefix += "many/";
  dds::Participant pub(s, "test-many");
  auto w = pub.writer<ecoflight::ServiceStatusPubSubType>(dds::topic::kStatus, dds::QosClass::Latched, 16);
  for (std::uint32_t v = 1; v <= kVehicles; ++v) {
    ecoflight::ServiceStatus st;
    st.vehicle_id(v);
    st.service("plant");
    st.state(ecoflight::SERVICE_RUNNING);
    ASSERT_TRUE(w.write(st));
  }
  dds::Participant sub(s, "test-late");
  Collected got;
  dds::ReaderScope scope(sub);
  sub.reader<ecoflight::ServiceStatusPubSubType>(
      dds::topic::kStatus, dds::QosClass::Latched,
      [&](const ecoflight::ServiceStatus& st) {
        std::lock_guard lock(got.m);
        got.vehicles.insert(st.vehicle_id());
        got.cv.notify_all();
      },
      16, /*all_vehicles=*/true);
  EXPECT_TRUE(got.wait([&] { return got.vehicles.size() >= kVehicles; })) << got.vehicles.size() << " vehicles";
}

TEST(DdsLayer, HeartbeatPublishesStateChanges) {
  auto s = test_settings(5);
  s.topic_prefix += "hb/";
  dds::Participant p(s, "test-hb");
  Collected got;
  std::vector<int> states;
  dds::ReaderScope scope(p);
  p.reader<ecoflight::ServiceStatusPubSubType>(dds::topic::kStatus, dds::QosClass::Latched, [&](const ecoflight::ServiceStatus& st) {
    std::lock_guard lock(got.m);
    states.push_back(static_cast<int>(st.state()));
    got.cv.notify_all();
  }, 16);
  dds::Heartbeat hb(p, "unit", 0.05);
  hb.progress(7, 70);
  hb.set(dds::Heartbeat::State::Running, "ok");
  EXPECT_TRUE(got.wait([&] { return states.size() >= 3; }));  // starting, running, periodic beats
  hb.finish(dds::Heartbeat::State::Finished, "done", 0, 2.0);
  EXPECT_TRUE(got.wait([&] { return !states.empty() && states.back() == ecoflight::SERVICE_FINISHED; }));
}

}  // namespace
}  // namespace ecoflight
