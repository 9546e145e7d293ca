#include "server/ws/ws_hub.h"

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace server {
namespace {

using nlohmann::json;

WsMessage Msg(const std::string& topic, int64_t seq, const std::string& type = "episode",
              const std::string& data = "{}") {
  return WsMessage{topic, seq, type, data};
}

// Pops without waiting; nullopt-like empty json when nothing is queued.
json Pop(WsHub* hub, int64_t id, bool* closed = nullptr) {
  std::string out;
  bool was_closed = false;
  if (!hub->PopMessage(id, 0, &out, &was_closed)) {
    if (closed) *closed = was_closed;
    return json();
  }
  if (closed) *closed = false;
  return json::parse(out);
}

std::vector<int64_t> PopSeqs(WsHub* hub, int64_t id) {
  std::vector<int64_t> seqs;
  for (json m = Pop(hub, id); !m.is_null(); m = Pop(hub, id)) seqs.push_back(m["seq"]);
  return seqs;
}

TEST(WsMessage, ToJsonHasTheFourFieldsAndSplicesData) {
  const json j = json::parse(Msg("run:7", 42, "frame", R"({"t":1.5,"xs":[1,2]})").ToJson());
  EXPECT_EQ(j.size(), 4u);
  EXPECT_EQ(j["topic"], "run:7");
  EXPECT_EQ(j["seq"], 42);
  EXPECT_EQ(j["type"], "frame");
  EXPECT_EQ(j["data"], json::parse(R"({"t":1.5,"xs":[1,2]})"));
  // Empty data becomes {}; strings are escaped.
  const json e = json::parse(Msg("we\"ird", 1, "a\nb", "").ToJson());
  EXPECT_EQ(e["topic"], "we\"ird");
  EXPECT_EQ(e["type"], "a\nb");
  EXPECT_EQ(e["data"], json::object());
}

TEST(WsHub, DeliversInOrderToSubscribersOfTheTopicOnly) {
  WsHub hub(WsHubOptions{}, nullptr);
  const int64_t run1 = hub.AddClient({"run:1"}, -1);
  const int64_t jobs = hub.AddClient({"jobs"}, -1);
  const int64_t both = hub.AddClient({"run:1", "jobs"}, -1);
  EXPECT_EQ(hub.client_count(), 3u);
  hub.Publish(Msg("run:1", 1));
  hub.Publish(Msg("jobs", 1));
  hub.Publish(Msg("run:2", 1));
  hub.Publish(Msg("run:1", 2));
  EXPECT_EQ(PopSeqs(&hub, run1), (std::vector<int64_t>{1, 2}));
  const json j = Pop(&hub, jobs);
  EXPECT_EQ(j["topic"], "jobs");
  EXPECT_TRUE(Pop(&hub, jobs).is_null());
  std::vector<std::string> topics;
  for (json m = Pop(&hub, both); !m.is_null(); m = Pop(&hub, both)) topics.push_back(m["topic"]);
  EXPECT_EQ(topics, (std::vector<std::string>{"run:1", "jobs", "run:1"}));
}

TEST(WsHub, SkipsRepeatedAndOlderSeqs) {
  WsHub hub(WsHubOptions{}, nullptr);
  const int64_t id = hub.AddClient({"run:1"}, -1);
  hub.Publish(Msg("run:1", 5));
  hub.Publish(Msg("run:1", 5));
  hub.Publish(Msg("run:1", 3));
  hub.Publish(Msg("run:1", 6));
  EXPECT_EQ(PopSeqs(&hub, id), (std::vector<int64_t>{5, 6}));
}

TEST(WsHub, InvalidDataIsReplacedNotForwarded) {
  WsHub hub(WsHubOptions{}, nullptr);
  const int64_t id = hub.AddClient({"jobs"}, -1);
  hub.Publish(Msg("jobs", 1, "status", "{not json"));
  const json j = Pop(&hub, id);  // would throw on a broken message
  EXPECT_EQ(j["data"]["error"], "invalid data_json");
}

TEST(WsHub, OverflowDropsOldestFramesBehindOneLaggedNoticeInTheirPlace) {
  WsHubOptions options;
  options.client_queue_max = 4;
  WsHub hub(options, nullptr);
  const int64_t id = hub.AddClient({"run:1"}, -1);
  hub.Publish(Msg("run:1", 1, "episode"));
  for (int64_t seq = 2; seq <= 6; ++seq) hub.Publish(Msg("run:1", seq, "frame"));
  // Queue of 4 real messages: 1 (episode, kept), frames 2 and 3 dropped, 4, 5, 6.
  EXPECT_EQ(hub.dropped_messages(), 2);
  std::vector<json> got;
  for (json m = Pop(&hub, id); !m.is_null(); m = Pop(&hub, id)) got.push_back(m);
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0]["seq"], 1);
  EXPECT_EQ(got[1]["type"], "lagged");
  EXPECT_EQ(got[1]["topic"], "run:1");
  EXPECT_EQ(got[1]["seq"], 3);  // the last frame dropped
  EXPECT_EQ(got[1]["data"]["dropped"], 2);
  EXPECT_EQ(got[2]["seq"], 4);
  EXPECT_EQ(got[4]["seq"], 6);
  // Once delivered, the next overflow starts a new notice.
  for (int64_t seq = 7; seq <= 12; ++seq) hub.Publish(Msg("run:1", seq, "frame"));
  const json again = Pop(&hub, id);
  EXPECT_EQ(again["type"], "lagged");
  EXPECT_EQ(again["data"]["dropped"], 2);
  EXPECT_EQ(again["seq"], 8);
  EXPECT_EQ(PopSeqs(&hub, id), (std::vector<int64_t>{9, 10, 11, 12}));
}

TEST(WsHub, OverflowWithNothingDroppableClosesTheClientOnly) {
  WsHubOptions options;
  options.client_queue_max = 2;
  WsHub hub(options, nullptr);
  const int64_t slow = hub.AddClient({"run:1"}, -1);
  const int64_t fast = hub.AddClient({"run:1"}, -1);
  hub.Publish(Msg("run:1", 1));
  hub.Publish(Msg("run:1", 2));
  EXPECT_EQ(Pop(&hub, fast)["seq"], 1);
  hub.Publish(Msg("run:1", 3));  // slow: 3 episodes > 2, nothing droppable
  bool closed = false;
  EXPECT_TRUE(Pop(&hub, slow, &closed).is_null());
  EXPECT_TRUE(closed);
  EXPECT_EQ(PopSeqs(&hub, fast), (std::vector<int64_t>{2, 3}));
}

TEST(WsHub, ReplaysHistoryAfterSinceThenLive) {
  WsHub hub(WsHubOptions{}, [](const std::string& topic, int64_t since) {
    std::vector<WsMessage> out;
    for (int64_t seq = since + 1; seq <= 5; ++seq) out.push_back(Msg(topic, seq));
    return out;
  });
  const int64_t id = hub.AddClient({"run:1"}, 2);
  hub.Publish(Msg("run:1", 5));  // already replayed
  hub.Publish(Msg("run:1", 6));
  EXPECT_EQ(PopSeqs(&hub, id), (std::vector<int64_t>{3, 4, 5, 6}));
  // since < 0: no replay at all.
  const int64_t live = hub.AddClient({"run:1"}, -1);
  hub.Publish(Msg("run:1", 7));
  EXPECT_EQ(PopSeqs(&hub, live), (std::vector<int64_t>{7}));
}

TEST(WsHub, MessagesPublishedDuringTheReplayAreMergedWithoutGapsOrRepeats) {
  // The store is read without the hub lock; what is published meanwhile (here from inside the
  // replay, the worst moment) is held and merged by seq.
  WsHub* hub_ptr = nullptr;
  std::vector<WsMessage> store;
  for (int64_t seq = 1; seq <= 5; ++seq) store.push_back(Msg("run:1", seq));
  WsHub hub(WsHubOptions{}, [&](const std::string&, int64_t since) {
    store.push_back(Msg("run:1", 6));
    hub_ptr->Publish(store.back());  // in the store and live: must come once
    std::vector<WsMessage> out;
    for (const WsMessage& m : store) {
      if (m.seq > since) out.push_back(m);
    }
    hub_ptr->Publish(Msg("run:1", 7));  // after the read: only live
    return out;
  });
  hub_ptr = &hub;
  const int64_t id = hub.AddClient({"run:1"}, 2);
  hub.Publish(Msg("run:1", 8));
  EXPECT_EQ(PopSeqs(&hub, id), (std::vector<int64_t>{3, 4, 5, 6, 7, 8}));
}

TEST(WsHub, ReplayIsNotBoundedByTheLiveQueue) {
  WsHubOptions options;
  options.client_queue_max = 4;
  WsHub hub(options, [](const std::string& topic, int64_t since) {
    std::vector<WsMessage> out;
    for (int64_t seq = since + 1; seq <= 100; ++seq) out.push_back(Msg(topic, seq));
    return out;
  });
  const int64_t id = hub.AddClient({"jobs"}, 0);
  const std::vector<int64_t> seqs = PopSeqs(&hub, id);
  ASSERT_EQ(seqs.size(), 100u);
  EXPECT_EQ(seqs.front(), 1);
  EXPECT_EQ(seqs.back(), 100);
}

TEST(WsHub, PopWaitsForAPublishAndRemoveWakesIt) {
  WsHub hub(WsHubOptions{}, nullptr);
  const int64_t id = hub.AddClient({"run:1"}, -1);
  std::string out;
  bool closed = true;
  EXPECT_FALSE(hub.PopMessage(id, 20, &out, &closed));  // timeout
  EXPECT_FALSE(closed);
  std::thread publisher([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    hub.Publish(Msg("run:1", 1));
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(hub.PopMessage(id, 5000, &out, &closed));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4));
  publisher.join();
  std::thread remover([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    hub.RemoveClient(id);
  });
  EXPECT_FALSE(hub.PopMessage(id, 5000, &out, &closed));
  EXPECT_TRUE(closed);
  remover.join();
  EXPECT_EQ(hub.client_count(), 0u);
}

TEST(WsHub, OnReadyFiresForEachQueuedMessageAndForAClose) {
  WsHubOptions options;
  options.client_queue_max = 1;
  WsHub hub(options, nullptr);
  std::atomic<int> ready{0};
  hub.AddClient({"run:1"}, -1, [&] { ++ready; });
  hub.Publish(Msg("run:2", 1));
  EXPECT_EQ(ready, 0);
  hub.Publish(Msg("run:1", 1));
  EXPECT_EQ(ready, 1);
  hub.Publish(Msg("run:1", 2));  // overflow, nothing droppable: close
  EXPECT_EQ(ready, 2);
}

}  // namespace
}  // namespace server
