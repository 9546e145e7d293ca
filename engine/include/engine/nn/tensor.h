// Matrix types of the nn module: float32, row-major, so a batch is one row per sample (and, for
// the IQN, one row per (sample, tau) pair: row = b * n_taus + j).
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include <omp.h>

// GCC 12.2 reports its own AVX-512 intrinsics (the `__Y = __Y` idiom) as uninitialised once
// Eigen's kernels are inlined under -march=native (GCC PR 105593, fixed in 12.3). Only those two
// warnings, only for code that lives in the headers included here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop

#include "engine/nn/core_balance.h"

namespace engine {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;

// One contiguous parameter tensor and its gradient, as optimisers, clipping, target updates and
// model files see it. The memory belongs to the layer; a span is a view.
struct ParamSpan {
  float* value = nullptr;
  float* grad = nullptr;
  int64_t size = 0;
};
using ParamList = std::vector<ParamSpan>;

int64_t ParamCount(const ParamList& params);

// Sets the calling thread's thread count for Eigen's own parallel products for one scope, and
// restores it after. Eigen takes that count from the thread's OpenMP default as long as nothing
// calls Eigen::setNbThreads (nothing in this project does): a process-wide count would let one
// caller's setting (an evaluation's one thread, say) leak into another's products.
class ScopedEigenThreads {
 public:
  explicit ScopedEigenThreads(int threads) : saved_(omp_get_max_threads()), threads_(threads) {
    if (threads_ != saved_) omp_set_num_threads(threads_);
  }
  ~ScopedEigenThreads() {
    if (threads_ != saved_) omp_set_num_threads(saved_);
  }
  ScopedEigenThreads(const ScopedEigenThreads&) = delete;
  ScopedEigenThreads& operator=(const ScopedEigenThreads&) = delete;

 private:
  int saved_, threads_;
};

// Runs body(begin, end) over [0, n) in contiguous blocks on `balance`'s threads (the learning
// step's threads; null: one thread, as evaluation and flights decide). The elementwise passes
// between the GEMMs would otherwise run on one core while the other waits. Each element is
// computed the same way whatever the split. Below `min_parallel` items a second thread costs more
// than it saves: the body then runs whole on the calling thread, where Eigen's own products get
// the balance's thread count. The cuts are CoreBalance's (granule multiples), following its
// shares; an adaptive balance has each block timed for it.
template <class Body>
void ParallelRows(Eigen::Index n, const Body& body, Eigen::Index min_parallel = 64,
                  CoreBalance* balance = nullptr) {
  const int pass_threads = balance != nullptr ? balance->threads() : 1;
  const int threads = n >= min_parallel ? pass_threads : 1;
  if (threads <= 1) {
    const ScopedEigenThreads eigen_threads(pass_threads);
    body(Eigen::Index{0}, n);
    return;
  }
  const bool timed = balance->adaptive();
  CoreBalance::Cuts cuts;
  CoreBalance::Seconds seconds;
  balance->Split(n, &cuts);
  // One iteration per thread under a static schedule: iteration t runs on thread t, the same
  // pool thread (and usually the same core) every time.
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int t = 0; t < threads; ++t) {
    const auto start =
        timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
    body(cuts[static_cast<size_t>(t)], cuts[static_cast<size_t>(t) + 1]);
    if (timed)
      seconds[static_cast<size_t>(t)] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  if (timed) balance->Record(cuts, seconds);
}

// Resizes `m` only when its shape differs, so buffers reused across calls never reallocate.
inline void EnsureShape(Matrix* m, Eigen::Index rows, Eigen::Index cols) {
  if (m->rows() != rows || m->cols() != cols) m->resize(rows, cols);
}

}  // namespace engine
