// quavctl/desired_attitude.hpp - eq. (3): commanded force and yaw -> theta_d, phi_d, U1.
//
//   theta_d = atan((U_x cos psi + U_y sin psi) / U_z)
//   phi_d   = atan(cos(theta_d) (U_x sin psi - U_y cos psi) / U_z)
//   U1      = U_z / (cos theta_d cos phi_d)
// which inverts eq. (2) exactly. Departures: the paper prints cos(theta) (the
// measured pitch) in phi_d (PrintedForms::eq3_measured_theta selects it, in builds with
// QUAVCTL_PRINTED_FORMS only: printed_forms.hpp); and a
// U_z below uz_min (a demand for more than free fall, which a rotor cannot
// produce) is raised to uz_min and flagged instead of being divided through.
// Since theta_d, phi_d lie in (-pi/2, pi/2), the cosines in U1 are positive.
// Tilt limit (beyond the paper; tilt_max > 0): theta_d is clamped to +-tilt_max first, and
// phi_d is then computed with the clamped theta_d (its cos enters phi_d), then clamped;
// U1 uses both clamped angles, so U1 cos(theta_d) cos(phi_d) = U_z still holds
// (flag::kTiltLimit when a clamp binds). Without a binding clamp nothing changes.
// Non-finite input returns level angles and U1 = 0 with flag::kNonFiniteReference.
// Fast math policy (QUAVCTL_MATH_FAST, fast_pow.hpp): an angle that no clamp changed is
// atan(t), and its cosine is taken as cos(atan t) = 1 / sqrt(1 + t^2) (two cos fewer).
#pragma once

#include <cmath>
#include <cstdint>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/printed_forms.hpp"

namespace quavctl {

/// Result of eq. (3): the commanded attitude and collective thrust for a commanded force.
template <class T>
struct DesiredAttitude {
  /// Commanded roll phi_d, pitch theta_d [rad] (after the tilt limit) and collective thrust U1 [N].
  ///@{
  T phi_d = T(0), theta_d = T(0), u1 = T(0);
  ///@}
  T uz = T(0);  ///< the vertical force U_z used (after the uz_min guard) [N]
  std::uint32_t flags = 0;  ///< kUzGuard, kTiltLimit, kNonFiniteReference (quavctl::flag)
};

/// Eq. (3). `psi` is the measured yaw; `theta` the measured pitch (printed form only).
template <class T>
DesiredAttitude<T> desired_attitude(T ux, T uy, T uz, T psi, T theta, T uz_min,
                                    bool printed_measured_theta = false, T tilt_max = T(0)) noexcept {
  DesiredAttitude<T> d;
  if (!(is_finite(ux) && is_finite(uy) && is_finite(uz) && is_finite(psi) && is_finite(theta))) {
    d.flags |= flag::kNonFiniteReference;  // level, zero thrust: the caller decides
    return d;
  }
  if (!(uz >= uz_min)) {
    uz = uz_min;
    d.flags |= flag::kUzGuard;
  }
  d.uz = uz;
  const T c = std::cos(psi), s = std::sin(psi);
  const T t_theta = (ux * c + uy * s) / uz;
  d.theta_d = std::atan(t_theta);
  const bool limited = tilt_max > T(0);
  bool theta_clamped = false, phi_clamped = false;
  if (limited && !(std::abs(d.theta_d) <= tilt_max)) {
    d.theta_d = sat(d.theta_d, tilt_max);
    d.flags |= flag::kTiltLimit;
    theta_clamped = true;
  }
  // cos(theta_d): in the fast policy 1 / sqrt(1 + t^2) when theta_d = atan(t)
  T cos_theta_d;
  if constexpr (kMathFast) {
    cos_theta_d = theta_clamped ? std::cos(d.theta_d) : T(1) / std::sqrt(T(1) + t_theta * t_theta);
  } else {
    cos_theta_d = std::cos(d.theta_d);
  }
  const T cth = printed(printed_measured_theta) ? std::cos(theta) : cos_theta_d;
  const T t_phi = cth * (ux * s - uy * c) / uz;
  d.phi_d = std::atan(t_phi);
  if (limited && !(std::abs(d.phi_d) <= tilt_max)) {
    d.phi_d = sat(d.phi_d, tilt_max);
    d.flags |= flag::kTiltLimit;
    phi_clamped = true;
  }
  if constexpr (kMathFast) {
    const T cos_phi_d = phi_clamped ? std::cos(d.phi_d) : T(1) / std::sqrt(T(1) + t_phi * t_phi);
    d.u1 = uz / (cos_theta_d * cos_phi_d);
  } else {
    (void)phi_clamped;
    d.u1 = uz / (std::cos(d.theta_d) * std::cos(d.phi_d));
  }
  return d;
}

}  // namespace quavctl
