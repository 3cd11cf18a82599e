// quavctl/vehicle_params.hpp - the vehicle of Table 1.
//
// Units follow the model of eq. (4): J in kg m^2 (the paper prints N m/rad/s^2,
// which is the same), translational drag k_x, k_y, k_z in N/(m/s), rotational
// drag k_phi, k_theta, k_psi in N m/(rad/s) per metre of arm (the model uses
// k_i * d). Departure from the paper: the sign of the rotational drag term is
// a parameter. Eqs. (1), (4), (6) print `+k_i d / J_i * rate` (anti-damping);
// a physical rotor drag damps. rot_drag_sign = -1 (default) is damping,
// +1 is the printed sign. Controllers compensate whichever sign their model has.
#pragma once

#include <Eigen/Core>

#include "quavctl/validation.hpp"

namespace quavctl {

/// The vehicle of Table 1: mass, inertia, arm, drag, gravity and the sign of the rotational
/// drag of eq. (4); the nominal model every controller takes.
template <class T>
struct VehicleParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector

  T mass = T(2);                 ///< m [kg] (Table 1); the plant takes m(t) as an input
  Vec3 inertia{T(4e-3), T(4e-3), T(8e-3)};   ///< J_x, J_y, J_z [kg m^2]
  T arm_length = T(0.25);        ///< d [m]
  Vec3 trans_drag{T(5e-4), T(5e-4), T(6e-4)};  ///< k_x, k_y, k_z [N s/m]
  Vec3 rot_drag{T(5e-4), T(5e-4), T(6e-4)};    ///< k_phi, k_theta, k_psi [N m s/rad per m]
  T gravity = T(9.8);            ///< g [m/s^2]
  T rot_drag_sign = T(-1);       ///< -1 damping (physical), +1 as printed in eq. (4)

  /// Rotational drag gain per axis as it enters J*i_ddot: rot_drag_sign * k_i * d.
  Vec3 rot_drag_gain() const noexcept { return rot_drag_sign * arm_length * rot_drag; }

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "vehicle") const noexcept {
    r.positive(prefix, "mass", mass);
    r.positive_each(prefix, "inertia", inertia);
    r.positive(prefix, "arm_length", arm_length);
    r.nonnegative_each(prefix, "trans_drag", trans_drag);
    r.nonnegative_each(prefix, "rot_drag", rot_drag);
    r.positive(prefix, "gravity", gravity);
    if (!(rot_drag_sign == T(1) || rot_drag_sign == T(-1)))
      r.add(prefix, "rot_drag_sign", "{-1, +1}", double(rot_drag_sign));
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "vehicle") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

using VehicleParamsd = VehicleParams<double>;
using VehicleParamsf = VehicleParams<float>;

}  // namespace quavctl
