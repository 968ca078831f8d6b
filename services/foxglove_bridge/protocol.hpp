// The Foxglove WebSocket protocol v1 (subprotocol "foxglove.websocket.v1"), the part a live-data
// server needs: server info, channel advertisements, subscriptions and binary message frames.
// Pure: no sockets and no DDS, so unit tests drive it (tests/tools/test_foxglove_protocol.cpp).
// The network side is ws_server.hpp, the DDS side main.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ecoflight::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

/// One advertised stream: a DDS topic, JSON-encoded, with the JSON Schema of its IDL type.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;        // the full DDS topic name ("ecoflight/plant/state", prefix included)
  std::string schema_name;  // the DDS type ("ecoflight::PlantState")
  std::string schema;       // JSON Schema text
};

std::string server_info_json(const std::string& name, const std::string& session_id, const std::map<std::string, std::string>& metadata);
std::string advertise_json(const std::vector<Channel>& channels);
std::string unadvertise_json(const std::vector<std::uint32_t>& channel_ids);
/// level: 0 info, 1 warning, 2 error.
std::string status_json(int level, const std::string& message);
/// The binary Message Data frame: opcode 0x01, subscription id (u32 LE), receive time in ns (u64
/// LE), then the payload.
std::string message_data(std::uint32_t subscription_id, std::uint64_t receive_time_ns, std::string_view payload);

/// Channel ids by topic. A topic that disappears and comes back with the same type gets its old
/// id again (the protocol allows it, and a client's cached schema stays valid).
class ChannelRegistry {
 public:
  /// The channel of `topic`: a new one (`added` true), or the existing one.
  const Channel& add(const std::string& topic, const std::string& schema_name, const std::string& schema, bool* added = nullptr);
  /// Removes it; returns its id (nothing when it was not advertised).
  std::optional<std::uint32_t> remove(const std::string& topic);
  const Channel* find(std::uint32_t id) const;
  const Channel* find(const std::string& topic) const;
  std::vector<Channel> all() const;

 private:
  std::map<std::string, Channel> live_;      // by topic
  std::map<std::string, Channel> retired_;   // removed, for id reuse
  std::uint32_t next_id_ = 1;
};

/// One client's subscriptions (subscription id -> channel id) and its requests. Every malformed or
/// refused request gets a status message naming the reason; nothing a client sends throws.
class ClientSubscriptions {
 public:
  /// Handles one text message. `channel_exists` says whether a channel id is advertised. Returns
  /// the text replies to send (status messages), possibly none.
  template <class Exists>
  std::vector<std::string> on_text(std::string_view text, Exists&& channel_exists) {
    return handle(text, [&](std::uint32_t id) { return static_cast<bool>(channel_exists(id)); });
  }
  /// The client's subscription id on `channel`, if it subscribed.
  std::optional<std::uint32_t> subscription(std::uint32_t channel) const;
  /// channel id -> subscription id, every subscription of this client.
  const std::map<std::uint32_t, std::uint32_t>& by_channel() const { return by_channel_; }
  /// A channel went away: its subscription ends.
  void channel_removed(std::uint32_t channel);
  std::size_t size() const { return by_sub_.size(); }

 private:
  std::vector<std::string> handle(std::string_view text, const std::function<bool(std::uint32_t)>& exists);
  std::map<std::uint32_t, std::uint32_t> by_sub_;      // subscription id -> channel id
  std::map<std::uint32_t, std::uint32_t> by_channel_;  // channel id -> subscription id
};

/// The file under `root` that an HTTP GET of `target` names ("/" is index.html; a query string is
/// ignored; %XX is decoded). Nothing for a path that leaves the root (.., a symlink out of it),
/// a malformed escape or a file that does not exist.
std::optional<std::filesystem::path> static_file(const std::filesystem::path& root, std::string_view target);
/// The Content-Type for a file name (text/html, application/javascript, ...).
std::string content_type(const std::filesystem::path& file);

}  // namespace ecoflight::foxglove
