// Network faults injected inside the process (this kernel has no netem qdisc): a Fast DDS
// ChainingTransport over UDPv4 that drops and delays received datagrams. Enabled by deployment
// settings, never by a config file:
//   ECOFLIGHT_NET_DROP_PERCENT  [0, 100]     probability (%) that a datagram is dropped
//   ECOFLIGHT_NET_DELAY_MS      [0, 10000]   fixed delay of every datagram that is not dropped
//   ECOFLIGHT_NET_JITTER_MS     [0, 10000]   plus a delay uniform in [0, jitter] (datagrams reorder)
//   ECOFLIGHT_NET_SEED          [0, 2^63-1]  random seed (default 1; mixed with the participant name)
//   ECOFLIGHT_NET_TRAFFIC       user | all   user (default): only datagrams carrying a submessage of
//                                            a user (non-builtin) entity: DATA, HEARTBEAT, ACKNACK,
//                                            GAP of every topic, best effort and reliable alike;
//                                            all: discovery (SPDP/SEDP, liveliness) as well
// With any fault set, the participant's transports are replaced by this one alone (no
// shared memory, no builtin UDP), so that every datagram passes through it. docs/reliability.md.
#pragma once

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace ecoflight::dds {

/// The faults to inject; all zero means none (the participant keeps its transports).
struct NetworkFaults {
  double drop_percent = 0;
  double delay_ms = 0;
  double jitter_ms = 0;
  std::uint64_t seed = 1;
  bool all_traffic = false;  // false: user traffic only
  bool active() const { return drop_percent > 0 || delay_ms > 0 || jitter_ms > 0; }
  std::string describe() const;
};

/// Reads the ECOFLIGHT_NET_* variables. A variable that is set must be valid: empty, malformed or
/// out of range is a DdsError naming it (resolve_settings() calls this, so services exit 3).
NetworkFaults network_faults_from_env();

/// When `faults` are active: replaces the transports of `qos` by a fault transport over UDPv4
/// (over a copy of the UDPv4 descriptor already there, e.g. from FASTRTPS_DEFAULT_PROFILES_FILE,
/// else a default one) and logs one line saying so. Otherwise leaves `qos` alone.
void apply_network_faults(eprosima::fastdds::dds::DomainParticipantQos& qos, const NetworkFaults& faults,
                          const std::string& participant_name);

/// What a fault transport did; logged when it is destroyed (at the participant's end).
struct FaultCounts {
  std::uint64_t received = 0;   // every datagram from the socket
  std::uint64_t selected = 0;   // of those, the ones faults apply to (user traffic unless "all")
  std::uint64_t dropped = 0;
  std::uint64_t delayed = 0;    // held back and delivered later
  std::uint64_t discarded = 0;  // held back, and their channel closed before they were due
  double delay_sum_ms = 0, delay_max_ms = 0;
};

/// True when the RTPS message carries a submessage of a user entity (reader or writer id with a
/// user entity kind); false for pure discovery/builtin traffic and for what is not RTPS.
bool carries_user_traffic(const std::uint8_t* data, std::uint32_t size);

class FaultTransport : public eprosima::fastdds::rtps::ChainingTransport {
 public:
  /// `config` is a copy of the descriptor that creates this transport (get_configuration()).
  FaultTransport(std::shared_ptr<eprosima::fastdds::rtps::ChainingTransportDescriptor> config, const NetworkFaults& faults,
                 std::string participant_name);
  ~FaultTransport() override;
  FaultTransport(const FaultTransport&) = delete;
  FaultTransport& operator=(const FaultTransport&) = delete;

  bool send(eprosima::fastrtps::rtps::SenderResource* low_sender_resource, const eprosima::fastrtps::rtps::octet* send_buffer,
            std::uint32_t send_buffer_size, eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_begin,
            eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_end,
            const std::chrono::steady_clock::time_point& timeout) override;
  void receive(eprosima::fastdds::rtps::TransportReceiverInterface* next_receiver, const eprosima::fastrtps::rtps::octet* receive_buffer,
               std::uint32_t receive_buffer_size, const eprosima::fastrtps::rtps::Locator_t& local_locator,
               const eprosima::fastrtps::rtps::Locator_t& remote_locator) override;
  /// Closes the channel below, then forgets what is held back for it (its receiver goes away next).
  bool CloseInputChannel(const eprosima::fastrtps::rtps::Locator_t& loc) override;
  eprosima::fastdds::rtps::TransportDescriptorInterface* get_configuration() override { return config_.get(); }

  FaultCounts counts() const;

 private:
  struct Held {
    eprosima::fastdds::rtps::TransportReceiverInterface* receiver;
    std::vector<std::uint8_t> data;
    eprosima::fastrtps::rtps::Locator_t local, remote;
  };
  void deliver_loop();

  std::shared_ptr<eprosima::fastdds::rtps::ChainingTransportDescriptor> config_;
  const NetworkFaults faults_;
  const std::string name_;
  // Lock order: deliver_ before queue_. deliver_ is held while a held datagram is handed on, so a
  // closing channel waits for it; queue_ guards the rest.
  std::mutex deliver_;
  mutable std::mutex queue_;
  std::condition_variable wake_;
  std::multimap<std::chrono::steady_clock::time_point, Held> held_;  // by due time, FIFO among equals
  std::mt19937_64 rng_;
  FaultCounts counts_;
  bool stop_ = false;
  std::thread thread_;  // last: started when everything above exists
};

}  // namespace ecoflight::dds
