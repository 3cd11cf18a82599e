// quavctl/math.hpp - scalar helpers shared by every control law.
//
// sig^a(x) = sign(x) |x|^a is the sign-preserving power the paper writes as
// |x|^a sign(x) in eqs. (5), (9), (12), (19). The fractional powers of the control step
// go through sig() or pow_pos() (x > 0), so that odd-root semantics hold for negative x
// and the math policy (fast_pow.hpp) decides how they are computed: std::pow in the exact
// policy (the default), fast_pow() in the fast one (QUAVCTL_MATH_FAST).
//
// Finiteness is tested on the bit pattern (is_finite(), all_finite()), never with
// std::isfinite: under -ffast-math (-ffinite-math-only) a compiler may fold
// std::isfinite(x) to true, which would remove every fault guard of the library.

#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "quavctl/fast_pow.hpp"

namespace quavctl {

/// sign(x) in {-1, 0, +1}; sign(0) = 0 as in the sliding-mode literature.
template <class T>
inline T sgn(T x) noexcept {
  return (x > T(0)) ? T(1) : ((x < T(0)) ? T(-1) : T(0));
}

/// x^a for x > 0 by the math policy: std::pow (exact) or fast_pow() (QUAVCTL_MATH_FAST).
template <class T>
inline T pow_pos(T x, T a) noexcept {
  if constexpr (kMathFast) {
    return fast_pow(x, a);
  } else {
    return std::pow(x, a);
  }
}

/// Sign-preserving power sig^a(x) = sign(x) |x|^a (a > 0). sig^a(0) = 0.
template <class T>
inline T sig(T x, T a) noexcept {
  if constexpr (kMathFast) {
    return x == T(0) ? T(0) : sgn(x) * fast_pow(std::abs(x), a);
  } else {
    return sgn(x) * std::pow(std::abs(x), a);
  }
}

/// Clamp x into [lo, hi] (lo <= hi is the caller's contract).
template <class T>
inline T sat(T x, T lo, T hi) noexcept {
  return x < lo ? lo : (x > hi ? hi : x);
}

/// Symmetric saturation into [-limit, limit].
template <class T>
inline T sat(T x, T limit) noexcept {
  return sat(x, -limit, limit);
}

/// Finite (not inf, not NaN), from the bit pattern: survives -ffast-math.
inline bool is_finite(float x) noexcept {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x7f800000u) != 0x7f800000u;
}
inline bool is_finite(double x) noexcept {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x7ff0000000000000ull) != 0x7ff0000000000000ull;
}
/// long double (the host reference scalar of scripts/embedded.sh): the exponent
/// field of its format; without this overload a long double call is ambiguous.
inline bool is_finite(long double x) noexcept {
#if defined(__LDBL_MANT_DIG__) && __LDBL_MANT_DIG__ == 64  // x87 80-bit extended (little-endian)
  unsigned char b[sizeof(long double)];
  std::memcpy(b, &x, sizeof b);
  return ((unsigned(b[9]) << 8 | unsigned(b[8])) & 0x7fffu) != 0x7fffu;
#elif defined(__LDBL_MANT_DIG__) && __LDBL_MANT_DIG__ == 113  // IEEE binary128
  unsigned char b[sizeof(long double)];
  std::memcpy(b, &x, sizeof b);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  return ((unsigned(b[0]) << 8 | unsigned(b[1])) & 0x7fffu) != 0x7fffu;
#else
  return ((unsigned(b[15]) << 8 | unsigned(b[14])) & 0x7fffu) != 0x7fffu;
#endif
#else  // long double is double (Arm EABI, MSVC), or a double-double whose leading double decides
  double d;
  std::memcpy(&d, &x, sizeof d);
  return is_finite(d);
#endif
}

template <class I, typename std::enable_if<std::is_integral<I>::value, int>::type = 0>
inline bool is_finite(I) noexcept {
  return true;
}

/// True when every coefficient of a (fixed-size) Eigen expression is finite (bit test).
template <class Derived>
inline bool all_finite(const Derived& m) noexcept {
  bool ok = true;
  for (int i = 0; i < int(m.size()); ++i) ok &= is_finite(m.coeff(i));
  return ok;
}

template <class T>
inline bool finite(T x) noexcept {
  return is_finite(x);
}

/// Wrap an angle into (-pi, pi]. The same arithmetic as fmod(a + pi, 2 pi) (exact), by
/// branches for |a| < 3 pi; fmod only further out.
template <class T>
inline T wrap_pi(T a) noexcept {
  const T pi = T(3.14159265358979323846);
  const T two_pi = T(2) * pi;
  if (!is_finite(a)) return a;
  T y = a + pi;
  if (y >= two_pi) {
    if (y < T(2) * two_pi) y -= two_pi;  // exact (Sterbenz), as fmod
    else y = std::fmod(y, two_pi);
  } else if (y <= -two_pi) {
    y = std::fmod(y, two_pi);
  }
  if (y <= T(0)) y += two_pi;
  return y - pi;
}

template <class T>
constexpr T pi_v() noexcept {
  return T(3.14159265358979323846);
}

}  // namespace quavctl
