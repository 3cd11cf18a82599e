// quavctl/sensor_offset.hpp - the state at the centre of mass from the state at the
// sensor point, and back: what PX4's EKF2_IMU_POS_X/Y/Z tell the estimator.
//
// Every loop of the cascade (eqs. 8-35) reads the state of eq. (4), which is the state of
// the centre of mass (CoM): p, v of the CoM, the attitude and the rates of the body.
// An autopilot's estimate is the state of its sensor point (the IMU, or whatever point
// the estimator reports) unless it is told the offset. With r the sensor point's offset
// from the CoM in the body frame (FLU, [m]), R = R_world_body and w the body rates
// (FLU, [rad/s]), rigid-body kinematics give
//   p_s = p + R r                      v_s = v + R (w x r)
// and their inverse, which the controller needs:
//   p   = p_s - R r                    v   = v_s - R (w x r)
// The attitude and the rates are the same at every point of a rigid body. On the
// 12-state of state.hpp the body rates come from the Euler rates, w = E(eta) eta_dot
// (frames.hpp), and R = Rz(psi) Ry(theta) Rx(phi).
// Size of the error it removes: at 2 cm below the CoM, a roll rate of 3 rad/s reads as a
// lateral velocity of 6 cm/s, which the position loop's derivative term sees as noise of
// the attitude loop's bandwidth (docs/vehicles.md, "The sensor point").
// Header-only, no heap, no exceptions; float and double.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quavctl/frames.hpp"
#include "quavctl/state.hpp"

namespace quavctl {

/// A point and its velocity, in the world frame.
template <class T>
struct PointState {
  Eigen::Matrix<T, 3, 1> p = Eigen::Matrix<T, 3, 1>::Zero();  ///< position [m]
  Eigen::Matrix<T, 3, 1> v = Eigen::Matrix<T, 3, 1>::Zero();  ///< velocity [m/s]
};

/// The CoM's position and velocity from the sensor point's: p = p_s - R r, v = v_s - R (w x r).
/// R: body -> world; w: body rates; r: sensor point from the CoM, body frame.
template <class T>
inline PointState<T> com_from_sensor(const Eigen::Matrix<T, 3, 1>& p_s, const Eigen::Matrix<T, 3, 1>& v_s,
                                     const Eigen::Matrix<T, 3, 3>& R, const Eigen::Matrix<T, 3, 1>& w,
                                     const Eigen::Matrix<T, 3, 1>& r) noexcept {
  PointState<T> out;
  out.p = p_s - R * r;
  out.v = v_s - R * w.cross(r);
  return out;
}

/// The sensor point's position and velocity from the CoM's: p_s = p + R r, v_s = v + R (w x r).
template <class T>
inline PointState<T> sensor_from_com(const Eigen::Matrix<T, 3, 1>& p, const Eigen::Matrix<T, 3, 1>& v,
                                     const Eigen::Matrix<T, 3, 3>& R, const Eigen::Matrix<T, 3, 1>& w,
                                     const Eigen::Matrix<T, 3, 1>& r) noexcept {
  PointState<T> out;
  out.p = p + R * r;
  out.v = v + R * w.cross(r);
  return out;
}

namespace detail {
/// The 12-state with its position and velocity moved by `sign` R r, `sign` R (w x r).
template <class T>
inline StateVector<T> shift_state(const StateVector<T>& x, const Eigen::Matrix<T, 3, 1>& r, T sign) noexcept {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const Vec3 eta = x.template segment<3>(idx::att);
  const Eigen::Matrix<T, 3, 3> R = frames::quaternion_from_euler<T>(eta).toRotationMatrix();
  const Vec3 w = frames::body_rates_from_euler<T>(eta, x.template segment<3>(idx::rate));
  StateVector<T> out = x;
  out.template segment<3>(idx::pos) += sign * (R * r);
  out.template segment<3>(idx::vel) += sign * (R * w.cross(r));
  return out;
}
}  // namespace detail

/// The 12-state of the CoM from the 12-state measured at the sensor point r (body frame).
template <class T>
inline StateVector<T> com_state_from_sensor(const StateVector<T>& x_sensor, const Eigen::Matrix<T, 3, 1>& r) noexcept {
  return detail::shift_state<T>(x_sensor, r, T(-1));
}

/// The 12-state a sensor at r (body frame) measures on a vehicle whose CoM has state x.
template <class T>
inline StateVector<T> sensor_state_from_com(const StateVector<T>& x_com, const Eigen::Matrix<T, 3, 1>& r) noexcept {
  return detail::shift_state<T>(x_com, r, T(1));
}

}  // namespace quavctl
