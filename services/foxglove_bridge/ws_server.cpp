#include "ws_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

#include "protocol.hpp"

namespace ecoflight::foxglove {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {
std::string session_id() {
  return std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}
/// True when the comma-separated Sec-WebSocket-Protocol list offers `want`.
bool offers(std::string_view list, std::string_view want) {
  while (!list.empty()) {
    const auto comma = list.find(',');
    std::string_view item = list.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item == want) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}
}  // namespace

class WsSession;
class HttpSession;

struct Server::Impl : std::enable_shared_from_this<Server::Impl> {
  explicit Impl(ServerOptions o) : opt(std::move(o)), acceptor(io), session(session_id()) {}

  ServerOptions opt;
  asio::io_context io;
  tcp::acceptor acceptor;
  std::thread thread;
  const std::string session;

  mutable std::mutex m;              // channels (the DDS threads advertise and ask)
  ChannelRegistry channels;
  std::set<std::uint32_t> subscribed;  // channels some client subscribes to (I/O thread writes, under m)

  // Sessions live on the I/O thread only.
  std::set<std::shared_ptr<WsSession>> sessions;
  std::vector<std::weak_ptr<HttpSession>> http;  // to close at stop()
  std::atomic<std::uint64_t> clients_now{0};

  std::atomic<std::uint64_t> clients_connected{0}, http_requests{0}, frames_sent{0}, frames_dropped{0}, bytes_sent{0};

  void accept();
  void refresh_subscribed();
};

// ----------------------------------------------------------------------------------- WebSocket

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, std::shared_ptr<Server::Impl> server) : ws_(std::move(socket)), server_(std::move(server)) {}

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, "ecoflight-foxglove-bridge");
    }));
    ws_.read_message_max(1 << 20);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  /// I/O thread. `data`: a Message Data frame (dropped when the queue is full) or control text.
  void send(std::shared_ptr<const std::string> frame, bool binary, bool droppable) {
    if (closed_) return;
    if (droppable && queued_bytes_ + frame->size() > server_->opt.max_queue_bytes) {
      ++server_->frames_dropped;
      ++dropped_;
      return;
    }
    queued_bytes_ += frame->size();
    queue_.push_back({std::move(frame), binary, droppable});
    if (!writing_) write_next();
  }
  void publish(std::uint32_t channel, std::uint64_t t_ns, const std::string& payload) {
    if (const auto sub = subs_.subscription(channel))
      send(std::make_shared<const std::string>(message_data(*sub, t_ns, payload)), true, true);
  }
  const ClientSubscriptions& subscriptions() const { return subs_; }
  void channel_removed(std::uint32_t channel) { subs_.channel_removed(channel); }
  void close() {
    closed_ = true;
    beast::get_lowest_layer(ws_).close();  // pending reads and writes end with operation_aborted
  }

 private:
  struct Frame {
    std::shared_ptr<const std::string> data;
    bool binary = false;
    bool droppable = false;
  };

  void on_accept(beast::error_code ec) {
    if (ec) return finish("handshake: " + ec.message());
    // Small frames at 100 Hz and more: Nagle's algorithm would hold them for the peer's delayed
    // ACK (p95 32 ms measured without this).
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
    peer_ = beast::get_lowest_layer(ws_).socket().remote_endpoint(ec).address().to_string();
    ++server_->clients_connected;
    server_->sessions.insert(shared_from_this());
    server_->clients_now = server_->sessions.size();
    spdlog::info("client {} connected ({} now)", peer_, server_->sessions.size());
    send(std::make_shared<const std::string>(server_info_json(server_->opt.name, server_->session, server_->opt.metadata)), false, false);
    std::vector<Channel> all;
    {
      std::lock_guard l(server_->m);
      all = server_->channels.all();
    }
    // The protocol: at least one advertise upon connection, even an empty one.
    send(std::make_shared<const std::string>(advertise_json(all)), false, false);
    read();
  }

  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) return finish(ec == websocket::error::closed ? std::string("closed by the client") : ec.message());
    if (!ws_.got_text()) {
      send(std::make_shared<const std::string>(status_json(2, "binary client messages (clientPublish, services) are not supported")), false,
           false);
    } else {
      const std::string text = beast::buffers_to_string(in_.data());
      std::vector<std::string> replies;
      {
        std::lock_guard l(server_->m);
        replies = subs_.on_text(text, [&](std::uint32_t id) { return server_->channels.find(id) != nullptr; });
      }
      for (auto& r : replies) {
        spdlog::warn("client {}: {}", peer_, r);
        send(std::make_shared<const std::string>(std::move(r)), false, false);
      }
      server_->refresh_subscribed();
    }
    in_.consume(in_.size());
    read();
  }

  void write_next() {
    if (queue_.empty() || closed_) {
      writing_ = false;
      return;
    }
    writing_ = true;
    ws_.binary(queue_.front().binary);
    ws_.async_write(asio::buffer(*queue_.front().data), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      auto& f = self->queue_.front();
      self->queued_bytes_ -= f.data->size();
      if (f.droppable) ++self->server_->frames_sent;
      self->server_->bytes_sent += n;
      self->queue_.pop_front();
      if (ec) return self->finish("write: " + ec.message());
      self->write_next();
    });
  }

  void finish(const std::string& why) {
    closed_ = true;
    if (server_->sessions.erase(shared_from_this())) {
      server_->clients_now = server_->sessions.size();
      spdlog::info("client {} gone: {} ({} data frames dropped for it; {} clients now)", peer_, why, dropped_, server_->sessions.size());
      server_->refresh_subscribed();
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<Server::Impl> server_;
  beast::flat_buffer in_;
  ClientSubscriptions subs_;
  std::deque<Frame> queue_;
  std::size_t queued_bytes_ = 0;
  std::uint64_t dropped_ = 0;
  bool writing_ = false, closed_ = false;
  std::string peer_ = "?";
};

void Server::Impl::refresh_subscribed() {
  std::set<std::uint32_t> now;
  for (const auto& s : sessions)
    for (const auto& [channel, sub] : s->subscriptions().by_channel()) now.insert(channel);
  std::lock_guard l(m);
  subscribed = std::move(now);
}

// ---------------------------------------------------------------------------------------- HTTP

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, std::shared_ptr<Server::Impl> server) : stream_(std::move(socket)), server_(std::move(server)) {}
  void start() { read(); }
  void close() { stream_.close(); }

 private:
  void read() {
    req_ = {};
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, req_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) return;  // closed, timed out or malformed: nothing to answer
    ++server_->http_requests;
    if (websocket::is_upgrade(req_)) {
      if (!offers(req_[http::field::sec_websocket_protocol], kSubprotocol))
        return reply_text(http::status::bad_request, std::string("this WebSocket server speaks the ") + kSubprotocol +
                                                         " subprotocol only; ask for it in Sec-WebSocket-Protocol\n");
      stream_.expires_never();
      std::make_shared<WsSession>(stream_.release_socket(), server_)->start(std::move(req_));
      return;
    }
    if (req_.method() != http::verb::get && req_.method() != http::verb::head)
      return reply_text(http::status::method_not_allowed, "GET or HEAD only\n");
    const auto file = server_->opt.web_root.empty() ? std::nullopt : static_file(server_->opt.web_root, req_.target());
    if (!file) return reply_text(http::status::not_found, "not found: " + std::string(req_.target()) + "\n");
    http::file_body::value_type body;
    beast::error_code fec;
    body.open(file->c_str(), beast::file_mode::scan, fec);
    if (fec) return reply_text(http::status::not_found, "cannot open " + std::string(req_.target()) + "\n");
    auto res = std::make_shared<http::response<http::file_body>>(std::piecewise_construct, std::make_tuple(std::move(body)),
                                                                 std::make_tuple(http::status::ok, req_.version()));
    res->set(http::field::server, "ecoflight-foxglove-bridge");
    res->set(http::field::content_type, content_type(*file));
    res->set(http::field::cache_control, "no-cache");
    res->keep_alive(req_.keep_alive());
    res->prepare_payload();
    if (req_.method() == http::verb::head) res->body().close();
    write(res);
  }
  void reply_text(http::status status, std::string text) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req_.version());
    res->set(http::field::server, "ecoflight-foxglove-bridge");
    res->set(http::field::content_type, "text/plain; charset=utf-8");
    res->keep_alive(req_.keep_alive());
    res->body() = std::move(text);
    res->prepare_payload();
    write(res);
  }
  template <class Response>
  void write(std::shared_ptr<Response> res) {
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec || !res->keep_alive()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    });
  }

  beast::tcp_stream stream_;
  std::shared_ptr<Server::Impl> server_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> req_;
};

void Server::Impl::accept() {
  acceptor.async_accept(asio::make_strand(io), [self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (!self->acceptor.is_open()) return;
    if (!ec) {
      auto h = std::make_shared<HttpSession>(std::move(socket), self);
      std::erase_if(self->http, [](const auto& w) { return w.expired(); });
      self->http.push_back(h);
      h->start();
    }
    self->accept();
  });
}

// -------------------------------------------------------------------------------------- Server

Server::Server(ServerOptions options) : impl_(std::make_shared<Impl>(std::move(options))) {
  auto& im = *impl_;
  beast::error_code ec;
  const auto addr = asio::ip::make_address(im.opt.address, ec);
  if (ec) throw std::runtime_error("bridge address '" + im.opt.address + "': " + ec.message());
  const tcp::endpoint ep(addr, im.opt.port);
  im.acceptor.open(ep.protocol(), ec);
  if (!ec) im.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) im.acceptor.bind(ep, ec);
  if (!ec) im.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + im.opt.address + ":" + std::to_string(im.opt.port) + ": " + ec.message());
  im.accept();
  im.thread = std::thread([impl = impl_] { impl->io.run(); });
}

Server::~Server() { stop(); }

void Server::stop() {
  if (!impl_->thread.joinable()) return;
  // Close everything, so that every pending operation ends and io.run() returns with no handler
  // (and no session) left; a last resort stops the loop after 3 s.
  asio::post(impl_->io, [impl = impl_] {
    beast::error_code ec;
    impl->acceptor.close(ec);
    for (const auto& w : impl->http)
      if (auto h = w.lock()) h->close();
    impl->http.clear();
    for (const auto& s : std::set(impl->sessions)) s->close();
    impl->sessions.clear();
    impl->clients_now = 0;
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (!impl_->io.stopped() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  impl_->io.stop();
  impl_->thread.join();
}

std::uint16_t Server::port() const { return impl_->acceptor.local_endpoint().port(); }

std::uint32_t Server::advertise(const std::string& topic, const std::string& schema_name, const std::string& schema) {
  bool added = false;
  Channel c;
  {
    std::lock_guard l(impl_->m);
    c = impl_->channels.add(topic, schema_name, schema, &added);
  }
  if (added)
    asio::post(impl_->io, [impl = impl_, text = std::make_shared<const std::string>(advertise_json({c}))] {
      for (const auto& s : impl->sessions) s->send(text, false, false);
    });
  return c.id;
}

void Server::unadvertise(const std::string& topic) {
  std::optional<std::uint32_t> id;
  {
    std::lock_guard l(impl_->m);
    id = impl_->channels.remove(topic);
  }
  if (!id) return;
  asio::post(impl_->io, [impl = impl_, id = *id, text = std::make_shared<const std::string>(unadvertise_json({*id}))] {
    for (const auto& s : impl->sessions) {
      s->channel_removed(id);
      s->send(text, false, false);
    }
    impl->refresh_subscribed();
  });
}

void Server::publish(std::uint32_t channel, std::uint64_t receive_time_ns, std::string payload) {
  asio::post(impl_->io, [impl = impl_, channel, receive_time_ns, p = std::move(payload)] {
    for (const auto& s : impl->sessions) s->publish(channel, receive_time_ns, p);
  });
}

bool Server::has_subscribers(std::uint32_t channel) const {
  std::lock_guard l(impl_->m);
  return impl_->subscribed.count(channel) > 0;
}

ServerStats Server::stats() const {
  ServerStats s;
  s.clients_connected = impl_->clients_connected;
  s.http_requests = impl_->http_requests;
  s.frames_sent = impl_->frames_sent;
  s.frames_dropped = impl_->frames_dropped;
  s.bytes_sent = impl_->bytes_sent;
  s.clients_now = impl_->clients_now;
  return s;
}

}  // namespace ecoflight::foxglove
