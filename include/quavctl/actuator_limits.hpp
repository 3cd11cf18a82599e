// quavctl/actuator_limits.hpp - limits the paper leaves out ("saturation ... our future
// works", Section V): collective thrust, per-axis torque and commanded tilt.
//
// The tilt limit clamps phi_d and theta_d of eq. (3) into [-tilt_max, tilt_max]
// before they reach the TDs, so U1 = U_z / (cos theta_d cos phi_d) stays finite
// near pi/2. Thrust and torques are clamped channel by channel; every clamp is
// reported (flag::kSatU1..kSatU4, kTiltLimit). With `enabled` false (the default,
// the paper's unlimited actuator) nothing is clamped.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// The actuator limits the paper leaves out (Section V): collective thrust, per-axis torque
/// and commanded tilt, each clamp reported by a flag; off by default (the paper's unlimited actuator).
template <class T>
struct ActuatorLimits {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis torque vector (roll, pitch, yaw)
  bool enabled = false;                 ///< false: nothing is clamped (the paper's actuator)
  T u1_min = T(0);                       ///< [N]
  T u1_max = T(2 * 2 * 9.8);             ///< [N], twice the weight of the 2 kg vehicle
  Vec3 torque_max{T(1), T(1), T(0.3)};   ///< |U2|, |U3|, |U4| [N m]
  T tilt_max = T(1.0);                   ///< |phi_d|, |theta_d| [rad], in (0, pi/2)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "actuator") const noexcept {
    r.nonnegative(prefix, "u1_min", u1_min);
    if (!(is_finite(u1_max) && u1_max > u1_min)) r.add(prefix, "u1_max", "(u1_min, inf)", double(u1_max));
    r.positive_each(prefix, "torque_max", torque_max);
    r.open_interval(prefix, "tilt_max", tilt_max, T(0), pi_v<T>() / 2, "(0, pi/2)");
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "actuator") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }

  /// Clamp an angle command; sets kTiltLimit in `flags` when it binds.
  T limit_tilt(T angle, std::uint32_t& flags) const noexcept {
    if (!enabled || std::abs(angle) <= tilt_max) return angle;
    flags |= flag::kTiltLimit;
    return sat(angle, tilt_max);
  }

  /// Clamp U1..U4 in place; returns the kSatU* flags of the channels that bound.
  template <class Vec4>
  std::uint32_t apply(Vec4& u) const noexcept {
    if (!enabled) return 0;
    std::uint32_t f = 0;
    if (u[0] < u1_min || u[0] > u1_max) {
      u[0] = sat(u[0], u1_min, u1_max);
      f |= flag::kSatU1;
    }
    for (int i = 0; i < 3; ++i)
      if (std::abs(u[1 + i]) > torque_max[i]) {
        u[1 + i] = sat(u[1 + i], torque_max[i]);
        f |= (flag::kSatU2 << i);
      }
    return f;
  }
};

using ActuatorLimitsd = ActuatorLimits<double>;
using ActuatorLimitsf = ActuatorLimits<float>;

}  // namespace quavctl
