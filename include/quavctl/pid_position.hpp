// quavctl/pid_position.hpp - the position half of the PID baseline (beyond the paper):
// the structure of PX4's multicopter PositionControl, in the frame of eq. (4) (z up).
//
//   velocity setpoint   v_sp = Kp_pos (p_d - p) + v_d,  |v_sp,xy| <= vel_max_xy,
//                              v_sp,z in [-vel_max_down, vel_max_up]       (kVelLimit)
//   velocity PID        e_v = v_sp - v
//                       a_sp = Kp_vel e_v + i_v - Kd_vel a_meas + a_d      (a_d: feed-forward)
//   thrust vector       F = (T_h / g) (a_sp + g e_z)                       (T_h: hover thrust [N])
//   tilt limit          angle(F, e_z) <= tilt_max: F_xy scaled, F_z kept   (kTiltLimit)
//   thrust limit        |F| <= u1_max keeps F_z (vertical first), F_xy gets what is left;
//                       |F| >= u1_min                                       (kSatU1)
//   attitude command    n = F/|F| turned by -psi_d:  phi_d = asin(-n'_y),
//                       theta_d = atan2(n'_x, n_z),  U1 = |F|
// Anti-windup (PX4's): the vertical integrator stops while the thrust is limited in the
// direction of e_v,z; the horizontal one integrates the tracking error
//   e_v,xy - (2 / Kp_vel,xy) (a_sp,xy - a_xy produced)   when the produced horizontal
// acceleration is smaller than asked; |i_v| <= int_max per axis.
// a_meas is the vehicle's measured acceleration (the baseline differentiates and filters
// the velocity). compute() is pure; integrate() commits the integrator.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "quavctl/actuator_limits.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// Defaults: the gains `quav-harness linear` designs for the vehicle of Table 1
/// (python/quav_harness/studies/linear.py; docs/controllers.md): velocity crossover 2.5 rad/s,
/// position 0.625 rad/s, PI zero 5x below crossover; tests/python/test_linear.py checks them.
template <class T>
struct PidPositionParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;                 ///< per-axis vector (x, y, z)
  Vec3 kp_pos{T(0.550447), T(0.550447), T(0.555745)};  ///< position P [1/s]
  Vec3 kp_vel{T(2.53985), T(2.53985), T(2.45145)};     ///< velocity P [1/s]
  Vec3 ki_vel{T(1.26993), T(1.26993), T(1.22573)};     ///< velocity I [1/s^2]
  Vec3 kd_vel{T(0), T(0), T(0)};        ///< velocity D on the measured acceleration [-]
  Vec3 int_max{T(3), T(3), T(9.8)};     ///< |i_v| bound per axis [m/s^2]
  T vel_max_xy = T(5);                  ///< [m/s]
  T vel_max_up = T(3);                  ///< [m/s]
  T vel_max_down = T(2);                ///< [m/s]

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "position") const noexcept {
    r.positive_each(prefix, "kp_pos", kp_pos);
    r.positive_each(prefix, "kp_vel", kp_vel);
    r.nonnegative_each(prefix, "ki_vel", ki_vel);
    r.nonnegative_each(prefix, "kd_vel", kd_vel);
    r.positive_each(prefix, "int_max", int_max);
    r.positive(prefix, "vel_max_xy", vel_max_xy);
    r.positive(prefix, "vel_max_up", vel_max_up);
    r.positive(prefix, "vel_max_down", vel_max_down);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "position") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// One evaluation of the position law (no state changed).
template <class T>
struct PidPositionOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)
  Vec3 vel_sp = Vec3::Zero();   ///< velocity setpoint [m/s]
  Vec3 vel_err = Vec3::Zero();  ///< v_sp - v [m/s]
  Vec3 acc_sp = Vec3::Zero();   ///< acceleration setpoint [m/s^2]
  Vec3 thrust = Vec3::Zero();   ///< thrust vector F after the tilt and thrust limits [N], world frame
  Vec3 vel_int = Vec3::Zero();  ///< integrator i_v used [m/s^2]
  Vec3 int_err = Vec3::Zero();  ///< what integrate() will accumulate (after anti-windup) [m/s]
  /// Commanded roll phi_d, pitch theta_d [rad] and collective thrust U1 = |F| [N].
  ///@{
  T phi_d = T(0), theta_d = T(0), u1 = T(0);
  ///@}
  std::uint32_t flags = 0;  ///< kVelLimit, kTiltLimit, kSatU1 (quavctl::flag)
};

/// The position half of the PID baseline: PX4's PositionControl structure (position P to a
/// velocity setpoint, velocity PID to a thrust vector, then the attitude command).
template <class T>
class PidPosition {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)

  /// Validate and apply the gains; invalid input keeps the old ones and returns the issues.
  ValidationReport set_params(const PidPositionParams<T>& p) noexcept {
    ValidationReport r;
    set_params_into(r, p);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const PidPositionParams<T>& p) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    reset();
    return true;
  }
  /// The gains in use.
  const PidPositionParams<T>& params() const noexcept { return p_; }
  /// Velocity integrator i_v to zero.
  void reset() noexcept { i_v_.setZero(); }
  /// The velocity integrator i_v [m/s^2].
  const Vec3& integrator() const noexcept { return i_v_; }

  /// The law for position p, velocity v, measured acceleration a_meas, reference
  /// (p_d, v_d, a_d, psi_d), hover thrust T_h [N], gravity g and the actuator limits.
  PidPositionOutput<T> compute(const Vec3& p, const Vec3& v, const Vec3& a_meas, const Vec3& p_d, const Vec3& v_d,
                               const Vec3& a_d, T psi_d, T hover_thrust, T g,
                               const ActuatorLimits<T>& lim) const noexcept {
    PidPositionOutput<T> o;
    o.vel_sp = p_.kp_pos.cwiseProduct(p_d - p) + v_d;
    const T vxy = std::hypot(o.vel_sp[0], o.vel_sp[1]);
    if (vxy > p_.vel_max_xy) {
      o.vel_sp[0] *= p_.vel_max_xy / vxy;
      o.vel_sp[1] *= p_.vel_max_xy / vxy;
      o.flags |= flag::kVelLimit;
    }
    if (o.vel_sp[2] > p_.vel_max_up || o.vel_sp[2] < -p_.vel_max_down) {
      o.vel_sp[2] = sat(o.vel_sp[2], -p_.vel_max_down, p_.vel_max_up);
      o.flags |= flag::kVelLimit;
    }
    o.vel_err = o.vel_sp - v;
    o.vel_int = i_v_;
    o.acc_sp = p_.kp_vel.cwiseProduct(o.vel_err) + i_v_ - p_.kd_vel.cwiseProduct(a_meas) + a_d;

    const T mass_eq = hover_thrust / g;  // T_h / g [kg]
    Vec3 f = mass_eq * (o.acc_sp + Vec3(T(0), T(0), g));
    // tilt limit: keep F_z (at least a small upward part), shrink F_xy
    const T fz_floor = T(1e-3) * hover_thrust;
    const T tilt_max = lim.enabled ? lim.tilt_max : pi_v<T>() / 2 - T(1e-3);
    if (f[2] < fz_floor) {
      f[2] = fz_floor;
      o.flags |= flag::kTiltLimit;
    }
    T fxy = std::hypot(f[0], f[1]);
    const T fxy_max = f[2] * std::tan(tilt_max);
    if (fxy > fxy_max) {
      f[0] *= fxy_max / fxy;
      f[1] *= fxy_max / fxy;
      fxy = fxy_max;
      o.flags |= flag::kTiltLimit;
    }
    // thrust limits: vertical first
    bool sat_hi = false, sat_lo = false;
    if (lim.enabled) {
      if (f.norm() > lim.u1_max) {
        sat_hi = true;
        if (f[2] > lim.u1_max) f[2] = lim.u1_max;
        const T room = std::sqrt(std::max(T(0), lim.u1_max * lim.u1_max - f[2] * f[2]));
        if (fxy > room) {
          f[0] *= fxy > T(0) ? room / fxy : T(0);
          f[1] *= fxy > T(0) ? room / fxy : T(0);
        }
      } else if (f.norm() < lim.u1_min) {
        sat_lo = true;
        f *= lim.u1_min / f.norm();
      }
      if (sat_hi || sat_lo) o.flags |= flag::kSatU1;
    }
    o.thrust = f;
    o.u1 = f.norm();

    // anti-windup
    o.int_err = o.vel_err;
    if ((sat_hi && o.vel_err[2] > T(0)) || (sat_lo && o.vel_err[2] < T(0))) o.int_err[2] = T(0);
    const T ax = o.acc_sp[0], ay = o.acc_sp[1];
    const T px = f[0] / mass_eq, py = f[1] / mass_eq;  // horizontal acceleration produced
    if (ax * ax + ay * ay > px * px + py * py) {
      o.int_err[0] -= T(2) / p_.kp_vel[0] * (ax - px);
      o.int_err[1] -= T(2) / p_.kp_vel[1] * (ay - py);
    }

    // attitude from the thrust direction and the yaw setpoint
    const Vec3 n = f / o.u1;
    const T c = std::cos(psi_d), s = std::sin(psi_d);
    const T nx = c * n[0] + s * n[1], ny = -s * n[0] + c * n[1];
    o.phi_d = std::asin(sat(-ny, T(1)));
    o.theta_d = std::atan2(nx, n[2]);
    return o;
  }

  /// Commit the integrator: i_v += Ki_vel * int_err * dt, clamped to int_max.
  void integrate(const PidPositionOutput<T>& o, T dt) noexcept {
    for (int i = 0; i < 3; ++i) i_v_[i] = sat(i_v_[i] + p_.ki_vel[i] * o.int_err[i] * dt, p_.int_max[i]);
  }

 private:
  PidPositionParams<T> p_{};
  Vec3 i_v_ = Vec3::Zero();
};

using PidPositionParamsd = PidPositionParams<double>;
using PidPositionParamsf = PidPositionParams<float>;
using PidPositiond = PidPosition<double>;
using PidPositionf = PidPosition<float>;

}  // namespace quavctl
