// quavctl/attitude_arsmc.hpp - the adaptive recursive sliding-mode attitude loop (ARSMC).
//
// Per axis i in (phi, theta, psi), with e, e_dot of eq. (8):
//   eps_i     = e + lambda sig^alpha(e_dot)                                   (9)
//   s_i       = eps_i + omega sigma_i,   sigma_i' = sig^beta(eps_i)            (11), (12)
//   sigma_i(0) = -eps_i(0) / omega, so s_i(0) = 0                            (13)
//   U_eq      = J/(lambda alpha) [-sig^(2-alpha)(e_dot) - g(e_dot) omega sig^beta(eps)]
//               - sd k_i d i_dot + J i_dd_d                                  (18)
//   U_sw      = -J/(lambda alpha) g(e_dot) (k1 s + k2 sig^nu(s))
//               - J (b0_hat + b1_hat |e| + b2_hat |e_dot|) sign(s)           (19)
//   b0_hat' = eta0 |s|, b1_hat' = eta1 |e| |s|, b2_hat' = eta2 |e_dot| |s|   (20)
//   U_i = U_eq + U_sw                                                        (21)
// where g(e_dot) = max(|e_dot|, delta)^(1 - alpha). Departures from the printed paper
// (each selectable through PrintedForms, see docs/paper-errata.md):
//  - (9) prints lambda |e|^alpha sign(e_dot) (ntsm_e_power); (14) and (17) need |e_dot|^alpha;
//  - (14) divides eps(0) by omega, which with (13) gives s(0) != 0 (sigma0_stray_omega);
//  - (18) prints +d k_i i_dot, which cancels the drag only for a damping plant; we
//    cancel the model's own sign sd (eq18_drag_plus selects the printed term);
//  - (19) prints +(b...) sign(s), positive feedback (eq19_plus_sign), not scaled by J
//    although the bound (7) is in rad/s^2 (eq19_no_inertia);
//  - the yaw error of (8) is wrapped into (-pi, pi], so psi_d = pi - a and psi = -pi + a
//    are 2a apart, not 2 pi - 2a (the paper's angles never cross +-pi);
//  - |e_dot|^(1-alpha) is singular at e_dot = 0: |e_dot|^(1-alpha) e_dot is written as the
//    regular sig^(2-alpha)(e_dot); every other factor uses the floor delta (default 1e-3 rad/s).
// Beyond the paper: projection of b_hat into [0, b_hat_max], optional leakage and a
// per-axis anti-windup scale (integrate()); the law (20) alone only ever grows.
// Robustifications beyond the paper (docs/controllers.md, "Robust ARSMC"); each off by
// default, which is the paper's law bit for bit:
//  - boundary layer s_layer = phi_i > 0 on the switching terms of (19): sign(s) ->
//    sat(s / phi_i) and sig^nu(s) -> phi_i^(nu-1) s inside |s| < phi_i (continuous at
//    phi_i, Lipschitz at s = 0);
//  - adapt_dead_zone: (20) is zero while |s_i| <= phi_i (b_hat does not grow on noise
//    inside the layer); leakage and projection still apply;
//  - sigma_max > 0: projection of the recursive integral of (12) into
//    [-sigma_max, sigma_max] (kAdaptClamp when it binds; unbounded in the paper). The
//    default 10 never binds in the paper's cases (their largest |sigma| is 5.24, the yaw
//    seat pi/6 / omega_psi of (13)) and bounds the windup of an axis that cannot follow;
//    0 selects the paper's unbounded integral;
//  - rate_filter_tau > 0: the first-order low-pass of low_pass.hpp on the measured Euler
//    rates, w_f(t_0) = w(t_0); w_f replaces the measured rate everywhere the law reads it
//    (e_dot of (8), the drag term of (18)). Why: e_dot enters (18), (19) through
//    |e_dot|^(1-alpha), a gain that grows as e_dot shrinks, and sig^alpha(e_dot) of (9),
//    so white rate noise becomes torque noise and, through the mixer, rotor-command
//    variance; a rotor that lags its command delivers less mean thrust from it, which the
//    mass adaptation reads as mass (docs/vehicles.md, "m_hat under the study's noise").
//    The filter costs its phase lag atan(w tau) in the attitude loop.
// sigma and b_hat integrate with forward Euler over the dt given to step();
// compute() + integrate() split the step for the cascade's anti-windup.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "quavctl/attitude_types.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/low_pass.hpp"
#include "quavctl/math.hpp"
#include "quavctl/state.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// Gains of one axis of the ARSMC (one column of Table 2): the surfaces (9)-(12), the
/// reaching law (19) and the adaptation rates of (20).
template <class T>
struct ArsmcAxisParams {
  T lam = T(0.5);          ///< lambda of (9) (> 0)
  T alpha = T(1.4);        ///< alpha of (9), in (1, 2)
  T beta = T(0.5);         ///< beta of (12), in (0, 1)
  T omega = T(0.5);        ///< omega of (11) (> 0)
  T k1 = T(0.5);           ///< linear reaching gain of (19) (> 0)
  T k2 = T(0.5);           ///< power reaching gain of (19) (> 0)
  T nu = T(0.8);           ///< reaching exponent v of (19), in (0, 1)
  ///@{
  T eta0 = T(0.5), eta1 = T(0.5), eta2 = T(0.5);  ///< adaptation rates of (20) (>= 0)
  ///@}
  T s_layer = T(0);        ///< boundary layer phi of (19) [rad] (>= 0; 0: sign(s), the paper's law)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix) const noexcept {
    r.positive(prefix, "lam", lam);
    r.open_interval(prefix, "alpha", alpha, T(1), T(2), "(1, 2)");
    r.open_interval(prefix, "beta", beta, T(0), T(1), "(0, 1)");
    r.positive(prefix, "omega", omega);
    r.positive(prefix, "k1", k1);
    r.positive(prefix, "k2", k2);
    r.open_interval(prefix, "nu", nu, T(0), T(1), "(0, 1)");
    r.nonnegative(prefix, "eta0", eta0);
    r.nonnegative(prefix, "eta1", eta1);
    r.nonnegative(prefix, "eta2", eta2);
    r.nonnegative(prefix, "s_layer", s_layer);
  }
  /// The violated constraints of these gains as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix) const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// Parameters of the ARSMC attitude loop, eqs. (8)-(21): the gains of the axes phi, theta,
/// psi (Table 2), the floor delta of g(e_dot) and the bounds on the adaptation beyond the paper.
template <class T>
struct ArsmcParams {
  ArsmcAxisParams<T> axis[3] = {
      {T(0.5), T(1.4), T(0.5), T(0.5), T(0.5), T(0.5), T(0.8), T(0.5), T(0.5), T(0.5)},  // phi
      {T(0.5), T(1.4), T(0.5), T(0.5), T(0.5), T(0.5), T(0.8), T(0.5), T(0.5), T(0.5)},  // theta
      {T(0.9), T(1.4), T(0.1), T(0.1), T(0.5), T(0.5), T(0.8), T(0.1), T(0.1), T(0.1)},  // psi
  };  ///< Table 2
  T e_dot_floor = T(1e-3);  ///< delta [rad/s] of the |e_dot|^(1-alpha) floor (> 0)
  // Bounded adaptation (not in the paper; the defaults never bind in its cases).
  T b_hat_max = T(1000);    ///< projection of every b_hat into [0, b_hat_max]
  T leak_b = T(0);          ///< sigma-modification: -leak_b b_hat [1/s]
  T sigma_max = T(10);      ///< projection of sigma of (12) into [-sigma_max, sigma_max] (>= 0; 0: unbounded, the paper's)
  // Robustifications (not in the paper; off by default).
  bool adapt_dead_zone = false;  ///< (20) frozen while |s_i| <= s_layer of axis i
  T rate_filter_tau = T(0);      ///< first-order low-pass of the measured Euler rates [s] (>= 0; 0: off, the paper's law)

  /// Append the violated constraints to r (names "<prefix>.<axis>.<field>", "<prefix>.<field>").
  void validate_into(ValidationReport& r, const char* prefix = "arsmc") const noexcept {
    static const char* names[3] = {"phi", "theta", "psi"};
    char buf[ParamIssue::kNameLen];
    for (int i = 0; i < 3; ++i) {
      ValidationReport::join(buf, prefix, names[i]);  // "<prefix>.<axis>"
      axis[i].validate_into(r, buf);
    }
    r.positive(prefix, "e_dot_floor", e_dot_floor);
    r.positive(prefix, "b_hat_max", b_hat_max);
    r.nonnegative(prefix, "leak_b", leak_b);
    r.nonnegative(prefix, "sigma_max", sigma_max);
    r.nonnegative(prefix, "rate_filter_tau", rate_filter_tau);
  }
  /// The violated constraints as a report of their own (names as validate_into()).
  ValidationReport validate(const char* prefix = "arsmc") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// The adaptive recursive sliding-mode attitude controller of eqs. (8)-(21): the torques
/// U2..U4 from the Euler-angle errors, with the recursive integrals sigma (12) and the
/// adaptive bounds b_hat (20) as its state.
template <class T>
class AttitudeArsmc {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  using Mat3 = Eigen::Matrix<T, 3, 3>;  ///< b_hat layout: rows phi, theta, psi; columns b0, b1, b2 of (20)
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)

  AttitudeArsmc() {
    fold(VehicleParams<T>{});
    reset();
  }

  /// Set gains, nominal vehicle (J, d, drag and its sign) and printed-form switches.
  /// Invalid input keeps the old parameters and returns the issues.
  ValidationReport set_params(const ArsmcParams<T>& p, const VehicleParams<T>& model = {},
                              const PrintedForms& f = {}) noexcept {
    ValidationReport r;
    set_params_into(r, p, model, f);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const ArsmcParams<T>& p, const VehicleParams<T>& model,
                       const PrintedForms& f) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    model.validate_into(r);
    f.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    printed_ = f;
    fold(model);
    reset();
    return true;
  }
  /// The gains in use (those of the last set_params() that was applied).
  const ArsmcParams<T>& params() const noexcept { return p_; }

  /// b_hat to zero; sigma is set by eq. (13) on the next step; the rate filter
  /// (rate_filter_tau) starts again at the next measured rate.
  void reset() noexcept {
    sigma_.setZero();
    b_hat_.setZero();
    rate_f_.setZero();
    rate_f_started_ = false;
    initialized_ = false;
  }
  /// b_hat to the given values (rows phi, theta, psi; columns b0, b1, b2).
  /// Non-finite entries become 0 and every entry is projected into [0, b_hat_max];
  /// returns flag::kAdaptClamp when anything was changed.
  std::uint32_t reset(const Mat3& b_hat0) noexcept {
    reset();
    std::uint32_t fl = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const T b = is_finite(b_hat0(i, j)) ? sat(b_hat0(i, j), T(0), p_.b_hat_max) : T(0);
        if (b != b_hat0(i, j)) fl |= flag::kAdaptClamp;
        b_hat_(i, j) = b;
      }
    return fl;
  }
  /// The recursive integrals sigma of (12) per axis, as of the last integrate().
  const Vec3& sigma() const noexcept { return sigma_; }
  /// The adaptive bound estimates of (20) (rows phi, theta, psi; columns b0, b1, b2).
  const Mat3& b_hat() const noexcept { return b_hat_; }
  /// The rate filter's state (rate_filter_tau) as of the last integrate(); zero before it starts.
  const Vec3& filtered_rate() const noexcept { return rate_f_; }

  /// Rates of the internal states, from compute(), applied by integrate().
  struct Rates {
    Vec3 sigma = Vec3::Zero();      ///< sigma used by this step (eq. 13 on the first step)
    Vec3 sigma_dot = Vec3::Zero();  ///< (12)
    Mat3 b_hat_dot = Mat3::Zero();  ///< (20), minus leakage
    Vec3 eps = Vec3::Zero();        ///< (9) at this step (for re-seating sigma)
    Vec3 rate_filtered = Vec3::Zero();  ///< the rate filter's next state (rate_filter_tau) [rad/s]
    bool rate_filter_step = false;      ///< integrate() commits rate_filtered
  };

  /// Torques U2..U4 for the measured state and the desired attitude; fills the rates.
  /// Changes nothing. Faulty input gives zero torque and the fault flags; so does a
  /// step whose torque or next sigma, b_hat would overflow (kNonFiniteOutput).
  AttitudeOutput<T> compute(const State& x, const AttitudeReference<T>& ref, T dt, Rates& rates) const noexcept {
    AttitudeOutput<T> out;
    compute_into(x, ref, dt, out, rates, true);
    return out;
  }

  /// compute() into `out` (every field written); `check_inputs` false skips the input
  /// checks, for a caller that has made them (the cascade checks its inputs once).
  void compute_into(const State& x, const AttitudeReference<T>& ref, T dt, AttitudeOutput<T>& out, Rates& rates,
                    bool check_inputs) const noexcept {
    out.flags = check_inputs ? input_faults(x, ref, dt) : 0u;
    out.sigma = sigma_;
    out.b_hat = b_hat_;
    rates.sigma = sigma_;
    rates.rate_filter_step = false;
    if (out.flags) {
      out.torque.setZero();
      out.e.setZero();
      out.e_dot.setZero();
      out.eps.setZero();
      out.s.setZero();
      rates.sigma_dot.setZero();
      rates.b_hat_dot.setZero();
      rates.eps.setZero();
      return;
    }
    const bool filtering = p_.rate_filter_tau > T(0);
    rates.rate_filter_step = filtering;

    for (int i = 0; i < 3; ++i) {
      const ArsmcAxisParams<T>& a = p_.axis[i];
      const Axis& c = folded_[i];
      T rate = x[idx::rate + i];
      if (filtering) {
        if (rate_f_started_) rate = low_pass_step(rate_f_[i], rate, dt, p_.rate_filter_tau);
        rates.rate_filtered[i] = rate;
      }
      T e = x[idx::att + i] - ref.angle[i];
      if (i == 2) e = wrap_pi(e);  // yaw error the short way round
      const T ed = rate - ref.rate[i];
      const T aed = std::abs(ed);
      const T sg = sgn(ed);
      // one power per axis: p = |e_dot|^(alpha-1) gives sig^alpha = sg |e_dot| p,
      // sig^(2-alpha) = sg |e_dot| / p and the floored |e_dot|^(1-alpha) = 1/p
      const T pw = aed > T(0) ? pow_pos(aed, a.alpha - T(1)) : T(0);
      const T sig_a = sg * (aed * pw);
      const T sig_2ma = pw > T(0) ? sg * (aed / pw) : T(0);
      const T eps = printed(printed_.ntsm_e_power) ? e + a.lam * std::pow(std::abs(e), a.alpha) * sg : e + a.lam * sig_a;
      if (!initialized_) rates.sigma[i] = -eps / c.sigma0_div;  // eq. (13); (14) as printed: omega^2
      const T s = eps + a.omega * rates.sigma[i];
      const T sig_eps = c.beta_half ? sgn(eps) * std::sqrt(std::abs(eps)) : sig(eps, a.beta);
      T pow_1ma;  // |e_dot|^(1-alpha), floored at e_dot_floor
      if (aed < p_.e_dot_floor) {
        out.flags |= (flag::kEdotFloorPhi << i);
        pow_1ma = c.floor_pow;
      } else {
        pow_1ma = T(1) / pw;
      }
      const T drag = c.drag * rate;
      const T u_eq = c.gain * (-sig_2ma - pow_1ma * a.omega * sig_eps) + drag + c.inertia * ref.accel[i];
      const T bound = b_hat_(i, 0) + b_hat_(i, 1) * std::abs(e) + b_hat_(i, 2) * aed;
      const T as = std::abs(s);
      const bool in_layer = as < a.s_layer;  // never with s_layer = 0 (the paper's sign(s))
      const T sw = in_layer ? s * c.inv_layer : sgn(s);
      const T reach = in_layer ? c.layer_pow * s : sig(s, a.nu);
      const T adapt = c.adapt * bound * sw;
      const T u_sw = -c.gain * pow_1ma * (a.k1 * s + a.k2 * reach) + adapt;
      out.torque[i] = u_eq + u_sw;
      out.e[i] = e;
      out.e_dot[i] = ed;
      out.eps[i] = eps;
      out.s[i] = s;
      rates.eps[i] = eps;
      rates.sigma_dot[i] = sig_eps;
      const T grow = (p_.adapt_dead_zone && as <= a.s_layer) ? T(0) : as;  // dead zone of (20)
      rates.b_hat_dot(i, 0) = a.eta0 * grow;
      rates.b_hat_dot(i, 1) = a.eta1 * std::abs(e) * grow;
      rates.b_hat_dot(i, 2) = a.eta2 * aed * grow;
    }
    if (!initialized_) out.sigma = rates.sigma;
    if (p_.leak_b != T(0)) rates.b_hat_dot -= p_.leak_b * b_hat_;
    // the step must leave finite states: overflow is a fault, not a new state
    if (!all_finite(out.torque) || !all_finite(rates.sigma + dt * rates.sigma_dot) ||
        !all_finite(b_hat_ + dt * rates.b_hat_dot)) {
      out.flags |= flag::kNonFiniteOutput;
      out.torque.setZero();
    }
  }

  /// Euler step of sigma and b_hat over dt. `adapt_scale` (per axis, in [0, 1])
  /// scales the b_hat rates: the anti-windup of the cascade (0 freezes). b_hat is
  /// projected into [0, b_hat_max]; returns kAdaptClamp when a bound was hit.
  /// Axes in `reseat` (bit i for axis i) instead take sigma = -eps/omega, eq. (13) at
  /// the current state: the cascade's anti-windup for an axis whose torque is limited,
  /// so that the integral of (12) does not wind up while the plant cannot follow it.
  /// With sigma_max > 0, sigma is projected into [-sigma_max, sigma_max] (kAdaptClamp).
  std::uint32_t integrate(const Rates& rates, T dt, const Vec3& adapt_scale = Vec3::Ones(),
                          std::uint32_t reseat = 0) noexcept {
    std::uint32_t fl = 0;
    if (rates.rate_filter_step) {  // a measurement filter: advances whatever the anti-windup does
      rate_f_ = rates.rate_filtered;
      rate_f_started_ = true;
    }
    sigma_ = rates.sigma + dt * rates.sigma_dot;
    for (int i = 0; i < 3; ++i)
      if (reseat & (1u << i)) sigma_[i] = -rates.eps[i] / p_.axis[i].omega;
    if (p_.sigma_max > T(0))
      for (int i = 0; i < 3; ++i)
        if (std::abs(sigma_[i]) > p_.sigma_max) {
          sigma_[i] = sat(sigma_[i], -p_.sigma_max, p_.sigma_max);
          fl |= flag::kAdaptClamp;
        }
    initialized_ = true;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        T b = b_hat_(i, j) + adapt_scale[i] * dt * rates.b_hat_dot(i, j);
        if (b < T(0) || b > p_.b_hat_max) {
          b = sat(b, T(0), p_.b_hat_max);
          fl |= flag::kAdaptClamp;
        }
        b_hat_(i, j) = b;
      }
    return fl;
  }

  /// compute() and, unless it faulted, integrate() over dt.
  AttitudeOutput<T> step(const State& x, const AttitudeReference<T>& ref, T dt) noexcept {
    Rates rates;
    AttitudeOutput<T> out = compute(x, ref, dt, rates);
    if (!(out.flags & flag::kFaultMask)) out.flags |= integrate(rates, dt);
    return out;
  }

  /// The NTSM surface eps of eq. (9) (or its printed form) for axis i.
  T surface(int i, T e, T ed) const noexcept {
    const ArsmcAxisParams<T>& a = p_.axis[i];
    return printed(printed_.ntsm_e_power) ? e + a.lam * std::pow(std::abs(e), a.alpha) * sgn(ed) : e + a.lam * sig(ed, a.alpha);
  }

 private:
  /// Per-axis constants folded at set_params.
  struct Axis {
    T gain = T(0);        ///< J / (lambda alpha) of (18), (19)
    T floor_pow = T(0);   ///< delta^(1 - alpha): the floored |e_dot|^(1-alpha) below the floor
    T drag = T(0);        ///< -sd k_i d of (18) (or the printed +d k_i)
    T inertia = T(0);     ///< J_i
    T adapt = T(0);       ///< -J (or the printed +1 / no J) of the adaptive term of (19)
    T sigma0_div = T(1);  ///< omega (eq. 13) or omega^2 (printed 14)
    T inv_layer = T(0);   ///< 1 / s_layer (0 without a layer)
    T layer_pow = T(0);   ///< s_layer^(nu - 1): slope of sig^nu(s) inside the layer
    bool beta_half = false;  ///< beta = 1/2: sig^beta by sqrt
  };
  /// The vehicle enters only here: the controller keeps the folded J_i and drag terms.
  void fold(const VehicleParams<T>& model) noexcept {
    const Vec3 kd = model.rot_drag_gain();
    for (int i = 0; i < 3; ++i) {
      const ArsmcAxisParams<T>& a = p_.axis[i];
      Axis& c = folded_[i];
      c.inertia = model.inertia[i];
      c.gain = c.inertia / (a.lam * a.alpha);
      c.floor_pow = std::pow(p_.e_dot_floor, T(1) - a.alpha);
      c.drag = printed(printed_.eq18_drag_plus) ? model.arm_length * model.rot_drag[i] : -kd[i];
      c.adapt = (printed(printed_.eq19_plus_sign) ? T(1) : T(-1)) * (printed(printed_.eq19_no_inertia) ? T(1) : c.inertia);
      c.sigma0_div = printed(printed_.sigma0_stray_omega) ? a.omega * a.omega : a.omega;
      c.beta_half = a.beta == T(0.5);
      c.inv_layer = a.s_layer > T(0) ? T(1) / a.s_layer : T(0);
      c.layer_pow = a.s_layer > T(0) ? std::pow(a.s_layer, a.nu - T(1)) : T(0);
    }
  }

  ArsmcParams<T> p_{};
  PrintedForms printed_{};
  Axis folded_[3] = {};
  Vec3 sigma_ = Vec3::Zero();
  Mat3 b_hat_ = Mat3::Zero();
  Vec3 rate_f_ = Vec3::Zero();    ///< rate filter state (rate_filter_tau)
  bool rate_f_started_ = false;   ///< rate_f_ holds a filtered rate
  bool initialized_ = false;
};

using ArsmcParamsd = ArsmcParams<double>;
using ArsmcParamsf = ArsmcParams<float>;
using AttitudeArsmcd = AttitudeArsmc<double>;
using AttitudeArsmcf = AttitudeArsmc<float>;

}  // namespace quavctl
