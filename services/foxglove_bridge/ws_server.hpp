// The bridge's network side: one TCP port that speaks the Foxglove WebSocket protocol to clients
// that ask for its subprotocol (Foxglove Studio, @foxglove/ws-protocol, the dashboard page) and
// serves the dashboard's static files to plain HTTP GETs. Boost.Beast over Boost.Asio, one I/O
// thread; every public method is thread-safe (the DDS listener threads call publish()).
//
// A slow client never slows the others or the DDS side: each has a bounded send queue, and a data
// frame that does not fit is dropped and counted (control messages always go out).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace ecoflight::foxglove {

struct ServerOptions {
  std::string address = "0.0.0.0";
  std::uint16_t port = 8765;          // 0: any free port (see Server::port())
  std::filesystem::path web_root;     // static files; empty: HTTP GETs get 404
  std::size_t max_queue_bytes = 8u << 20;  // per client
  std::string name = "ecoflight-foxglove-bridge";
  std::map<std::string, std::string> metadata;  // in serverInfo
};

struct ServerStats {
  std::uint64_t clients_connected = 0;  // WebSocket sessions opened so far
  std::uint64_t clients_now = 0;
  std::uint64_t http_requests = 0;
  std::uint64_t frames_sent = 0;        // data frames written to clients
  std::uint64_t frames_dropped = 0;     // data frames a full client queue refused
  std::uint64_t bytes_sent = 0;
};

class Server {
 public:
  /// Binds and listens (throws std::runtime_error naming the address and port when it cannot),
  /// then serves on its own thread until stop() or destruction.
  explicit Server(ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  /// Advertises `topic` to every client (and to later ones); returns its channel id.
  std::uint32_t advertise(const std::string& topic, const std::string& schema_name, const std::string& schema);
  /// The topic's writers are gone: unadvertised, its subscriptions end.
  void unadvertise(const std::string& topic);
  /// One sample for every client subscribed to `channel`.
  void publish(std::uint32_t channel, std::uint64_t receive_time_ns, std::string payload);
  /// True when some client subscribes to `channel` (lets the DDS side skip JSON nobody reads).
  bool has_subscribers(std::uint32_t channel) const;
  ServerStats stats() const;
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace ecoflight::foxglove
