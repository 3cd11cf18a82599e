// quavctl/attitude_smc.hpp - comparison controller 1 of Section IV: a conventional
// sliding-mode attitude loop (the paper names it but gives neither law nor gains).
//
// The yaw error is wrapped into (-pi, pi] as in the ARSMC.
// Textbook form (Slotine & Li, ch. 7), per axis with e, e_dot of eq. (8):
//   s = e_dot + c e
//   U = J (i_dd_d - c e_dot - k s - eta sign(s)) - sd k_i d i_dot
// so that, on the model of eq. (6), s_dot = -k s - eta sign(s) + Delta_i: s reaches
// zero in finite time when eta > |Delta_i|, then e decays as exp(-c t).
// Gains (ours): c = 4, k = 4, eta = 1 rad/s^2 for roll and pitch; c = 2, k = 2,
// eta = 0.5 for yaw; eta exceeds the default disturbance bound of each axis.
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
struct SmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 c{T(4), T(4), T(2)};        ///< surface slope per axis [1/s] (> 0)
  Vec3 k{T(4), T(4), T(2)};        ///< linear reaching gain [1/s] (> 0)
  Vec3 eta{T(1), T(1), T(0.5)};    ///< switching gain [rad/s^2] (>= 0)

  ValidationReport validate(const char* prefix = "smc") const noexcept {
    ValidationReport r;
    r.positive_each(prefix, "c", c);
    r.positive_each(prefix, "k", k);
    r.nonnegative_each(prefix, "eta", eta);
    return r;
  }
};

template <class T>
class AttitudeSmc {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using State = typename Plant<T>::State;

  ValidationReport set_params(const SmcParams<T>& p, const VehicleParams<T>& model = {}) noexcept {
    ValidationReport r = p.validate();
    r.merge(model.validate());
    if (r.ok()) {
      p_ = p;
      model_ = model;
    }
    return r;
  }
  const SmcParams<T>& params() const noexcept { return p_; }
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
      const T s = out.e_dot[i] + p_.c[i] * out.e[i];
      out.s[i] = s;
      const T acc = ref.accel[i] - p_.c[i] * out.e_dot[i] - p_.k[i] * s - p_.eta[i] * sgn(s);
      out.torque[i] = model_.inertia[i] * acc - kd[i] * rate[i];
    }
    if (!out.torque.allFinite()) {
      out.flags |= flag::kNonFiniteOutput;
      out.torque.setZero();
    }
    return out;
  }

 private:
  SmcParams<T> p_{};
  VehicleParams<T> model_{};
};

using SmcParamsd = SmcParams<double>;
using SmcParamsf = SmcParams<float>;
using AttitudeSmcd = AttitudeSmc<double>;
using AttitudeSmcf = AttitudeSmc<float>;

}  // namespace quavctl
