// The connection reaper over real loopback sockets in this process: a connection is shut down
// once no request head and no response has passed on it for the deadline, whatever its client
// trickles; a busy one (a request being handled) never is; other ports' sockets are left alone.
#include "server/http/connection_reaper.h"

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace server {
namespace {

using std::chrono::milliseconds;

// A listening socket and one accepted connection to it: `client` is the far end, `served` the
// end a server thread would own.
struct Connection {
  int listener = -1, client = -1, served = -1, port = 0;
  std::string peer;  // the client's address:port, as the server sees it

  Connection() {
    listener = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    listen(listener, 4);
    socklen_t len = sizeof(addr);
    getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
    port = ntohs(addr.sin_port);
    client = socket(AF_INET, SOCK_STREAM, 0);
    connect(client, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    served = accept(listener, nullptr, nullptr);
    sockaddr_in local{};
    len = sizeof(local);
    getsockname(client, reinterpret_cast<sockaddr*>(&local), &len);
    peer = "127.0.0.1:" + std::to_string(ntohs(local.sin_port));
    timeval tv{2, 0};  // no read here may hang the test
    setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }
  ~Connection() {
    close(client);
    close(served);
    close(listener);
  }

  // True once the server end is shut down: the client reads the end of the stream.
  bool ClientSeesEnd() const {
    char c;
    return recv(client, &c, 1, MSG_DONTWAIT) == 0;
  }
};

ConnectionReaperOptions Options(int port, double timeout_s) {
  ConnectionReaperOptions o;
  o.local_port = port;
  o.request_head_timeout_s = timeout_s;
  return o;
}

TEST(ConnectionReaper, ShutsDownASilentConnectionAfterTheDeadline) {
  Connection conn;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(conn.port, 0.3), &closed);
  EXPECT_EQ(reaper.ReapOnce(), 0);
  std::this_thread::sleep_for(milliseconds(400));
  EXPECT_EQ(reaper.ReapOnce(), 1) << "the client's own socket is not the server's";
  EXPECT_TRUE(conn.ClientSeesEnd());
  EXPECT_EQ(closed.load(), 1);
  EXPECT_EQ(reaper.ReapOnce(), 0) << "a connection already shut down is not counted again";
  char c;
  EXPECT_EQ(recv(conn.served, &c, 1, MSG_DONTWAIT), 0) << "its owner reads the end and closes";
}

TEST(ConnectionReaper, AHeaderByteNowAndThenDoesNotExtendTheDeadline) {
  Connection conn;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(conn.port, 0.3), &closed);
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(send(conn.client, "G", 1, MSG_NOSIGNAL), 1);
    std::this_thread::sleep_for(milliseconds(100));
  }
  EXPECT_EQ(reaper.ReapOnce(), 1);
  EXPECT_TRUE(conn.ClientSeesEnd());
}

TEST(ConnectionReaper, AResponseRestartsTheClock) {
  Connection conn;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(conn.port, 0.3), &closed);
  std::this_thread::sleep_for(milliseconds(250));
  ASSERT_EQ(send(conn.served, "x", 1, MSG_NOSIGNAL), 1);  // a response
  std::this_thread::sleep_for(milliseconds(150));         // 400 ms since accept, 150 since sent
  EXPECT_EQ(reaper.ReapOnce(), 0);
  EXPECT_FALSE(conn.ClientSeesEnd());
  std::this_thread::sleep_for(milliseconds(250));
  EXPECT_EQ(reaper.ReapOnce(), 1);
}

TEST(ConnectionReaper, NeverReapsAConnectionWhoseRequestIsBeingHandled) {
  Connection conn;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(conn.port, 0.3), &closed);
  reaper.RequestStarted(conn.peer);  // a long poll: nothing sent for longer than the deadline
  std::this_thread::sleep_for(milliseconds(400));
  EXPECT_EQ(reaper.ReapOnce(), 0);
  EXPECT_FALSE(conn.ClientSeesEnd());
  reaper.RequestFinished(conn.peer);
  EXPECT_EQ(reaper.ReapOnce(), 1);
}

TEST(ConnectionReaper, LeavesOtherPortsAlone) {
  Connection ours, other;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(ours.port, 0.2), &closed);
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_EQ(reaper.ReapOnce(), 1);
  EXPECT_TRUE(ours.ClientSeesEnd());
  EXPECT_FALSE(other.ClientSeesEnd());
}

TEST(ConnectionReaper, ItsThreadReapsWithinTheDeadlineAndAScan) {
  Connection conn;
  std::atomic<int64_t> closed{0};
  ConnectionReaper reaper(Options(conn.port, 0.2), &closed);
  const auto t0 = std::chrono::steady_clock::now();
  reaper.Start();
  char c;
  EXPECT_EQ(recv(conn.client, &c, 1, 0), 0) << "blocks until the server end is shut down";
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.2);
  EXPECT_LT(s, 0.2 + reaper.scan_interval_s() + 1.0) << "1 s of slack for a loaded machine";
  reaper.Stop();
  EXPECT_EQ(closed.load(), 1);
}

}  // namespace
}  // namespace server
