// Statistics for comparing evaluations: a mean over training seeds with its Student-t 95%
// interval, and the paired comparison of two agents on the same environments (difference in
// success rate with its 95% interval and the exact McNemar / sign test on discordant pairs).
#pragma once

#include <vector>

namespace engine {

struct SeedMean {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;            // sample sd (n - 1); 0 when n < 2
  double lo = 0.0, hi = 0.0;  // mean -+ t_{0.975, n-1} sd / sqrt(n); [mean, mean] when n < 2
};
SeedMean MeanOverSeeds(const std::vector<double>& values);

// Two-sided 97.5% quantile of Student's t with `dof` degrees of freedom (dof >= 1).
double StudentT975(int dof);

struct PairedComparison {
  int n = 0;            // paired environments
  double rate_a = 0.0;  // success rate of A
  double rate_b = 0.0;
  int only_a = 0;  // environments A solved and B did not
  int only_b = 0;
  double diff = 0.0;                    // rate_a - rate_b
  double diff_lo = 0.0, diff_hi = 0.0;  // 95% normal interval of the mean paired difference
  double p_value = 1.0;  // exact two-sided McNemar (binomial on only_a + only_b pairs at 1/2)
};
// a[i], b[i]: success (true) of agents A and B on environment i. Sizes must match.
PairedComparison ComparePaired(const std::vector<bool>& a, const std::vector<bool>& b);

// Exact two-sided binomial test of k successes in n trials at p = 1/2.
double SignTestPValue(int k, int n);

}  // namespace engine
