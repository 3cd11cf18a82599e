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
// Cost: the constants (2^(3/5) 4, eps^3 and the z3 scale) are folded when the
// parameters are set. next() computes the step without committing it, so a caller can
// check the result before keeping it (set_state()).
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
    initialized_ = true;
  }
  void reset() noexcept { initialized_ = false; }
  bool initialized() const noexcept { return initialized_; }

  /// (x1, x2, x3): tracked value and its first and second derivative estimates.
  const Vec3& state() const noexcept { return x_; }
  T value() const noexcept { return x_[0]; }
  T rate() const noexcept { return x_[1]; }
  T accel() const noexcept { return x_[2]; }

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

  /// Take x as the state (from next()).
  void set_state(const Vec3& x) noexcept {
    x_ = x;
    initialized_ = true;
  }

  /// Advance over dt with the input v held; returns the new (x1, x2, x3).
  /// An uninitialized TD starts at v (reset(v)) before the step.
  const Vec3& step(T v, T dt) noexcept {
    set_state(next(v, dt));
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
  bool initialized_ = false;
};

using TrackingDifferentiatord = TrackingDifferentiator<double>;
using TrackingDifferentiatorf = TrackingDifferentiator<float>;
using TdParamsd = TdParams<double>;
using TdParamsf = TdParams<float>;

}  // namespace quavctl
