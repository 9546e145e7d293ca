// Waiting on a condition nobody signals (another process, a device emulator) with a deadline.
#pragma once

#include <chrono>
#include <thread>

namespace testutil {

// Polls pred() every poll_ms until it holds: the seconds it took, or -1 after timeout_s.
template <typename Pred>
double WaitUntil(Pred pred, double timeout_s, int poll_ms = 5) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  while (elapsed() < timeout_s) {
    if (pred()) return elapsed();
    std::this_thread::sleep_for(std::chrono::milliseconds(poll_ms));
  }
  return pred() ? elapsed() : -1.0;
}

}  // namespace testutil
