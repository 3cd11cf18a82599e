// quavctl/attitude_smc.hpp - comparison controller 1 of Section IV: a conventional
// sliding-mode attitude loop (the paper names it but gives neither law nor gains).
//
// Input checks, yaw wrap and torque: memoryless_attitude_law.hpp.
// Textbook form (Slotine & Li, ch. 7), per axis with e, e_dot of eq. (8):
//   s = e_dot + c e
//   U = J (i_dd_d - c e_dot - k s - eta sign(s)) - sd k_i d i_dot
// so that, on the model of eq. (6), s_dot = -k s - eta sign(s) + Delta_i: s reaches
// zero in finite time when eta > |Delta_i|, then e decays as exp(-c t).
// Gains (ours): c = 4, k = 4, eta = 1 rad/s^2 for roll and pitch; c = 2, k = 2,
// eta = 0.5 for yaw; eta exceeds the default disturbance bound of each axis.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/math.hpp"
#include "quavctl/memoryless_attitude_law.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// Gains of the conventional sliding-mode comparison law (per axis phi, theta, psi; see the
/// header comment for the law).
template <class T>
struct SmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis gains (phi, theta, psi)
  Vec3 c{T(4), T(4), T(2)};        ///< surface slope per axis [1/s] (> 0)
  Vec3 k{T(4), T(4), T(2)};        ///< linear reaching gain [1/s] (> 0)
  Vec3 eta{T(1), T(1), T(0.5)};    ///< switching gain [rad/s^2] (>= 0)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "smc") const noexcept {
    r.positive_each(prefix, "c", c);
    r.positive_each(prefix, "k", k);
    r.nonnegative_each(prefix, "eta", eta);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "smc") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// Per-axis law (see the header comment); `s` receives the sliding variable.
template <class T>
struct SmcLaw {
  /// Torque of axis i [N m] from the error e [rad], its rate e_dot [rad/s] and the desired
  /// angular acceleration accel_ref [rad/s^2] of (8); `s` receives s = e_dot + c e.
  static T axis(const SmcParams<T>& p, int i, T e, T e_dot, T accel_ref, T& s) noexcept {
    s = e_dot + p.c[i] * e;
    return accel_ref - p.c[i] * e_dot - p.k[i] * s - p.eta[i] * sgn(s);
  }
};

template <class T>
using AttitudeSmc = MemorylessAttitudeLaw<T, SmcParams<T>, SmcLaw<T>>;

using SmcParamsd = SmcParams<double>;
using SmcParamsf = SmcParams<float>;
using AttitudeSmcd = AttitudeSmc<double>;
using AttitudeSmcf = AttitudeSmc<float>;

}  // namespace quavctl
