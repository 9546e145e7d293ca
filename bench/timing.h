// Small timing helpers for the benchmarks.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace bench {

inline double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The q-quantile (0..1) of `samples` (sorted in place).
inline double Quantile(std::vector<double>* samples, double q) {
  if (samples->empty()) return 0.0;
  std::sort(samples->begin(), samples->end());
  const size_t i =
      std::min(samples->size() - 1, static_cast<size_t>(q * (samples->size() - 1) + 0.5));
  return (*samples)[i];
}

}  // namespace bench
