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
// Cost: the constants (2^(3/5) 4, eps^3 and the z3 scale) are folded when the
// parameters are set. next() computes the step without committing it, so a caller can
// check the result before keeping it (commit()).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/math.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

template <class T>
struct TdParams {
  T eps = T(0.04);  ///< time scale epsilon of eq. (5) [s]
  bool step_mean_accel = true;  ///< reference_accel(): mean of x3 over the last step (true) or x3 (false)

  ValidationReport validate(const char* prefix = "td") const noexcept {
    ValidationReport r;
    r.positive(prefix, "eps", eps);
    return r;
  }
};

template <class T>
class TrackingDifferentiator {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  TrackingDifferentiator() noexcept { fold(); }
  explicit TrackingDifferentiator(const TdParams<T>& p, const PrintedForms& f = {}) noexcept
      : p_(p), eps_cubed_(f.td_eps_cubed) {
    fold();
  }

  /// Set the parameters; keeps the old ones and returns the issues if invalid.
  ValidationReport set_params(const TdParams<T>& p, const PrintedForms& f = {}) noexcept {
    ValidationReport r = p.validate();
    if (r.ok()) {
      p_ = p;
      eps_cubed_ = f.td_eps_cubed;
      fold();
    }
    return r;
  }
  const TdParams<T>& params() const noexcept { return p_; }

  /// Start at v0 with zero derivative estimates.
  void reset(T v0) noexcept {
    x_ << v0, T(0), T(0);
    a_mean_ = T(0);
    initialized_ = true;
  }
  void reset() noexcept { initialized_ = false; }
  bool initialized() const noexcept { return initialized_; }

  /// (x1, x2, x3): tracked value and its first and second derivative estimates.
  const Vec3& state() const noexcept { return x_; }
  T value() const noexcept { return x_[0]; }
  T rate() const noexcept { return x_[1]; }
  T accel() const noexcept { return x_[2]; }
  /// (x2 after - x2 before) / dt of the last step: the mean of x3 over it (0 after reset).
  T mean_accel() const noexcept { return a_mean_; }
  /// The acceleration reference a loop should use: mean_accel() or, with
  /// TdParams::step_mean_accel false, accel() (x3).
  T reference_accel() const noexcept { return p_.step_mean_accel ? a_mean_ : x_[2]; }

  /// Right-hand side of eq. (5) for input v.
  Vec3 derivative(const Vec3& x, T v) const noexcept {
    const T z2 = p_.eps * x[1];
    const T z3 = z3_scale_ * x[2];
    // cbrt = sig^(1/3). std::cbrt and std::pow stay: the TD is non-Lipschitz at 0 (sig^(1/3)),
    // so even 1-ulp differences of a faster root grow to 6e-12 (double) and 1e-5 (float) of
    // the torque scale in the golden replay (tests/cpp/test_golden_replay.cpp).
    const T x3dot = (-k1_ * std::cbrt(x[0] - v + sig(z2, T(9) / T(7))) - T(4) * sig(z3, T(0.6))) / e3_;
    return Vec3(x[1], x[2], x3dot);
  }

  /// The state one RK4 step of length dt ahead with the input v held; changes nothing.
  /// An uninitialized TD starts at (v, 0, 0).
  Vec3 next(T v, T dt) const noexcept {
    const Vec3 x0 = initialized_ ? x_ : Vec3(v, T(0), T(0));
    const Vec3 k1 = derivative(x0, v);
    const Vec3 k2 = derivative(x0 + (dt / 2) * k1, v);
    const Vec3 k3 = derivative(x0 + (dt / 2) * k2, v);
    const Vec3 k4 = derivative(x0 + dt * k3, v);
    return x0 + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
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
  void fold() noexcept {
    const T e = p_.eps, e2 = e * e, e3 = e2 * e;
    k1_ = T(4) * std::pow(T(2), T(0.6));  // 2^(3/5) * 4
    e3_ = e3;
    z3_scale_ = eps_cubed_ ? e3 : e2;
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
