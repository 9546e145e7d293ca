// CoreBalance: how the learn threads share a split pass's rows when their cores run at different
// speeds, as the vCPUs of a shared host do (which one is slower changes from minute to minute,
// so an even split leaves the faster thread waiting; docs/architecture.md, Threads). Every split
// is timed, and the next one gives each thread rows in proportion to its recent speed.
//
// Cuts are multiples of kRowGranule rows, and a block is either empty or at least that long: a
// one-thread Eigen product then sums every output row in the same order wherever the cut falls
// (tested), so a split never changes a result, only who computes it.
#pragma once

#include <array>
#include <cstddef>

namespace engine {

class CoreBalance {
 public:
  using Index = std::ptrdiff_t;  // the same type as Eigen::Index
  static constexpr int kMaxThreads = 64;
  // Eigen's float kernel takes the rows of a row-major product four at a time (the gebp
  // kernel's nr) and sends a single row to GEMV: cuts on multiples of 4 keep both out of reach.
  static constexpr Index kRowGranule = 4;
  // Blocks shorter than this are too short to time against a scheduler tick: not recorded.
  static constexpr double kMinTimedSeconds = 20e-6;
  // How far one timed split moves the shares (an exponential average over ~5 splits).
  static constexpr double kAdaptRate = 0.2;
  // A share that falls below this fraction of an even share is lifted back to it, so a core
  // that was slow for a moment keeps enough rows to be timed again.
  static constexpr double kMinShareOfEven = 0.25;

  using Cuts = std::array<Index, kMaxThreads + 1>;
  using Seconds = std::array<double, kMaxThreads>;

  // An even start over `threads` (clamped to [1, kMaxThreads]) that adapts when `adaptive`.
  explicit CoreBalance(int threads, bool adaptive = true);

  int threads() const { return threads_; }
  bool adaptive() const { return adaptive_; }
  double share(int thread) const { return shares_[static_cast<size_t>(thread)]; }
  // Fixes the shares (normalised; tests use it to force uneven splits). Entries past threads()
  // are ignored; a non-positive or non-finite share is refused by leaving the shares unchanged.
  bool SetShares(const double* shares);

  // Block t of n rows is [cuts[t], cuts[t + 1]): cuts[0] = 0, cuts[threads()] = n, non-decreasing.
  // Every cut below n is a multiple of kRowGranule; the n % kRowGranule leftover rows go to the
  // last block that starts below the last full granule, so no block is shorter than a granule
  // unless empty (or n itself is).
  void Split(Index n, Cuts* cuts) const;
  // One timed split: block t took seconds[t]. Moves the shares toward the measured speeds when
  // adaptive and every block was non-empty and long enough to time.
  void Record(const Cuts& cuts, const Seconds& seconds);

 private:
  int threads_;
  bool adaptive_;
  std::array<double, kMaxThreads> shares_{};
};

// A shared balance that splits evenly over `threads` (clamped as above) and never adapts, for
// passes that should use threads without measuring them (a decision while training, the
// gradient norm). Its shares never change, so any thread may use it.
CoreBalance* EvenSplit(int threads);

}  // namespace engine
