#include "engine/nn/core_balance.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace engine {

CoreBalance* EvenSplit(int threads) {
  static std::vector<CoreBalance> even = [] {
    std::vector<CoreBalance> v;
    for (int t = 1; t <= CoreBalance::kMaxThreads; ++t) v.emplace_back(t, /*adaptive=*/false);
    return v;
  }();
  return &even[static_cast<size_t>(std::clamp(threads, 1, CoreBalance::kMaxThreads) - 1)];
}

CoreBalance::CoreBalance(int threads, bool adaptive)
    : threads_(std::clamp(threads, 1, kMaxThreads)), adaptive_(adaptive) {
  for (int t = 0; t < threads_; ++t) shares_[static_cast<size_t>(t)] = 1.0 / threads_;
}

bool CoreBalance::SetShares(const double* shares) {
  double sum = 0.0;
  for (int t = 0; t < threads_; ++t) {
    if (!(shares[t] > 0.0) || !std::isfinite(shares[t])) return false;
    sum += shares[t];
  }
  for (int t = 0; t < threads_; ++t) shares_[static_cast<size_t>(t)] = shares[t] / sum;
  return true;
}

void CoreBalance::Split(Index n, Cuts* cuts) const {
  const Index granules = n / kRowGranule;
  const Index full = granules * kRowGranule;
  double cumulative = 0.0;
  (*cuts)[0] = 0;
  for (int t = 1; t < threads_; ++t) {
    cumulative += shares_[static_cast<size_t>(t - 1)];
    const auto at = static_cast<Index>(std::llround(cumulative * static_cast<double>(granules)));
    (*cuts)[static_cast<size_t>(t)] =
        std::clamp(at * kRowGranule, (*cuts)[static_cast<size_t>(t - 1)], full);
  }
  (*cuts)[static_cast<size_t>(threads_)] = n;
  // Blocks that would hold only the leftover rows hand them to the block before them.
  for (int t = threads_ - 1; t >= 1 && (*cuts)[static_cast<size_t>(t)] == full; --t)
    (*cuts)[static_cast<size_t>(t)] = n;
}

void CoreBalance::Record(const Cuts& cuts, const Seconds& seconds) {
  if (!adaptive_ || threads_ < 2) return;
  std::array<double, kMaxThreads> speed{};
  double total = 0.0;
  for (int t = 0; t < threads_; ++t) {
    const auto rows =
        static_cast<double>(cuts[static_cast<size_t>(t) + 1] - cuts[static_cast<size_t>(t)]);
    const double s = seconds[static_cast<size_t>(t)];
    if (rows <= 0.0 || !(s >= kMinTimedSeconds)) return;
    speed[static_cast<size_t>(t)] = rows / s;
    total += speed[static_cast<size_t>(t)];
  }
  // Both the shares and the measured speeds sum to 1, so their mix does too.
  for (int t = 0; t < threads_; ++t) {
    double& share = shares_[static_cast<size_t>(t)];
    share = (1.0 - kAdaptRate) * share + kAdaptRate * speed[static_cast<size_t>(t)] / total;
  }
  // Lift shares below the floor to it, paid for by the others in proportion to their shares.
  const double floor = kMinShareOfEven / threads_;
  double lifted = 0.0, rest = 0.0;
  for (int t = 0; t < threads_; ++t) {
    const double share = shares_[static_cast<size_t>(t)];
    if (share < floor)
      lifted += floor;
    else
      rest += share;
  }
  if (lifted == 0.0) return;
  for (int t = 0; t < threads_; ++t) {
    double& share = shares_[static_cast<size_t>(t)];
    share = share < floor ? floor : share * (1.0 - lifted) / rest;
  }
}

}  // namespace engine
