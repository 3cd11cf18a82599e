// quavctl/state.hpp - the state every loop reads: the 12 states of eq. (4) and their layout.
//
// Position p = (x, y, z) [m], velocity (3) [m/s], Euler angles eta = (phi, theta, psi)
// ZYX [rad], Euler rates (3) [rad/s]: the state of eq. (4), which the position loop
// (eqs. 22-35) and the attitude loop (eqs. 8-21) read. Its own header so that the
// controllers do not include the simulator's plant (quavctl/plant.hpp).
#pragma once

#include <Eigen/Core>

namespace quavctl {

/// Index layout of the 12-element state vector.
namespace idx {
/// Indices of the position x, y, z [m] and the velocity vx, vy, vz [m/s] (ENU).
///@{
constexpr int x = 0, y = 1, z = 2, vx = 3, vy = 4, vz = 5;
///@}
/// Indices of the ZYX Euler angles phi, theta, psi [rad] and of their rates p, q, r [rad/s]
/// (Euler rates phi_dot, theta_dot, psi_dot, not gyro rates).
///@{
constexpr int phi = 6, theta = 7, psi = 8, p = 9, q = 10, r = 11;
///@}
/// First index of each 3-element block: position, velocity, attitude, rates.
///@{
constexpr int pos = 0, vel = 3, att = 6, rate = 9;
///@}
}  // namespace idx

/// The 12-element state vector (layout: quavctl::idx).
template <class T>
using StateVector = Eigen::Matrix<T, 12, 1>;
using StateVectord = StateVector<double>;
using StateVectorf = StateVector<float>;

}  // namespace quavctl
