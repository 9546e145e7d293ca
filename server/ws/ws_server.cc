// The only translation unit that includes Boost.Beast (it costs ~20 s and ~0.8 GB to compile).
// One I/O thread runs every connection; each connection lives on its own strand. A connection
// reads the HTTP upgrade request, checks it, registers its client in the hub (on the registrar
// thread, since a replay from the store may be slow), accepts the upgrade, then writes one hub
// message at a time whenever the hub wakes it, while a read loop notices the peer going away.
#include "server/ws/ws_server.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "server/ws/ws_query.h"

namespace server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

constexpr auto kRequestTimeout = std::chrono::seconds(10);   // to send the upgrade request
constexpr auto kHandshakeTimeout = std::chrono::seconds(5);  // WebSocket accept and close
constexpr auto kIdleTimeout = std::chrono::seconds(20);      // pinged at half; closed after
constexpr auto kStopGrace = std::chrono::milliseconds(1000);
constexpr auto kAcceptRetry = std::chrono::milliseconds(100);
constexpr size_t kMaxHeaderBytes = 8 * 1024;
constexpr size_t kReadMessageMax = 64 * 1024;  // clients have nothing big to say
constexpr const char* kServerName = "artiqn-ws";

std::string_view View(beast::string_view s) { return std::string_view(s.data(), s.size()); }

bool AsciiIEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// Compares secrets in time independent of where they differ (only the length leaks).
bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |=
        static_cast<unsigned>(static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]));
  }
  return diff == 0;
}

struct Rejection {
  http::status status = http::status::ok;
  std::string body;
  bool ok() const { return status == http::status::ok; }
};

// Checks an upgrade request in the order path, upgrade, origin, token, topics, since.
Rejection CheckUpgrade(const WsServerOptions& options, const http::request<http::empty_body>& req,
                       WsSubscription* sub) {
  const std::string_view target = View(req.target());
  const size_t question = target.find('?');
  const std::string_view path = target.substr(0, question);
  const std::string_view query =
      question == std::string_view::npos ? std::string_view() : target.substr(question + 1);
  if (path != "/ws") return {http::status::not_found, "not found: the WebSocket endpoint is /ws"};
  if (!websocket::is_upgrade(req)) {
    return {http::status::upgrade_required,
            "expected a WebSocket upgrade (GET, Upgrade: websocket)"};
  }
  const auto origin = req.find(http::field::origin);
  if (origin != req.end()) {
    bool allowed = false;
    for (const std::string& o : options.allowed_origins) {
      allowed = allowed || AsciiIEquals(View(origin->value()), o);
    }
    if (!allowed) {
      return {http::status::forbidden,
              "origin not allowed: " + std::string(View(origin->value()).substr(0, 200))};
    }
  }
  std::map<std::string, std::string> params;
  if (!ParseQuery(query, &params)) return {http::status::bad_request, "malformed query string"};
  if (!options.token.empty()) {
    bool authorized = false;
    const auto token = params.find("token");
    if (token != params.end()) authorized = ConstantTimeEquals(token->second, options.token);
    const auto auth = req.find(http::field::authorization);
    if (!authorized && auth != req.end()) {
      std::string_view value = View(auth->value());
      if (value.size() > 7 && AsciiIEquals(value.substr(0, 7), "Bearer ")) {
        value.remove_prefix(7);
        while (!value.empty() && value.front() == ' ') value.remove_prefix(1);
        while (!value.empty() && value.back() == ' ') value.remove_suffix(1);
        authorized = ConstantTimeEquals(value, options.token);
      }
    }
    if (!authorized) {
      return {http::status::unauthorized,
              "missing or wrong token (?token= or Authorization: Bearer)"};
    }
  }
  if (std::string error = ParseWsSubscription(params, sub); !error.empty()) {
    return {http::status::bad_request, std::move(error)};
  }
  return {};
}

class Session;

// Everything the server owns; WsServer::Impl is this.
class Core {
 public:
  Core(const WsServerOptions& options, WsHub* hub)
      : options_(options), hub_(hub), acceptor_(io_), retry_(io_) {}

  engine::Status Start();
  void Stop();
  int port() const { return port_; }
  size_t connection_count() const {
    std::lock_guard<std::mutex> lock(sessions_mutex_);
    return sessions_.size();
  }

  const WsServerOptions& options() const { return options_; }
  WsHub* hub() const { return hub_; }
  asio::thread_pool& registrar() { return *registrar_; }
  bool stopping() const { return stopping_.load(); }
  void Forget(Session* session) {
    std::lock_guard<std::mutex> lock(sessions_mutex_);
    sessions_.erase(session);
    sessions_cv_.notify_all();
  }

 private:
  void DoAccept();
  void OnAccept(tcp::socket socket);
  std::vector<std::shared_ptr<Session>> Snapshot() const {
    std::lock_guard<std::mutex> lock(sessions_mutex_);
    std::vector<std::shared_ptr<Session>> out;
    for (const auto& [raw, session] : sessions_) out.push_back(session);
    return out;
  }

  WsServerOptions options_;
  WsHub* hub_;
  asio::io_context io_{1};
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work_;
  tcp::acceptor acceptor_;
  asio::steady_timer retry_;
  std::unique_ptr<asio::thread_pool> registrar_;  // AddClient (store replay) off the I/O thread
  std::thread io_thread_;
  std::atomic<bool> stopping_{false};
  bool started_ = false;
  bool stopped_ = false;
  int port_ = 0;
  mutable std::mutex sessions_mutex_;
  std::condition_variable sessions_cv_;
  std::map<Session*, std::shared_ptr<Session>> sessions_;  // guarded by sessions_mutex_
};

// One connection. Every member is touched on its strand only, except finished_flag_ and
// wake_pending_ (atomics) and the const strand_/core_.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, Core* core)
      : strand_(socket.get_executor()), ws_(std::move(socket)), core_(core) {}

  const asio::any_io_executor& strand() const { return strand_; }

  void Start() {
    asio::post(strand_, [self = shared_from_this()] { self->ReadRequest(); });
  }

  // The server is stopping: a normal close (1001) once the write in flight is done.
  void Shutdown() {
    stopping_ = true;
    if (finished_) return;
    if (!open_) return Finish();
    if (!writing_) Close(websocket::close_code::going_away, "server stopping");
  }

  // Tears the connection down at once (idempotent): hub client removed, socket closed.
  void Finish() {
    if (finished_) return;
    finished_ = true;
    finished_flag_ = true;
    if (registered_) {
      core_->hub()->RemoveClient(client_id_);
      registered_ = false;
    }
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).close();
    core_->Forget(this);  // the caller's handler still holds a reference
  }

 private:
  void ReadRequest() {
    beast::get_lowest_layer(ws_).expires_after(kRequestTimeout);
    parser_.emplace();
    parser_->header_limit(kMaxHeaderBytes);
    http::async_read(
        ws_.next_layer(), buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, size_t) { self->OnRequest(ec); });
  }

  void OnRequest(beast::error_code ec) {
    if (ec || finished_ || core_->stopping()) return Finish();
    request_ = parser_->release();
    parser_.reset();
    WsSubscription sub;
    const Rejection rejection = CheckUpgrade(core_->options(), request_, &sub);
    if (!rejection.ok()) return Reject(rejection);
    asio::post(core_->registrar(),
               [self = shared_from_this(), sub = std::move(sub)] { self->Register(sub); });
  }

  void Reject(const Rejection& rejection) {
    response_.emplace(rejection.status, request_.version());
    response_->set(http::field::server, kServerName);
    response_->set(http::field::content_type, "text/plain; charset=utf-8");
    if (rejection.status == http::status::unauthorized) {
      response_->set(http::field::www_authenticate, "Bearer");
    }
    response_->keep_alive(false);
    response_->body() = rejection.body + "\n";
    response_->prepare_payload();
    http::async_write(ws_.next_layer(), *response_,
                      [self = shared_from_this()](beast::error_code, size_t) { self->Finish(); });
  }

  // On the registrar thread: the replay may read the store, so not on the I/O thread.
  void Register(const WsSubscription& sub) {
    if (finished_flag_) return;
    std::weak_ptr<Session> weak = shared_from_this();
    const int64_t id = core_->hub()->AddClient(sub.topics, sub.since, [weak] {
      if (auto self = weak.lock()) self->Wake();
    });
    asio::post(strand_, [self = shared_from_this(), id] { self->OnRegistered(id); });
  }

  void OnRegistered(int64_t id) {
    if (finished_) {
      core_->hub()->RemoveClient(id);
      return;
    }
    client_id_ = id;
    registered_ = true;
    if (core_->stopping()) return Finish();
    beast::get_lowest_layer(ws_).expires_never();  // the stream's own timeouts from here on
    websocket::stream_base::timeout timeout;
    timeout.handshake_timeout = kHandshakeTimeout;
    timeout.idle_timeout = kIdleTimeout;
    timeout.keep_alive_pings = true;
    ws_.set_option(timeout);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, kServerName); }));
    ws_.read_message_max(kReadMessageMax);
    ws_.text(true);
    ws_.async_accept(request_,
                     [self = shared_from_this()](beast::error_code ec) { self->OnAccepted(ec); });
  }

  void OnAccepted(beast::error_code ec) {
    if (ec || finished_) return Finish();
    open_ = true;
    ReadLoop();
    if (stopping_ || core_->stopping()) return Shutdown();
    Pump();
  }

  // Client messages are not used; reading notices close frames, pongs and a vanished peer.
  void ReadLoop() {
    ws_.async_read(read_buffer_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return self->Finish();
      self->read_buffer_.consume(self->read_buffer_.size());
      self->ReadLoop();
    });
  }

  // From the hub's on_ready (any thread, under the hub lock): one pending wake-up at a time.
  void Wake() {
    if (wake_pending_.exchange(true)) return;
    asio::post(strand_, [self = shared_from_this()] {
      self->wake_pending_ = false;
      self->Pump();
    });
  }

  void Pump() {
    if (!open_ || finished_ || writing_ || closing_) return;
    bool closed = false;
    if (core_->hub()->PopMessage(client_id_, 0, &out_, &closed)) {
      writing_ = true;
      ws_.async_write(asio::buffer(out_), [self = shared_from_this()](
                                              beast::error_code ec, size_t) { self->OnWrite(ec); });
    } else if (closed) {
      // Its queue overflowed with nothing droppable: it reconnects with since= and catches up.
      Close(websocket::close_code::try_again_later, "too slow: reconnect with since=");
    }
  }

  void OnWrite(beast::error_code ec) {
    writing_ = false;
    if (ec) return Finish();
    if (stopping_) return Close(websocket::close_code::going_away, "server stopping");
    Pump();
  }

  void Close(websocket::close_code code, const char* reason) {
    if (closing_ || finished_) return;
    closing_ = true;
    ws_.async_close(websocket::close_reason(code, reason),
                    [self = shared_from_this()](beast::error_code) { self->Finish(); });
  }

  const asio::any_io_executor strand_;
  websocket::stream<beast::tcp_stream> ws_;
  Core* const core_;
  beast::flat_buffer buffer_;       // the upgrade request
  beast::flat_buffer read_buffer_;  // client messages, discarded
  std::optional<http::request_parser<http::empty_body>> parser_;
  http::request<http::empty_body> request_;
  std::optional<http::response<http::string_body>> response_;
  std::string out_;  // the message being written
  int64_t client_id_ = 0;
  bool registered_ = false;
  bool open_ = false;     // upgrade accepted
  bool writing_ = false;  // an async_write is in flight
  bool closing_ = false;  // async_close started
  bool stopping_ = false;
  bool finished_ = false;
  std::atomic<bool> finished_flag_{false};  // finished_, readable from the registrar
  std::atomic<bool> wake_pending_{false};
};

engine::Status Core::Start() {
  if (started_) return engine::Status::FailedPrecondition("ws server already started");
  const std::string where = options_.host + ":" + std::to_string(options_.port);
  beast::error_code ec;
  tcp::resolver resolver(io_);
  const auto results =
      resolver.resolve(options_.host, std::to_string(options_.port), tcp::resolver::passive, ec);
  if (ec || results.empty()) {
    return engine::Status::IoError("ws: cannot resolve " + where + ": " + ec.message());
  }
  const tcp::endpoint endpoint = results.begin()->endpoint();
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    beast::error_code ignored;
    acceptor_.close(ignored);
    return engine::Status::IoError("ws: cannot listen on " + where + ": " + ec.message());
  }
  port_ = acceptor_.local_endpoint(ec).port();
  registrar_ = std::make_unique<asio::thread_pool>(1);
  work_.emplace(io_.get_executor());
  DoAccept();
  io_thread_ = std::thread([this] {
    for (;;) {
      try {
        io_.run();
        return;
      } catch (const std::exception&) {
        // A handler threw (out of memory): keep serving the other connections.
      }
    }
  });
  started_ = true;
  return engine::Status::Ok();
}

void Core::Stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  stopping_ = true;
  asio::post(io_, [this] {
    beast::error_code ec;
    acceptor_.close(ec);
    retry_.cancel();
    for (auto& s : Snapshot()) asio::post(s->strand(), [s] { s->Shutdown(); });
  });
  {
    std::unique_lock<std::mutex> lock(sessions_mutex_);
    sessions_cv_.wait_for(lock, kStopGrace, [this] { return sessions_.empty(); });
  }
  // Whoever did not answer the close (a stalled reader with a write in flight) is cut off.
  asio::post(io_, [this] {
    for (auto& s : Snapshot()) asio::post(s->strand(), [s] { s->Finish(); });
  });
  registrar_->join();  // registrations in flight post their result, which removes the client
  work_.reset();
  io_thread_.join();
}

void Core::DoAccept() {
  acceptor_.async_accept(asio::make_strand(io_), [this](beast::error_code ec, tcp::socket socket) {
    if (stopping_ || !acceptor_.is_open()) return;
    if (ec) {  // e.g. out of file descriptors: try again shortly instead of spinning
      retry_.expires_after(kAcceptRetry);
      retry_.async_wait([this](beast::error_code wait_ec) {
        if (!wait_ec && !stopping_) DoAccept();
      });
      return;
    }
    OnAccept(std::move(socket));
    DoAccept();
  });
}

void Core::OnAccept(tcp::socket socket) {
  beast::error_code ec;
  socket.set_option(tcp::no_delay(true), ec);  // frames are small and latency matters
  if (options_.send_buffer_bytes > 0) {
    socket.set_option(asio::socket_base::send_buffer_size(options_.send_buffer_bytes), ec);
  }
  auto session = std::make_shared<Session>(std::move(socket), this);
  {
    std::lock_guard<std::mutex> lock(sessions_mutex_);
    sessions_.emplace(session.get(), session);
  }
  session->Start();
}

}  // namespace

struct WsServer::Impl : public Core {
  using Core::Core;
};

WsServer::WsServer(const WsServerOptions& options, WsHub* hub)
    : impl_(std::make_unique<Impl>(options, hub)) {}
WsServer::~WsServer() { Stop(); }
engine::Status WsServer::Start() { return impl_->Start(); }
void WsServer::Stop() { impl_->Stop(); }
int WsServer::port() const { return impl_->port(); }
size_t WsServer::connection_count() const { return impl_->connection_count(); }

// ---------------------------------------------------------------------------------------------
// WsClient

struct WsClient::Impl {
  asio::io_context io{1};
  websocket::stream<tcp::socket> ws{io};
  beast::flat_buffer buffer;
  bool open = false;
};

WsClient::WsClient() : impl_(std::make_unique<Impl>()) {}
WsClient::~WsClient() { Close(); }

engine::Status WsClient::Connect(const std::string& host, int port, const std::string& target,
                                 const std::vector<std::pair<std::string, std::string>>& headers) {
  if (impl_->open) return engine::Status::FailedPrecondition("ws client already connected");
  beast::error_code ec;
  tcp::resolver resolver(impl_->io);
  const auto results = resolver.resolve(host, std::to_string(port), ec);
  if (!ec) asio::connect(impl_->ws.next_layer(), results, ec);
  if (ec) return engine::Status::IoError("ws connect " + host + ": " + ec.message());
  impl_->ws.next_layer().set_option(tcp::no_delay(true), ec);
  impl_->ws.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
    for (const auto& [name, value] : headers) req.set(name, value);
  }));
  websocket::response_type response;
  impl_->ws.handshake(response, host + ":" + std::to_string(port), target, ec);
  if (ec) {
    beast::error_code ignored;
    impl_->ws.next_layer().close(ignored);
    if (ec == websocket::error::upgrade_declined) {
      return engine::Status::IoError("ws upgrade refused: HTTP " +
                                     std::to_string(response.result_int()) + " " + response.body());
    }
    return engine::Status::IoError("ws handshake: " + ec.message());
  }
  impl_->open = true;
  return engine::Status::Ok();
}

engine::Status WsClient::Read(std::string* message) {
  if (!impl_->open) return engine::Status::FailedPrecondition("ws client not connected");
  beast::error_code ec;
  impl_->buffer.clear();
  impl_->ws.read(impl_->buffer, ec);
  if (ec) {
    impl_->open = false;
    beast::error_code ignored;
    impl_->ws.next_layer().close(ignored);
    return engine::Status::IoError("ws read: " + ec.message());
  }
  *message = beast::buffers_to_string(impl_->buffer.data());
  return engine::Status::Ok();
}

void WsClient::Close() {
  if (!impl_->open) return;
  impl_->open = false;
  beast::error_code ec;
  impl_->ws.close(websocket::close_code::normal, ec);
  impl_->ws.next_layer().close(ec);
}

}  // namespace server
