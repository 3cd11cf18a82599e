// quavctl/tracking_differentiator.hpp - the third-order tracking differentiator of eq. (5).
//
//   x1' = x2,  x2' = x3,
//   eps^3 x3' = -2^(3/5) 4 sig^(1/3)(x1 - v + sig^(9/7)(eps x2)) - 4 sig^(3/5)(eps^2 x3)
// x1 tracks v(t), x2 and x3 estimate its first and second derivatives.
// Departure: the paper prints eps^3 x3 inside the last power; only eps^2 makes the
// system invariant under z1 = x1 - v, z2 = eps x2, z3 = eps^2 x3, tau = t / eps,
// and the printed form is unstable on its own. PrintedForms::td_eps_cubed
// selects the printed form. Every fractional power is sign-preserving.
// Integration: one RK4 step per call with v held over the step.
// The acceleration reference (reference_accel()): x2's increment over the last step
// divided by dt, the mean of x3 over that step, by default (TdParams::step_mean_accel);
// x3 itself when it is false (the paper's reading). Why: at a control step dt the
// explicit step of (5) does not resolve the stiff x3 mode (its gain grows like
// |eps^2 x3|^(-2/5) near zero), so the sampled x3 sits on a spurious offset or a
// period-2 cycle whose size grows roughly as (dt/eps)^2.5: at eps = 0.04 s and
// dt = 2 ms, an offset of up to 0.8 rad/s^2 lasting seconds where the true acceleration
// is 0.05 (docs/rates.md). The
// attitude loop feeds it forward as J x3 (eq. 18), a torque disturbance that made
// Table 2's gains rate-sensitive and non-monotonic (case 1: 0.48 m at 500 Hz, 0.20 m
// at 250 Hz). The step mean is the acceleration consistent with the x2 samples the
// loop tracks; x1 and x2 are unchanged. At dt = 1e-4 s both readings agree.
// Step bound: dt <= td_dt_max(eps) = eps / 4 (kTdStepRatioMax); the cascade rejects a longer
// step as it rejects one above its dt_max (kBadDt), and the simulator a longer control period
// at configure(). Why: in z1 = x1 - v, z2 = eps x2, z3 = eps^2 x3,
// tau = t / eps the RK4 step depends on h = dt / eps alone, and eq. (5) is homogeneous
// (weights 9/5, 7/5, 1, degree -2/5), so from any start and for any h the discrete TD settles
// on the same cycle, never diverging but growing fast with h: |z1| = 0.24 h^4.5,
// |z2| = 0.16 h^3.5, |z3| = 0.99 h^2.5, the step mean 0.11 h^2.5 (measured, float and double,
// tests/cpp/test_tracking_differentiator.cpp, NoAcceptedStepDestabilisesIt). At h = 1/4 the
// cycle is 4.7e-4 in x1 (units of v: rad, m); at h = 0.75 (dt 30 ms, eps 40 ms) it is 0.065
// with x3 at +-300 rad/s^2, and at 1.25 (dt 50 ms) 0.65: the loop then tracks the cycle.
// Cost: the constants (2^(3/5) 4, eps^3 and the z3 scale) are folded when the
// parameters are set. next() computes the step without committing it, so a caller can
// check the result before keeping it (commit()).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/fast_cbrt.hpp"
#include "quavctl/math.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// The largest dt / eps a TD step accepts (header comment: the cycle it leaves).
constexpr double kTdStepRatioMax = 0.25;

/// The longest step of a TD with time scale eps: eps / 4.
template <class T>
inline T td_dt_max(T eps) noexcept {
  return T(kTdStepRatioMax) * eps;
}

/// Parameters of the tracking differentiator of eq. (5).
template <class T>
struct TdParams {
  T eps = T(0.04);  ///< time scale epsilon of eq. (5) [s]
  bool step_mean_accel = true;  ///< reference_accel(): mean of x3 over the last step (true) or x3 (false)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "td") const noexcept {
    r.positive(prefix, "eps", eps);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "td") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// The third-order tracking differentiator of eq. (5): x1 tracks the input v, x2 and x3
/// estimate its first and second derivatives (one RK4 step per call).
template <class T>
class TrackingDifferentiator {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< the state (x1, x2, x3)

  /// Default parameters; others only through set_params(), which validates them (no
  /// constructor takes parameters: it could not report them invalid).
  TrackingDifferentiator() noexcept { fold(); }

  /// Set the parameters; keeps the old ones and returns the issues if invalid.
  ValidationReport set_params(const TdParams<T>& p, const PrintedForms& f = {}) noexcept {
    ValidationReport r;
    set_params_into(r, p, f);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const TdParams<T>& p, const PrintedForms& f) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    f.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    eps_cubed_ = f.td_eps_cubed;
    fold();
    return true;
  }
  /// The parameters in use.
  const TdParams<T>& params() const noexcept { return p_; }

  /// Start at v0 with zero derivative estimates.
  void reset(T v0) noexcept {
    x_ << v0, T(0), T(0);
    a_mean_ = T(0);
    initialized_ = true;
  }
  /// Start at the state (x1, x2, x3) (a recorded state: the one-step replay of the tests).
  void reset_to(const Vec3& x) noexcept {
    x_ = x;
    a_mean_ = T(0);
    initialized_ = true;
  }
  /// Forget the state: the next input starts the TD (initialized() is false until then).
  void reset() noexcept { initialized_ = false; }
  /// True once the TD has a state (after reset(v0), reset_to() or its first step).
  bool initialized() const noexcept { return initialized_; }

  /// (x1, x2, x3): tracked value and its first and second derivative estimates.
  const Vec3& state() const noexcept { return x_; }
  /// x1: the tracked value (units of the input v).
  T value() const noexcept { return x_[0]; }
  /// x2: the estimate of dv/dt.
  T rate() const noexcept { return x_[1]; }
  /// x3: the estimate of d^2v/dt^2 (reference_accel() is what the loops feed forward).
  T accel() const noexcept { return x_[2]; }
  /// (x2 after - x2 before) / dt of the last step: the mean of x3 over it (0 after reset).
  T mean_accel() const noexcept { return a_mean_; }
  /// The acceleration reference a loop should use: mean_accel() or, with
  /// TdParams::step_mean_accel false, accel() (x3).
  T reference_accel() const noexcept { return p_.step_mean_accel ? a_mean_ : x_[2]; }

  /// Right-hand side of eq. (5) for input v.
  Vec3 derivative(const Vec3& x, T v) const noexcept { return Vec3(x[1], x[2], x3_dot(x[0], x[1], x[2], v)); }

  /// The state one RK4 step of length dt ahead with the input v held; changes nothing.
  /// An uninitialized TD starts at (v, 0, 0). Written on scalars (x1' = x2 and x2' = x3
  /// make two of each stage's three slopes the previous stage's state) with the same
  /// operations in the same order as the vector form x0 + dt/6 (k1 + 2 k2 + 2 k3 + k4),
  /// so the results are the same; no vector temporaries on the stack.
  Vec3 next(T v, T dt) const noexcept {
    const T a0 = initialized_ ? x_[0] : v, b0 = initialized_ ? x_[1] : T(0), c0 = initialized_ ? x_[2] : T(0);
    const T h = dt / 2;
    const T d1 = x3_dot(a0, b0, c0, v);                            // k1 = (b0, c0, d1)
    const T a1 = a0 + h * b0, b1 = b0 + h * c0, c1 = c0 + h * d1;
    const T d2 = x3_dot(a1, b1, c1, v);                            // k2 = (b1, c1, d2)
    const T a2 = a0 + h * b1, b2 = b0 + h * c1, c2 = c0 + h * d2;
    const T d3 = x3_dot(a2, b2, c2, v);                            // k3 = (b2, c2, d3)
    const T a3 = a0 + dt * b2, b3 = b0 + dt * c2, c3 = c0 + dt * d3;
    const T d4 = x3_dot(a3, b3, c3, v);                            // k4 = (b3, c3, d4)
    const T s = dt / 6;
    return Vec3(a0 + s * (b0 + T(2) * b1 + T(2) * b2 + b3), b0 + s * (c0 + T(2) * c1 + T(2) * c2 + c3),
                c0 + s * (d1 + T(2) * d2 + T(2) * d3 + d4));
  }

  /// Take x, what next(v, dt) returned, as the state after a step of dt; the step mean
  /// of x3 is the x2 increment over it / dt (from x2 = 0 if the TD was uninitialized).
  void commit(const Vec3& x, T dt) noexcept {
    const T x2_before = initialized_ ? x_[1] : T(0);
    x_ = x;
    a_mean_ = (x_[1] - x2_before) / dt;
    initialized_ = true;
  }

  /// Advance over dt with the input v held; returns the new (x1, x2, x3).
  /// An uninitialized TD starts at v (reset(v)) before the step.
  const Vec3& step(T v, T dt) noexcept {
    commit(next(v, dt), dt);
    return x_;
  }

 private:
  /// x3' of eq. (5) at (x1, x2, x3) for input v. fast_cbrt = sig^(1/3) (fast_cbrt.hpp).
  T x3_dot(T x1, T x2, T x3, T v) const noexcept {
    const T z2 = p_.eps * x2;
    const T z3 = z3_scale_ * x3;
    return (-k1_ * fast_cbrt(x1 - v + sig(z2, T(9) / T(7))) - T(4) * sig(z3, T(0.6))) / e3_;
  }

  void fold() noexcept {
    const T e = p_.eps, e2 = e * e, e3 = e2 * e;
    k1_ = T(4) * std::pow(T(2), T(0.6));  // 2^(3/5) * 4
    e3_ = e3;
    z3_scale_ = printed(eps_cubed_) ? e3 : e2;
  }

  TdParams<T> p_{};
  bool eps_cubed_ = false;
  T k1_ = T(0), e3_ = T(1), z3_scale_ = T(0);
  Vec3 x_ = Vec3::Zero();
  T a_mean_ = T(0);
  bool initialized_ = false;
};

using TrackingDifferentiatord = TrackingDifferentiator<double>;
using TrackingDifferentiatorf = TrackingDifferentiator<float>;
using TdParamsd = TdParams<double>;
using TdParamsf = TdParams<float>;

}  // namespace quavctl
