#include "hw/connection.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "hw/crtp_param.h"

namespace hw {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool IsLogControlReply(const CrtpPacket& p, LogCommand command, uint8_t block_id) {
  return p.Is(CrtpPort::kLog, 1) && p.size == 3 && p.data[0] == static_cast<uint8_t>(command) &&
         (command == LogCommand::kReset || p.data[1] == block_id);
}

std::string ErrnoText(uint8_t error) {
  switch (error) {
    case kErrnoNoEntry:
      return "ENOENT (unknown block or variable)";
    case kErrnoE2Big:
      return "E2BIG (block over 26 bytes)";
    case kErrnoNoExec:
      return "ENOEXEC (unknown command)";
    case kErrnoNoMemory:
      return "ENOMEM (no free block or variable slot)";
    case kErrnoBusy:
      return "EBUSY";
    case kErrnoExists:
      return "EEXIST";
    default:
      return "errno " + std::to_string(error);
  }
}

}  // namespace

const char* ConnectionStateName(ConnectionState state) {
  switch (state) {
    case ConnectionState::kDisconnected:
      return "disconnected";
    case ConnectionState::kConnecting:
      return "connecting";
    case ConnectionState::kToc:
      return "toc";
    case ConnectionState::kReady:
      return "ready";
    case ConnectionState::kLost:
      return "lost";
  }
  return "unknown";
}

Status ConnectionConfig::Validate() const {
  auto check = [](int v, int lo, int hi, const char* field) {
    if (v < lo || v > hi) {
      return Status::InvalidArgument(
          field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    return Status::Ok();
  };
  ENGINE_RETURN_IF_ERROR(check(connect_timeout_ms, 10, 60000, "connect_timeout_ms"));
  ENGINE_RETURN_IF_ERROR(check(request_timeout_ms, 10, 60000, "request_timeout_ms"));
  ENGINE_RETURN_IF_ERROR(check(resend_ms, 5, 10000, "resend_ms"));
  ENGINE_RETURN_IF_ERROR(check(connect_attempts, 1, 10, "connect_attempts"));
  ENGINE_RETURN_IF_ERROR(check(lost_after_ms, 50, 60000, "lost_after_ms"));
  ENGINE_RETURN_IF_ERROR(check(ping_period_ms, 10, 10000, "ping_period_ms"));
  // The firmware levels out after 500 ms without a setpoint: resend well before that.
  ENGINE_RETURN_IF_ERROR(check(setpoint_period_ms, 10, 400, "setpoint_period_ms"));
  ENGINE_RETURN_IF_ERROR(check(poll_ms, 1, 50, "poll_ms"));
  return Status::Ok();
}

Connection::Connection(std::unique_ptr<Link> link, const ConnectionConfig& config)
    : link_(std::move(link)), uri_(link_ ? link_->uri() : ""), config_(config) {}

Connection::~Connection() { Close(); }

StatusOr<int> Connection::AddLogBlock(const std::vector<std::string>& variables, int period_ms,
                                      LogCallback callback) {
  if (state_.load() != ConnectionState::kDisconnected || io_running_.load()) {
    return Status::FailedPrecondition("log blocks must be declared before Connect()");
  }
  if (variables.empty() || variables.size() > 2 * kLogMaxVarsPerPacket) {
    return Status::InvalidArgument("variables", "a log block has 1..18 variables");
  }
  if (period_ms < 10 || period_ms > 2540) {
    return Status::InvalidArgument("period_ms", "must be in 10..2540");
  }
  if (static_cast<int>(blocks_.size()) >= kLogMaxBlocks) {
    return Status::InvalidArgument("variables", "at most 16 log blocks");
  }
  BlockSpec spec;
  spec.variables = variables;
  spec.period_ms = period_ms;
  spec.callback = std::move(callback);
  blocks_.push_back(std::move(spec));
  return static_cast<int>(blocks_.size()) - 1;
}

Status Connection::Connect() {
  if (closed_.load()) return Status::FailedPrecondition("connection to " + uri_ + " is closed");
  if (link_ == nullptr) return Status::FailedPrecondition("no link");
  if (io_running_.load()) return Status::FailedPrecondition("already connected to " + uri_);
  ENGINE_RETURN_IF_ERROR(config_.Validate());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = false;
    recover_ = false;
    outgoing_.clear();
    urgent_.clear();
    keep_alive_.reset();
    pings_.clear();
  }
  blocks_live_ = false;
  state_ = ConnectionState::kConnecting;
  io_running_ = true;
  io_thread_ = std::thread([this] { IoLoop(); });
  recovery_thread_ = std::thread([this] { RecoveryLoop(); });

  auto fail = [this](const Status& s) {
    StopThreads();
    state_ = ConnectionState::kDisconnected;
    std::lock_guard<std::mutex> lock(mutex_);
    last_error_ = s.message();
    return s;
  };
  StatusOr<CrtpPacket> version = Request(
      EncodeProtocolVersionRequest(),
      [](const CrtpPacket& p) { return DecodeProtocolVersionReply(p).has_value(); },
      config_.connect_timeout_ms);
  if (!version.ok()) {
    return fail(Status::IoError("no answer from the Crazyflie at " + uri_ + " within " +
                                std::to_string(config_.connect_timeout_ms) +
                                " ms (is it on, and the channel, address or port right?)"));
  }
  protocol_version_ = *DecodeProtocolVersionReply(*version);

  state_ = ConnectionState::kToc;
  Status s;
  for (int attempt = 0; attempt < config_.connect_attempts; ++attempt) {
    s = DownloadToc(CrtpPort::kLog, &log_toc_);
    if (s.ok()) s = DownloadToc(CrtpPort::kParam, &param_toc_);
    if (s.ok()) {
      // Resolve the block variables against the TOC (once per connect; the TOC is fixed).
      for (BlockSpec& spec : blocks_) {
        spec.types.clear();
        size_t bytes = 0;
        for (const std::string& name : spec.variables) {
          const TocItem* item = log_toc_.Find(name);
          if (item == nullptr) {
            return fail(Status::NotFound("log variable '" + name + "' is not in the log TOC of " +
                                         uri_ + " (missing deck or firmware module?)"));
          }
          const uint8_t type = item->type_byte & 0x0F;
          if (LogTypeSize(type) == 0) {
            return fail(Status::Corrupt("log variable '" + name + "' has unknown type " +
                                        std::to_string(type)));
          }
          spec.types.push_back(static_cast<LogType>(type));
          bytes += LogTypeSize(type);
        }
        if (bytes > kLogMaxBlockBytes) {
          return fail(Status::InvalidArgument(
              "variables", "log block of " + std::to_string(bytes) + " bytes (max 26)"));
        }
      }
      s = SetUpLogBlocks();
    }
    if (s.ok() || s.code() != engine::StatusCode::kIoError) break;
  }
  if (!s.ok()) return fail(s);
  last_rx_s_ = NowS();
  state_ = ConnectionState::kReady;
  return Status::Ok();
}

Status Connection::DownloadToc(CrtpPort port, Toc* toc) {
  const char* what = port == CrtpPort::kLog ? "log" : "param";
  StatusOr<CrtpPacket> reply = Request(EncodeTocInfoRequest(port), [port](const CrtpPacket& p) {
    return p.Is(port, 0) && p.size >= 1 && p.data[0] == 0x03;
  });
  if (!reply.ok())
    return Status::IoError(std::string(what) + " TOC info: " + reply.status().message());
  StatusOr<TocInfo> info = DecodeTocInfo(port, *reply);
  if (!info.ok())
    return Status::Corrupt(std::string(what) + " TOC info: " + info.status().message());
  if (toc->info.crc == info->crc && toc->items.size() == info->count && info->count > 0) {
    toc->info = *info;  // same CRC: the cached items are this TOC
    return Status::Ok();
  }
  Toc fresh;
  fresh.info = *info;
  fresh.items.reserve(info->count);
  for (uint16_t id = 0; id < info->count; ++id) {
    StatusOr<CrtpPacket> item_reply =
        Request(EncodeTocItemRequest(port, id), [port, id](const CrtpPacket& p) {
          if (!p.Is(port, 0) || p.size < 1 || p.data[0] != 0x02) return false;
          return p.size == 1 || (p.size >= 3 && (p.data[1] | (p.data[2] << 8)) == id);
        });
    if (!item_reply.ok()) {
      return Status::IoError(std::string(what) + " TOC item " + std::to_string(id) + ": " +
                             item_reply.status().message());
    }
    StatusOr<std::optional<TocItem>> item = DecodeTocItem(port, *item_reply);
    if (!item.ok()) return Status::Corrupt(item.status().message());
    if (!item->has_value()) {
      return Status::Corrupt(std::string(what) + " TOC announced " + std::to_string(info->count) +
                             " items but item " + std::to_string(id) + " is out of range");
    }
    fresh.items.push_back(std::move(**item));
  }
  *toc = std::move(fresh);
  return Status::Ok();
}

Status Connection::SetUpLogBlocks() {
  blocks_live_ = false;
  StatusOr<CrtpPacket> reset = Request(EncodeLogReset(), [](const CrtpPacket& p) {
    return IsLogControlReply(p, LogCommand::kReset, 0);
  });
  if (!reset.ok()) return Status::IoError("log reset: " + reset.status().message());
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const BlockSpec& spec = blocks_[i];
    const uint8_t id = static_cast<uint8_t>(i);
    std::vector<LogVariable> vars;
    for (size_t v = 0; v < spec.variables.size(); ++v) {
      vars.push_back({spec.types[v], log_toc_.Find(spec.variables[v])->id});
    }
    for (size_t first = 0; first < vars.size(); first += kLogMaxVarsPerPacket) {
      const bool create = first == 0;
      const std::vector<LogVariable> chunk(
          vars.begin() + static_cast<long>(first),
          vars.begin() + static_cast<long>(std::min(vars.size(), first + kLogMaxVarsPerPacket)));
      StatusOr<CrtpPacket> packet =
          create ? EncodeLogCreateBlock(id, chunk) : EncodeLogAppendBlock(id, chunk);
      if (!packet.ok()) return packet.status();
      const LogCommand cmd = create ? LogCommand::kCreateBlockV2 : LogCommand::kAppendBlockV2;
      StatusOr<CrtpPacket> reply = Request(
          *packet, [cmd, id](const CrtpPacket& p) { return IsLogControlReply(p, cmd, id); });
      if (!reply.ok()) {
        return Status::IoError("log block " + std::to_string(i) + ": " + reply.status().message());
      }
      const uint8_t error = reply->data[2];
      // EEXIST on create: a resent create whose first copy arrived, which is success.
      if (error != kErrnoOk && !(create && error == kErrnoExists)) {
        return Status::Internal("log block " + std::to_string(i) + " (" + spec.variables[0] +
                                ", ...): the Crazyflie refused it: " + ErrnoText(error));
      }
    }
    StatusOr<CrtpPacket> started = Request(
        EncodeLogStartBlock(id, LogPeriod10ms(spec.period_ms)),
        [id](const CrtpPacket& p) { return IsLogControlReply(p, LogCommand::kStartBlock, id); });
    if (!started.ok()) {
      return Status::IoError("log block " + std::to_string(i) +
                             " start: " + started.status().message());
    }
    if (started->data[2] != kErrnoOk) {
      return Status::Internal("log block " + std::to_string(i) +
                              " start refused: " + ErrnoText(started->data[2]));
    }
  }
  blocks_live_ = true;
  return Status::Ok();
}

void Connection::StopThreads() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (io_thread_.joinable()) io_thread_.join();
  if (recovery_thread_.joinable()) recovery_thread_.join();
  io_running_ = false;
  blocks_live_ = false;
}

void Connection::Close() {
  StopThreads();
  if (!closed_.exchange(true) && link_ != nullptr) {
    std::lock_guard<std::mutex> lock(link_mutex_);
    link_->Close();
  }
  state_ = ConnectionState::kDisconnected;
}

ConnectionStatus Connection::status() const {
  ConnectionStatus s;
  s.state = state_.load();
  const double last = last_rx_s_.load();
  s.last_rx_age_s = last < 0 ? std::numeric_limits<double>::infinity() : NowS() - last;
  s.sent = sent_.load();
  s.received = received_.load();
  const float link_quality = link_ != nullptr ? link_->quality() : 0.0f;
  std::lock_guard<std::mutex> lock(mutex_);
  s.quality = link_quality >= 0.0f ? link_quality : ping_quality_;
  if (s.state == ConnectionState::kLost || s.state == ConnectionState::kDisconnected) {
    s.quality = 0.0f;
  }
  s.rtt_ms = rtt_ms_;
  s.losses = losses_;
  s.last_error = last_error_;
  return s;
}

StatusOr<CrtpPacket> Connection::Request(const CrtpPacket& request, ReplyMatcher match,
                                         int timeout_ms) {
  auto pending = std::make_shared<Pending>();
  pending->request = request;
  pending->match = std::move(match);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::unique_lock<std::mutex> lock(mutex_);
  if (stop_ || !io_running_.load()) {
    return Status::FailedPrecondition("not connected to " + uri_);
  }
  pending_.push_back(pending);
  cv_.wait_until(lock, deadline, [&] { return pending->reply.has_value() || stop_; });
  for (size_t i = 0; i < pending_.size(); ++i) {
    if (pending_[i] == pending) {
      pending_.erase(pending_.begin() + static_cast<long>(i));
      break;
    }
  }
  if (pending->reply.has_value()) return *pending->reply;
  if (stop_) return Status::Cancelled("connection to " + uri_ + " closed during a request");
  return Status::IoError("no reply to " + PacketToString(request) + " from " + uri_ + " within " +
                         std::to_string(timeout_ms) + " ms");
}

StatusOr<double> Connection::ReadParam(const std::string& name) {
  const TocItem* item = param_toc_.Find(name);
  if (item == nullptr) return Status::NotFound("param '" + name + "' is not in the param TOC");
  const uint16_t id = item->id;
  StatusOr<CrtpPacket> reply = Request(EncodeParamRead(id), [id](const CrtpPacket& p) {
    return p.Is(CrtpPort::kParam, 1) && p.size >= 3 && (p.data[0] | (p.data[1] << 8)) == id;
  });
  if (!reply.ok()) return Status::IoError("reading " + name + ": " + reply.status().message());
  StatusOr<ParamMessage> m = DecodeParamReadReply(*reply);
  if (!m.ok()) return m.status();
  if (m->error != 0) {
    return Status::NotFound("the Crazyflie does not know param " + name + " (errno " +
                            std::to_string(m->error) + ")");
  }
  return DecodeParamValue(item->type_byte, m->value.data(), m->value_size);
}

Status Connection::WriteParam(const std::string& name, double value) {
  const TocItem* item = param_toc_.Find(name);
  if (item == nullptr) return Status::NotFound("param '" + name + "' is not in the param TOC");
  if ((item->type_byte & kParamReadOnly) != 0) {
    return Status::FailedPrecondition("param " + name + " is read-only");
  }
  StatusOr<CrtpPacket> packet = EncodeParamWrite(item->id, item->type_byte, value);
  if (!packet.ok()) return packet.status();
  const uint16_t id = item->id;
  StatusOr<CrtpPacket> reply = Request(*packet, [id](const CrtpPacket& p) {
    return p.Is(CrtpPort::kParam, 2) && p.size >= 3 && (p.data[0] | (p.data[1] << 8)) == id;
  });
  if (!reply.ok()) return Status::IoError("writing " + name + ": " + reply.status().message());
  const CrtpPacket& sent = *packet;
  if (reply->size == sent.size &&
      std::equal(sent.data.begin(), sent.data.begin() + sent.size, reply->data.begin())) {
    return Status::Ok();  // the echo of what we wrote
  }
  return Status::Internal("the Crazyflie refused " + name + " = " + std::to_string(value) +
                          ": reply " + PacketToString(*reply));
}

Status Connection::Send(const CrtpPacket& packet) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stop_ || !io_running_.load()) return Status::FailedPrecondition("not connected to " + uri_);
  outgoing_.push_back(packet);
  return Status::Ok();
}

void Connection::SendUrgent(const CrtpPacket& packet) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (io_running_.load() && !stop_) {
      urgent_.push_back(packet);
      return;
    }
  }
  // No I/O thread: send directly, unless someone else holds the link (then it is closing).
  std::unique_lock<std::mutex> link_lock(link_mutex_, std::try_to_lock);
  if (link_lock.owns_lock() && !closed_.load() && link_ != nullptr) {
    (void)link_->Send(packet);
    ++sent_;
  }
}

void Connection::SetKeepAlive(std::optional<CrtpPacket> setpoint, int hold_ms,
                              std::optional<CrtpPacket> then) {
  std::lock_guard<std::mutex> lock(mutex_);
  keep_alive_ = setpoint;
  keep_alive_then_ = hold_ms > 0 ? then : std::nullopt;
  keep_alive_until_s_ =
      hold_ms > 0 ? NowS() + hold_ms / 1000.0 : std::numeric_limits<double>::infinity();
  keep_alive_due_now_ = keep_alive_.has_value();
}

void Connection::SendNow(const CrtpPacket& packet) {
  Status s;
  {
    std::lock_guard<std::mutex> lock(link_mutex_);
    s = link_->Send(packet);
  }
  ++sent_;
  if (!s.ok()) {
    std::lock_guard<std::mutex> lock(mutex_);
    last_error_ = s.message();
  }
}

void Connection::Dispatch(const CrtpPacket& packet, double now_s) {
  ++received_;
  last_rx_s_ = now_s;
  if (packet.Is(CrtpPort::kLog, 2)) {
    if (!blocks_live_.load()) return;
    StatusOr<LogData> data = DecodeLogData(packet);
    if (!data.ok() || data->block_id >= blocks_.size()) return;
    const BlockSpec& spec = blocks_[data->block_id];
    LogSample sample;
    sample.block = data->block_id;
    sample.timestamp_ms = data->timestamp_ms;
    sample.rx_time_s = now_s;
    sample.count = spec.types.size();
    if (!DecodeLogValues(spec.types, data->values.data(), data->values_size, sample.values.data())
             .ok()) {
      return;  // a block of another client or an older layout: ignore
    }
    if (spec.callback) spec.callback(sample);
    // Log data also proves the link is alive, which is all a lost session waits for.
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (state_.load() == ConnectionState::kLost) {
    recover_ = true;
    cv_.notify_all();
  }
  if (std::optional<double> ping = DecodeEchoPing(packet)) {
    for (auto& [sent_s, replied] : pings_) {
      if (sent_s == *ping) {
        replied = true;
        rtt_ms_ = (now_s - sent_s) * 1000.0;
        break;
      }
    }
    return;
  }
  bool matched = false;
  for (const std::shared_ptr<Pending>& p : pending_) {
    if (!p->reply.has_value() && p->match(packet)) {
      p->reply = packet;
      matched = true;
      break;
    }
  }
  if (matched) cv_.notify_all();
}

void Connection::UpdatePingQuality(double now_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!pings_.empty() && pings_.front().first < now_s - 3.0) pings_.pop_front();
  int decided = 0, replied = 0;
  for (const auto& [sent_s, ok] : pings_) {
    if (ok || sent_s < now_s - 0.5) {  // a ping without reply after 500 ms is lost
      ++decided;
      replied += ok ? 1 : 0;
    }
  }
  if (decided > 0) ping_quality_ = static_cast<float>(replied) / static_cast<float>(decided);
}

void Connection::IoLoop() {
  double last_setpoint_s = -1e9;
  double last_ping_s = -1e9;
  std::vector<CrtpPacket> to_send;
  while (true) {
    to_send.clear();
    bool stopping;
    double now_s = NowS();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping = stop_;
      for (const CrtpPacket& p : urgent_) to_send.push_back(p);
      urgent_.clear();
      for (const CrtpPacket& p : outgoing_) to_send.push_back(p);
      outgoing_.clear();
      const bool resend = link_->lossy() || state_.load() != ConnectionState::kReady;
      for (const std::shared_ptr<Pending>& p : pending_) {
        if (!p->reply.has_value() && now_s >= p->next_send_s) {
          to_send.push_back(p->request);
          p->next_send_s =
              resend ? now_s + config_.resend_ms / 1000.0 : std::numeric_limits<double>::infinity();
        }
      }
      if (keep_alive_.has_value() && now_s >= keep_alive_until_s_) {
        keep_alive_ = keep_alive_then_;  // held long enough: the safe follow-up (or nothing)
        keep_alive_then_.reset();
        keep_alive_until_s_ = std::numeric_limits<double>::infinity();
      }
      if (keep_alive_.has_value() &&
          (keep_alive_due_now_ || now_s - last_setpoint_s >= config_.setpoint_period_ms / 1000.0)) {
        to_send.push_back(*keep_alive_);
        keep_alive_due_now_ = false;
        last_setpoint_s = now_s;
      }
    }
    for (const CrtpPacket& p : to_send) SendNow(p);
    if (stopping) break;  // the queue is flushed

    if (now_s - last_ping_s >= config_.ping_period_ms / 1000.0) {
      SendNow(EncodeEchoPing(now_s));
      last_ping_s = now_s;
      std::lock_guard<std::mutex> lock(mutex_);
      pings_.emplace_back(now_s, false);
    }

    CrtpPacket packet;
    StatusOr<bool> got = false;
    {
      std::lock_guard<std::mutex> lock(link_mutex_);
      got = link_->Receive(config_.poll_ms, &packet);
    }
    for (int drained = 0; got.ok() && *got && drained < 32; ++drained) {
      Dispatch(packet, NowS());
      std::lock_guard<std::mutex> lock(link_mutex_);
      got = link_->Receive(0, &packet);
    }
    if (!got.ok()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        last_error_ = got.status().message();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(config_.poll_ms));
    }

    now_s = NowS();
    const double last_rx_s = last_rx_s_.load();
    if (state_.load() == ConnectionState::kReady && last_rx_s >= 0 &&
        now_s - last_rx_s > config_.lost_after_ms / 1000.0) {
      std::lock_guard<std::mutex> lock(mutex_);
      state_ = ConnectionState::kLost;
      ++losses_;
      keep_alive_.reset();  // never replay a stale command into a recovered link
      keep_alive_then_.reset();
      last_error_ =
          "nothing heard from " + uri_ + " for " + std::to_string(config_.lost_after_ms) + " ms";
    }
    UpdatePingQuality(now_s);
  }
}

void Connection::RecoveryLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || recover_; });
    if (stop_) return;
    recover_ = false;
    lock.unlock();
    // Heard again after a loss: the firmware may have deleted the log blocks; set them up anew.
    state_ = ConnectionState::kToc;
    const Status s = SetUpLogBlocks();
    lock.lock();
    if (stop_) return;
    if (s.ok()) {
      state_ = ConnectionState::kReady;
    } else {
      state_ = ConnectionState::kLost;
      last_error_ = "recovering the link: " + s.message();
    }
  }
}

}  // namespace hw
