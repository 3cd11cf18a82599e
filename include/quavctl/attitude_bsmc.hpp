// quavctl/attitude_bsmc.hpp - comparison controller 2 of Section IV: a backstepping
// sliding-mode attitude loop (the paper names it but gives neither law nor gains).
//
// The yaw error is wrapped into (-pi, pi] as in the ARSMC.
// Textbook form (backstepping with a sliding second step), per axis:
//   z1 = e,  virtual rate i_dot* = i_dot_d - c1 z1,  z2 = i_dot - i_dot* = e_dot + c1 e
//   U  = J (i_dd_d - c1 e_dot - z1 - c2 z2 - eta sign(z2)) - sd k_i d i_dot
// With V = z1^2/2 + z2^2/2 on the model of eq. (6):
//   V_dot = -c1 z1^2 - c2 z2^2 - eta |z2| + z2 Delta_i <= 0 for eta >= |Delta_i|.
// Gains (ours): c1 = 3, c2 = 3, eta = 1 rad/s^2 (roll, pitch); c1 = 1.5, c2 = 1.5,
// eta = 0.5 (yaw).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/attitude_types.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

template <class T>
struct BsmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 c1{T(3), T(3), T(1.5)};    ///< first-step gain [1/s] (> 0)
  Vec3 c2{T(3), T(3), T(1.5)};    ///< second-step gain [1/s] (> 0)
  Vec3 eta{T(1), T(1), T(0.5)};   ///< switching gain [rad/s^2] (>= 0)

  ValidationReport validate(const char* prefix = "bsmc") const noexcept {
    ValidationReport r;
    r.positive_each(prefix, "c1", c1);
    r.positive_each(prefix, "c2", c2);
    r.nonnegative_each(prefix, "eta", eta);
    return r;
  }
};

template <class T>
class AttitudeBsmc {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using State = typename Plant<T>::State;

  ValidationReport set_params(const BsmcParams<T>& p, const VehicleParams<T>& model = {}) noexcept {
    ValidationReport r = p.validate();
    r.merge(model.validate());
    if (r.ok()) {
      p_ = p;
      model_ = model;
    }
    return r;
  }
  const BsmcParams<T>& params() const noexcept { return p_; }
  void reset() noexcept {}  // memoryless

  AttitudeOutput<T> step(const State& x, const AttitudeReference<T>& ref, T dt) const noexcept {
    AttitudeOutput<T> out;
    out.flags = input_faults(x, ref, dt);
    if (out.flags) return out;
    const Vec3 rate = x.template segment<3>(idx::rate);
    out.e = x.template segment<3>(idx::att) - ref.angle;
    out.e[2] = wrap_pi(out.e[2]);  // yaw error the short way round
    out.e_dot = rate - ref.rate;
    const Vec3 kd = model_.rot_drag_gain();
    for (int i = 0; i < 3; ++i) {
      const T z1 = out.e[i];
      const T z2 = out.e_dot[i] + p_.c1[i] * z1;
      out.s[i] = z2;
      const T acc = ref.accel[i] - p_.c1[i] * out.e_dot[i] - z1 - p_.c2[i] * z2 - p_.eta[i] * sgn(z2);
      out.torque[i] = model_.inertia[i] * acc - kd[i] * rate[i];
    }
    if (!out.torque.allFinite()) {
      out.flags |= flag::kNonFiniteOutput;
      out.torque.setZero();
    }
    return out;
  }

 private:
  BsmcParams<T> p_{};
  VehicleParams<T> model_{};
};

using BsmcParamsd = BsmcParams<double>;
using BsmcParamsf = BsmcParams<float>;
using AttitudeBsmcd = AttitudeBsmc<double>;
using AttitudeBsmcf = AttitudeBsmc<float>;

}  // namespace quavctl
