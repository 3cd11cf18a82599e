// quavctl/position_asmc.hpp - the adaptive sliding-mode position loop (ASMC), eqs. (35)-(48).
//
//   e = p - p_d, e_dot = v - v_d                         (35)
//   s_j = e_dot_j + r_j e_j                               (36)
//   Ubar_z = g + z_dd_d - r_z e_dot_z - c1 s_z           (40)
//   Ubar_x = x_dd_d - r_x e_dot_x - c1 s_x, same for y   (48)
//   U_a,b,c = m_hat Ubar - Delta_hat                      (40), (48)
//   U_j = U_a,b,c + k_j v_j   (commanded force; the drag of (39) is compensated)
//   Delta_hat_j' = beta_j1 s_j,   m_hat' = -beta_z2 s_z Ubar_z   (38) as required by (47)
// Departures from the printed paper (PrintedForms selects each printed form):
//  - (38)-(40), (48) write k_z, k_x, k_y where the surface gains r_z, r_x, r_y belong
//    (asmc_k_for_r);
//  - (38) drives Delta_hat_x with |s_y| and Delta_hat_y with |s_x| (eq38_xy_swap) and
//    uses |s|, which only grows (eq38_abs_s); the proof (47) needs signed s per channel;
//  - Delta_hat is the force-equivalent m * Delta (eq. 4 gives accelerations, (39)-(41)
//    treat Delta_z as a force); one m_hat, driven by the z channel, serves all axes
//    (beta2[0], beta2[1] of Table 2 are kept for completeness and unused).
// The estimates integrate with forward Euler over the dt given to step().
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

template <class T>
struct AsmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  T c1 = T(6);                                   ///< reaching gain c_1 (Table 2)
  Vec3 r{T(0.005), T(0.005), T(0.1)};            ///< surface gains r_x, r_y, r_z (36)
  Vec3 beta1{T(0.5), T(0.5), T(0.5)};            ///< disturbance adaptation beta_x1, beta_y1, beta_z1
  Vec3 beta2{T(0.25), T(0.25), T(0.25)};         ///< mass adaptation beta_x2, beta_y2, beta_z2 (z used)
  T m_hat0 = T(2);                               ///< initial mass estimate [kg]
  Vec3 delta_hat0 = Vec3::Zero();                ///< initial force-equivalent disturbance estimate [N]

  ValidationReport validate(const char* prefix = "asmc") const noexcept {
    ValidationReport rep;
    rep.positive(prefix, "c1", c1);
    rep.positive_each(prefix, "r", r);
    rep.nonnegative_each(prefix, "beta1", beta1);
    rep.nonnegative_each(prefix, "beta2", beta2);
    rep.positive(prefix, "m_hat0", m_hat0);
    rep.finite_each(prefix, "delta_hat0", delta_hat0);
    return rep;
  }
};

/// Position and its first two derivatives, the reference of the outer loop.
template <class T>
struct PositionReference {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  bool finite() const noexcept { return p.allFinite() && v.allFinite() && a.allFinite(); }
};

template <class T>
struct AsmcOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 force = Vec3::Zero();      ///< commanded force U_x, U_y, U_z [N] (input of eq. 3)
  Vec3 s = Vec3::Zero();          ///< sliding variables s_x, s_y, s_z (36)
  Vec3 ubar = Vec3::Zero();       ///< Ubar_b, Ubar_c, Ubar_a [m/s^2]
  T m_hat = T(0);                 ///< mass estimate used in this step [kg]
  Vec3 delta_hat = Vec3::Zero();  ///< disturbance estimates used in this step [N]
  std::uint32_t flags = 0;
};

template <class T>
class PositionAsmc {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using State = typename Plant<T>::State;

  PositionAsmc() { reset(); }

  /// Set gains, nominal vehicle and printed-form switches; invalid input keeps the old ones.
  ValidationReport set_params(const AsmcParams<T>& p, const VehicleParams<T>& model = {},
                              const PrintedForms& f = {}) noexcept {
    ValidationReport r = p.validate();
    r.merge(model.validate());
    if (r.ok()) {
      p_ = p;
      model_ = model;
      f_ = f;
      reset();
    }
    return r;
  }
  const AsmcParams<T>& params() const noexcept { return p_; }

  /// Estimates back to m_hat0 and delta_hat0.
  void reset() noexcept {
    m_hat_ = p_.m_hat0;
    delta_hat_ = p_.delta_hat0;
  }
  T m_hat() const noexcept { return m_hat_; }
  const Vec3& delta_hat() const noexcept { return delta_hat_; }

  /// Control for the current estimates, then an Euler step of the adaptive laws.
  /// Non-finite input or dt <= 0 returns the hover force m_hat g, zero s, a fault
  /// flag, and leaves the estimates unchanged.
  AsmcOutput<T> step(const State& x, const PositionReference<T>& ref, T dt) noexcept {
    AsmcOutput<T> out;
    out.m_hat = m_hat_;
    out.delta_hat = delta_hat_;
    out.flags = input_faults(x, ref, dt);
    if (out.flags) {
      out.force = Vec3(T(0), T(0), m_hat_ * model_.gravity);
      return out;
    }
    const Vec3 pos = x.template segment<3>(idx::pos);
    const Vec3 vel = x.template segment<3>(idx::vel);
    const Vec3 e = pos - ref.p;
    const Vec3 ed = vel - ref.v;
    const Vec3 s = ed + p_.r.cwiseProduct(e);
    const Vec3& kgain = f_.asmc_k_for_r ? model_.trans_drag : p_.r;
    Vec3 ubar = ref.a - kgain.cwiseProduct(ed) - p_.c1 * s;
    ubar[2] += model_.gravity;
    const Vec3 ua = m_hat_ * ubar - delta_hat_;
    out.force = ua + model_.trans_drag.cwiseProduct(vel);
    out.s = s;
    out.ubar = ubar;
    if (!out.force.allFinite()) {
      out.flags |= flag::kNonFiniteOutput;
      out.force = Vec3(T(0), T(0), m_hat_ * model_.gravity);
      return out;
    }
    // adaptive laws (38) in the form (47) requires
    Vec3 drive = s;
    if (f_.eq38_xy_swap) std::swap(drive[0], drive[1]);
    if (f_.eq38_abs_s) drive = drive.cwiseAbs();
    delta_hat_ += dt * p_.beta1.cwiseProduct(drive);
    m_hat_ += dt * (-p_.beta2[2] * s[2] * ubar[2]);
    return out;
  }

 private:
  AsmcParams<T> p_{};
  VehicleParams<T> model_{};
  PrintedForms f_{};
  T m_hat_ = T(2);
  Vec3 delta_hat_ = Vec3::Zero();
};

using AsmcParamsd = AsmcParams<double>;
using AsmcParamsf = AsmcParams<float>;
using PositionAsmcd = PositionAsmc<double>;
using PositionAsmcf = PositionAsmc<float>;

}  // namespace quavctl
