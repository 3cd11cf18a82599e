// quavctl/plant.hpp - the quadrotor model of eq. (4) and a fixed-step RK4.
//
// State (12): position p = (x, y, z) [m], velocity (3) [m/s], Euler angles
// eta = (phi, theta, psi) ZYX [rad], Euler rates (3) [rad/s]. Inputs U1
// (collective thrust, N) and U2..U4 (torques, N m). The mass m and the six
// disturbances Delta_j (m/s^2 for x, y, z; rad/s^2 for phi, theta, psi) are
// inputs of the model, as in eq. (4):
//   x_dd = (c_phi s_th c_psi + s_phi s_psi) U1/m - k_x x_d/m + Delta_x
//   y_dd = (c_phi s_th s_psi - s_phi c_psi) U1/m - k_y y_d/m + Delta_y
//   z_dd = (c_phi c_th) U1/m - k_z z_d/m - g + Delta_z
//   i_dd = sd k_i d / J_i * i_d + U_i / J_i + Delta_i     (i = phi, theta, psi)
// Departure: sd = VehicleParams::rot_drag_sign (eq. 4 prints sd = +1).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/state.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// The quadrotor model of eq. (4) and a fixed-step RK4 integrator of it.
template <class T>
class Plant {
 public:
  using State = StateVector<T>;          ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Input = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m]
  using Disturbance = Eigen::Matrix<T, 6, 1>;  ///< Delta_x, _y, _z [m/s^2], Delta_phi, _theta, _psi [rad/s^2] of eq. (4)

  Plant() = default;
  /// A model with the vehicle parameters vp (not validated: see set_params()).
  explicit Plant(const VehicleParams<T>& vp) noexcept : vp_(vp) {}

  /// Set the vehicle; returns the validation report and keeps the old vehicle if invalid.
  ValidationReport set_params(const VehicleParams<T>& vp) noexcept {
    ValidationReport r = vp.validate();
    if (r.ok()) vp_ = vp;
    return r;
  }
  /// The vehicle parameters in use.
  const VehicleParams<T>& params() const noexcept { return vp_; }

  /// dx/dt of eq. (4) for mass m and disturbance vector d.
  State derivative(const State& x, const Input& u, T m, const Disturbance& d) const noexcept {
    using std::cos;
    using std::sin;
    const T cph = cos(x[idx::phi]), sph = sin(x[idx::phi]);
    const T cth = cos(x[idx::theta]), sth = sin(x[idx::theta]);
    const T cps = cos(x[idx::psi]), sps = sin(x[idx::psi]);
    const T u1m = u[0] / m;
    State dx;
    dx.template segment<3>(idx::pos) = x.template segment<3>(idx::vel);
    dx[idx::vx] = (cph * sth * cps + sph * sps) * u1m - vp_.trans_drag[0] * x[idx::vx] / m + d[0];
    dx[idx::vy] = (cph * sth * sps - sph * cps) * u1m - vp_.trans_drag[1] * x[idx::vy] / m + d[1];
    dx[idx::vz] = (cph * cth) * u1m - vp_.trans_drag[2] * x[idx::vz] / m - vp_.gravity + d[2];
    dx.template segment<3>(idx::att) = x.template segment<3>(idx::rate);
    const auto kd = vp_.rot_drag_gain();
    for (int i = 0; i < 3; ++i)
      dx[idx::rate + i] = (kd[i] * x[idx::rate + i] + u[1 + i]) / vp_.inertia[i] + d[3 + i];
    return dx;
  }

  /// One classical RK4 step of length dt with the input held. `env(t, m, d)`
  /// fills the mass and disturbance at time t, so time-varying loads and
  /// disturbances are sampled at the RK4 stages.
  template <class Env>
  State rk4_step(const State& x, const Input& u, T t, T dt, Env&& env) const noexcept {
    T m;
    Disturbance d;
    env(t, m, d);
    const State k1 = derivative(x, u, m, d);
    env(t + dt / 2, m, d);
    const State k2 = derivative(x + (dt / 2) * k1, u, m, d);
    const State k3 = derivative(x + (dt / 2) * k2, u, m, d);
    env(t + dt, m, d);
    const State k4 = derivative(x + dt * k3, u, m, d);
    return x + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
  }

  /// RK4 step with constant mass and disturbance.
  State rk4_step(const State& x, const Input& u, T m, const Disturbance& d, T dt) const noexcept {
    return rk4_step(x, u, T(0), dt, [&](T, T& mm, Disturbance& dd) {
      mm = m;
      dd = d;
    });
  }

 private:
  VehicleParams<T> vp_{};
};

using Plantd = Plant<double>;
using Plantf = Plant<float>;

}  // namespace quavctl
