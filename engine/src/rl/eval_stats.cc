#include "engine/rl/eval_stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace engine {

double StudentT975(int dof) {
  // Tabulated quantiles for small dof (where the normal is far off), then the Cornish-Fisher
  // expansion, which is within 1e-4 of the exact value from dof 30 on.
  static constexpr double kTable[] = {
      12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
      2.2010,  2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
      2.0796,  2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423};
  if (dof < 1) throw std::invalid_argument("StudentT975: dof must be >= 1");
  if (dof <= 30) return kTable[dof - 1];
  const double z = 1.959963984540054;
  const double v = dof;
  const double z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v);
}

SeedMean MeanOverSeeds(const std::vector<double>& values) {
  SeedMean m;
  m.n = static_cast<int>(values.size());
  if (m.n == 0) return m;
  double sum = 0.0;
  for (double v : values) sum += v;
  m.mean = sum / m.n;
  m.lo = m.hi = m.mean;
  if (m.n < 2) return m;
  double ss = 0.0;
  for (double v : values) ss += (v - m.mean) * (v - m.mean);
  m.sd = std::sqrt(ss / (m.n - 1));
  const double half = StudentT975(m.n - 1) * m.sd / std::sqrt(static_cast<double>(m.n));
  m.lo = m.mean - half;
  m.hi = m.mean + half;
  return m;
}

double SignTestPValue(int k, int n) {
  if (n <= 0) return 1.0;
  // P(X <= min(k, n-k)) doubled, with log-binomials so n in the thousands stays exact enough.
  const int tail = std::min(k, n - k);
  double p = 0.0;
  for (int i = 0; i <= tail; ++i) {
    const double log_choose =
        std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0);
    p += std::exp(log_choose - n * std::log(2.0));
  }
  return std::min(1.0, 2.0 * p);
}

PairedComparison ComparePaired(const std::vector<bool>& a, const std::vector<bool>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("ComparePaired: sizes differ");
  PairedComparison c;
  c.n = static_cast<int>(a.size());
  if (c.n == 0) return c;
  int wins_a = 0, wins_b = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    wins_a += a[i] ? 1 : 0;
    wins_b += b[i] ? 1 : 0;
    if (a[i] && !b[i]) ++c.only_a;
    if (b[i] && !a[i]) ++c.only_b;
  }
  c.rate_a = static_cast<double>(wins_a) / c.n;
  c.rate_b = static_cast<double>(wins_b) / c.n;
  c.diff = c.rate_a - c.rate_b;
  // d_i in {-1, 0, 1}: sum d_i^2 = only_a + only_b.
  const double mean_sq = static_cast<double>(c.only_a + c.only_b) / c.n;
  const double var = c.n > 1 ? (mean_sq - c.diff * c.diff) * c.n / (c.n - 1) : 0.0;
  const double half = 1.959963984540054 * std::sqrt(std::max(0.0, var) / c.n);
  c.diff_lo = c.diff - half;
  c.diff_hi = c.diff + half;
  c.p_value = SignTestPValue(c.only_a, c.only_a + c.only_b);
  return c;
}

}  // namespace engine
