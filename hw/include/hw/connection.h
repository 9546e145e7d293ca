// Connection: a CRTP session with one Crazyflie over any Link. It owns an I/O thread that is the
// only user of the link: it sends queued packets, resends the keep-alive setpoint so the
// firmware's setpoint watchdog stays quiet while flying, pings the echo port (so silence is
// noticed on every transport and the round trip is known), receives, and hands replies to
// waiting requests and log data to callbacks. States:
//   disconnected -> connecting (waiting for the protocol version) -> toc (TOC download, log
//   blocks) -> ready -> lost (nothing heard for lost_after_ms) -> toc (log blocks again, since
//   the firmware deletes them after 1 s of silence) -> ready ...
// Thread-safety: every public method may be called from any thread except the I/O thread (log
// callbacks must not call Request/ReadParam/WriteParam). SendUrgent never waits on the link.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hw/crtp.h"
#include "hw/crtp_log.h"
#include "hw/crtp_toc.h"
#include "hw/link.h"

namespace hw {

enum class ConnectionState { kDisconnected, kConnecting, kToc, kReady, kLost };
const char* ConnectionStateName(ConnectionState state);

struct ConnectionConfig {
  int connect_timeout_ms = 5000;  // the first answer (protocol version) must come within this
  int request_timeout_ms = 2000;  // one request, resends included
  int resend_ms = 200;            // resend a request without a reply (lossy links; all links
                                  // while connecting)
  int connect_attempts = 3;       // TOC + log set-up attempts after the first answer
  int lost_after_ms = 1000;       // ready and nothing heard for this long: lost
  int ping_period_ms = 100;       // echo ping (cflib pings every 100 ms)
  int setpoint_period_ms = 100;   // keep-alive setpoint resend (watchdog: 500 ms)
  int poll_ms = 5;                // I/O loop receive timeout: bounds the latency of SendUrgent
  Status Validate() const;        // InvalidArgument naming the field
};

// One log block's data as it arrived.
struct LogSample {
  int block = 0;                                   // index returned by AddLogBlock
  uint32_t timestamp_ms = 0;                       // firmware clock (24 bits)
  double rx_time_s = 0.0;                          // steady clock when it arrived
  std::array<double, kLogMaxBlockBytes> values{};  // in the order of the block's variables
  size_t count = 0;
};
// Runs on the I/O thread; must be quick and must not block on the connection.
using LogCallback = std::function<void(const LogSample&)>;

struct ConnectionStatus {
  ConnectionState state = ConnectionState::kDisconnected;
  float quality = 0.0f;        // 0..1: the link's ACK ratio (radio) or the echo reply ratio (UDP)
  double last_rx_age_s = 0.0;  // since the last packet from the drone; +inf if none yet
  double rtt_ms = -1.0;        // last echo round trip; < 0 when unknown
  int losses = 0;              // times the state went ready -> lost
  uint64_t sent = 0, received = 0;
  std::string last_error;  // last failed send or set-up step
};

// Matches a reply to a request.
using ReplyMatcher = std::function<bool(const CrtpPacket&)>;

class Connection {
 public:
  Connection(std::unique_ptr<Link> link, const ConnectionConfig& config);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Declares a log block created on every (re)connect: `variables` are "group.name" fetched as
  // their TOC type, at most 26 bytes together. Returns its index for LogSample::block.
  // FailedPrecondition after Connect().
  StatusOr<int> AddLogBlock(const std::vector<std::string>& variables, int period_ms,
                            LogCallback callback);

  // Starts the I/O thread and brings the session to ready: protocol version, log reset, log and
  // param TOCs (kept across reconnects when the CRC is unchanged), log blocks. IoError when the
  // Crazyflie does not answer in time; NotFound when a log variable is not in its TOC.
  Status Connect();
  // Flushes the queued packets, stops the threads and closes the link. Idempotent.
  void Close();

  ConnectionState state() const { return state_.load(); }
  ConnectionStatus status() const;
  int protocol_version() const { return protocol_version_.load(); }
  std::string uri() const { return uri_; }
  // Valid after a successful Connect(); not modified afterwards.
  const Toc& log_toc() const { return log_toc_; }
  const Toc& param_toc() const { return param_toc_; }

  // Sends `request` and waits for the first packet `match` accepts, resending every resend_ms
  // when the link is lossy or the session is not ready yet. IoError on timeout or closed.
  StatusOr<CrtpPacket> Request(const CrtpPacket& request, ReplyMatcher match, int timeout_ms);
  StatusOr<CrtpPacket> Request(const CrtpPacket& request, ReplyMatcher match) {
    return Request(request, std::move(match), config_.request_timeout_ms);
  }
  // By "group.name" from the param TOC. NotFound for an unknown name, FailedPrecondition when
  // writing a read-only one, IoError when the drone does not confirm.
  StatusOr<double> ReadParam(const std::string& name);
  Status WriteParam(const std::string& name, double value);

  // Queues one packet for the I/O thread (in order). FailedPrecondition when closed.
  Status Send(const CrtpPacket& packet);
  // Sends `packet` ahead of everything queued, at the I/O thread's next step (within poll_ms),
  // or directly when no I/O thread runs. Never blocks on a request.
  void SendUrgent(const CrtpPacket& packet);
  // The setpoint the I/O thread sends now and then every setpoint_period_ms (nullopt: stop
  // resending). With hold_ms > 0 it is resent only for that long and `then` afterwards, so a
  // caller that stops commanding gets a safe setpoint (hover in place), not its last velocity
  // forever. Cleared when the link is lost, so a recovered link never replays a stale command.
  void SetKeepAlive(std::optional<CrtpPacket> setpoint, int hold_ms = 0,
                    std::optional<CrtpPacket> then = std::nullopt);

 private:
  struct BlockSpec {
    std::vector<std::string> variables;
    int period_ms = 100;
    LogCallback callback;
    std::vector<LogType> types;  // resolved on connect
  };
  struct Pending {
    CrtpPacket request;
    ReplyMatcher match;
    std::optional<CrtpPacket> reply;
    double next_send_s = 0.0;
  };
  void IoLoop();
  void RecoveryLoop();
  void SendNow(const CrtpPacket& packet);  // I/O thread only
  void Dispatch(const CrtpPacket& packet, double now_s);
  void UpdatePingQuality(double now_s);
  Status DownloadToc(CrtpPort port, Toc* toc);
  Status SetUpLogBlocks();
  void StopThreads();

  std::unique_ptr<Link> link_;
  const std::string uri_;
  const ConnectionConfig config_;
  std::atomic<ConnectionState> state_{ConnectionState::kDisconnected};
  std::atomic<int> protocol_version_{0};
  Toc log_toc_, param_toc_;
  std::vector<BlockSpec> blocks_;  // fixed after Connect()

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<CrtpPacket> outgoing_;            // GUARDED_BY(mutex_)
  std::deque<CrtpPacket> urgent_;              // GUARDED_BY(mutex_)
  std::optional<CrtpPacket> keep_alive_;       // GUARDED_BY(mutex_)
  std::optional<CrtpPacket> keep_alive_then_;  // GUARDED_BY(mutex_)
  double keep_alive_until_s_ = 0.0;            // GUARDED_BY(mutex_): switch to _then_ after this
  bool keep_alive_due_now_ = false;            // GUARDED_BY(mutex_)
  std::vector<std::shared_ptr<Pending>> pending_;  // GUARDED_BY(mutex_)
  bool stop_ = false;                              // GUARDED_BY(mutex_)
  bool recover_ = false;                           // GUARDED_BY(mutex_): lost, and heard again
  std::string last_error_;                         // GUARDED_BY(mutex_)
  std::deque<std::pair<double, bool>> pings_;      // GUARDED_BY(mutex_): sent time, replied
  float ping_quality_ = 0.0f;                      // GUARDED_BY(mutex_)
  double rtt_ms_ = -1.0;                           // GUARDED_BY(mutex_)
  int losses_ = 0;                                 // GUARDED_BY(mutex_)

  std::atomic<double> last_rx_s_{-1.0};
  std::atomic<uint64_t> sent_{0}, received_{0};
  std::atomic<bool> io_running_{false};
  std::atomic<bool> blocks_live_{false};  // block types resolved and blocks created
  std::atomic<bool> closed_{false};
  std::mutex link_mutex_;  // the link: the I/O thread, or SendUrgent when none runs
  std::thread io_thread_, recovery_thread_;
};

}  // namespace hw
