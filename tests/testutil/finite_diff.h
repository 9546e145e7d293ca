// Gradient checks by central differences, one element at a time: the numeric derivative
// (L(v + h) - L(v - h)) / 2h of a scalar loss against the analytic gradient a backward pass wrote.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include <gtest/gtest.h>

namespace testutil {

// |analytic - numeric| <= abs + rel * |numeric|: the absolute part covers gradients near zero,
// where the loss's own rounding dominates the difference quotient.
struct GradTolerance {
  double abs = 0.0;
  double rel = 0.0;
};

// For each i in [0, size): moves values[i] by +h and -h (in T's own arithmetic, so a float
// parameter sees the float step the layer would), evaluates loss() at both, restores the value,
// and EXPECTs analytic[i] to match the difference quotient within `tol`, naming `what`[i] on a
// mismatch. Returns the largest |numeric| seen, so a caller can insist that the gradient is not
// zero everywhere (an all-zero gradient would agree with any broken backward pass).
template <typename T, typename G, typename Loss>
double ExpectGradientMatches(T* values, const G* analytic, int64_t size, T h, const Loss& loss,
                             GradTolerance tol, const std::string& what) {
  double largest = 0.0;
  for (int64_t i = 0; i < size; ++i) {
    const T saved = values[i];
    values[i] = saved + h;
    const double plus = static_cast<double>(loss());
    values[i] = saved - h;
    const double minus = static_cast<double>(loss());
    values[i] = saved;
    const double numeric = (plus - minus) / (2.0 * static_cast<double>(h));
    largest = std::max(largest, std::abs(numeric));
    EXPECT_NEAR(static_cast<double>(analytic[i]), numeric, tol.abs + tol.rel * std::abs(numeric))
        << what << "[" << i << "]";
  }
  return largest;
}

}  // namespace testutil
