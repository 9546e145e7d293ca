#include "server/ws/ws_hub.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include <nlohmann/json.hpp>

namespace server {
namespace {

// A JSON string literal; invalid UTF-8 is replaced rather than thrown on.
std::string JsonString(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string LaggedJson(const std::string& topic, int64_t seq, int64_t dropped) {
  WsMessage notice;
  notice.topic = topic;
  notice.seq = seq;
  notice.type = "lagged";
  notice.data_json = "{\"dropped\":" + std::to_string(dropped) + "}";
  return notice.ToJson();
}

}  // namespace

std::string WsMessage::ToJson() const {
  const std::string topic_json = JsonString(topic);
  const std::string type_json = JsonString(type);
  const std::string seq_text = std::to_string(seq);
  std::string out;
  out.reserve(40 + topic_json.size() + type_json.size() + seq_text.size() + data_json.size());
  out += "{\"topic\":";
  out += topic_json;
  out += ",\"seq\":";
  out += seq_text;
  out += ",\"type\":";
  out += type_json;
  out += ",\"data\":";
  out += data_json.empty() ? std::string("{}") : data_json;
  out += '}';
  return out;
}

WsHub::WsHub(const WsHubOptions& options, ReplayFn replay)
    : options_(options), replay_(std::move(replay)) {
  options_.client_queue_max = std::max<size_t>(1, options_.client_queue_max);
}

std::shared_ptr<const WsHub::Shared> WsHub::MakeShared(const WsMessage& message) {
  auto shared = std::make_shared<Shared>();
  shared->topic = message.topic;
  shared->seq = message.seq;
  shared->droppable = message.type == "frame";
  // The payload is spliced into every client's text unparsed, so check once that it is JSON:
  // one bad producer must not break every browser's JSON.parse.
  if (message.data_json.empty() || nlohmann::json::accept(message.data_json)) {
    shared->json = message.ToJson();
  } else {
    WsMessage fixed = message;
    fixed.data_json = R"({"error":"invalid data_json"})";
    shared->json = fixed.ToJson();
  }
  return shared;
}

int64_t WsHub::AddClient(const std::vector<std::string>& topics, int64_t since,
                         std::function<void()> on_ready) {
  const std::set<std::string> topic_set(topics.begin(), topics.end());
  const bool replay = since >= 0 && replay_ && !topic_set.empty();
  int64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_id_++;
    auto client = std::make_unique<Client>();
    client->topics = topic_set;
    client->replaying = replay;
    client->on_ready = std::move(on_ready);
    clients_[id] = std::move(client);
  }
  if (!replay) return id;

  // Registered first, so live messages are held from here on; the store is read without the
  // lock (it may be slow) and the two are merged by seq below.
  std::map<std::string, std::vector<std::shared_ptr<const Shared>>> history;
  bool failed = false;
  for (const std::string& topic : topic_set) {
    std::vector<WsMessage> stored;
    try {
      stored = replay_(topic, since);
    } catch (...) {
      failed = true;  // the client cannot be given a gapless stream: close it
      break;
    }
    auto& out = history[topic];
    int64_t last = since;
    for (const WsMessage& m : stored) {
      if (m.topic != topic || m.seq <= last) continue;  // out of order or foreign: skip
      last = m.seq;
      out.push_back(MakeShared(m));
    }
  }

  std::lock_guard<std::mutex> lock(mutex_);
  auto it = clients_.find(id);
  if (it == clients_.end()) return id;
  Client* client = it->second.get();
  client->replaying = false;
  if (failed) {
    client->close = true;
    client->queue.clear();
    client->notices = 0;
  } else {
    std::map<std::string, int64_t> replayed_to;
    for (auto& [topic, messages] : history) {
      if (messages.empty()) continue;
      const int64_t last = messages.back()->seq;
      replayed_to[topic] = last;
      int64_t& seen = client->last_seq[topic];
      seen = std::max(seen, last);
      for (auto& m : messages) client->replay.push_back(Entry{std::move(m), {}, 0, 0});
    }
    // Live messages that arrived while the store was read: keep only what the replay lacks.
    std::deque<Entry> live;
    for (Entry& e : client->queue) {
      const std::string& topic = e.message ? e.message->topic : e.lag_topic;
      const int64_t seq = e.message ? e.message->seq : e.lag_seq;
      auto r = replayed_to.find(topic);
      if (r != replayed_to.end() && seq <= r->second) {
        if (!e.message) --client->notices;
        continue;
      }
      live.push_back(std::move(e));
    }
    client->queue = std::move(live);
  }
  if (client->on_ready) client->on_ready();
  if (waiters_ > 0) cv_.notify_all();
  return id;
}

void WsHub::RemoveClient(int64_t client_id) {
  std::unique_ptr<Client> gone;  // destroyed outside the lock
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = clients_.find(client_id);
    if (it == clients_.end()) return;
    gone = std::move(it->second);
    clients_.erase(it);
    if (waiters_ > 0) cv_.notify_all();
  }
}

bool WsHub::PopMessage(int64_t client_id, int timeout_ms, std::string* out, bool* closed) {
  *closed = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  Entry entry;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      auto it = clients_.find(client_id);
      if (it == clients_.end() || it->second->close) {
        *closed = true;
        return false;
      }
      Client* client = it->second.get();
      if (!client->replaying && !client->replay.empty()) {
        entry = std::move(client->replay.front());
        client->replay.pop_front();
        break;
      }
      if (!client->replaying && !client->queue.empty()) {
        entry = std::move(client->queue.front());
        client->queue.pop_front();
        if (!entry.message) --client->notices;
        break;
      }
      if (timeout_ms <= 0 || std::chrono::steady_clock::now() >= deadline) return false;
      ++waiters_;
      cv_.wait_until(lock, deadline);
      --waiters_;
    }
  }
  if (entry.message) {
    *out = entry.message->json;
  } else {
    *out = LaggedJson(entry.lag_topic, entry.lag_seq, entry.lag_dropped);
  }
  return true;
}

void WsHub::Publish(const WsMessage& message) {
  const std::shared_ptr<const Shared> shared = MakeShared(message);  // outside the lock
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [id, client] : clients_) {
    if (client->topics.count(message.topic) != 0) EnqueueLocked(client.get(), shared);
  }
  if (waiters_ > 0) cv_.notify_all();
}

void WsHub::EnqueueLocked(Client* client, const std::shared_ptr<const Shared>& message) {
  if (client->close) return;
  auto seen = client->last_seq.find(message->topic);
  if (seen != client->last_seq.end() && message->seq <= seen->second) return;  // a repeat
  client->last_seq[message->topic] = message->seq;
  client->queue.push_back(Entry{message, {}, 0, 0});
  while (client->queue.size() - client->notices > options_.client_queue_max) {
    if (!DropOldestFrameLocked(client)) {
      // Nothing may be dropped (all episodes, statuses...): disconnect; those are in the store,
      // so the client reconnects with since= and misses nothing.
      client->close = true;
      client->queue.clear();
      client->replay.clear();
      client->notices = 0;
      break;
    }
  }
  if (client->on_ready && !client->replaying) client->on_ready();
}

bool WsHub::DropOldestFrameLocked(Client* client) {
  std::deque<Entry>& q = client->queue;
  for (size_t i = 0; i < q.size(); ++i) {
    if (!q[i].message || !q[i].message->droppable) continue;
    Entry notice;
    notice.lag_topic = q[i].message->topic;
    notice.lag_seq = q[i].message->seq;
    notice.lag_dropped = 1;
    // Every notice sits before every frame (each took the place of the then-oldest frame), so
    // an earlier notice of this topic is before i: fold it into the new one, which takes the
    // dropped frame's place and keeps the topic's seqs increasing.
    for (size_t j = 0; j < i; ++j) {
      if (!q[j].message && q[j].lag_topic == notice.lag_topic) {
        notice.lag_dropped += q[j].lag_dropped;
        q.erase(q.begin() + static_cast<std::ptrdiff_t>(j));
        --client->notices;
        --i;
        break;
      }
    }
    q[i] = std::move(notice);
    ++client->notices;
    ++dropped_;
    return true;
  }
  return false;
}

size_t WsHub::client_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return clients_.size();
}

int64_t WsHub::dropped_messages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

}  // namespace server
