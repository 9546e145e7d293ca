// WsServer end to end: a real server on 127.0.0.1 (port 0) and real Beast clients.
#include "server/ws/ws_server.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/server/ws/ws_test_client.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/wait_until.h"

namespace server {
namespace {

using nlohmann::json;
using wstest::Headers;
using wstest::Ms;
using wstest::TestWsClient;
using Clock = std::chrono::steady_clock;

WsMessage Msg(const std::string& topic, int64_t seq, const std::string& type = "episode",
              const std::string& data = "{}") {
  return WsMessage{topic, seq, type, data};
}

// About 1 KB of frame payload.
std::string FrameData(int64_t seq) {
  return R"({"i":)" + std::to_string(seq) + R"(,"pad":")" + std::string(1000, 'x') + "\"}";
}

// The server's own threads close connections and drop clients: nothing signals the test.
template <class Pred>
bool WaitFor(Pred pred) {
  return testutil::WaitUntil(pred, /*timeout_s=*/3.0, /*poll_ms=*/2) >= 0.0;
}

class WsServerTest : public ::testing::Test {
 protected:
  // A vector standing in for the store; Replay() is what the server gives the hub.
  void Store(const WsMessage& m) {
    std::lock_guard<std::mutex> lock(store_mutex_);
    store_.push_back(m);
  }
  std::vector<WsMessage> Replay(const std::string& topic, int64_t since) {
    if (replay_delay_.count() > 0) std::this_thread::sleep_for(replay_delay_);
    std::lock_guard<std::mutex> lock(store_mutex_);
    std::vector<WsMessage> out;
    for (const WsMessage& m : store_) {
      if (m.topic == topic && m.seq > since) out.push_back(m);
    }
    return out;
  }

  void StartServer(WsServerOptions options = {}, WsHubOptions hub_options = {}) {
    hub_ = std::make_unique<WsHub>(hub_options, [this](const std::string& topic, int64_t since) {
      return Replay(topic, since);
    });
    options.host = "127.0.0.1";
    options.port = 0;
    server_ = std::make_unique<WsServer>(options, hub_.get());
    ASSERT_OK(server_->Start());
    ASSERT_GT(server_->port(), 0);
  }

  std::unique_ptr<TestWsClient> Connect(const std::string& target, const Headers& headers = {},
                                        int receive_buffer = 0) {
    auto client = std::make_unique<TestWsClient>(server_->port());
    const wstest::Upgrade up = client->Connect(target, headers, receive_buffer);
    EXPECT_TRUE(up.ok) << target << ": " << up.status << " " << up.error << " " << up.body;
    return client;
  }

  void TearDown() override {
    if (server_) server_->Stop();
  }

  std::mutex store_mutex_;
  std::vector<WsMessage> store_;
  Ms replay_delay_{0};
  std::unique_ptr<WsHub> hub_;
  std::unique_ptr<WsServer> server_;
};

TEST_F(WsServerTest, SubscriberReceivesPublishedMessagesInOrder) {
  StartServer();
  auto client = Connect("/ws?topics=run:1");
  // Registered before the upgrade completes: nothing published from here on is missed.
  for (int64_t seq = 1; seq <= 3; ++seq) {
    hub_->Publish(Msg("run:1", seq, "episode", R"({"return":)" + std::to_string(seq * 10) + "}"));
  }
  for (int64_t seq = 1; seq <= 3; ++seq) {
    const std::optional<json> m = client->ReadJson();
    ASSERT_TRUE(m) << "message " << seq;
    ASSERT_TRUE(m->is_object());
    EXPECT_EQ(m->size(), 4u);
    EXPECT_EQ((*m)["topic"], "run:1");
    EXPECT_EQ((*m)["seq"], seq);
    EXPECT_EQ((*m)["type"], "episode");
    EXPECT_EQ((*m)["data"]["return"], seq * 10);
  }
}

TEST_F(WsServerTest, SinceReplaysFromTheStoreWithoutGapsOrRepeatsWhilePublishing) {
  StartServer();
  constexpr int64_t kStored = 10, kLast = 80;
  for (int64_t seq = 1; seq <= kStored; ++seq) Store(Msg("run:1", seq));
  replay_delay_ = Ms(40);  // widen the window in which live messages race the replay
  std::atomic<bool> go{false};
  std::thread publisher([&] {
    while (!go) std::this_thread::yield();
    for (int64_t seq = kStored + 1; seq <= kLast; ++seq) {
      Store(Msg("run:1", seq));  // store first, then publish, as the server does
      hub_->Publish(Msg("run:1", seq));
      std::this_thread::sleep_for(Ms(1));
    }
  });
  go = true;
  auto client = Connect("/ws?topics=run:1&since=2");
  std::vector<int64_t> seqs;
  while (seqs.empty() || seqs.back() < kLast) {
    const std::optional<json> m = client->ReadJson();
    ASSERT_TRUE(m) << "after " << seqs.size() << " messages";
    seqs.push_back((*m)["seq"]);
  }
  publisher.join();
  std::vector<int64_t> expected;
  for (int64_t seq = 3; seq <= kLast; ++seq) expected.push_back(seq);
  EXPECT_EQ(seqs, expected);
}

TEST_F(WsServerTest, ClientsGetOnlyTheirTopics) {
  StartServer();
  auto jobs = Connect("/ws?topics=jobs");
  auto run1 = Connect("/ws?topics=run:1");
  auto both = Connect("/ws?topics=run:1,jobs");
  hub_->Publish(Msg("run:1", 1));
  hub_->Publish(Msg("run:2", 1));
  hub_->Publish(Msg("jobs", 1, "status"));
  hub_->Publish(Msg("run:1", 2));
  auto next = [](TestWsClient* c) {
    const std::optional<json> m = c->ReadJson();
    return m ? (*m)["topic"].get<std::string>() + "/" + std::to_string((*m)["seq"].get<int64_t>())
             : std::string("none");
  };
  EXPECT_EQ(next(jobs.get()), "jobs/1");
  EXPECT_EQ(next(run1.get()), "run:1/1");
  EXPECT_EQ(next(run1.get()), "run:1/2");
  EXPECT_EQ(next(both.get()), "run:1/1");
  EXPECT_EQ(next(both.get()), "jobs/1");
  EXPECT_EQ(next(both.get()), "run:1/2");
  hub_->Publish(Msg("jobs", 2, "status"));  // jobs saw neither run:1 nor run:2 before this
  EXPECT_EQ(next(jobs.get()), "jobs/2");
}

TEST_F(WsServerTest, BadUpgradeRequestsGetAnHttpError) {
  WsServerOptions options;
  options.allowed_origins = {"http://127.0.0.1:8080"};
  options.token = "s3cret";
  StartServer(options);
  const Headers good_origin = {{"Origin", "http://127.0.0.1:8080"}};
  struct Case {
    std::string target;
    Headers headers;
    int status;  // 101: accepted
  };
  const std::vector<Case> cases = {
      {"/nope?topics=jobs&token=s3cret", {}, 404},
      {"/ws/x?topics=jobs&token=s3cret", {}, 404},
      {"/ws?token=s3cret", {}, 400},
      {"/ws?topics=&token=s3cret", {}, 400},
      {"/ws?topics=run:0&token=s3cret", {}, 400},
      {"/ws?topics=run:-3&token=s3cret", {}, 400},
      {"/ws?topics=run:abc&token=s3cret", {}, 400},
      {"/ws?topics=run:1,,jobs&token=s3cret", {}, 400},
      {"/ws?topics=metrics&token=s3cret", {}, 400},
      {"/ws?topics=jobs&since=-1&token=s3cret", {}, 400},
      {"/ws?topics=jobs&since=x&token=s3cret", {}, 400},
      {"/ws?topics=jobs&token=s3cret", {{"Origin", "http://evil.example"}}, 403},
      {"/ws?topics=jobs&token=s3cret", {{"Origin", "null"}}, 403},
      {"/ws?topics=jobs", {}, 401},
      {"/ws?topics=jobs&token=wrong", {}, 401},
      {"/ws?topics=jobs", {{"Authorization", "Bearer wrong"}}, 401},
      {"/ws?topics=jobs", {{"Authorization", "Bearer s3cret"}}, 101},
      {"/ws?topics=jobs&token=s3cret", good_origin, 101},
      {"/ws?topics=run%3A12%2Cjobs&since=0&token=s3cret", good_origin, 101},
  };
  for (const Case& c : cases) {
    TestWsClient client(server_->port());
    const wstest::Upgrade up = client.Connect(c.target, c.headers);
    EXPECT_EQ(up.status, c.status) << c.target << " " << up.error;
    EXPECT_EQ(up.ok, c.status == 101) << c.target;
    if (c.status != 101) {
      EXPECT_FALSE(up.body.empty()) << c.target;
    }
  }
  EXPECT_EQ(wstest::PlainGet(server_->port(), "/ws?topics=jobs&token=s3cret"), 426);
  EXPECT_EQ(wstest::PlainGet(server_->port(), "/"), 404);
  EXPECT_TRUE(WaitFor([&] { return server_->connection_count() == 0; }));
  EXPECT_EQ(hub_->client_count(), 0u);
}

TEST_F(WsServerTest, SlowConsumerLosesOldFramesButHoldsBackNobody) {
  WsServerOptions options;
  options.send_buffer_bytes = 4096;
  WsHubOptions hub_options;
  hub_options.client_queue_max = 32;
  StartServer(options, hub_options);
  auto slow = Connect("/ws?topics=run:1", {}, /*receive_buffer=*/4096);  // never reads (yet)
  auto fast = Connect("/ws?topics=run:1");
  constexpr int64_t kFrames = 3000, kBatch = 16;
  Clock::duration publishing{0};
  const auto t0 = Clock::now();
  int64_t received = 0;
  bool fast_lagged = false;
  for (int64_t seq = 1; seq <= kFrames; ++seq) {
    const WsMessage m = Msg("run:1", seq, "frame", FrameData(seq));
    const auto p0 = Clock::now();
    hub_->Publish(m);
    publishing += Clock::now() - p0;
    // The fast client keeps up batch by batch, so its own queue never overflows.
    if (seq % kBatch == 0 || seq == kFrames) {
      while (received < seq) {
        const std::optional<json> got = fast->ReadJson(Ms(2000));
        ASSERT_TRUE(got) << "fast client stalled after " << received;
        fast_lagged = fast_lagged || (*got)["type"] == "lagged";
        ASSERT_EQ((*got)["seq"], received + 1);
        ++received;
      }
    }
  }
  const auto fast_time = Clock::now() - t0;
  EXPECT_EQ(received, kFrames);
  EXPECT_FALSE(fast_lagged);
  EXPECT_LT(fast_time, std::chrono::seconds(5));   // typically ~0.1 s
  EXPECT_LT(publishing, std::chrono::seconds(1));  // typically a few ms
  EXPECT_GT(hub_->dropped_messages(), kFrames / 2);

  // The slow client, reading at last: increasing seqs, frames plus dropped adds up, one or more
  // lagged notices, and the newest frame at the end.
  int64_t frames = 0, dropped = 0, notices = 0, last_seq = 0;
  while (last_seq < kFrames) {
    const std::optional<json> m = slow->ReadJson(Ms(2000));
    ASSERT_TRUE(m) << "slow client after seq " << last_seq;
    ASSERT_GT((*m)["seq"].get<int64_t>(), last_seq);
    last_seq = (*m)["seq"];
    if ((*m)["type"] == "lagged") {
      ++notices;
      dropped += (*m)["data"]["dropped"].get<int64_t>();
    } else {
      ASSERT_EQ((*m)["type"], "frame");
      ASSERT_EQ((*m)["data"]["i"], last_seq);
      ++frames;
    }
  }
  EXPECT_GE(notices, 1);
  EXPECT_EQ(frames + dropped, kFrames);
  EXPECT_EQ(dropped, hub_->dropped_messages());
}

TEST_F(WsServerTest, SlowConsumerWithNothingDroppableIsClosedAndCanResume) {
  WsServerOptions options;
  options.send_buffer_bytes = 4096;
  WsHubOptions hub_options;
  hub_options.client_queue_max = 8;
  StartServer(options, hub_options);
  auto slow = Connect("/ws?topics=run:1", {}, /*receive_buffer=*/4096);
  constexpr int64_t kEpisodes = 300;
  for (int64_t seq = 1; seq <= kEpisodes; ++seq) {
    const WsMessage m = Msg("run:1", seq, "episode", FrameData(seq));
    Store(m);
    hub_->Publish(m);
  }
  // Its write stays stuck until it reads; then it gets what the kernel held and the close.
  int64_t last_seq = 0;
  while (std::optional<json> m = slow->ReadJson(Ms(2000))) last_seq = (*m)["seq"];
  EXPECT_EQ(slow->close_code(), 1013);  // try again later
  EXPECT_TRUE(WaitFor([&] { return hub_->client_count() == 0; }));
  ASSERT_LT(last_seq, kEpisodes);
  // Reconnecting with since= misses nothing: the rest comes from the store.
  auto again = Connect("/ws?topics=run:1&since=" + std::to_string(last_seq));
  for (int64_t seq = last_seq + 1; seq <= kEpisodes; ++seq) {
    const std::optional<json> m = again->ReadJson();
    ASSERT_TRUE(m);
    ASSERT_EQ((*m)["seq"], seq);
  }
}

TEST_F(WsServerTest, DisconnectedClientsLeaveTheHub) {
  StartServer();
  auto polite = Connect("/ws?topics=jobs");
  auto rude = Connect("/ws?topics=jobs");
  EXPECT_EQ(hub_->client_count(), 2u);
  polite->Close();
  EXPECT_TRUE(WaitFor([&] { return hub_->client_count() == 1; }));
  rude->Abort();  // no close frame
  EXPECT_TRUE(WaitFor([&] { return hub_->client_count() == 0; }));
  EXPECT_TRUE(WaitFor([&] { return server_->connection_count() == 0; }));
}

TEST_F(WsServerTest, StopReturnsWithConnectedClientsAndClosesThem) {
  WsServerOptions options;
  options.send_buffer_bytes = 4096;
  StartServer(options);
  auto idle = Connect("/ws?topics=jobs");
  auto stalled = Connect("/ws?topics=run:1", {}, /*receive_buffer=*/4096);
  for (int64_t seq = 1; seq <= 200; ++seq) {
    hub_->Publish(Msg("run:1", seq, "frame", FrameData(seq)));
  }
  wstest::asio::io_context io;
  wstest::tcp::socket half_open(io);  // TCP connected, upgrade request never sent
  half_open.connect(
      {wstest::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(server_->port())});
  EXPECT_TRUE(WaitFor([&] { return server_->connection_count() == 3; }));
  const auto t0 = Clock::now();
  server_->Stop();
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(3));
  EXPECT_EQ(hub_->client_count(), 0u);
  EXPECT_EQ(server_->connection_count(), 0u);
  EXPECT_FALSE(idle->Read(Ms(2000)));
  EXPECT_EQ(idle->close_code(), 1001);  // going away
  server_->Stop();                      // again: a no-op
}

TEST_F(WsServerTest, StartReportsBindErrors) {
  StartServer();
  WsServerOptions taken;
  taken.host = "127.0.0.1";
  taken.port = server_->port();
  WsServer second(taken, hub_.get());
  const engine::Status status = second.Start();
  EXPECT_EQ(status.code(), engine::StatusCode::kIoError) << status.ToString();
  EXPECT_EQ(server_->Start().code(), engine::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace server
