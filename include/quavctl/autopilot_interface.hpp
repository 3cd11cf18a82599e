// quavctl/autopilot_interface.hpp - what an autopilot hands the controller and what it
// takes back: PX4-style state (NED position/velocity, FRD->NED quaternion, FRD gyro
// rates) or its ENU/FLU twin -> the controller's 12-state; U1..U4 -> body thrust and
// moments in FLU or FRD; PX4's normalised thrust and torque setpoints.
//
// Frames (frames.hpp states them exactly): the controller state of state.hpp is
//   (x, y, z, vx, vy, vz) in ENU [m, m/s],  (phi, theta, psi) ZYX of R_enu_flu [rad],
//   (phi_dot, theta_dot, psi_dot) Euler rates [rad/s] (NOT gyro rates),
// and U1 is the thrust along +z_FLU [N], U2..U4 the torques of eq. (4) [N m], which
// drive the Euler angles: J_i i_ddot = U_i (+ drag and disturbance).
// Conversions:
//   state_from_ned(): p_enu = A p_ned, v_enu = A v_ned, q_enu_flu = q_A q_ned_frd q_B,
//     w_flu = B w_frd, eta = ZYX(q_enu_flu), eta_dot = E(eta)^-1 w_flu (guarded, frames.hpp)
//   reference_from_ned(): a PX4 trajectory setpoint (NED position, velocity,
//     acceleration, yaw, yawspeed) -> quavctl::Reference (ENU; psi = pi/2 - yaw, rates negated)
//   body_moments(): U2..U4 -> body moments tau_flu, two readings:
//     MomentMap::kDirect          tau_flu = (U2, U3, U4): the small-angle reading of eq. (4),
//                                 where Euler rates and body rates coincide;
//     MomentMap::kInverseDynamics tau_flu = J (E eta_ddot + E_dot eta_dot) + w x J w with
//                                 eta_ddot_i = U_i / J_i: the moment under which a rigid body
//                                 with inertia diag(J) has exactly the Euler accelerations
//                                 U_i / J_i the controller's model assumes. Equal to kDirect
//                                 at hover (eta = 0, w = 0); no singularity (E is regular).
//   body_wrench_frd(): thrust (0, 0, -U1) [N] and moments B tau_flu in FRD.
//   normalized_setpoint(): PX4's vehicle_thrust_setpoint.xyz = thrust_frd / thrust_max
//     (so (0, 0, -U1/thrust_max), z in [-1, 0]) and vehicle_torque_setpoint.xyz =
//     tau_frd / torque_max per axis, in [-1, 1]; each clamp is flagged kSatU1..kSatU4
//     (U1 for thrust, U2..U4 for FRD x, y, z torques); non-finite input gives zero torque,
//     zero thrust and kNonFiniteOutput. wrench_from_normalized() is the inverse map (for a
//     plant or mixer that takes PX4 setpoints).
// Header-only, no heap, no exceptions; float and double.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>

#include "quavctl/cascade.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/frames.hpp"
#include "quavctl/math.hpp"
#include "quavctl/state.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// The controller's 12-state (state.hpp layout) and the flags of the conversion.
template <class T>
struct ControllerState {
  StateVector<T> x = StateVector<T>::Zero();
  std::uint32_t flags = 0;  ///< kEulerSingular, kNonFiniteState (x then holds NaN: a controller rejects it)
};

/// ENU/FLU input: position and velocity in ENU, q = rotation FLU body -> ENU world,
/// w = gyro body rates in FLU [rad/s].
template <class T>
ControllerState<T> state_from_enu(const Eigen::Matrix<T, 3, 1>& p_enu, const Eigen::Matrix<T, 3, 1>& v_enu,
                                  const Eigen::Quaternion<T>& q_enu_flu, const Eigen::Matrix<T, 3, 1>& w_flu,
                                  const frames::EulerGuard<T>& guard = {}) noexcept {
  ControllerState<T> s;
  const frames::EulerAngles<T> ang = frames::euler_from_quaternion(q_enu_flu, guard);
  const frames::EulerRates<T> rates = frames::euler_rates_from_body(ang.eta, w_flu, guard);
  s.x.template segment<3>(idx::pos) = p_enu;
  s.x.template segment<3>(idx::vel) = v_enu;
  s.x.template segment<3>(idx::att) = ang.eta;
  s.x.template segment<3>(idx::rate) = rates.eta_dot;
  s.flags = ang.flags | rates.flags;
  if (!s.x.allFinite()) s.flags |= flag::kNonFiniteState;
  return s;
}

/// PX4 input (vehicle_local_position x, y, z, vx, vy, vz in NED; vehicle_attitude.q,
/// FRD -> NED; vehicle_angular_velocity.xyz in FRD) -> the controller's state.
template <class T>
ControllerState<T> state_from_ned(const Eigen::Matrix<T, 3, 1>& p_ned, const Eigen::Matrix<T, 3, 1>& v_ned,
                                  const Eigen::Quaternion<T>& q_ned_frd, const Eigen::Matrix<T, 3, 1>& w_frd,
                                  const frames::EulerGuard<T>& guard = {}) noexcept {
  return state_from_enu<T>(frames::ned_to_enu(p_ned), frames::ned_to_enu(v_ned), frames::attitude_ned_to_enu(q_ned_frd),
                           frames::frd_to_flu(w_frd), guard);
}

/// A PX4-style trajectory setpoint in NED (yaw 0 North, clockwise) -> the controller's reference.
template <class T>
Reference<T> reference_from_ned(const Eigen::Matrix<T, 3, 1>& p_ned, const Eigen::Matrix<T, 3, 1>& v_ned,
                                const Eigen::Matrix<T, 3, 1>& a_ned, T yaw, T yawspeed = T(0),
                                T yaw_accel = T(0)) noexcept {
  Reference<T> r;
  r.p = frames::ned_to_enu(p_ned);
  r.v = frames::ned_to_enu(v_ned);
  r.a = frames::ned_to_enu(a_ned);
  r.psi = frames::yaw_ned_to_enu(yaw);
  r.psi_dot = -yawspeed;
  r.psi_ddot = -yaw_accel;
  return r;
}

/// How U2..U4 (torques about the Euler axes of eq. 4) become body moments.
enum class MomentMap : int { kDirect = 0, kInverseDynamics = 1 };

/// Body moments in FLU [N m] for U = (U1..U4) at attitude eta with Euler rates eta_dot
/// (the controller's state), for a body of inertia diag(inertia) [kg m^2].
template <class T>
Eigen::Matrix<T, 3, 1> body_moments(const Eigen::Matrix<T, 4, 1>& u, const Eigen::Matrix<T, 3, 1>& eta,
                                    const Eigen::Matrix<T, 3, 1>& eta_dot, const Eigen::Matrix<T, 3, 1>& inertia,
                                    MomentMap map = MomentMap::kInverseDynamics) noexcept {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const Vec3 tau_euler = u.template tail<3>();
  if (map == MomentMap::kDirect) return tau_euler;
  const Vec3 eta_ddot = tau_euler.cwiseQuotient(inertia);
  const Vec3 w = frames::body_rates_from_euler(eta, eta_dot);
  const Vec3 w_dot = frames::body_rates_matrix(eta) * eta_ddot + frames::body_rates_matrix_dot_times(eta, eta_dot);
  const Vec3 jw = inertia.cwiseProduct(w);
  return inertia.cwiseProduct(w_dot) + w.cross(jw);
}

/// Thrust and moments in one body frame.
template <class T>
struct BodyWrench {
  Eigen::Matrix<T, 3, 1> thrust = Eigen::Matrix<T, 3, 1>::Zero();  ///< [N]
  Eigen::Matrix<T, 3, 1> moment = Eigen::Matrix<T, 3, 1>::Zero();  ///< [N m]
};

/// U1..U4 -> thrust (0, 0, U1) and moments in FLU.
template <class T>
BodyWrench<T> body_wrench_flu(const Eigen::Matrix<T, 4, 1>& u, const Eigen::Matrix<T, 3, 1>& eta,
                              const Eigen::Matrix<T, 3, 1>& eta_dot, const Eigen::Matrix<T, 3, 1>& inertia,
                              MomentMap map = MomentMap::kInverseDynamics) noexcept {
  BodyWrench<T> b;
  b.thrust << T(0), T(0), u[0];
  b.moment = body_moments(u, eta, eta_dot, inertia, map);
  return b;
}

/// U1..U4 -> thrust (0, 0, -U1) and moments in FRD (PX4's body frame).
template <class T>
BodyWrench<T> body_wrench_frd(const Eigen::Matrix<T, 4, 1>& u, const Eigen::Matrix<T, 3, 1>& eta,
                              const Eigen::Matrix<T, 3, 1>& eta_dot, const Eigen::Matrix<T, 3, 1>& inertia,
                              MomentMap map = MomentMap::kInverseDynamics) noexcept {
  BodyWrench<T> b = body_wrench_flu(u, eta, eta_dot, inertia, map);
  b.thrust = frames::flu_to_frd(b.thrust);
  b.moment = frames::flu_to_frd(b.moment);
  return b;
}

/// The vehicle's limits that PX4's normalised setpoints are relative to.
template <class T>
struct SetpointLimits {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  T thrust_max = T(39.2);              ///< collective thrust at setpoint 1 [N] (default: 2 x weight of 2 kg)
  Vec3 torque_max{T(1), T(1), T(0.3)}; ///< |moment| at setpoint +-1 about FRD x, y, z [N m]

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "setpoint_limits") const noexcept {
    r.positive(prefix, "thrust_max", thrust_max);
    r.positive_each(prefix, "torque_max", torque_max);
  }
  ValidationReport validate(const char* prefix = "setpoint_limits") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// PX4's vehicle_thrust_setpoint.xyz and vehicle_torque_setpoint.xyz (FRD, normalised).
template <class T>
struct NormalizedSetpoint {
  Eigen::Matrix<T, 3, 1> thrust = Eigen::Matrix<T, 3, 1>::Zero();  ///< (0, 0, -U1/thrust_max), z in [-1, 0]
  Eigen::Matrix<T, 3, 1> torque = Eigen::Matrix<T, 3, 1>::Zero();  ///< tau_frd / torque_max, each in [-1, 1]
  std::uint32_t flags = 0;  ///< kSatU1 (thrust), kSatU2..4 (FRD x, y, z torque), kNonFiniteOutput
};

/// FRD wrench -> normalised setpoints, clamped and flagged.
template <class T>
NormalizedSetpoint<T> normalized_setpoint(const BodyWrench<T>& frd, const SetpointLimits<T>& lim) noexcept {
  NormalizedSetpoint<T> sp;
  if (!frd.thrust.allFinite() || !frd.moment.allFinite()) {
    sp.flags = flag::kNonFiniteOutput;
    return sp;
  }
  // a multicopter's rotors push along -z_FRD: only the z component is producible
  T tz = frd.thrust[2] / lim.thrust_max;
  if (tz < T(-1) || tz > T(0) || frd.thrust[0] != T(0) || frd.thrust[1] != T(0)) sp.flags |= flag::kSatU1;
  sp.thrust << T(0), T(0), sat(tz, T(-1), T(0));
  for (int i = 0; i < 3; ++i) {
    const T n = frd.moment[i] / lim.torque_max[i];
    if (std::abs(n) > T(1)) sp.flags |= flag::kSatU2 << i;
    sp.torque[i] = sat(n, T(1));
  }
  return sp;
}

/// Normalised setpoints -> FRD wrench [N, N m] (the inverse map, without clamping).
template <class T>
BodyWrench<T> wrench_from_normalized(const NormalizedSetpoint<T>& sp, const SetpointLimits<T>& lim) noexcept {
  BodyWrench<T> b;
  b.thrust = sp.thrust * lim.thrust_max;
  b.moment = sp.torque.cwiseProduct(lim.torque_max);
  return b;
}

}  // namespace quavctl
