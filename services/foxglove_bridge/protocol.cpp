#include "protocol.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <system_error>

namespace ecoflight::foxglove {

using nlohmann::json;

std::string server_info_json(const std::string& name, const std::string& session_id, const std::map<std::string, std::string>& metadata) {
  json j{{"op", "serverInfo"}, {"name", name}, {"capabilities", json::array()}, {"metadata", metadata}, {"sessionId", session_id}};
  return j.dump();
}

std::string advertise_json(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const auto& c : channels)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "json"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", "jsonschema"}});
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertise_json(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status_json(int level, const std::string& message) {
  // error_handler::replace: a client's bytes quoted back (not UTF-8, perhaps) never throw.
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string message_data(std::uint32_t subscription_id, std::uint64_t receive_time_ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back('\x01');
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((subscription_id >> (8 * i)) & 0xFF));
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((receive_time_ns >> (8 * i)) & 0xFF));
  out.append(payload);
  return out;
}

// ------------------------------------------------------------------------------ ChannelRegistry

const Channel& ChannelRegistry::add(const std::string& topic, const std::string& schema_name, const std::string& schema, bool* added) {
  if (added) *added = false;
  if (auto it = live_.find(topic); it != live_.end()) return it->second;
  Channel c;
  if (auto old = retired_.find(topic); old != retired_.end() && old->second.schema_name == schema_name && old->second.schema == schema) {
    c = old->second;
    retired_.erase(old);
  } else {
    c = Channel{next_id_++, topic, schema_name, schema};
  }
  if (added) *added = true;
  return live_.emplace(topic, std::move(c)).first->second;
}

std::optional<std::uint32_t> ChannelRegistry::remove(const std::string& topic) {
  auto it = live_.find(topic);
  if (it == live_.end()) return std::nullopt;
  const auto id = it->second.id;
  retired_[topic] = std::move(it->second);
  live_.erase(it);
  return id;
}

const Channel* ChannelRegistry::find(std::uint32_t id) const {
  for (const auto& [t, c] : live_)
    if (c.id == id) return &c;
  return nullptr;
}

const Channel* ChannelRegistry::find(const std::string& topic) const {
  auto it = live_.find(topic);
  return it == live_.end() ? nullptr : &it->second;
}

std::vector<Channel> ChannelRegistry::all() const {
  std::vector<Channel> out;
  for (const auto& [t, c] : live_) out.push_back(c);
  return out;
}

// --------------------------------------------------------------------------- ClientSubscriptions

namespace {
/// A JSON number that is an unsigned 32-bit integer (ids), else nothing.
std::optional<std::uint32_t> u32(const json& j) {
  if (j.is_number_unsigned() && j.get<std::uint64_t>() <= 0xFFFFFFFFu) return static_cast<std::uint32_t>(j.get<std::uint64_t>());
  if (j.is_number_integer() && j.get<std::int64_t>() >= 0 && j.get<std::int64_t>() <= 0xFFFFFFFF)
    return static_cast<std::uint32_t>(j.get<std::int64_t>());
  return std::nullopt;
}
std::string clip(std::string_view s) { return std::string(s.substr(0, 120)) + (s.size() > 120 ? "..." : ""); }
}  // namespace

std::vector<std::string> ClientSubscriptions::handle(std::string_view text, const std::function<bool(std::uint32_t)>& exists) {
  std::vector<std::string> out;
  const auto error = [&](const std::string& m) { out.push_back(status_json(2, m)); };
  const json msg = json::parse(text, nullptr, false);
  if (msg.is_discarded() || !msg.is_object()) {
    error("not a JSON object: '" + clip(text) + "'");
    return out;
  }
  const auto op = msg.find("op");
  if (op == msg.end() || !op->is_string()) {
    error("a message without a string 'op': '" + clip(text) + "'");
    return out;
  }
  const std::string name = op->get<std::string>();
  if (name == "subscribe") {
    const auto subs = msg.find("subscriptions");
    if (subs == msg.end() || !subs->is_array()) {
      error("subscribe: 'subscriptions' must be an array");
      return out;
    }
    for (const auto& s : *subs) {
      const auto id = s.is_object() && s.contains("id") ? u32(s["id"]) : std::nullopt;
      const auto channel = s.is_object() && s.contains("channelId") ? u32(s["channelId"]) : std::nullopt;
      if (!id || !channel) {
        error("subscribe: each subscription needs an unsigned 32-bit 'id' and 'channelId', got " + clip(s.dump()));
        continue;
      }
      if (by_sub_.count(*id)) {
        error("subscribe: subscription id " + std::to_string(*id) + " is already in use");
        continue;
      }
      if (!exists(*channel)) {
        error("subscribe: channel " + std::to_string(*channel) + " is not advertised");
        continue;
      }
      if (by_channel_.count(*channel)) {
        error("subscribe: channel " + std::to_string(*channel) + " already has subscription " + std::to_string(by_channel_[*channel]));
        continue;
      }
      by_sub_[*id] = *channel;
      by_channel_[*channel] = *id;
    }
  } else if (name == "unsubscribe") {
    const auto ids = msg.find("subscriptionIds");
    if (ids == msg.end() || !ids->is_array()) {
      error("unsubscribe: 'subscriptionIds' must be an array");
      return out;
    }
    for (const auto& j : *ids) {
      const auto id = u32(j);
      auto it = id ? by_sub_.find(*id) : by_sub_.end();
      if (it == by_sub_.end()) {
        error("unsubscribe: no subscription " + clip(j.dump()));
        continue;
      }
      by_channel_.erase(it->second);
      by_sub_.erase(it);
    }
  } else {
    // clientPublish, parameters, services, ... are not among the capabilities we announce.
    error("unsupported operation '" + clip(name) + "' (this server announces no capabilities)");
  }
  return out;
}

std::optional<std::uint32_t> ClientSubscriptions::subscription(std::uint32_t channel) const {
  auto it = by_channel_.find(channel);
  if (it == by_channel_.end()) return std::nullopt;
  return it->second;
}

void ClientSubscriptions::channel_removed(std::uint32_t channel) {
  auto it = by_channel_.find(channel);
  if (it == by_channel_.end()) return;
  by_sub_.erase(it->second);
  by_channel_.erase(it);
}

// ------------------------------------------------------------------------------- static files

namespace {
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::optional<std::filesystem::path> static_file(const std::filesystem::path& root, std::string_view target) {
  namespace fs = std::filesystem;
  if (const auto q = target.find_first_of("?#"); q != std::string_view::npos) target = target.substr(0, q);
  if (target.empty() || target.front() != '/') return std::nullopt;
  std::string path;
  for (std::size_t i = 0; i < target.size(); ++i) {
    if (target[i] != '%') {
      path.push_back(target[i]);
      continue;
    }
    if (i + 2 >= target.size() || hex_value(target[i + 1]) < 0 || hex_value(target[i + 2]) < 0) return std::nullopt;
    path.push_back(static_cast<char>(hex_value(target[i + 1]) * 16 + hex_value(target[i + 2])));
    i += 2;
  }
  if (path.find('\0') != std::string::npos || path.find('\\') != std::string::npos) return std::nullopt;
  if (path.back() == '/') path += "index.html";
  const fs::path rel = fs::path(path).relative_path();
  for (const auto& part : rel)
    if (part == "..") return std::nullopt;
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(root, ec);
  if (ec) return std::nullopt;
  const fs::path file = fs::weakly_canonical(base / rel, ec);
  if (ec) return std::nullopt;
  // The resolved file (symlinks followed) must still lie under the root.
  const auto [b, f] = std::mismatch(base.begin(), base.end(), file.begin(), file.end());
  if (b != base.end()) return std::nullopt;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  return file;
}

std::string content_type(const std::filesystem::path& file) {
  static const std::map<std::string, std::string> types{
      {".html", "text/html; charset=utf-8"}, {".js", "application/javascript; charset=utf-8"},
      {".mjs", "application/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".map", "application/json"}, {".png", "image/png"},
      {".svg", "image/svg+xml"}, {".ico", "image/x-icon"}, {".txt", "text/plain; charset=utf-8"}};
  auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace ecoflight::foxglove
