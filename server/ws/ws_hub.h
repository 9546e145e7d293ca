// WsHub: topics, sequence numbers and per-client bounded queues for WebSocket streaming, with no
// networking inside (ws_server.cc owns Boost.Beast). Producers Publish(); each connection pops
// its client's next message, either blocking in PopMessage() or woken by the on_ready callback
// given to AddClient(). A slow client never blocks a producer: when its queue is full the oldest
// droppable message ("frame") goes, the client gets a "lagged" notice in its place, and if nothing
// is droppable the client is marked for closing. Thread-safe.
//
// The lagged notice: {"topic": T, "seq": S, "type": "lagged", "data": {"dropped": N}} where T is
// the topic of the dropped frames, N how many were dropped since the previous notice of T, and S
// the seq of the last one dropped. It sits where that frame was, so the seqs a client sees on a
// topic still only increase; a client may resume with since=S (frames dropped live stay lost).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace server {

// On the wire: {"topic": ..., "seq": ..., "type": ..., "data": {...}}.
struct WsMessage {
  std::string topic;      // "jobs" or "run:ID"
  int64_t seq = 0;        // per topic, increasing; equals the stored event's seq
  std::string type;       // "episode", "frame", "status", ...
  std::string data_json;  // one JSON value, spliced as is ("{}" when empty)
  std::string ToJson() const;
};

struct WsHubOptions {
  size_t client_queue_max = 512;  // live messages waiting per client (a replay may add more)
};

class WsHub {
 public:
  // Messages of `topic` with seq > since, from the store (for reconnecting clients), in seq
  // order. It runs without the hub lock, so it must return every message whose Publish() began
  // before the AddClient() call that asks (publish after the store has the event); messages
  // published meanwhile are merged by seq, never lost or repeated.
  using ReplayFn = std::function<std::vector<WsMessage>(const std::string& topic, int64_t since)>;
  WsHub(const WsHubOptions& options, ReplayFn replay);

  // Registers a client on `topics`; with since >= 0 the stored history after `since` is queued
  // first (each topic replayed from the store, then live messages without gaps or repeats).
  // on_ready (optional) is called, under the hub lock, whenever the client has a new message or
  // must be closed; it must be quick and must not call back into the hub (post a wake-up).
  int64_t AddClient(const std::vector<std::string>& topics, int64_t since,
                    std::function<void()> on_ready = nullptr);
  void RemoveClient(int64_t client_id);
  // Waits up to timeout_ms (0: does not wait) for the client's next message. False on timeout or
  // when the client is gone or must be closed (*closed = true then).
  bool PopMessage(int64_t client_id, int timeout_ms, std::string* out, bool* closed);

  // Queues `message` for every client subscribed to its topic. A client that already has this
  // topic's seq (or a later one) skips it. Never waits for a client.
  void Publish(const WsMessage& message);
  size_t client_count() const;
  int64_t dropped_messages() const;  // frames dropped for slow clients, all clients together

 private:
  struct Shared {  // one published message, serialised once for every client
    std::string topic;
    int64_t seq = 0;
    bool droppable = false;  // type "frame"
    std::string json;
  };
  struct Entry {
    std::shared_ptr<const Shared> message;  // null: a lagged notice
    std::string lag_topic;
    int64_t lag_seq = 0;
    int64_t lag_dropped = 0;
  };
  struct Client {
    std::set<std::string> topics;
    std::map<std::string, int64_t> last_seq;  // per topic: what was queued, to skip repeats
    std::deque<Entry> replay;  // history from the store, delivered first, not bounded
    std::deque<Entry> queue;   // live messages and lagged notices
    size_t notices = 0;        // lagged notices in `queue` (not counted against the bound)
    bool replaying = false;    // AddClient is still fetching history: hold live messages
    bool close = false;
    std::function<void()> on_ready;
  };
  void EnqueueLocked(Client* client, const std::shared_ptr<const Shared>& message);
  bool DropOldestFrameLocked(Client* client);
  static std::shared_ptr<const Shared> MakeShared(const WsMessage& message);

  WsHubOptions options_;
  ReplayFn replay_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int waiters_ = 0;  // threads blocked in PopMessage
  std::map<int64_t, std::unique_ptr<Client>> clients_;
  int64_t next_id_ = 1;
  int64_t dropped_ = 0;
};

}  // namespace server
