// quavctl/fast_pow.hpp - the math policy, and the fast policy's power x^a for x > 0.
//
// Math policy. The default build is the EXACT policy: every power is std::pow, cos is
// std::cos; its results are the oracle (tests/cpp/test_golden_replay.cpp, 1e-12 in double).
// Defining QUAVCTL_MATH_FAST (to 1, or empty) before the first quavctl include selects the
// FAST policy for the whole program (one policy per program: the two give different inline
// functions under the same names): sig() and pow_pos() (math.hpp) use fast_pow() below,
// and desired_attitude() takes cos(atan t) as 1 / sqrt(1 + t^2). What the fast policy must
// meet (tests/cpp/test_fast_policy.cpp, tests/cpp/test_math.cpp, docs/embedded.md):
// fast_pow() within 2 ulp of a long double reference (float: measured 1 ulp) over every
// exponent the parameters accept; the replayed flights of tests/data within 1e-4 of each
// field's scale with the fault, tilt and U_z flags exact; the closed-loop metrics within 1e-3.
//
// fast_pow(x, a) = 2^(a log2 x), without libm, table-driven (fast_pow_tables.hpp, written by
// scripts/gen_fast_pow_tables.py), with no fused multiply-add needed (the same bits on every
// IEEE target without contraction):
//  1. x = 2^e m, m in [1, 2); j = the top 5 bits of m's fraction; invc = 1/c_j (c_j the middle
//     of j's interval) with few bits, so r = m invc - 1 = (m_hi invc - 1) + m_lo invc is
//     computed from two exact products (m = m_hi + m_lo split by masking), |r| < 0.016;
//  2. log2 x = (e + logc_hi) + (logc_lo + P(r)), logc = -log2(invc) split so that e + logc_hi
//     is exact; P is the Taylor series of log2(1 + r) (degree 4 float, 8 double);
//  3. y = a log2 x = a_hi (e + logc_hi) [exact: a_hi has few bits] + (a_lo (e + logc_hi) +
//     a (logc_lo + P)); y = k/32 + f with |f| <= 1/64; 2^y = 2^(k >> 5) 2^((k & 31)/32) 2^f,
//     2^f - 1 by Taylor (degree 3 float, 6 double), 2^(i/32) as a sum of two table entries.
// The error comes mainly from the last rounding; the inexact part of y is ~2^-28 (float) /
// 2^-57 (double) times |a|. A float power on a target with double arithmetic in hardware
// (x86, Cortex-M7; kFastPowFloatInDouble) takes the same steps in double, where no splitting
// is needed; a single-precision FPU (Cortex-M4F) takes the float steps above. Measured
// against long double (tests/cpp/test_math.cpp, FastPow): 0.52 ulp (float in double),
// 0.59 ulp (float steps), 0.58 ulp (double). Outside the fast range (x zero, subnormal, inf or NaN; 2^y
// subnormal or overflowing) it returns std::pow(x, a): a rarely taken branch, not a
// special case of the validated ranges. Other scalars (long double) always use std::pow.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "quavctl/fast_pow_tables.hpp"

namespace quavctl {

#if defined(QUAVCTL_MATH_FAST)
constexpr bool kMathFast = true;   ///< the fast math policy (QUAVCTL_MATH_FAST defined)
#else
constexpr bool kMathFast = false;  ///< the exact math policy (the default)
#endif

namespace detail {

template <class T>
struct PowFormat;
template <>
struct PowFormat<float> {
  using U = std::uint32_t;
  using I = std::int32_t;
  static constexpr int kMant = 23, kBias = 127;
  static constexpr U kMantMask = 0x007fffffu, kOne = 0x3f800000u;
  static constexpr float kYmin = -124.0f, kYmax = 127.0f;  ///< 2^y normal and finite
  static constexpr float kShift = 0x1.8p23f;               ///< round to integer by addition
};
template <>
struct PowFormat<double> {
  using U = std::uint64_t;
  using I = std::int64_t;
  static constexpr int kMant = 52, kBias = 1023;
  static constexpr U kMantMask = 0x000fffffffffffffull, kOne = 0x3ff0000000000000ull;
  static constexpr double kYmin = -1020.0, kYmax = 1023.0;
  static constexpr double kShift = 0x1.8p52;
};

template <class T, class U>
inline U pow_bits(T x) noexcept {
  U u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
template <class T, class U>
inline T pow_from(U u) noexcept {
  T x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

/// log2(1 + r) / r - 1/ln2 and 2^f - 1: Taylor polynomials (the truncation is far below an ulp).
inline float log2_tail(float r) noexcept {
  constexpr float c2 = -0x1.715476p-1f, c3 = 0x1.ec709ep-2f, c4 = -0x1.715476p-2f;  // -1/(2 ln2), 1/(3 ln2), -1/(4 ln2)
  return r * (c2 + r * (c3 + r * c4));
}
inline double log2_tail(double r) noexcept {
  constexpr double c2 = -0x1.71547652b82fep-1, c3 = 0x1.ec709dc3a03fdp-2, c4 = -0x1.71547652b82fep-2,
                   c5 = 0x1.2776c50ef9bfep-2, c6 = -0x1.ec709dc3a03fdp-3, c7 = 0x1.a61762a7aded9p-3,
                   c8 = -0x1.71547652b82fep-3;
  return r * (c2 + r * (c3 + r * (c4 + r * (c5 + r * (c6 + r * (c7 + r * c8))))));
}
inline float exp2m1_small(float f) noexcept {
  constexpr float e1 = 0x1.62e430p-1f, e2 = 0x1.ebfbe0p-3f, e3 = 0x1.c6b08ep-5f;  // ln2, ln2^2/2, ln2^3/6
  return f * (e1 + f * (e2 + f * e3));
}
inline double exp2m1_small(double f) noexcept {
  constexpr double e1 = 0x1.62e42fefa39efp-1, e2 = 0x1.ebfbdff82c58fp-3, e3 = 0x1.c6b08d704a0c0p-5,
                   e4 = 0x1.3b2ab6fba4e77p-7, e5 = 0x1.5d87fe78a6731p-10, e6 = 0x1.430912f86c787p-13;
  return f * (e1 + f * (e2 + f * (e3 + f * (e4 + f * (e5 + f * e6)))));
}

template <class T>
inline T fast_pow_impl(T x, T a) noexcept {
  using F = PowFormat<T>;
  using Tab = PowTables<T>;
  using U = typename F::U;
  using I = typename F::I;
  const U bx = pow_bits<T, U>(x);
  constexpr U min_normal = U(1) << F::kMant, inf = U(2 * F::kBias + 1) << F::kMant;
  if (!(bx - min_normal < inf - min_normal)) return std::pow(x, a);  // 0, subnormal, inf, NaN, x < 0
  constexpr T inv_ln2 = T(1.44269504088896340735992468100189214L);
  // m keeps 12 (float) / 32 (double) significant bits, a 12 / 22: the products below are exact
  constexpr U split_m = std::is_same<T, float>::value ? U(0xfffff000u) : U(0xffffffffffe00000ull);
  constexpr U split_a = std::is_same<T, float>::value ? U(0xfffff000u) : U(0xffffffff80000000ull);
  const int e = int(bx >> F::kMant) - F::kBias;
  const int j = int((bx >> (F::kMant - 5)) & 31u);
  const T m = pow_from<T, U>((bx & F::kMantMask) | F::kOne);
  const T m_hi = pow_from<T, U>(pow_bits<T, U>(m) & split_m);
  const T m_lo = m - m_hi;  // exact
  const T invc = Tab::invc[j];
  const T r = (m_hi * invc - T(1)) + m_lo * invc;  // both products exact; m_hi invc - 1 exact
  const T l_hi = T(e) + Tab::logc_hi[j];           // exact
  const T l_lo = Tab::logc_lo[j] + (r * inv_ln2 + r * log2_tail(r));
  const T a_hi = pow_from<T, U>(pow_bits<T, U>(a) & split_a);
  const T a_lo = a - a_hi;
  const T t = a_hi * l_hi;              // exact
  const T u = a_lo * l_hi + a * l_lo;   // the small part of y
  const T y = t + u;
  if (!(y > F::kYmin && y < F::kYmax)) return std::pow(x, a);  // 2^y subnormal or overflowing
  const T kt = y * T(32) + F::kShift;
  const I k = I(pow_bits<T, U>(kt)) - I(pow_bits<T, U>(F::kShift));
  const T kf = kt - F::kShift;
  const T f = (t - kf * T(1.0 / 32)) + u;  // |f| <= 1/64 (+ an ulp)
  const int i = int(k & 31);
  const T s = Tab::exp_hi[i];
  const T res = s + (s * exp2m1_small(f) + Tab::exp_lo[i]);
  return pow_from<T, U>(pow_bits<T, U>(res) + (U(k & ~I(31)) << (F::kMant - 5)));
}

/// float x^a computed in double, for FPUs with double arithmetic (x86, Cortex-M7): the same
/// steps, but r = m invc - 1 and y = a log2 x need no splitting (the products have <= 48
/// bits), and the float tables' Taylor degrees suffice (the error of y is ~2^-31 |a|).
inline float fast_powf_in_double(float x, float a) noexcept {
  using F = PowFormat<float>;
  using Tab = PowTables<float>;
  using DTab = PowTables<double>;
  const std::uint32_t bx = pow_bits<float, std::uint32_t>(x);
  if (!(bx - 0x00800000u < 0x7f000000u)) return std::pow(x, a);  // 0, subnormal, inf, NaN (and x < 0)
  const int e = int(bx >> 23) - F::kBias;
  const int j = int((bx >> 18) & 31u);
  const double m = double(pow_from<float, std::uint32_t>((bx & F::kMantMask) | F::kOne));
  const double r = m * double(Tab::invc[j]) - 1.0;  // exact: 24 + 12 bits
  constexpr double c1 = 0x1.71547652b82fep+0, c2 = -0x1.71547652b82fep-1, c3 = 0x1.ec709dc3a03fdp-2,
                   c4 = -0x1.71547652b82fep-2, c5 = 0x1.2776c50ef9bfep-2;
  const double l = (double(e) + (double(Tab::logc_hi[j]) + double(Tab::logc_lo[j]))) +
                   r * (c1 + r * (c2 + r * (c3 + r * (c4 + r * c5))));
  const double y = double(a) * l;
  if (!(y > -124.0 && y < 127.0)) return std::pow(x, a);
  constexpr double shift = 0x1.8p52;
  const double kt = y * 32.0 + shift;
  const std::int64_t k = std::int64_t(pow_bits<double, std::uint64_t>(kt)) - std::int64_t(pow_bits<double, std::uint64_t>(shift));
  const double f = y - (kt - shift) * (1.0 / 32);
  constexpr double e1 = 0x1.62e42fefa39efp-1, e2 = 0x1.ebfbdff82c58fp-3, e3 = 0x1.c6b08d704a0c0p-5,
                   e4 = 0x1.3b2ab6fba4e77p-7;
  const int i = int(k & 31);
  const double p = DTab::exp_hi[i] * (1.0 + f * (e1 + f * (e2 + f * (e3 + f * e4))));
  return float(pow_from<double, std::uint64_t>(pow_bits<double, std::uint64_t>(p) +
                                                  (std::uint64_t(k & ~std::int64_t(31)) << 47)));
}

}  // namespace detail

/// Whether float fast_pow() computes in double: on every target with double arithmetic in
/// hardware; not on an Arm core whose FPU is single precision only (Cortex-M4F) or absent.
#if defined(__arm__) && (!defined(__ARM_FP) || !(__ARM_FP & 8))
constexpr bool kFastPowFloatInDouble = false;
#else
constexpr bool kFastPowFloatInDouble = true;
#endif

/// x^a for x > 0 by the fast policy's table-driven algorithm (header comment), whatever the
/// policy; float and double. Other scalars: std::pow.
template <class T, typename std::enable_if<std::is_same<T, float>::value || std::is_same<T, double>::value, int>::type = 0>
inline T fast_pow(T x, T a) noexcept {
  if constexpr (std::is_same<T, float>::value && kFastPowFloatInDouble) {
    return detail::fast_powf_in_double(x, a);
  } else {
    return detail::fast_pow_impl(x, a);
  }
}
template <class T, typename std::enable_if<!std::is_same<T, float>::value && !std::is_same<T, double>::value, int>::type = 0>
inline T fast_pow(T x, T a) noexcept {
  return std::pow(x, a);
}

}  // namespace quavctl
