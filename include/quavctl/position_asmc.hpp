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
// Beyond the paper: projection of m_hat into [m_hat_min, m_hat_max] and of Delta_hat
// into +-delta_hat_max, optional leakage, an anti-windup scale (integrate()), and
// mass-scaled adaptation rates (scale_rates_by_mass):
//   Delta_hat_j' = k beta_j1 s_j,   m_hat' = -k beta_z2 s_z Ubar_z,   k = m_hat / m_hat0.
// With fixed rates the adaptation acts on the acceleration through 1/m, so its loop gain
// doubles when half the mass is dropped (measured: with 50 ms of rotor lag, gains that fly
// at 2 kg oscillate or diverge at 1 kg, docs/rigid-body.md); k keeps it as tuned at m_hat0.
// The proof (47) takes constant rates; with k the rates are positive and bounded by the
// projection, and V_dot gains a term in k' that the proof does not cover.
// Optional velocity low-pass (vel_filter_tau, per axis; 0, the default, is the paper's law):
//   v_f = the first-order low-pass of low_pass.hpp of the measured v, v_f(t_0) = v(t_0),
// and v_f replaces the measured v everywhere the law reads it (e_dot, s, the drag term).
// Why: an IMU d below the CoM, not told to the estimator, reads v_s = v + R (w x r): the
// measured lateral motion per unit tilt is (g + d w^2) / w^2 instead of g / w^2, so the
// position loop's gain rises with frequency (x 1.54 at 2.6 Hz for d = 2 cm) and the loop
// whose gain margin is smaller limit-cycles through the attitude loop (docs/vehicles.md,
// "The untold offset's limit cycle"). The low-pass bounds the velocity path's extra gain
// (c1 + r) d w / g by (c1 + r) d / (g tau) at the cost of its phase lag atan(w tau).
// The estimates integrate with forward Euler over the dt given to step();
// compute() + integrate() split the step for a caller (the cascade) that decides
// the anti-windup scale between the two.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>

#include "quavctl/flags.hpp"
#include "quavctl/low_pass.hpp"
#include "quavctl/math.hpp"
#include "quavctl/state.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// Parameters of the ASMC position loop, eqs. (35)-(48): the gains of Table 2 and the
/// projections, leakage and rate scaling beyond the paper.
template <class T>
struct AsmcParams {
  using Vec3 = Eigen::Matrix<T, 3, 1>;           ///< per-axis vector (x, y, z)
  T c1 = T(6);                                   ///< reaching gain c_1 (Table 2)
  Vec3 r{T(0.005), T(0.005), T(0.1)};            ///< surface gains r_x, r_y, r_z (36)
  Vec3 beta1{T(0.5), T(0.5), T(0.5)};            ///< disturbance adaptation beta_x1, beta_y1, beta_z1
  Vec3 beta2{T(0.25), T(0.25), T(0.25)};         ///< mass adaptation beta_x2, beta_y2, beta_z2 (z used)
  // Zero (the default) in m_hat0 and the bounds means "relative to the vehicle" (the
  // model's mass m): m_hat0 = m, m_hat_min = 0.05 m, m_hat_max = 50 m, delta_hat_max = 500 m
  // [N] per axis, so that a 30 g and a 30 kg vehicle both validate with the defaults; for
  // the paper's 2 kg vehicle these are exactly 2, 0.1, 100 and 1000 (for_vehicle()).
  T m_hat0 = T(0);                               ///< initial mass estimate [kg] (0: model.mass)
  Vec3 delta_hat0 = Vec3::Zero();                ///< initial force-equivalent disturbance estimate [N]
  // Bounded adaptation (not in the paper; the defaults never bind in its cases).
  T m_hat_min = T(0);                            ///< projection bounds of m_hat [kg] (0: 0.05 model.mass)
  T m_hat_max = T(0);                            ///< (0: 50 model.mass)
  Vec3 delta_hat_max = Vec3::Zero();             ///< |Delta_hat_j| bound [N] (0: 500 model.mass each)
  T leak_m = T(0);                               ///< sigma-modification: -leak_m (m_hat - m_hat0) [1/s]
  T leak_delta = T(0);                           ///< sigma-modification: -leak_delta Delta_hat [1/s]
  bool scale_rates_by_mass = false;              ///< adaptation rates times m_hat / m_hat0 (not in the paper)
  Vec3 vel_filter_tau = Vec3::Zero();            ///< first-order low-pass of the measured velocity per axis [s] (0: off, the paper)

  /// Append the violated constraints to rep (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& rep, const char* prefix = "asmc") const noexcept {
    rep.positive(prefix, "c1", c1);
    rep.positive_each(prefix, "r", r);
    rep.nonnegative_each(prefix, "beta1", beta1);
    rep.nonnegative_each(prefix, "beta2", beta2);
    if (!(is_finite(m_hat0) && m_hat0 >= T(0))) rep.add(prefix, "m_hat0", "[0, inf) (0: model.mass)", double(m_hat0));
    rep.finite_each(prefix, "delta_hat0", delta_hat0);
    if (!(is_finite(m_hat_min) && m_hat_min >= T(0))) rep.add(prefix, "m_hat_min", "[0, inf) (0: 0.05 model.mass)", double(m_hat_min));
    if (!(is_finite(m_hat_max) && m_hat_max >= T(0)) || (m_hat_max > T(0) && !(m_hat_max > m_hat_min)))
      rep.add(prefix, "m_hat_max", "(m_hat_min, inf) (0: 50 model.mass)", double(m_hat_max));
    if (m_hat0 > T(0) && m_hat_min > T(0) && m_hat_max > T(0) && !(m_hat0 >= m_hat_min && m_hat0 <= m_hat_max))
      rep.add(prefix, "m_hat0", "[m_hat_min, m_hat_max]", double(m_hat0));
    for (int i = 0; i < 3; ++i)
      if (!(is_finite(delta_hat_max[i]) && delta_hat_max[i] >= T(0)))
        rep.add_elem(prefix, "delta_hat_max", i, "[0, inf) (0: 500 model.mass)", double(delta_hat_max[i]));
    rep.nonnegative(prefix, "leak_m", leak_m);
    rep.nonnegative(prefix, "leak_delta", leak_delta);
    rep.nonnegative_each(prefix, "vel_filter_tau", vel_filter_tau);
  }
  /// With the nominal vehicle: the bounds relative to its mass (when zero) must hold
  /// together with the given ones, and the hover thrust m_hat g of every safe output must be
  /// finite for any m_hat the projection allows (a 1e308 kg m_hat_max made U1 = inf).
  void validate_with_model_into(ValidationReport& rep, const VehicleParams<T>& model,
                                const char* prefix = "asmc") const noexcept {
    if (!(is_finite(model.mass) && model.mass > T(0))) return;  // the model's own report names it
    // the three values for_vehicle() gives, as scalars (a copy of the struct would double this
    // frame, which set_params() stacks on its own: the stack bound of scripts/check_stack.sh)
    const T m = model.mass;
    const T v_m_hat0 = m_hat0 > T(0) ? m_hat0 : m;
    const T v_min = m_hat_min > T(0) ? m_hat_min : T(0.05) * m;
    const T v_max = m_hat_max > T(0) ? m_hat_max : T(50) * m;
    if (m_hat_max > T(0) && is_finite(model.gravity) && !is_finite(v_max * model.gravity)) {
      rep.add(prefix, "m_hat_max", "(m_hat_min, inf) with m_hat_max * model.gravity finite", double(m_hat_max));
      return;
    }
    if (!(v_max > v_min)) rep.add(prefix, "m_hat_max", "(m_hat_min, inf) (0: 50 model.mass)", double(v_max));
    else if (!(v_m_hat0 >= v_min && v_m_hat0 <= v_max))
      rep.add(prefix, "m_hat0", "[m_hat_min, m_hat_max] (0: model.mass)", double(v_m_hat0));
  }
  /// These parameters with every zero "relative to the vehicle" entry filled in from model.mass.
  AsmcParams<T> for_vehicle(const VehicleParams<T>& model) const noexcept {
    AsmcParams<T> v = *this;
    v.resolve_for(model);
    return v;
  }
  /// for_vehicle() in place (no copy on the stack of set_params()).
  void resolve_for(const VehicleParams<T>& model) noexcept {
    const T m = model.mass;
    if (!(m_hat0 > T(0))) m_hat0 = m;
    if (!(m_hat_min > T(0))) m_hat_min = T(0.05) * m;
    if (!(m_hat_max > T(0))) m_hat_max = T(50) * m;
    for (int i = 0; i < 3; ++i)
      if (!(delta_hat_max[i] > T(0))) delta_hat_max[i] = T(500) * m;
  }
  /// The initial mass estimate for the vehicle `model`.
  T initial_mass(const VehicleParams<T>& model) const noexcept { return m_hat0 > T(0) ? m_hat0 : model.mass; }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "asmc") const noexcept {
    ValidationReport rep;
    validate_into(rep, prefix);
    return rep;
  }
};

/// Position and its first two derivatives, the reference of the outer loop.
template <class T>
struct PositionReference {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)
  /// Desired position p_d [m], velocity v_d [m/s] and acceleration [m/s^2] of (35).
  ///@{
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  ///@}
  /// True when every component is finite (the loop rejects the step otherwise).
  bool finite() const noexcept { return all_finite(p) && all_finite(v) && all_finite(a); }
};

/// One step of the ASMC: the commanded force and the signals of eqs. (36)-(48).
template <class T>
struct AsmcOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)
  Vec3 force = Vec3::Zero();      ///< commanded force U_x, U_y, U_z [N] (input of eq. 3)
  Vec3 s = Vec3::Zero();          ///< sliding variables s_x, s_y, s_z (36)
  Vec3 ubar = Vec3::Zero();  ///< Ubar_b, Ubar_c, Ubar_a of (40), (48) [m/s^2]
  T m_hat = T(0);                 ///< mass estimate used in this step [kg]
  Vec3 delta_hat = Vec3::Zero();  ///< disturbance estimates used in this step [N]
  std::uint32_t flags = 0;        ///< OR of the quavctl::flag bits this step raised
};

/// The adaptive sliding-mode position controller of eqs. (35)-(48): the commanded force
/// U_x, U_y, U_z from the position error, with the mass estimate m_hat and the disturbance
/// estimates Delta_hat of (38) as its state.
template <class T>
class PositionAsmc {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)

  PositionAsmc() { reset(); }

  /// Set gains, nominal vehicle and printed-form switches; invalid input keeps the old ones.
  ValidationReport set_params(const AsmcParams<T>& p, const VehicleParams<T>& model = {},
                              const PrintedForms& f = {}) noexcept {
    ValidationReport r;
    set_params_into(r, p, model, f);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const AsmcParams<T>& p, const VehicleParams<T>& model,
                       const PrintedForms& f) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    model.validate_into(r);
    p.validate_with_model_into(r, model);
    f.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    p_.resolve_for(model);
    filtering_ = (p_.vel_filter_tau.array() > T(0)).any();
    gravity_ = model.gravity;
    trans_drag_ = model.trans_drag;
    printed_ = f;
    reset();
    return true;
  }
  /// The parameters in use: the zero "relative to the vehicle" entries filled in (for_vehicle()).
  const AsmcParams<T>& params() const noexcept { return p_; }

  /// Estimates back to m_hat0 and delta_hat0.
  void reset() noexcept {
    m_hat_ = p_.m_hat0;
    delta_hat_ = p_.delta_hat0;
    vel_f_.setZero();
    vel_f_started_ = false;
  }
  /// m_hat := m (e.g. seeded from a hover-thrust estimate), projected into [m_hat_min,
  /// m_hat_max] (kAdaptClamp when it was); a non-finite or non-positive m changes nothing
  /// and returns kNonFiniteReference. Delta_hat is kept.
  std::uint32_t seed_mass(T m) noexcept {
    if (!(is_finite(m) && m > T(0))) return flag::kNonFiniteReference;
    m_hat_ = sat(m, p_.m_hat_min, p_.m_hat_max);
    return m_hat_ != m ? flag::kAdaptClamp : 0u;
  }
  /// The mass estimate m_hat of (38) [kg], as of the last integrate().
  T m_hat() const noexcept { return m_hat_; }
  /// The disturbance estimates Delta_hat of (38), force-equivalent [N], as of the last integrate().
  const Vec3& delta_hat() const noexcept { return delta_hat_; }

  /// Time derivatives of the estimates, from compute(), applied by integrate().
  struct Rates {
    Vec3 delta_hat_dot = Vec3::Zero();  ///< Delta_hat' of (38) [N/s]
    T m_hat_dot = T(0);                 ///< m_hat' of (38) [kg/s]
    Vec3 vel_filtered = Vec3::Zero();   ///< the velocity low-pass's next state (vel_filter_tau) [m/s]
    bool vel_filter_step = false;       ///< integrate() commits vel_filtered
  };
  /// The velocity low-pass's state (the measured velocity when it is off or not started).
  const Vec3& filtered_velocity() const noexcept { return vel_f_; }

  /// Control for the current estimates; fills the adaptive-law rates. Changes nothing.
  /// Non-finite input or dt <= 0 gives the hover force m_hat g, zero s and a fault flag;
  /// so does a step whose output or next estimates would overflow (kNonFiniteOutput).
  AsmcOutput<T> compute(const State& x, const PositionReference<T>& ref, T dt, Rates& rates) const noexcept {
    AsmcOutput<T> out;
    compute_into(x, ref, dt, out, rates, true);
    return out;
  }

  /// compute() into `out` (every field written); `check_inputs` false skips the input
  /// checks, for a caller that has made them (the cascade checks its inputs once).
  void compute_into(const State& x, const PositionReference<T>& ref, T dt, AsmcOutput<T>& out, Rates& rates,
                    bool check_inputs) const noexcept {
    out.m_hat = m_hat_;
    out.delta_hat = delta_hat_;
    out.flags = check_inputs ? input_faults(x, ref, dt) : 0u;
    if (out.flags) {
      rates = Rates{};
      out.force = Vec3(T(0), T(0), m_hat_ * gravity_);
      out.s.setZero();
      out.ubar.setZero();
      return;
    }
    const Vec3 pos = x.template segment<3>(idx::pos);
    Vec3 vel = x.template segment<3>(idx::vel);
    if (filtering_) {
      for (int i = 0; i < 3; ++i) {
        const T tau = p_.vel_filter_tau[i];
        if (tau > T(0) && vel_f_started_) vel[i] = low_pass_step(vel_f_[i], vel[i], dt, tau);
      }
      rates.vel_filtered = vel;
    }
    const Vec3 e = pos - ref.p;
    const Vec3 ed = vel - ref.v;
    const Vec3 s = ed + p_.r.cwiseProduct(e);
    const Vec3& kgain = printed(printed_.asmc_k_for_r) ? trans_drag_ : p_.r;
    Vec3 ubar = ref.a - kgain.cwiseProduct(ed) - p_.c1 * s;
    ubar[2] += gravity_;
    const Vec3 ua = m_hat_ * ubar - delta_hat_;
    out.force = ua + trans_drag_.cwiseProduct(vel);
    out.s = s;
    out.ubar = ubar;
    if (!all_finite(out.force)) {
      out.flags |= flag::kNonFiniteOutput;
      out.force = Vec3(T(0), T(0), m_hat_ * gravity_);
      rates = Rates{};
      return;
    }
    // adaptive laws (38) in the form (47) requires, with optional leakage
    Vec3 drive = s;
    if (printed(printed_.eq38_xy_swap)) std::swap(drive[0], drive[1]);
    if (printed(printed_.eq38_abs_s)) drive = drive.cwiseAbs();
    rates.vel_filter_step = filtering_;
    const T k = p_.scale_rates_by_mass ? m_hat_ / p_.m_hat0 : T(1);
    rates.delta_hat_dot = k * p_.beta1.cwiseProduct(drive) - p_.leak_delta * delta_hat_;
    rates.m_hat_dot = -k * p_.beta2[2] * s[2] * ubar[2] - p_.leak_m * (m_hat_ - p_.m_hat0);
    // the step must leave finite estimates: overflow here is a fault, not a new state
    if (!is_finite(m_hat_ + dt * rates.m_hat_dot) || !all_finite(delta_hat_ + dt * rates.delta_hat_dot)) {
      out.flags |= flag::kNonFiniteOutput;
      out.force = Vec3(T(0), T(0), m_hat_ * gravity_);
      rates = Rates{};
    }
  }

  /// Euler step of the estimates over dt with the rates scaled by `scale` in [0, 1]
  /// (anti-windup: 0 freezes), then projection into [m_hat_min, m_hat_max] and
  /// [-delta_hat_max, delta_hat_max]. Returns kAdaptClamp when a bound was hit.
  std::uint32_t integrate(const Rates& rates, T dt, T scale = T(1)) noexcept {
    std::uint32_t fl = 0;
    if (rates.vel_filter_step) {  // a measurement filter: advances whatever the anti-windup scale
      vel_f_ = rates.vel_filtered;
      vel_f_started_ = true;
    }
    m_hat_ += scale * dt * rates.m_hat_dot;
    delta_hat_ += (scale * dt) * rates.delta_hat_dot;
    if (m_hat_ < p_.m_hat_min || m_hat_ > p_.m_hat_max) {
      m_hat_ = sat(m_hat_, p_.m_hat_min, p_.m_hat_max);
      fl |= flag::kAdaptClamp;
    }
    for (int i = 0; i < 3; ++i)
      if (std::abs(delta_hat_[i]) > p_.delta_hat_max[i]) {
        delta_hat_[i] = sat(delta_hat_[i], p_.delta_hat_max[i]);
        fl |= flag::kAdaptClamp;
      }
    return fl;
  }

  /// compute() and, unless it faulted, integrate() over dt.
  AsmcOutput<T> step(const State& x, const PositionReference<T>& ref, T dt) noexcept {
    Rates rates;
    AsmcOutput<T> out = compute(x, ref, dt, rates);
    if (!(out.flags & flag::kFaultMask)) out.flags |= integrate(rates, dt);
    return out;
  }

 private:
  AsmcParams<T> p_ = AsmcParams<T>{}.for_vehicle(VehicleParams<T>{});
  // of the nominal vehicle, only what the law uses
  T gravity_ = VehicleParams<T>{}.gravity;          ///< g
  Vec3 trans_drag_ = VehicleParams<T>{}.trans_drag;  ///< k_x, k_y, k_z
  PrintedForms printed_{};
  T m_hat_ = T(2);
  Vec3 delta_hat_ = Vec3::Zero();
  Vec3 vel_f_ = Vec3::Zero();    ///< velocity low-pass state (vel_filter_tau)
  bool vel_f_started_ = false;   ///< vel_f_ holds a measurement (false: the next one starts it)
  bool filtering_ = false;       ///< some vel_filter_tau > 0
};

using AsmcParamsd = AsmcParams<double>;
using AsmcParamsf = AsmcParams<float>;
using PositionAsmcd = PositionAsmc<double>;
using PositionAsmcf = PositionAsmc<float>;

}  // namespace quavctl
