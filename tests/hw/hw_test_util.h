// Test helpers for hw/: Status assertions, packets from hand-written bytes, and waiting for a
// condition with a deadline.
#pragma once

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "hw/crtp.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/wait_until.h"

namespace hw {
namespace testing_util {

// The wire bytes of a packet (header first).
inline std::vector<uint8_t> Bytes(const CrtpPacket& p) {
  uint8_t b[kCrtpMaxData + 1];
  const size_t n = PacketToBytes(p, b);
  return std::vector<uint8_t>(b, b + n);
}

inline CrtpPacket FromBytes(const std::vector<uint8_t>& bytes) {
  StatusOr<CrtpPacket> p = PacketFromBytes(bytes.data(), bytes.size());
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? *p : CrtpPacket{};
}

inline double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

using ::testutil::WaitUntil;  // the seconds it took, or -1 on timeout

}  // namespace testing_util
}  // namespace hw
