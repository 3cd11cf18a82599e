// quavctl/math.hpp - scalar helpers shared by every control law.
//
// sig^a(x) = sign(x) |x|^a is the sign-preserving power the paper writes as
// |x|^a sign(x) in eqs. (5), (9), (12), (19). All fractional powers in the
// library go through sig() so that odd-root semantics hold for negative x.
#pragma once

#include <cmath>
#include <limits>

namespace quavctl {

/// sign(x) in {-1, 0, +1}; sign(0) = 0 as in the sliding-mode literature.
template <class T>
inline T sgn(T x) noexcept {
  return (x > T(0)) ? T(1) : ((x < T(0)) ? T(-1) : T(0));
}

/// Sign-preserving power sig^a(x) = sign(x) |x|^a (a > 0). sig^a(0) = 0.
template <class T>
inline T sig(T x, T a) noexcept {
  return sgn(x) * std::pow(std::abs(x), a);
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

/// Wrap an angle into (-pi, pi].
template <class T>
inline T wrap_pi(T a) noexcept {
  const T pi = T(3.14159265358979323846);
  const T two_pi = T(2) * pi;
  if (!std::isfinite(a)) return a;
  a = std::fmod(a + pi, two_pi);
  if (a <= T(0)) a += two_pi;
  return a - pi;
}

/// True when every coefficient of an Eigen expression (or a scalar) is finite.
template <class Derived>
inline bool all_finite(const Derived& m) noexcept {
  return m.allFinite();
}

template <class T>
inline bool finite(T x) noexcept {
  return std::isfinite(x);
}

template <class T>
constexpr T pi_v() noexcept {
  return T(3.14159265358979323846);
}

}  // namespace quavctl
