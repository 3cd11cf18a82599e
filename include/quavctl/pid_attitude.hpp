// quavctl/pid_attitude.hpp - the attitude half of the PID baseline (beyond the paper):
// the structure of PX4's AttitudeControl (P on the attitude error -> rate setpoint) and
// RateControl (rate PID with feed-forward -> torque), on the plant of eq. (4).
//
//   attitude error  e = (phi_d - phi, theta_d - theta, wrap(psi_d - psi))
//   rate setpoint   w_sp = Kp_att e + (0, 0, psi_dot_d),   |w_sp,i| <= rate_max_i   (kRateLimit)
//   rate PID        e_w = w_sp - w
//                   U_i = J_i (Kp_rate e_w + i_w - Kd_rate w_dot_meas + Kff w_sp)_i
//   integrator      i_w += Ki_rate f(e_w) e_w dt, f(e) = max(0, 1 - (e / 400 deg/s)^2) (PX4's i-factor),
//                   |i_w| <= rate_int_max; an axis whose torque is limited in the direction
//                   of e_w does not integrate (anti-windup)
// Departure from PX4: eq. (4) writes the attitude as Euler angles whose second
// derivatives are U_i / J_i (axis-decoupled), so the error is per Euler angle, not the
// quaternion error; the rates w are the Euler rates of the state (p, q, r). The gains
// are per unit inertia (angular acceleration per rad/s), so U = J (...) is in N m.
// w_dot_meas is the filtered rate derivative the baseline computes.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// Defaults: the gains `quav-harness linear` designs for the vehicle of Table 1
/// (python/quav_harness/studies/linear.py): rate crossover 40 rad/s (yaw 20), attitude 10 (yaw 5),
/// 2 ms loop delay; tests/python/test_linear.py checks them.
template <class T>
struct PidAttitudeParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;                 ///< per-axis vector (phi, theta, psi)
  Vec3 kp_att{T(8.86391), T(8.86391), T(4.44118)};     ///< attitude P [1/s]
  Vec3 rate_max{T(10), T(10), T(5)};                    ///< |w_sp| [rad/s]
  Vec3 kp_rate{T(39.2232), T(39.2232), T(19.6116)};    ///< rate P [1/s]
  Vec3 ki_rate{T(313.786), T(313.786), T(78.4465)};    ///< rate I [1/s^2]
  Vec3 kd_rate{T(0), T(0), T(0)};          ///< rate D on the measured angular acceleration [-]
  Vec3 kff_rate{T(0), T(0), T(0)};         ///< rate feed-forward [1/s]
  Vec3 rate_int_max{T(5), T(5), T(5)};     ///< |i_w| [rad/s^2]

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "attitude") const noexcept {
    r.positive_each(prefix, "kp_att", kp_att);
    r.positive_each(prefix, "rate_max", rate_max);
    r.positive_each(prefix, "kp_rate", kp_rate);
    r.nonnegative_each(prefix, "ki_rate", ki_rate);
    r.nonnegative_each(prefix, "kd_rate", kd_rate);
    r.nonnegative_each(prefix, "kff_rate", kff_rate);
    r.positive_each(prefix, "rate_int_max", rate_int_max);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "attitude") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// One evaluation of the attitude half of the PID baseline (no state changed).
template <class T>
struct PidAttitudeOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  Vec3 att_err = Vec3::Zero();   ///< e [rad]
  Vec3 rate_sp = Vec3::Zero();   ///< w_sp [rad/s]
  Vec3 rate_err = Vec3::Zero();  ///< e_w [rad/s]
  Vec3 rate_int = Vec3::Zero();  ///< i_w used [rad/s^2]
  Vec3 torque = Vec3::Zero();    ///< U2, U3, U4 before the limits [N m]
  std::uint32_t flags = 0;       ///< kRateLimit and the fault flags (quavctl::flag)
};

/// The attitude half of the PID baseline: P on the Euler-angle error to a rate setpoint,
/// then a rate PID with feed-forward to the torques U2..U4 (header comment).
template <class T>
class PidAttitude {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)

  /// Set the gains and the inertia J [kg m^2] the torques are scaled by; invalid input keeps
  /// the old ones and returns the issues.
  ValidationReport set_params(const PidAttitudeParams<T>& p, const Vec3& inertia) noexcept {
    ValidationReport r;
    set_params_into(r, p, inertia);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const PidAttitudeParams<T>& p, const Vec3& inertia) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    r.positive_each("model", "inertia", inertia);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    J_ = inertia;
    reset();
    return true;
  }
  /// The gains in use.
  const PidAttitudeParams<T>& params() const noexcept { return p_; }
  /// Rate integrators i_w to zero.
  void reset() noexcept { i_w_.setZero(); }
  /// The rate integrators i_w [rad/s^2].
  const Vec3& integrator() const noexcept { return i_w_; }

  /// The laws for attitude `att`, rates `rate`, measured rate derivative `rate_dot`,
  /// commanded attitude `att_d` and yaw-rate feed-forward `psi_dot_d`.
  PidAttitudeOutput<T> compute(const Vec3& att, const Vec3& rate, const Vec3& rate_dot, const Vec3& att_d,
                               T psi_dot_d) const noexcept {
    PidAttitudeOutput<T> o;
    o.att_err = att_d - att;
    o.att_err[2] = wrap_pi(o.att_err[2]);
    o.rate_sp = p_.kp_att.cwiseProduct(o.att_err);
    o.rate_sp[2] += psi_dot_d;
    for (int i = 0; i < 3; ++i)
      if (std::abs(o.rate_sp[i]) > p_.rate_max[i]) {
        o.rate_sp[i] = sat(o.rate_sp[i], p_.rate_max[i]);
        o.flags |= flag::kRateLimit;
      }
    o.rate_err = o.rate_sp - rate;
    o.rate_int = i_w_;
    const Vec3 acc = p_.kp_rate.cwiseProduct(o.rate_err) + i_w_ - p_.kd_rate.cwiseProduct(rate_dot) +
                     p_.kff_rate.cwiseProduct(o.rate_sp);
    o.torque = J_.cwiseProduct(acc);
    return o;
  }

  /// Commit the integrator. `limited` bit i: torque i was limited, with `sign_limited[i]`
  /// the sign of the torque that was cut (+1 cut from above, -1 from below).
  void integrate(const PidAttitudeOutput<T>& o, std::uint32_t limited, const Vec3& sign_limited, T dt) noexcept {
    const T e_ref = T(400) * pi_v<T>() / T(180);
    for (int i = 0; i < 3; ++i) {
      const T e = o.rate_err[i];
      if ((limited >> i) & 1u)
        if (sign_limited[i] * e > T(0)) continue;  // would push further into the limit
      const T q = e / e_ref;
      const T factor = q * q < T(1) ? T(1) - q * q : T(0);
      i_w_[i] = sat(i_w_[i] + p_.ki_rate[i] * factor * e * dt, p_.rate_int_max[i]);
    }
  }

 private:
  PidAttitudeParams<T> p_{};
  Vec3 J_{T(4e-3), T(4e-3), T(8e-3)};
  Vec3 i_w_ = Vec3::Zero();
};

using PidAttitudeParamsd = PidAttitudeParams<double>;
using PidAttitudeParamsf = PidAttitudeParams<float>;
using PidAttituded = PidAttitude<double>;
using PidAttitudef = PidAttitude<float>;

}  // namespace quavctl
