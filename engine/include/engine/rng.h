// Rng: a small, fast, explicitly seeded generator (xoshiro256**) whose whole state is a plain
// struct, so environments, agents and trainers can checkpoint it and resume bit for bit.
// Distributions are ours (not <random>'s) so results do not depend on the standard library.
// Not thread-safe: one Rng per thread or per environment.
#pragma once

#include <cstdint>

namespace engine {

struct RngState {
  uint64_t s[4] = {0, 0, 0, 0};
  bool has_spare_normal = false;  // Box-Muller makes normals in pairs; the second waits here
  double spare_normal = 0.0;
};

// Mixes a base seed with stream indices into an independent 64-bit seed (SplitMix64 chain), so
// "evaluation env i of suite seed S at n_obs n" is a pure function of (S, n, i).
uint64_t DeriveSeed(uint64_t base, uint64_t a, uint64_t b = 0, uint64_t c = 0);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { Seed(seed); }
  void Seed(uint64_t seed);

  uint64_t NextU64();
  // Uniform in [0, 1) with 53 (double) or 24 (float) random bits.
  double Uniform01();
  float Uniform01f();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  // Uniform integer in [lo, hi], both inclusive. REQUIRES: lo <= hi.
  int64_t UniformInt(int64_t lo, int64_t hi);
  // Standard normal N(0, 1).
  double Normal();

  const RngState& state() const { return state_; }
  void set_state(const RngState& state) { state_ = state; }

 private:
  RngState state_;
};

}  // namespace engine
