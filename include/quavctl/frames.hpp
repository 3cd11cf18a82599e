// quavctl/frames.hpp - the library's frames and the autopilot's: NED/FRD <-> ENU/FLU,
// quaternion <-> ZYX Euler angles, gyro body rates <-> Euler rates.
//
// The library's frame (the paper's, eq. 2 and eq. 4): world x, y, z with z UP and
// gravity along -z; the body axes are x forward, y left, z up, thrust along +z_body.
// quavctl reads them as ENU world (x East, y North, z Up) and FLU body (x Forward,
// y Left, z Up), the ROS REP-103 convention. The attitude is the ZYX Euler triple
//   R_world_body = Rz(psi) Ry(theta) Rx(phi)        (eq. 2's third column is R e_z)
// PX4's frames: NED world (x North, y East, z Down), FRD body (x Forward, y Right,
// z Down); vehicle_attitude.q is the rotation FRD body -> NED world, [w, x, y, z].
//
// The fixed maps (each a half turn, so its own inverse: A about (1, 1, 0)/sqrt2, B about x):
//   world  ENU <- NED : (x, y, z)_enu = ( y, x, -z)_ned      A = [0 1 0; 1 0 0; 0 0 -1]
//   body   FLU <- FRD : (x, y, z)_flu = ( x, -y, -z)_frd     B = diag(1, -1, -1)
//   R_enu_flu = A R_ned_frd B
// which for the ZYX angles is exactly
//   phi_enu = phi_ned,  theta_enu = -theta_ned,  psi_enu = pi/2 - psi_ned (wrapped)
// (PX4's yaw is 0 facing North and positive clockwise seen from above; the
// library's is 0 facing East and positive counter-clockwise). Body-frame vectors
// (gyro rates, moments) map with B: (p, q, r)_flu = (p, -q, -r)_frd.
//
// Euler kinematics (ZYX, body rates w = (p, q, r) in the body frame of the same
// convention):
//   w = E(eta) eta_dot,  E = [1 0 -s_th; 0 c_ph s_ph c_th; 0 -s_ph c_ph c_th]
//   eta_dot = E^-1 w:  phi_dot   = p + (s_ph q + c_ph r) tan th
//                      theta_dot = c_ph q - s_ph r
//                      psi_dot   = (s_ph q + c_ph r) / c_th
// E^-1 is singular at theta = +-pi/2 (gimbal lock). euler_rates_from_body() guards it:
// when |theta| > EulerGuard::theta_max it divides by sign(c_th) cos(theta_max) instead
// of c_th, and returns flag::kEulerSingular. euler_from_quaternion() raises the same
// flag there, where phi and psi are ill-conditioned (only phi - psi or phi + psi is
// defined at the lock). theta is taken with atan2(sin, cos), accurate up to the lock
// in float as well. Non-finite or zero quaternions give NaN angles and
// flag::kNonFiniteState, so a controller that is fed them rejects the step too.
// No heap: Eigen fixed-size types only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace frames {

template <class T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <class T>
using Quat = Eigen::Quaternion<T>;

// ---- fixed maps between the two conventions ----

/// World vector NED -> ENU (positions, velocities, accelerations, forces). Its own inverse.
template <class T>
inline Vec3<T> ned_to_enu(const Vec3<T>& v) noexcept {
  return Vec3<T>(v[1], v[0], -v[2]);
}
template <class T>
inline Vec3<T> enu_to_ned(const Vec3<T>& v) noexcept {
  return ned_to_enu(v);
}

/// Body vector FRD -> FLU (gyro rates, moments, body forces). Its own inverse.
template <class T>
inline Vec3<T> frd_to_flu(const Vec3<T>& v) noexcept {
  return Vec3<T>(v[0], -v[1], -v[2]);
}
template <class T>
inline Vec3<T> flu_to_frd(const Vec3<T>& v) noexcept {
  return frd_to_flu(v);
}

/// The rotation A (NED -> ENU coordinates), a half turn about (1, 1, 0)/sqrt2:
/// (w, x, y, z) = (0, 1/sqrt2, 1/sqrt2, 0).
template <class T>
inline Quat<T> q_enu_from_ned() noexcept {
  const T h = T(1) / std::sqrt(T(2));
  return Quat<T>(T(0), h, h, T(0));
}
/// The rotation B (FLU -> FRD coordinates), a half turn about x: (w, x, y, z) = (0, 1, 0, 0).
template <class T>
inline Quat<T> q_frd_from_flu() noexcept {
  return Quat<T>(T(0), T(1), T(0), T(0));
}

/// Attitude FRD -> NED (PX4's vehicle_attitude.q) to FLU -> ENU: q_enu_flu = q_enu_ned q_ned_frd q_frd_flu.
template <class T>
inline Quat<T> attitude_ned_to_enu(const Quat<T>& q_ned_frd) noexcept {
  return q_enu_from_ned<T>() * q_ned_frd * q_frd_from_flu<T>();
}
/// Attitude FLU -> ENU to FRD -> NED (the inverse map).
template <class T>
inline Quat<T> attitude_enu_to_ned(const Quat<T>& q_enu_flu) noexcept {
  return q_enu_from_ned<T>().conjugate() * q_enu_flu * q_frd_from_flu<T>().conjugate();
}

/// Yaw NED (0 North, clockwise) <-> ENU (0 East, counter-clockwise): psi_enu = pi/2 - psi_ned,
/// wrapped into (-pi, pi]. Its own inverse. Yaw rates and accelerations change sign.
template <class T>
inline T yaw_ned_to_enu(T psi_ned) noexcept {
  return wrap_pi(pi_v<T>() / 2 - psi_ned);
}
template <class T>
inline T yaw_enu_to_ned(T psi_enu) noexcept {
  return yaw_ned_to_enu(psi_enu);
}

// ---- ZYX Euler angles ----

/// Where the Euler-rate map is guarded: |theta| <= theta_max is the regular range.
template <class T>
struct EulerGuard {
  T theta_max = T(1.48352986419518);  ///< [rad] (85 deg), in (0, pi/2)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "euler_guard") const noexcept {
    r.open_interval(prefix, "theta_max", theta_max, T(0), pi_v<T>() / 2, "(0, pi/2)");
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "euler_guard") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// ZYX angles (phi, theta, psi) with the flags of their extraction.
template <class T>
struct EulerAngles {
  Vec3<T> eta = Vec3<T>::Zero();  ///< (phi, theta, psi) [rad]; theta in [-pi/2, pi/2], phi, psi in (-pi, pi]
  std::uint32_t flags = 0;        ///< kEulerSingular near the lock; kNonFiniteState for a bad quaternion
};

/// A quaternion from PX4's q[4] = [w, x, y, z] (vehicle_attitude.q, vehicle_attitude_setpoint.q_d).
/// Eigen stores (x, y, z, w): an Eigen::Map over a PX4 array would be silently wrong.
template <class T>
inline Quat<T> quaternion_from_wxyz(const T (&q)[4]) noexcept {
  return Quat<T>(q[0], q[1], q[2], q[3]);
}
/// PX4's q[4] = [w, x, y, z] of a quaternion.
template <class T>
inline void wxyz_from_quaternion(const Quat<T>& q, T (&out)[4]) noexcept {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

/// The unit quaternion of R = Rz(psi) Ry(theta) Rx(phi).
template <class T>
inline Quat<T> quaternion_from_euler(const Vec3<T>& eta) noexcept {
  const T hp = eta[0] / 2, ht = eta[1] / 2, hs = eta[2] / 2;
  const T cp = std::cos(hp), sp = std::sin(hp), ct = std::cos(ht), st = std::sin(ht), cs = std::cos(hs), ss = std::sin(hs);
  return Quat<T>(cs * ct * cp + ss * st * sp, cs * ct * sp - ss * st * cp, cs * st * cp + ss * ct * sp,
                 ss * ct * cp - cs * st * sp);
}

/// ZYX angles of a rotation quaternion (normalised here; either sign of q).
/// kEulerSingular when |theta| > guard.theta_max; NaN angles and kNonFiniteState
/// when q is not finite or has (near) zero norm.
template <class T>
inline EulerAngles<T> euler_from_quaternion(const Quat<T>& q_in, const EulerGuard<T>& guard = {}) noexcept {
  EulerAngles<T> out;
  const T n2 = q_in.squaredNorm();
  if (!(is_finite(n2) && n2 > T(1e-12))) {
    out.eta.setConstant(std::numeric_limits<T>::quiet_NaN());
    out.flags = flag::kNonFiniteState;
    return out;
  }
  const T inv = T(1) / std::sqrt(n2);
  const T w = q_in.w() * inv, x = q_in.x() * inv, y = q_in.y() * inv, z = q_in.z() * inv;
  // R entries: R32 = 2(yz + wx), R33 = 1 - 2(x^2 + y^2), R31 = 2(xz - wy), R21 = 2(xy + wz), R11 = 1 - 2(y^2 + z^2)
  const T r32 = T(2) * (y * z + w * x), r33 = T(1) - T(2) * (x * x + y * y);
  const T r21 = T(2) * (x * y + w * z), r11 = T(1) - T(2) * (y * y + z * z);
  const T sth = T(2) * (w * y - x * z);  // -R31
  out.eta[0] = std::atan2(r32, r33);
  out.eta[1] = std::atan2(sth, std::sqrt(r32 * r32 + r33 * r33));
  out.eta[2] = std::atan2(r21, r11);
  if (std::abs(out.eta[1]) > guard.theta_max) out.flags |= flag::kEulerSingular;
  return out;
}

/// E(eta): body rates from Euler rates, w = E eta_dot (no singularity).
template <class T>
inline Mat3<T> body_rates_matrix(const Vec3<T>& eta) noexcept {
  const T cph = std::cos(eta[0]), sph = std::sin(eta[0]), cth = std::cos(eta[1]), sth = std::sin(eta[1]);
  Mat3<T> e;
  e << T(1), T(0), -sth, T(0), cph, sph * cth, T(0), -sph, cph * cth;
  return e;
}

/// Body rates (p, q, r) from the Euler rates at attitude eta: w = E(eta) eta_dot.
template <class T>
inline Vec3<T> body_rates_from_euler(const Vec3<T>& eta, const Vec3<T>& eta_dot) noexcept {
  return body_rates_matrix(eta) * eta_dot;
}

/// Euler rates with the flags of the conversion.
template <class T>
struct EulerRates {
  Vec3<T> eta_dot = Vec3<T>::Zero();  ///< (phi_dot, theta_dot, psi_dot) [rad/s]
  std::uint32_t flags = 0;            ///< kEulerSingular when |theta| > theta_max
};

/// Euler rates from body rates w = (p, q, r): eta_dot = E(eta)^-1 w, with cos(theta)
/// held at sign(c_th) cos(theta_max) beyond the guard (flag::kEulerSingular).
template <class T>
inline EulerRates<T> euler_rates_from_body(const Vec3<T>& eta, const Vec3<T>& w, const EulerGuard<T>& guard = {}) noexcept {
  EulerRates<T> out;
  const T cph = std::cos(eta[0]), sph = std::sin(eta[0]);
  T cth = std::cos(eta[1]);
  T sth = std::sin(eta[1]);
  if (std::abs(eta[1]) > guard.theta_max) {
    out.flags |= flag::kEulerSingular;
    const T cmin = std::cos(guard.theta_max);
    cth = cth < T(0) ? -cmin : cmin;
    sth = sth < T(0) ? -std::sin(guard.theta_max) : std::sin(guard.theta_max);
  }
  const T a = sph * w[1] + cph * w[2];
  out.eta_dot << w[0] + a * sth / cth, cph * w[1] - sph * w[2], a / cth;
  return out;
}

/// d/dt E(eta) times eta_dot: the term of w_dot = E eta_ddot + E_dot eta_dot.
template <class T>
inline Vec3<T> body_rates_matrix_dot_times(const Vec3<T>& eta, const Vec3<T>& eta_dot) noexcept {
  const T cph = std::cos(eta[0]), sph = std::sin(eta[0]), cth = std::cos(eta[1]), sth = std::sin(eta[1]);
  const T phi_dot = eta_dot[0], theta_dot = eta_dot[1], psi_dot = eta_dot[2];
  return Vec3<T>(-cth * theta_dot * psi_dot,
                 -sph * phi_dot * theta_dot + (cph * cth * phi_dot - sph * sth * theta_dot) * psi_dot,
                 -cph * phi_dot * theta_dot - (sph * cth * phi_dot + cph * sth * theta_dot) * psi_dot);
}

}  // namespace frames
}  // namespace quavctl
