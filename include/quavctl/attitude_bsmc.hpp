// quavctl/attitude_bsmc.hpp - comparison controller 2 of Section IV: a backstepping
// sliding-mode attitude loop (the paper names it but gives neither law nor gains).
//
// Input checks, yaw wrap and torque: memoryless_attitude_law.hpp.
// Textbook form (backstepping with a sliding second step), per axis:
//   z1 = e,  virtual rate i_dot* = i_dot_d - c1 z1,  z2 = i_dot - i_dot* = e_dot + c1 e
//   U  = J (i_dd_d - c1 e_dot - z1 - c2 z2 - eta sign(z2)) - sd k_i d i_dot
// With V = z1^2/2 + z2^2/2 on the model of eq. (6):
//   V_dot = -c1 z1^2 - c2 z2^2 - eta |z2| + z2 Delta_i <= 0 for eta >= |Delta_i|.
// Gains (ours): c1 = 3, c2 = 3, eta = 1 rad/s^2 (roll, pitch); c1 = 1.5, c2 = 1.5,
// eta = 0.5 (yaw).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/math.hpp"
#include "quavctl/memoryless_attitude_law.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// Gains of the backstepping sliding-mode comparison law (per axis phi, theta, psi; see the
/// header comment for the law).
template <class T>
struct BsmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis gains (phi, theta, psi)
  Vec3 c1{T(3), T(3), T(1.5)};    ///< first-step gain [1/s] (> 0)
  Vec3 c2{T(3), T(3), T(1.5)};    ///< second-step gain [1/s] (> 0)
  Vec3 eta{T(1), T(1), T(0.5)};   ///< switching gain [rad/s^2] (>= 0)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "bsmc") const noexcept {
    r.positive_each(prefix, "c1", c1);
    r.positive_each(prefix, "c2", c2);
    r.nonnegative_each(prefix, "eta", eta);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "bsmc") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// Per-axis law (see the header comment); `s` receives the sliding variable.
template <class T>
struct BsmcLaw {
  /// Torque of axis i [N m] from the error e [rad], its rate e_dot [rad/s] and the desired
  /// angular acceleration accel_ref [rad/s^2] of (8); `s` receives z2 = e_dot + c1 e.
  static T axis(const BsmcParams<T>& p, int i, T e, T e_dot, T accel_ref, T& s) noexcept {
    s = e_dot + p.c1[i] * e;  // z2, with z1 = e
    return accel_ref - p.c1[i] * e_dot - e - p.c2[i] * s - p.eta[i] * sgn(s);
  }
};

template <class T>
using AttitudeBsmc = MemorylessAttitudeLaw<T, BsmcParams<T>, BsmcLaw<T>>;

using BsmcParamsd = BsmcParams<double>;
using BsmcParamsf = BsmcParams<float>;
using AttitudeBsmcd = AttitudeBsmc<double>;
using AttitudeBsmcf = AttitudeBsmc<float>;

}  // namespace quavctl
