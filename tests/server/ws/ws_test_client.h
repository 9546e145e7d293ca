// TestWsClient: a small synchronous WebSocket client for the server tests, written against Beast
// directly (independent of server::WsClient) with a timeout on every call, so a broken server
// fails a test instead of hanging it. Includes Beast: include it from one test file only.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace server {
namespace wstest {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Headers = std::vector<std::pair<std::string, std::string>>;
using Ms = std::chrono::milliseconds;

struct Upgrade {
  bool ok = false;   // 101 and a usable WebSocket
  int status = 0;    // the HTTP status of the answer
  std::string body;  // the answer's body when refused
  std::string error;
};

class TestWsClient {
 public:
  explicit TestWsClient(int port) : port_(port) {}
  ~TestWsClient() { Abort(); }

  // Connects to 127.0.0.1:port and upgrades on `target`. receive_buffer > 0 sets SO_RCVBUF
  // first (a small one makes a client that does not read stall the server quickly).
  Upgrade Connect(const std::string& target, const Headers& headers = {}, int receive_buffer = 0,
                  Ms timeout = Ms(5000)) {
    Upgrade result;
    beast::error_code ec;
    tcp::socket& socket = ws_.next_layer();
    socket.open(tcp::v4(), ec);
    if (receive_buffer > 0) {
      socket.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    }
    socket.connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port_)), ec);
    if (ec) {
      result.error = "connect: " + ec.message();
      return result;
    }
    ws_.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
      for (const auto& [name, value] : headers) req.set(name, value);
    }));
    websocket::response_type response;
    bool done = false;
    ws_.async_handshake(response, "127.0.0.1:" + std::to_string(port_), target,
                        [&](beast::error_code e) {
                          ec = e;
                          done = true;
                        });
    if (!RunUntil(&done, timeout)) {
      result.error = "handshake timed out";
      return result;
    }
    result.status = static_cast<int>(response.result_int());
    result.body = response.body();
    if (ec) {
      result.error = ec.message();
      return result;
    }
    result.ok = true;
    open_ = true;
    return result;
  }

  // The next message within `timeout`; nullopt on a timeout (the stream is unusable after it),
  // a close or an error.
  std::optional<std::string> Read(Ms timeout = Ms(3000)) {
    if (!open_) return std::nullopt;
    buffer_.clear();
    beast::error_code ec;
    bool done = false;
    ws_.async_read(buffer_, [&](beast::error_code e, size_t) {
      ec = e;
      done = true;
    });
    if (!RunUntil(&done, timeout) || ec) {
      last_error_ = ec;
      open_ = false;
      return std::nullopt;
    }
    return beast::buffers_to_string(buffer_.data());
  }

  std::optional<nlohmann::json> ReadJson(Ms timeout = Ms(3000)) {
    std::optional<std::string> text = Read(timeout);
    if (!text) return std::nullopt;
    return nlohmann::json::parse(*text);
  }

  // A normal close handshake.
  void Close(Ms timeout = Ms(2000)) {
    if (!open_) return;
    open_ = false;
    bool done = false;
    ws_.async_close(websocket::close_code::normal, [&](beast::error_code) { done = true; });
    RunUntil(&done, timeout);
    Abort();
  }

  // Drops the TCP connection without a close frame.
  void Abort() {
    open_ = false;
    beast::error_code ec;
    ws_.next_layer().close(ec);
  }

  bool open() const { return open_; }
  beast::error_code last_error() const { return last_error_; }
  int close_code() const { return static_cast<int>(ws_.reason().code); }

 private:
  // Runs the I/O until *done or the timeout; on a timeout cancels the operation.
  bool RunUntil(bool* done, Ms timeout) {
    io_.restart();
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!*done && std::chrono::steady_clock::now() < deadline) {
      if (io_.run_one_until(deadline) == 0 && io_.stopped()) break;
    }
    if (*done) return true;
    beast::error_code ec;
    ws_.next_layer().cancel(ec);
    io_.restart();
    while (!*done && io_.run_one() > 0) {
    }
    return false;
  }

  int port_;
  asio::io_context io_{1};
  websocket::stream<tcp::socket> ws_{io_};
  beast::flat_buffer buffer_;
  bool open_ = false;
  beast::error_code last_error_;
};

// A plain HTTP GET (no upgrade); returns the status, 0 on failure.
inline int PlainGet(int port, const std::string& target) {
  asio::io_context io;
  tcp::socket socket(io);
  beast::error_code ec;
  socket.connect(
      tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)), ec);
  if (ec) return 0;
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  http::write(socket, req, ec);
  if (ec) return 0;
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res, ec);
  if (ec) return 0;
  return static_cast<int>(res.result_int());
}

}  // namespace wstest
}  // namespace server
