#include "engine/rng.h"

#include <cmath>
#include <initializer_list>

namespace engine {
namespace {

uint64_t SplitMix64(uint64_t* x) {
  uint64_t z = (*x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

__extension__ using Uint128 = unsigned __int128;

}  // namespace

uint64_t DeriveSeed(uint64_t base, uint64_t a, uint64_t b, uint64_t c) {
  uint64_t x = base;
  uint64_t h = SplitMix64(&x);
  for (uint64_t v : {a, b, c}) {
    x = h ^ (v + 0x632BE59BD9B4E019ULL);
    h = SplitMix64(&x);
  }
  return h;
}

void Rng::Seed(uint64_t seed) {
  uint64_t x = seed;
  for (auto& word : state_.s) word = SplitMix64(&x);
  state_.has_spare_normal = false;
  state_.spare_normal = 0.0;
}

uint64_t Rng::NextU64() {
  uint64_t* s = state_.s;
  const uint64_t result = Rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = Rotl(s[3], 45);
  return result;
}

double Rng::Uniform01() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

float Rng::Uniform01f() { return static_cast<float>(NextU64() >> 40) * 0x1.0p-24f; }

int64_t Rng::UniformInt(int64_t lo, int64_t hi) {
  const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
  if (span == 0) return static_cast<int64_t>(NextU64());  // the full 64-bit range
  // Lemire's nearly-divisionless bounded draw, rejection keeps it exactly uniform.
  const uint64_t limit = (0 - span) % span;
  for (;;) {
    const uint64_t r = NextU64();
    const Uint128 m = static_cast<Uint128>(r) * span;
    if (static_cast<uint64_t>(m) >= limit) return lo + static_cast<int64_t>(m >> 64);
  }
}

double Rng::Normal() {
  if (state_.has_spare_normal) {
    state_.has_spare_normal = false;
    return state_.spare_normal;
  }
  // Box-Muller; 1 - U keeps the log argument in (0, 1].
  const double u1 = 1.0 - Uniform01();
  const double u2 = Uniform01();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * M_PI * u2;
  state_.spare_normal = radius * std::sin(angle);
  state_.has_spare_normal = true;
  return radius * std::cos(angle);
}

}  // namespace engine
