// quavctl/motor_mixer.hpp - motor mixing for the "x" configuration of Fig. 2, with
// per-motor thrust limits and desaturation.
//
// Body axes x forward, y left, z up (the frame of eq. 4); d is the model's arm
// length (VehicleParams::arm_length). Motor k sits at
// (x_k, y_k) = (d/sqrt2) (sx_k, sy_k); r_k = +1 for a rotor whose drag torque on
// the body is +c f_k about z (it spins clockwise seen from above), -1 otherwise:
//   k:     1 front-right  2 rear-left  3 front-left  4 rear-right
//   sx:    +1             -1           +1            -1
//   sy:    -1             +1           +1            -1
//   r:     +1             +1           -1            -1
// With thrusts f_k along +z:  U1 = sum f_k,  U2 = sum y_k f_k,  U3 = -sum x_k f_k,
// U4 = sum r_k c f_k, c = k_m / k_f the rotor's drag-to-thrust ratio [m].
// Thrust of motor k is k_f w_k^2; limits are per motor, [f_min, f_max] [N].
//
// Desaturation, in order of priority (PX4's "airmode off" order):
//  1. roll and pitch: if their differential alone does not fit in [f_min, f_max],
//     scale roll and pitch down together (keeping the torque direction);
//  2. collective thrust: shift all four motors together to fit the roll/pitch
//     differential (altitude error is recoverable, loss of attitude is not);
//  3. yaw: add as much of the yaw differential as still fits (the yaw torque of a
//     rotor's drag is weak and yaw errors are harmless to stability).
// Every reduction is flagged per channel (kSatU1..kSatU4) and with kMotorSat.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

template <class T>
struct MixerParams {
  bool enabled = false;       ///< off: U1..U4 pass unchanged (the paper's model)
  T k_f = T(1e-5);            ///< thrust coefficient [N/(rad/s)^2]
  T k_m = T(1.6e-7);          ///< drag-torque coefficient [N m/(rad/s)^2]; c = k_m/k_f
  T f_min = T(0);             ///< per-motor thrust [N]
  T f_max = T(9.8);           ///< per-motor thrust [N] (4 f_max = 2x the weight of 2 kg)

  /// Append the violated constraints to r (names "<prefix>.<field>"); no report of its own.
  void validate_into(ValidationReport& r, const char* prefix = "mixer") const noexcept {
    r.positive(prefix, "k_f", k_f);
    r.positive(prefix, "k_m", k_m);
    r.nonnegative(prefix, "f_min", f_min);
    if (!(is_finite(f_max) && f_max > f_min)) r.add(prefix, "f_max", "(f_min, inf)", double(f_max));
  }
  ValidationReport validate(const char* prefix = "mixer") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

template <class T>
class MotorMixer {
 public:
  using Vec4 = Eigen::Matrix<T, 4, 1>;

  /// Mixer parameters and the arm length d of the vehicle model (Table 1).
  ValidationReport set_params(const MixerParams<T>& p, T arm_length) noexcept {
    ValidationReport r;
    set_params_into(r, p, arm_length);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const MixerParams<T>& p, T arm_length) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    r.positive("mixer", "arm_length", arm_length);
    if (r.size() + r.dropped() != before) return false;
    p_ = p;
    arm_ = arm_length;
    return true;
  }
  const MixerParams<T>& params() const noexcept { return p_; }

  /// Motor thrusts for U1..U4 without limits (the inverse of to_inputs()).
  Vec4 to_thrusts(const Vec4& u) const noexcept {
    const T a = arm_ / std::sqrt(T(2));
    const T c = p_.k_m / p_.k_f;
    Vec4 f;
    for (int k = 0; k < 4; ++k)
      f[k] = u[0] / 4 + u[1] * kSy[k] / (4 * a) - u[2] * kSx[k] / (4 * a) + u[3] * kR[k] / (4 * c);
    return f;
  }

  /// U1..U4 produced by motor thrusts f.
  Vec4 to_inputs(const Vec4& f) const noexcept {
    const T a = arm_ / std::sqrt(T(2));
    const T c = p_.k_m / p_.k_f;
    Vec4 u = Vec4::Zero();
    for (int k = 0; k < 4; ++k) {
      u[0] += f[k];
      u[1] += a * kSy[k] * f[k];
      u[2] -= a * kSx[k] * f[k];
      u[3] += c * kR[k] * f[k];
    }
    return u;
  }

  /// Desaturate U1..U4 in place to what the motors can produce; returns the flags.
  /// `thrusts` receives the motor thrusts.
  std::uint32_t mix(Vec4& u, Vec4& thrusts) const noexcept {
    const T lo = p_.f_min, hi = p_.f_max;
    Vec4 rp = to_thrusts(Vec4(T(0), u[1], u[2], T(0)));  // roll/pitch differential
    Vec4 yw = to_thrusts(Vec4(T(0), T(0), T(0), u[3]));  // yaw differential
    std::uint32_t fl = 0;
    // 1. roll/pitch spread must fit in the motor range
    const T spread = rp.maxCoeff() - rp.minCoeff();
    if (spread > hi - lo) {
      rp *= (hi - lo) / spread;
      fl |= flag::kSatU2 | flag::kSatU3 | flag::kMotorSat;
    }
    // 2. collective: shift so that roll/pitch fits
    T coll = u[0] / 4;
    const T cmin = lo - rp.minCoeff(), cmax = hi - rp.maxCoeff();
    if (coll < cmin || coll > cmax) {
      coll = sat(coll, cmin, cmax);
      fl |= flag::kSatU1 | flag::kMotorSat;
    }
    Vec4 f = rp.array() + coll;
    // 3. yaw: the largest fraction that fits
    T k = T(1);
    for (int m = 0; m < 4; ++m) {
      if (yw[m] > T(0) && f[m] + yw[m] > hi) k = std::min(k, (hi - f[m]) / yw[m]);
      if (yw[m] < T(0) && f[m] + yw[m] < lo) k = std::min(k, (lo - f[m]) / yw[m]);
    }
    k = sat(k, T(0), T(1));
    if (k < T(1)) fl |= flag::kSatU4 | flag::kMotorSat;
    f += k * yw;
    thrusts = f;
    u = to_inputs(f);
    return fl;
  }

 private:
  static constexpr T kSx[4] = {T(1), T(-1), T(1), T(-1)};
  static constexpr T kSy[4] = {T(-1), T(1), T(1), T(-1)};
  static constexpr T kR[4] = {T(1), T(1), T(-1), T(-1)};
  MixerParams<T> p_{};
  T arm_ = T(0.25);
};

using MixerParamsd = MixerParams<double>;
using MixerParamsf = MixerParams<float>;
using MotorMixerd = MotorMixer<double>;
using MotorMixerf = MotorMixer<float>;

}  // namespace quavctl
