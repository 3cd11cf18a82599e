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
//     w_flu = B w_frd, eta = ZYX(q_enu_flu), eta_dot = E(eta)^-1 w_flu (guarded, frames.hpp);
//     q as an Eigen quaternion or as PX4's q[4] = [w, x, y, z].
//   state_from_ned_at_sensor() / state_from_enu_at_sensor(): the same for an estimate of
//     the sensor point r (body FLU, from the CoM; PX4's EKF2_IMU_POS_* in FRD, so
//     r_flu = frd_to_flu(r_frd)): the CoM state the cascade needs (sensor_offset.hpp),
//       p_cm = p_s - R r,   v_cm = v_s - R (w x r),   attitude and rates unchanged.
//   reference_from_ned(): a PX4 trajectory setpoint (NED position, velocity,
//     acceleration, yaw, yawspeed) -> quavctl::Reference (ENU; psi = pi/2 - yaw, rates negated).
//   reference_from_setpoint(): the same with PX4's TrajectorySetpoint semantics, where NaN
//     means "not controlled", per component: NaN position -> the current position (e = 0:
//     velocity control on that axis); NaN velocity or acceleration -> no feed-forward (0);
//     NaN yaw -> the current yaw (e_psi = 0: the yaw is held by the rate terms); NaN
//     yawspeed -> 0. A field that is +-inf is a fault, as before.
//   attitude_command_from_setpoint(): PX4's vehicle_attitude_setpoint (q_d FRD -> NED,
//     thrust_body normalised, yaw_sp_move_rate) -> the AttitudeTask's command (split_rate.hpp).
//   body_moments(): U2..U4 -> body moments tau_flu, two readings:
//     MomentMap::kDirect          tau_flu = (U2, U3, U4): the small-angle reading of eq. (4),
//                                 where Euler rates and body rates coincide;
//     MomentMap::kInverseDynamics tau_flu = J (E eta_ddot + E_dot eta_dot) + w x J w with
//                                 eta_ddot_i = U_i / J_i: the moment under which a rigid body
//                                 with inertia diag(J) has exactly the Euler accelerations
//                                 U_i / J_i the controller's model assumes. Equal to kDirect
//                                 at hover (eta = 0, w = 0); no singularity (E is regular).
//   body_wrench_frd(): thrust (0, 0, -U1) [N] and moments B tau_flu in FRD.
//   normalized_setpoint(): PX4's vehicle_thrust_setpoint.xyz = b thrust_frd / thrust_max
//     (so (0, 0, -b U1/thrust_max), z in [-1, 0]) and vehicle_torque_setpoint.xyz =
//     b tau_frd / torque_max per axis, in [-1, 1], with b the battery scale (PX4's
//     battery_status.scale, as mc_rate_control applies it; 1 without); each clamp is flagged
//     kSatU1..kSatU4 (U1 for thrust, U2..U4 for FRD x, y, z torques). Thrust and torque fall
//     back separately: a non-finite moment (e.g. from a bad quaternion) gives zero torque
//     and kNonFiniteOutput and keeps the thrust (the cascade's hover thrust), a non-finite
//     thrust gives zero thrust and keeps a finite torque. Invalid limits or battery scale
//     give zero setpoints and kInvalidLimits (SetpointLimits::validate() names the field).
//     wrench_from_normalized() is the inverse map (for a plant or mixer that takes PX4
//     setpoints).
//   setpoint_limits_from_effectiveness(): the thrust_max and torque_max PX4's allocator
//     normalises by, from an effectiveness matrix (rows: thrust along +z_FLU, roll, pitch,
//     yaw torque in FLU, per newton of rotor thrust; one column per rotor, 4..8) and each
//     rotor's maximum thrust. With B = E diag(f_max) in FRD and M = B^T (B B^T)^-1 (PX4's
//     pseudo-inverse), the scales are PX4's ControlAllocationPseudoInverse ones:
//       s_rp = sqrt(max(|M_roll|^2, |M_pitch|^2) / (N / 2))  (roll and pitch share it),
//       s_yaw = max_i M_yaw,i,   s_T = mean_i |M_thrust,i| over the rotors that thrust,
//     and a normalised setpoint of 1 is 1 / s of that axis: torque_max = (1/s_rp, 1/s_rp,
//     1/s_yaw), thrust_max = 1/s_T. A layout that cannot produce an axis independently
//     (rank < 4) is an error naming the axis.
// Header-only, no heap, no exceptions; float and double.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

#include <Eigen/LU>

#include "quavctl/cascade.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/frames.hpp"
#include "quavctl/math.hpp"
#include "quavctl/sensor_offset.hpp"
#include "quavctl/split_rate.hpp"
#include "quavctl/state.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// The controller's 12-state (state.hpp layout) and the flags of the conversion.
template <class T>
struct ControllerState {
  StateVector<T> x = StateVector<T>::Zero();  ///< the 12 states of state.hpp: ENU position, velocity, ZYX Euler angles and rates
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
  if (!all_finite(s.x)) s.flags |= flag::kNonFiniteState;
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

/// state_from_ned() with PX4's vehicle_attitude.q as q[4] = [w, x, y, z].
template <class T>
ControllerState<T> state_from_ned(const Eigen::Matrix<T, 3, 1>& p_ned, const Eigen::Matrix<T, 3, 1>& v_ned,
                                  const T (&q_ned_frd_wxyz)[4], const Eigen::Matrix<T, 3, 1>& w_frd,
                                  const frames::EulerGuard<T>& guard = {}) noexcept {
  return state_from_ned<T>(p_ned, v_ned, frames::quaternion_from_wxyz(q_ned_frd_wxyz), w_frd, guard);
}

/// ENU/FLU input at the sensor point r_flu (body FLU, from the CoM) -> the CoM's state:
/// p = p_s - R r, v = v_s - R (w x r) (sensor_offset.hpp), with R of q_enu_flu and the gyro w.
template <class T>
ControllerState<T> state_from_enu_at_sensor(const Eigen::Matrix<T, 3, 1>& p_s_enu, const Eigen::Matrix<T, 3, 1>& v_s_enu,
                                            const Eigen::Quaternion<T>& q_enu_flu, const Eigen::Matrix<T, 3, 1>& w_flu,
                                            const Eigen::Matrix<T, 3, 1>& r_flu,
                                            const frames::EulerGuard<T>& guard = {}) noexcept {
  const T n = q_enu_flu.norm();
  const Eigen::Matrix<T, 3, 3> R = (n > T(0) ? Eigen::Quaternion<T>(q_enu_flu.coeffs() / n) : q_enu_flu).toRotationMatrix();
  const PointState<T> com = com_from_sensor<T>(p_s_enu, v_s_enu, R, w_flu, r_flu);
  ControllerState<T> s = state_from_enu<T>(com.p, com.v, q_enu_flu, w_flu, guard);
  if (!all_finite(r_flu)) s.flags |= flag::kNonFiniteState;
  return s;
}

/// PX4 input at the sensor point (vehicle_local_position of the IMU or estimator point,
/// vehicle_attitude.q, vehicle_angular_velocity.xyz) and r_flu -> the CoM's state.
template <class T>
ControllerState<T> state_from_ned_at_sensor(const Eigen::Matrix<T, 3, 1>& p_s_ned, const Eigen::Matrix<T, 3, 1>& v_s_ned,
                                            const Eigen::Quaternion<T>& q_ned_frd, const Eigen::Matrix<T, 3, 1>& w_frd,
                                            const Eigen::Matrix<T, 3, 1>& r_flu,
                                            const frames::EulerGuard<T>& guard = {}) noexcept {
  return state_from_enu_at_sensor<T>(frames::ned_to_enu(p_s_ned), frames::ned_to_enu(v_s_ned),
                                     frames::attitude_ned_to_enu(q_ned_frd), frames::frd_to_flu(w_frd), r_flu, guard);
}

/// A PX4-style trajectory setpoint in NED (yaw 0 North, clockwise) -> the controller's reference.
/// Plain conversion: a NaN field stays NaN (the cascade rejects it); reference_from_setpoint()
/// gives PX4's "NaN = not controlled".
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

namespace detail {
/// NaN (not +-inf), from the bit pattern (math.hpp's -ffast-math rule): PX4's "not controlled".
inline bool is_nan_bits(float x) noexcept {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x7f800000u) == 0x7f800000u && (b & 0x007fffffu) != 0u;
}
inline bool is_nan_bits(double x) noexcept {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x7ff0000000000000ull) == 0x7ff0000000000000ull && (b & 0x000fffffffffffffull) != 0u;
}
}  // namespace detail

/// PX4's trajectory_setpoint (NED; NaN = not controlled, per component).
template <class T>
struct TrajectorySetpoint {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< NED vector [m], [m/s], [m/s^2]
  Vec3 position = Vec3::Zero();      ///< [m], NED
  Vec3 velocity = Vec3::Zero();      ///< [m/s], NED (feed-forward)
  Vec3 acceleration = Vec3::Zero();  ///< [m/s^2], NED (feed-forward)
  T yaw = T(0);                      ///< [rad], 0 North, clockwise
  T yawspeed = T(0);                 ///< [rad/s], clockwise
};

/// Which fields of a setpoint were not controlled (NaN), as bits: 1 << i for position axis
/// i (NED x, y, z), 8 << i for velocity, 64 << i for acceleration, 512 yaw, 1024 yawspeed.
template <class T>
struct SetpointReference {
  Reference<T> ref{};                ///< the controller's reference (NaN fields replaced; see reference_from_setpoint())
  std::uint32_t not_controlled = 0;  ///< bits of the fields that were NaN (layout above)
};

/// PX4's trajectory_setpoint with its NaN semantics -> the controller's reference, given the
/// current controller state x (for the held position and yaw). NaN (not inf) means "not
/// controlled": position -> x's position on that axis, velocity and acceleration -> 0, yaw ->
/// x's yaw, yawspeed -> 0.
template <class T>
SetpointReference<T> reference_from_setpoint(const TrajectorySetpoint<T>& sp, const StateVector<T>& x) noexcept {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  SetpointReference<T> out;
  const Vec3 p_here = frames::enu_to_ned(Vec3(x.template segment<3>(idx::pos)));
  Vec3 p = sp.position, v = sp.velocity, a = sp.acceleration;
  for (int i = 0; i < 3; ++i) {
    if (detail::is_nan_bits(p[i])) {
      p[i] = p_here[i];
      out.not_controlled |= 1u << i;
    }
    if (detail::is_nan_bits(v[i])) {
      v[i] = T(0);
      out.not_controlled |= 8u << i;
    }
    if (detail::is_nan_bits(a[i])) {
      a[i] = T(0);
      out.not_controlled |= 64u << i;
    }
  }
  T yaw = sp.yaw, yawspeed = sp.yawspeed;
  if (detail::is_nan_bits(yaw)) {
    yaw = frames::yaw_enu_to_ned(x[idx::psi]);
    out.not_controlled |= 512u;
  }
  if (detail::is_nan_bits(yawspeed)) {
    yawspeed = T(0);
    out.not_controlled |= 1024u;
  }
  out.ref = reference_from_ned<T>(p, v, a, yaw, yawspeed);
  if (!(out.not_controlled & 512u)) return out;
  out.ref.psi = x[idx::psi];  // exactly the current yaw (no round trip through NED)
  return out;
}

/// PX4's vehicle_attitude_setpoint (q_d: FRD -> NED as [w, x, y, z]; thrust_body: normalised,
/// z in [-1, 0]; yaw_sp_move_rate [rad/s], clockwise) -> the AttitudeTask's command, for the
/// attitude task alone: phi_d, theta_d, psi of q_d in ENU/FLU, U1 = -thrust_body.z thrust_max,
/// psi_dot = -yaw_sp_move_rate. `hover_thrust` [N] becomes u1_hover (the safe output's
/// thrust; NaN: the task keeps the last one it had). flags: kEulerSingular of q_d, and
/// kNonFiniteReference when q_d is not finite (the command then holds NaN: the task rejects it).
template <class T>
AttitudeCommand<T> attitude_command_from_setpoint(const T (&q_d_wxyz)[4], const Eigen::Matrix<T, 3, 1>& thrust_body,
                                                  T yaw_sp_move_rate, T thrust_max,
                                                  T hover_thrust = std::numeric_limits<T>::quiet_NaN(),
                                                  const frames::EulerGuard<T>& guard = {}) noexcept {
  AttitudeCommand<T> c;
  const frames::EulerAngles<T> ang =
      frames::euler_from_quaternion(frames::attitude_ned_to_enu(frames::quaternion_from_wxyz(q_d_wxyz)), guard);
  c.phi_d = ang.eta[0];
  c.theta_d = ang.eta[1];
  c.psi = ang.eta[2];
  c.psi_dot = -yaw_sp_move_rate;
  c.psi_ddot = T(0);
  c.u1 = -thrust_body[2] * thrust_max;
  c.u1_hover = hover_thrust;
  c.flags = ang.flags & flag::kEulerSingular;
  if (ang.flags & flag::kNonFiniteState) c.flags |= flag::kNonFiniteReference;
  return c;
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
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis torque vector (roll, pitch, yaw)
  T thrust_max = T(39.2);              ///< collective thrust at setpoint 1 [N] (default: 2 x weight of 2 kg)
  Vec3 torque_max{T(1), T(1), T(0.3)}; ///< |moment| at setpoint +-1 about FRD x, y, z [N m]
  // (the defaults are the paper vehicle's actuator limits; setpoint_limits_from_effectiveness()
  // derives them from a rotor layout the way PX4 normalises its allocation)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "setpoint_limits") const noexcept {
    r.positive(prefix, "thrust_max", thrust_max);
    r.positive_each(prefix, "torque_max", torque_max);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "setpoint_limits") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
  /// validate() without a report: every maximum finite and > 0.
  bool valid() const noexcept {
    return is_finite(thrust_max) && thrust_max > T(0) && all_finite(torque_max) && torque_max.minCoeff() > T(0);
  }
};

/// PX4's vehicle_thrust_setpoint.xyz and vehicle_torque_setpoint.xyz (FRD, normalised).
template <class T>
struct NormalizedSetpoint {
  Eigen::Matrix<T, 3, 1> thrust = Eigen::Matrix<T, 3, 1>::Zero();  ///< (0, 0, -U1/thrust_max), z in [-1, 0]
  Eigen::Matrix<T, 3, 1> torque = Eigen::Matrix<T, 3, 1>::Zero();  ///< tau_frd / torque_max, each in [-1, 1]
  std::uint32_t flags = 0;  ///< kSatU1 (thrust), kSatU2..4 (FRD x, y, z torque), kNonFiniteOutput
};

/// FRD wrench -> normalised setpoints, times the battery scale, clamped and flagged.
template <class T>
NormalizedSetpoint<T> normalized_setpoint(const BodyWrench<T>& frd, const SetpointLimits<T>& lim,
                                          T battery_scale = T(1)) noexcept {
  NormalizedSetpoint<T> sp;
  if (!lim.valid() || !(is_finite(battery_scale) && battery_scale > T(0))) {
    sp.flags = flag::kInvalidLimits;
    return sp;
  }
  // thrust and torque fall back separately: a bad moment must not drop the hover thrust
  if (all_finite(frd.thrust)) {
    // a multicopter's rotors push along -z_FRD: only the z component is producible
    const T tz = battery_scale * frd.thrust[2] / lim.thrust_max;
    if (tz < T(-1) || tz > T(0) || frd.thrust[0] != T(0) || frd.thrust[1] != T(0)) sp.flags |= flag::kSatU1;
    sp.thrust << T(0), T(0), sat(tz, T(-1), T(0));
  } else {
    sp.flags |= flag::kNonFiniteOutput;
  }
  if (all_finite(frd.moment)) {
    for (int i = 0; i < 3; ++i) {
      const T n = battery_scale * frd.moment[i] / lim.torque_max[i];
      if (std::abs(n) > T(1)) sp.flags |= flag::kSatU2 << i;
      sp.torque[i] = sat(n, T(1));
    }
  } else {
    sp.flags |= flag::kNonFiniteOutput;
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

/// An effectiveness matrix for 4..8 rotors (no heap): rows thrust along +z_FLU, roll, pitch,
/// yaw torque about FLU x, y, z, per newton of each rotor's thrust; one column per rotor.
template <class T>
using Effectiveness = Eigen::Matrix<T, 4, Eigen::Dynamic, 0, 4, 8>;
template <class T>
using RotorVector = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, 8, 1>;

/// PX4's normalisation of its allocation (see the header) applied to E and f_max: the
/// SetpointLimits a normalised setpoint of 1 stands for. Invalid input (a size out of 4..8,
/// columns and f_max of different lengths, a non-finite entry, an f_max <= 0, or an axis
/// the rotors cannot produce independently of the others) leaves `out` as it was and is
/// reported, naming "effectiveness.<axis>" or "f_max".
template <class T>
ValidationReport setpoint_limits_from_effectiveness(const Effectiveness<T>& E, const RotorVector<T>& f_max,
                                                    SetpointLimits<T>& out) noexcept {
  using Mat4 = Eigen::Matrix<T, 4, 4>;
  ValidationReport r;
  const int n = int(E.cols());
  if (n < 4 || n > 8) r.add("effectiveness", "columns", "[4, 8] rotors", double(n));
  if (int(f_max.size()) != n) r.add("", "f_max", "one entry per effectiveness column", double(f_max.size()));
  if (!r.ok()) return r;
  if (!all_finite(E)) r.add("", "effectiveness", "finite", 0.0);
  r.positive_each("", "f_max", f_max);
  if (!r.ok()) return r;
  // B: per unit of normalised actuator, in PX4's frames (FRD: thrust -z, pitch and yaw negated)
  Effectiveness<T> B = E * f_max.asDiagonal();
  B.row(0) *= T(-1);
  B.row(2) *= T(-1);
  B.row(3) *= T(-1);
  static const char* axes[4] = {"thrust", "roll", "pitch", "yaw"};
  const Eigen::FullPivLU<Mat4> lu(B * B.transpose());
  if (lu.rank() < 4) {
    for (int i = 0; i < 4; ++i) {  // an axis whose row lies in the span of the others
      Eigen::Matrix<T, 3, Eigen::Dynamic, 0, 3, 8> others(3, n);
      for (int j = 0, k = 0; j < 4; ++j)
        if (j != i) others.row(k++) = B.row(j);
      const Eigen::Matrix<T, 3, 3> g = others * others.transpose();
      if (Eigen::FullPivLU<Eigen::Matrix<T, 3, 3>>(g).rank() == lu.rank())
        r.add("effectiveness", axes[i], "producible independently of the other axes (rank 4)", double(lu.rank()));
    }
    if (r.ok()) r.add("", "effectiveness", "rank 4", double(lu.rank()));
    return r;
  }
  const Eigen::Matrix<T, Eigen::Dynamic, 4, 0, 8, 4> M = B.transpose() * lu.inverse();
  const T s_rp = std::sqrt(std::max(M.col(1).squaredNorm(), M.col(2).squaredNorm()) / (T(n) / T(2)));
  const T s_yaw = M.col(3).maxCoeff();
  T sum = T(0);
  int thrusting = 0;
  for (int i = 0; i < n; ++i) {
    const T a = std::abs(M(i, 0));
    sum += a;
    if (a > std::numeric_limits<T>::epsilon()) ++thrusting;
  }
  const T s_t = thrusting > 0 ? sum / T(thrusting) : T(0);
  if (!(s_rp > T(0)) || !(s_yaw > T(0)) || !(s_t > T(0))) {
    r.add("", "effectiveness", "a layout whose allocation scales are > 0", double(std::min(s_rp, std::min(s_yaw, s_t))));
    return r;
  }
  out.thrust_max = T(1) / s_t;
  out.torque_max << T(1) / s_rp, T(1) / s_rp, T(1) / s_yaw;
  return r;
}

}  // namespace quavctl
