// Test helpers for hw/: Status assertions, packets from hand-written bytes, and waiting for a
// condition with a deadline.
#pragma once

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "hw/crtp.h"

#define ASSERT_OK(expr)                                    \
  do {                                                     \
    const ::engine::Status assert_ok_ = (expr);            \
    ASSERT_TRUE(assert_ok_.ok()) << assert_ok_.ToString(); \
  } while (0)
#define EXPECT_OK(expr)                                    \
  do {                                                     \
    const ::engine::Status expect_ok_ = (expr);            \
    EXPECT_TRUE(expect_ok_.ok()) << expect_ok_.ToString(); \
  } while (0)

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

// Polls pred every 5 ms; returns the seconds it took, or a negative value on timeout.
template <class Pred>
double WaitUntil(Pred pred, double timeout_s) {
  const double start = NowS();
  while (NowS() - start < timeout_s) {
    if (pred()) return NowS() - start;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred() ? NowS() - start : -1.0;
}

}  // namespace testing_util
}  // namespace hw
