// quavctl/hover_thrust_estimator.hpp - a one-state Kalman filter of the hover thrust,
// the structure of PX4's mc_hover_thrust_estimator (beyond the paper: the PID
// baseline's answer to a time-varying mass).
//
// State: the hover thrust T_h [N], the collective thrust that holds the vehicle
// (T_h = m g for the plant of eq. 4 without disturbance). Random-walk model:
//   predict:  P <- P + q^2 dt                          (q: process noise [N/sqrt(s)])
// Measurement: the vertical acceleration a_z [m/s^2] (z up) for the vertical
// thrust T_z = U1 cos(phi) cos(theta) [N] that produced it:
//   a_z = g T_z / T_h - g + v,   v ~ N(0, r^2)          (drag and Delta_z neglected)
//   H = d a_z / d T_h = -g T_z / T_h^2
//   S = H P H + r^2,  K = P H / S,  innovation y = a_z - (g T_z / T_h - g)
//   gate: the update is skipped (flagged) when y^2 > gate^2 S
//   T_h <- clamp(T_h + K y, [th_min, th_max]),  P <- (1 - K H) P  (P floored at p_min)
// Departures from PX4: units are newtons (PX4 normalises thrust to [0, 1]); no
// adaptive measurement noise; a gate rejection is reported, not silently absorbed.
// A payload change shows up as a change of T_h: m_hat = T_h / g.
// Scale: a field left at 0 takes its default for the vehicle, resolved(W) with W = m g the
// model's weight: T_h(0) = W, and std0, process_std, th_min, th_max the values tuned on the
// paper's 2 kg vehicle (2 N, 1 N/sqrt(s), 1 N, 100 N) times W / 19.6 N. So a 30 g and a
// 30 kg vehicle both validate with the defaults, and the 2 kg vehicle gets exactly the old
// numbers (the factor is W / W = 1).
#pragma once

#include <cmath>
#include <cstdint>

#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// Tuning of the hover-thrust Kalman filter (header comment); a field left at 0 takes its
/// default for the vehicle's weight (resolved()).
template <class T>
struct HoverThrustParams {
  T hover_thrust0 = T(0);        ///< initial estimate T_h(0) [N]; 0: the vehicle's weight m g
  T std0 = T(0);                 ///< initial standard deviation of T_h [N]; 0: 2 N x W / 19.6 N
  T process_std = T(0);          ///< q, random-walk noise of T_h [N/sqrt(s)]; 0: 1 x W / 19.6 N
  T accel_std = T(0.5);          ///< r, noise of the a_z measurement [m/s^2]
  T gate = T(5);                 ///< innovation gate [standard deviations]
  T th_min = T(0);               ///< lower bound of T_h [N]; 0: 1 N x W / 19.6 N
  T th_max = T(0);               ///< upper bound of T_h [N]; 0: 100 N x W / 19.6 N

  /// These parameters with every field left at 0 set for a vehicle of weight `weight` = m g [N].
  HoverThrustParams resolved(T weight) const noexcept {
    HoverThrustParams p = *this;
    const T k = weight / (T(2) * T(9.8));  // exactly 1 for the paper's 2 kg at g = 9.8
    if (p.hover_thrust0 == T(0)) p.hover_thrust0 = weight;
    if (p.std0 == T(0)) p.std0 = T(2) * k;
    if (p.process_std == T(0)) p.process_std = T(1) * k;
    if (p.th_min == T(0)) p.th_min = T(1) * k;
    if (p.th_max == T(0)) p.th_max = T(100) * k;
    return p;
  }

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  /// A field at 0 is "the vehicle's default" (resolved() sets it): the range checks that
  /// involve it apply once it is resolved, as PidBaseline and HoverThrustEstimator do.
  void validate_into(ValidationReport& r, const char* prefix = "hte") const noexcept {
    r.nonnegative(prefix, "std0", std0);
    r.nonnegative(prefix, "process_std", process_std);
    r.positive(prefix, "accel_std", accel_std);
    r.positive(prefix, "gate", gate);
    r.nonnegative(prefix, "th_min", th_min);
    r.nonnegative(prefix, "th_max", th_max);
    r.nonnegative(prefix, "hover_thrust0", hover_thrust0);
    const bool bounds = th_min > T(0) && th_max > T(0);
    if (bounds && !(th_max > th_min)) r.add(prefix, "th_max", "(th_min, inf)", double(th_max));
    if (bounds && hover_thrust0 > T(0) && !(hover_thrust0 >= th_min && hover_thrust0 <= th_max))
      r.add(prefix, "hover_thrust0", "[th_min, th_max]", double(hover_thrust0));
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "hte") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// One-state Kalman filter of the hover thrust T_h [N] (PX4's mc_hover_thrust_estimator
/// structure): the PID baseline's estimate of a time-varying mass, m_hat = T_h / g.
template <class T>
class HoverThrustEstimator {
 public:
  /// Result of one update.
  enum : std::uint32_t { kGated = 1u, kClamped = 2u, kSkipped = 4u };

  /// p with its 0 fields resolved for a vehicle of weight m g [N] (HoverThrustParams::resolved).
  ValidationReport set_params(const HoverThrustParams<T>& p, T weight) noexcept {
    ValidationReport r;
    set_params_into(r, p, weight);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const HoverThrustParams<T>& p, T weight) noexcept {
    const std::size_t before = r.size() + r.dropped();
    if (!(is_finite(weight) && weight > T(0))) r.add("hte", "weight", "(0, inf)", double(weight));
    const HoverThrustParams<T> q = p.resolved(weight);
    q.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    p_ = q;
    reset();
    return true;
  }
  /// The parameters in use, with their 0 fields resolved for the vehicle.
  const HoverThrustParams<T>& params() const noexcept { return p_; }

  /// T_h back to hover_thrust0 and its variance to std0^2.
  void reset() noexcept {
    hover_thrust_ = p_.hover_thrust0;
    P_ = p_.std0 * p_.std0;
  }

  /// The current estimate T_h [N].
  T hover_thrust() const noexcept { return hover_thrust_; }
  /// The standard deviation sqrt(P) of the estimate [N].
  T stddev() const noexcept { return std::sqrt(P_); }

  /// Predict over dt, then fuse a_z measured for the vertical thrust t_z. Returns
  /// kSkipped (non-finite input or dt <= 0: nothing changes), kGated (innovation
  /// outside the gate: predicted only) and kClamped (T_h hit a bound).
  std::uint32_t update(T a_z, T t_z, T g, T dt) noexcept {
    if (!(std::isfinite(a_z) && std::isfinite(t_z) && std::isfinite(dt) && dt > T(0) && std::isfinite(g) && g > T(0)))
      return kSkipped;
    P_ += p_.process_std * p_.process_std * dt;
    const T H = -g * t_z / (hover_thrust_ * hover_thrust_);
    const T S = H * P_ * H + p_.accel_std * p_.accel_std;
    const T y = a_z - (g * t_z / hover_thrust_ - g);
    if (y * y > p_.gate * p_.gate * S) return kGated;
    const T K = P_ * H / S;
    const T th = hover_thrust_ + K * y;
    std::uint32_t f = 0;
    hover_thrust_ = sat(th, p_.th_min, p_.th_max);
    if (hover_thrust_ != th) f |= kClamped;
    P_ = (T(1) - K * H) * P_;
    const T p_min = T(1e-6) * p_.th_max * p_.th_max;  // keeps P > 0 in float
    if (!(P_ > p_min)) P_ = p_min;
    return f;
  }

 private:
  HoverThrustParams<T> p_ = HoverThrustParams<T>{}.resolved(T(2) * T(9.8));  // until set_params: the paper's 2 kg
  T hover_thrust_ = T(2 * 9.8);
  T P_ = T(4);
};

using HoverThrustParamsd = HoverThrustParams<double>;
using HoverThrustParamsf = HoverThrustParams<float>;
using HoverThrustEstimatord = HoverThrustEstimator<double>;
using HoverThrustEstimatorf = HoverThrustEstimator<float>;

}  // namespace quavctl
