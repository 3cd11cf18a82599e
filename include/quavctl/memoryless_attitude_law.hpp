// quavctl/memoryless_attitude_law.hpp - the frame shared by the comparison attitude laws
// of Section IV (attitude_smc.hpp, attitude_bsmc.hpp).
//
// A memoryless law maps, per axis, the errors of eq. (8) and the reference's second
// derivative to a sliding variable and a desired angular acceleration; this class
// checks the inputs, wraps the yaw error into (-pi, pi] (as the ARSMC does) and turns
// the acceleration into a torque through the model of eq. (6):
//   U_i = J_i acc_i - sd k_i d i_dot        (cancelling the model's drag).
// `Law` provides `static T axis(const Params&, int i, T e, T e_dot, T accel_ref, T& s)`.
#pragma once

#include <Eigen/Core>

#include "quavctl/attitude_types.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/in_place.hpp"
#include "quavctl/math.hpp"
#include "quavctl/state.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// A comparison attitude law of Section IV (SMC, BSMC) from its per-axis `Law`: input checks,
/// the yaw wrap of (8) and the torque U_i = J_i acc_i - sd k_i d i_dot through the model of (6).
template <class T, class Params, class Law>
class MemorylessAttitudeLaw {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)

  /// Set gains and nominal vehicle; invalid input keeps the old ones.
  ValidationReport set_params(const Params& p, const VehicleParams<T>& model = {}) noexcept {
    ValidationReport r;
    set_params_into(r, p, model);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const Params& p, const VehicleParams<T>& model) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    model.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    inertia_ = model.inertia;
    drag_gain_ = model.rot_drag_gain();
    return true;
  }
  /// The gains in use.
  const Params& params() const noexcept { return p_; }
  /// Nothing to reset: the law has no state (the same interface as AttitudeArsmc).
  void reset() noexcept {}  // memoryless

  /// Torques U2..U4 [N m] for the measured state x and the reference ref, with the errors and
  /// sliding variables; faulty input gives zero torque and the fault flags.
  AttitudeOutput<T> step(const State& x, const AttitudeReference<T>& ref, T dt) const noexcept {
    AttitudeOutput<T> out;
    step_into(x, ref, dt, out);
    return out;
  }
  /// step() written into out (reset first), without a temporary output on the stack.
  void step_into(const State& x, const AttitudeReference<T>& ref, T dt, AttitudeOutput<T>& out) const noexcept {
    reset_in_place(out);
    out.flags = input_faults(x, ref, dt);
    if (out.flags) return;
    const Vec3 rate = x.template segment<3>(idx::rate);
    out.e = x.template segment<3>(idx::att) - ref.angle;
    out.e[2] = wrap_pi(out.e[2]);  // yaw error the short way round
    out.e_dot = rate - ref.rate;
    for (int i = 0; i < 3; ++i) {
      const T acc = Law::axis(p_, i, out.e[i], out.e_dot[i], ref.accel[i], out.s[i]);
      out.torque[i] = inertia_[i] * acc - drag_gain_[i] * rate[i];
    }
    if (!all_finite(out.torque)) {
      out.flags |= flag::kNonFiniteOutput;
      out.torque.setZero();
    }
  }

 private:
  Params p_{};
  // of the nominal vehicle, only what the law uses
  Vec3 inertia_ = VehicleParams<T>{}.inertia;           ///< J_i
  Vec3 drag_gain_ = VehicleParams<T>{}.rot_drag_gain();  ///< sd d k_i of the drag torque, which the law cancels
};

}  // namespace quavctl
