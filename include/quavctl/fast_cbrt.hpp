// quavctl/fast_cbrt.hpp - a fast, accurate real cube root: the TD's sig^(1/3) of eq. (5).
//
// The TD calls a cube root in each of its four RK4 stages; libm's cbrt is a general routine
// (glibc: ~1 ulp, and its cbrtf is as slow as cbrt). Here: a seed from the bit pattern
// (the exponent divided by 3, the classic magic-constant trick, ~3 % off), two Halley steps
// y <- y (y^3 + 2a) / (2 y^3 + a) (cubic convergence: ~1e-5, then ~1e-15 relative), and a
// final correction from the residual a - y^3:
//   double: y + (a / y^2 - y) / 3, within 1 ulp (correctly rounded for ~91 % of inputs;
//           glibc's cbrt for ~45 %);
//   float:  the residual computed exactly (two fma, where the FPU has them: Cortex-M4F/M7,
//           x86 with FMA; no double arithmetic) or in double (elsewhere, e.g. baseline
//           x86-64), within 1 ulp and correctly rounded for every sampled input (double
//           residual) or all but ~3 in 100,000 (fma residual); glibc's cbrtf misses ~11 %.
// tests/cpp/test_math.cpp measures these against a long double reference; the golden replay
// (tests/cpp/test_golden_replay.cpp) passes with it. Subnormal and huge inputs are scaled
// by 2^(+-3k) so the seed and y^3 stay in range; 0, -0, +-inf and NaN return themselves.
// Odd: fast_cbrt(-x) = -fast_cbrt(x).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "quavctl/math.hpp"

namespace quavctl {

namespace detail {
inline double cbrt_seed(double a) noexcept {
  std::uint64_t i;
  std::memcpy(&i, &a, sizeof i);
  i = i / 3 + 0x2a9f7893782da1ceULL;
  double y;
  std::memcpy(&y, &i, sizeof y);
  return y;
}
inline float cbrt_seed(float a) noexcept {
  std::uint32_t i;
  std::memcpy(&i, &a, sizeof i);
  i = i / 3 + 0x2a5137a0u;
  float y;
  std::memcpy(&y, &i, sizeof y);
  return y;
}
template <class T>
inline T cbrt_halley2(T a) noexcept {
  T y = cbrt_seed(a);
  for (int k = 0; k < 2; ++k) {
    const T y3 = y * y * y;
    y *= (y3 + T(2) * a) / (T(2) * y3 + a);  // the ratio first: y (y^3 + 2a) would leave the range
  }
  return y;
}
/// The cube root of a normal a > 0 within the range where y^3 and 2 y^3 are finite.
inline double cbrt_positive(double a) noexcept {
  const double y = cbrt_halley2(a);
  return y + (a / (y * y) - y) * (1.0 / 3.0);
}
inline float cbrt_positive(float a) noexcept {
  const float y = cbrt_halley2(a);
#if defined(__FP_FAST_FMAF)
  // a - y^3 exactly: y^2 = y2 + e2 and y2 y = y3 + e3 (fma gives each rounding error)
  const float y2 = y * y, e2 = std::fma(y, y, -y2);
  const float y3 = y2 * y, e3 = std::fma(y2, y, -y3);
  const float r = ((a - y3) - e3) - e2 * y;
  return y + r / (3.0f * y2);
#else
  const double yd = double(y);
  return float(yd + (double(a) / (yd * yd) - yd) * (1.0 / 3.0));
#endif
}
template <class T>
struct CbrtRange;
template <>
struct CbrtRange<double> {
  static constexpr double lo = 0x1p-1000, hi = 0x1p+1000;  // scale outside [lo, hi]
  static constexpr double up = 0x1p+180, up_root = 0x1p-60, down = 0x1p-180, down_root = 0x1p+60;
};
template <>
struct CbrtRange<float> {
  static constexpr float lo = 0x1p-120f, hi = 0x1p+120f;
  static constexpr float up = 0x1p+60f, up_root = 0x1p-20f, down = 0x1p-60f, down_root = 0x1p+20f;
};
}  // namespace detail

/// Real cube root (sig^(1/3)), float or double; see the header comment for its accuracy.
/// Other scalars (the long double host reference of scripts/embedded.sh) use std::cbrt.
template <class T, typename std::enable_if<!std::is_same<T, float>::value && !std::is_same<T, double>::value, int>::type = 0>
inline T fast_cbrt(T x) noexcept {
  return std::cbrt(x);
}
template <class T, typename std::enable_if<std::is_same<T, float>::value || std::is_same<T, double>::value, int>::type = 0>
inline T fast_cbrt(T x) noexcept {
  if (x == T(0) || !is_finite(x)) return x + x;  // +-0, +-inf, NaN
  using R = detail::CbrtRange<T>;
  const T a = x < T(0) ? -x : x;
  T y;
  if (a < R::lo)
    y = detail::cbrt_positive(a * R::up) * R::up_root;
  else if (a > R::hi)
    y = detail::cbrt_positive(a * R::down) * R::down_root;
  else
    y = detail::cbrt_positive(a);
  return x < T(0) ? -y : y;
}

}  // namespace quavctl
