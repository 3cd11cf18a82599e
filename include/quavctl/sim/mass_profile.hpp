// quavctl/sim/mass_profile.hpp - the time-varying vehicle mass m(t) of Section IV.
//
// Piecewise linear through breakpoints (t_k, m_k) sorted by time, constant before
// the first and after the last. Two breakpoints at the same time make a step
// (the value after the step is the second one). This covers eq. (49) (sowing ramp),
// (51) (two drops), (53) (a drop then a ramp) and the text's reading of case 3.
#pragma once

#include <cmath>

#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// The vehicle mass m(t) of Section IV [kg]: piecewise linear through breakpoints (t_k, m_k)
/// sorted by time, constant outside them; two breakpoints at one time make a step.
template <class T>
struct MassProfile {
  static constexpr int kMaxPoints = 32;  ///< breakpoint capacity
  T t[kMaxPoints] = {};                  ///< breakpoint times t_k [s], non-decreasing
  T m[kMaxPoints] = {};                  ///< breakpoint masses m_k [kg]
  int n = 0;                             ///< breakpoints in use

  MassProfile() { add(T(0), T(2)); }

  /// Remove every breakpoint (m(t) is then 0).
  void clear() noexcept { n = 0; }
  /// Append the breakpoint (tk [s], mk [kg]); false when the profile is full.
  bool add(T tk, T mk) noexcept {
    if (n >= kMaxPoints) return false;
    t[n] = tk;
    m[n] = mk;
    ++n;
    return true;
  }

  /// A profile through the N breakpoints {t_k [s], m_k [kg]}.
  template <int N>
  static MassProfile from(const T (&pts)[N][2]) noexcept {
    MassProfile p;
    p.clear();
    for (int k = 0; k < N; ++k) p.add(pts[k][0], pts[k][1]);
    return p;
  }

  /// The mass at `time` [s] [kg].
  T operator()(T time) const noexcept {
    if (n == 0) return T(0);
    if (time < t[0]) return m[0];
    int i = 0;  // last breakpoint with t[i] <= time
    while (i + 1 < n && t[i + 1] <= time) ++i;
    if (i + 1 >= n) return m[n - 1];
    const T span = t[i + 1] - t[i];
    return m[i] + (m[i + 1] - m[i]) * (time - t[i]) / span;  // span > 0 here
  }

  /// Eq. (49): 2 kg to 5 s, 2 - 0.05 (t - 5) to 25 s, then 1 kg (sowing).
  static MassProfile case1() noexcept { return from({{T(0), T(2)}, {T(5), T(2)}, {T(25), T(1)}}); }
  /// Eq. (51): drops of 0.5 kg at 10 s and 20 s.
  static MassProfile case2() noexcept {
    return from({{T(0), T(2)}, {T(10), T(2)}, {T(10), T(1.5)}, {T(20), T(1.5)}, {T(20), T(1)}});
  }
  /// Eq. (53) as printed: 2 kg to 10 s, then 1.5 - t/40 (a step to 1.25 kg) to 20 s, then 1 kg.
  static MassProfile case3() noexcept {
    return from({{T(0), T(2)}, {T(10), T(2)}, {T(10), T(1.25)}, {T(20), T(1)}});
  }
  /// Case 3 as the text reads it: a linear decrease from 2 kg at 5 s to 1 kg at 20 s.
  static MassProfile case3_text() noexcept { return from({{T(0), T(2)}, {T(5), T(2)}, {T(20), T(1)}}); }
  /// The constant mass `mass` [kg].
  static MassProfile constant(T mass) noexcept { return from({{T(0), mass}}); }

  /// The violated constraints as a report of their own (names "<prefix>.points", "<prefix>.t[k]", "<prefix>.m[k]").
  ValidationReport validate(const char* prefix = "mass") const noexcept {
    ValidationReport r;
    if (n < 1 || n > kMaxPoints) r.add(prefix, "points", "1 to 32 breakpoints", double(n));
    for (int k = 0; k < n && k < kMaxPoints; ++k) {
      if (!(std::isfinite(t[k]) && t[k] >= T(0))) r.add_elem(prefix, "t", k, "[0, inf)", double(t[k]));
      if (!(std::isfinite(m[k]) && m[k] > T(0))) r.add_elem(prefix, "m", k, "(0, inf)", double(m[k]));
      if (k > 0 && !(t[k] >= t[k - 1])) r.add_elem(prefix, "t", k, "non-decreasing", double(t[k]));
    }
    return r;
  }
};

}  // namespace sim
}  // namespace quavctl
