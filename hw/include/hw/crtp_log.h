// Log subsystem codec (port 5): block control on channel 1 (create/append V2, start, stop,
// delete, reset and their 3-byte replies) and log data on channel 2 ([block id, timestamp u24
// ms, values packed in block order]). The TOC (channel 0) is in crtp_toc.h. Limits: 16 blocks,
// 128 variables, 26 value bytes per block. Thread-safe: pure functions.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "hw/crtp.h"

namespace hw {

// Log variable types (TOC type byte, and the low nibble of a block entry's type byte).
enum class LogType : uint8_t {
  kUint8 = 1,
  kUint16 = 2,
  kUint32 = 3,
  kInt8 = 4,
  kInt16 = 5,
  kInt32 = 6,
  kFloat = 7,
  kFp16 = 8,  // IEEE half
};
// Size in bytes; 0 for a byte that is no log type.
size_t LogTypeSize(uint8_t type);
inline size_t LogTypeSize(LogType type) { return LogTypeSize(static_cast<uint8_t>(type)); }

inline constexpr size_t kLogMaxBlockBytes = 26;
inline constexpr size_t kLogMaxVarsPerPacket = 9;  // (30 - cmd - block id) / 3
inline constexpr int kLogMaxBlocks = 16;

enum class LogCommand : uint8_t {
  kDeleteBlock = 0x02,
  kStartBlock = 0x03,  // period u8 in 10 ms units (0 = send once)
  kStopBlock = 0x04,
  kReset = 0x05,  // deletes all blocks
  kCreateBlockV2 = 0x06,
  kAppendBlockV2 = 0x07,
  kStartBlockV2 = 0x08,  // period u16 ms (fw 2024.10 and newer)
};

// One block entry: the TOC variable and the type the firmware should send it as (it converts).
struct LogVariable {
  LogType fetch_as = LogType::kFloat;
  uint16_t var_id = 0;
};

// InvalidArgument for more than kLogMaxVarsPerPacket variables (use append for the rest).
StatusOr<CrtpPacket> EncodeLogCreateBlock(uint8_t block_id, const std::vector<LogVariable>& vars);
StatusOr<CrtpPacket> EncodeLogAppendBlock(uint8_t block_id, const std::vector<LogVariable>& vars);
CrtpPacket EncodeLogStartBlock(uint8_t block_id, uint8_t period_10ms);
CrtpPacket EncodeLogStopBlock(uint8_t block_id);
CrtpPacket EncodeLogDeleteBlock(uint8_t block_id);
CrtpPacket EncodeLogReset();
// The START_BLOCK period for `period_ms`, rounded to 10 ms and clamped to 1..254 (as cflib).
uint8_t LogPeriod10ms(int period_ms);

// A decoded control request (the emulator's side).
struct LogControlRequest {
  LogCommand command = LogCommand::kReset;
  uint8_t block_id = 0;
  int period_ms = 0;                   // start commands; 0 = send once
  std::vector<LogVariable> variables;  // create / append
};
StatusOr<LogControlRequest> DecodeLogControlRequest(const CrtpPacket& packet);

// Reply to every control request: [cmd, block id, errno].
struct LogControlReply {
  LogCommand command = LogCommand::kReset;
  uint8_t block_id = 0;
  uint8_t error = 0;  // kErrno*
};
CrtpPacket EncodeLogControlReply(const LogControlReply& reply);
StatusOr<LogControlReply> DecodeLogControlReply(const CrtpPacket& packet);

// Log data on 5:2.
struct LogData {
  uint8_t block_id = 0;
  uint32_t timestamp_ms = 0;  // ms since boot, 24 bits (wraps after ~4.66 h)
  std::array<uint8_t, kLogMaxBlockBytes> values{};
  size_t values_size = 0;
};
StatusOr<CrtpPacket> EncodeLogData(const LogData& data);
StatusOr<LogData> DecodeLogData(const CrtpPacket& packet);

// Unpacks values of `types` in order into out[0..types.size()); Corrupt when the byte count
// does not match the types.
Status DecodeLogValues(const std::vector<LogType>& types, const uint8_t* bytes, size_t size,
                       double* out);
// Packs one value as `type` (integers saturate; NaN becomes 0). Returns bytes written.
size_t EncodeLogValue(LogType type, double value, uint8_t* out);

// IEEE-754 half precision.
float HalfToFloat(uint16_t half);
uint16_t FloatToHalf(float value);  // round to nearest even; overflow -> inf

}  // namespace hw
