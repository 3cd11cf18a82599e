// quavctl/motor_mixer.hpp - the controllers' motor mixing: U1..U4 to per-motor thrusts
// with per-motor limits and desaturation, for the paper's "x" of Fig. 2 or any rotor layout.
//
// The allocation and its desaturation are control_allocator.hpp's (one copy); this file
// holds the parameters the controllers take (CascadeParams::mixer, PidParams::mixer) and
// picks the layout:
//  - layout.count == 0 (the default): the X of Fig. 2 with arm d = VehicleParams::arm_length
//    and the coefficients k_f, k_m, f_min, f_max below (RotorLayout::paper_x: motor k at
//    (d/sqrt2)(sx_k, sy_k) in body FLU, spin s_k, s = +1 counter-clockwise seen from above):
//      k:     1 front-right  2 rear-left  3 front-left  4 rear-right
//      sx:    +1             -1           +1            -1
//      sy:    -1             +1           +1            -1
//      s:     -1             -1           +1            +1
//    With thrusts f_k along +z: U1 = sum f_k, U2 = sum y_k f_k, U3 = -sum x_k f_k,
//    U4 = -sum s_k c f_k, c = k_m / k_f [m]. Motor 1 turns clockwise here, counter-clockwise
//    in PX4's Quad X (RotorLayout::quad_x): this numbering is kept so that the paper's
//    configuration replays bit for bit; a PX4 vehicle sets layout = quad_x(...) or from_px4().
//  - layout.count in [4, 8]: that layout, each rotor with its own k_f, k_m, f_min, f_max (the
//    four fields above are then not used, but still validated).
// Desaturation (control_allocator.hpp), in PX4's "airmode off" order: roll and pitch
// scaled together to fit, then the collective shifted, then the largest fraction of yaw;
// every reduction flagged per channel (kSatU1..kSatU4) and with kMotorSat.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "quavctl/control_allocator.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/rotor_layout.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// The controllers' mixer settings (CascadeParams::mixer, PidParams::mixer): off by default;
/// when enabled, the paper's X of Fig. 2 or a RotorLayout, with per-motor limits.
template <class T>
struct MixerParams {
  bool enabled = false;       ///< off: U1..U4 pass unchanged (the paper's model)
  T k_f = T(1e-5);            ///< thrust coefficient [N/(rad/s)^2] (the default X)
  T k_m = T(1.6e-7);          ///< drag-torque coefficient [N m/(rad/s)^2]; c = k_m/k_f (the default X)
  T f_min = T(0);             ///< per-motor thrust [N] (the default X)
  T f_max = T(9.8);           ///< per-motor thrust [N] (4 f_max = 2x the weight of 2 kg) (the default X)
  RotorLayout<T> layout{};    ///< count 0: the X of arm_length with the fields above; else these rotors

  /// Append the violated constraints to r (names "<prefix>.<field>", "<prefix>.layout.*").
  void validate_into(ValidationReport& r, const char* prefix = "mixer") const noexcept {
    r.positive(prefix, "k_f", k_f);
    r.positive(prefix, "k_m", k_m);
    r.nonnegative(prefix, "f_min", f_min);
    if (!(is_finite(f_max) && f_max > f_min)) r.add(prefix, "f_max", "(f_min, inf)", double(f_max));
    if (layout.count != 0) layout.validate_into(r, prefix);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "mixer") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

/// U1..U4 to per-motor thrusts for the X of Fig. 2 or any rotor layout, with per-motor
/// limits and desaturation (ControlAllocator does the allocation).
template <class T>
class MotorMixer {
 public:
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m]
  using Thrusts = RotorVector<T>;       ///< per-motor thrusts [N] (size N)

  /// Mixer parameters and the arm length d of the vehicle model (Table 1; used by the default X).
  ValidationReport set_params(const MixerParams<T>& p, T arm_length) noexcept {
    ValidationReport r;
    set_params_into(r, p, arm_length);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const MixerParams<T>& p, T arm_length) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    if (p.layout.count == 0) r.positive("mixer", "arm_length", arm_length);
    if (r.size() + r.dropped() != before) return false;
    apply(p, arm_length);
    return true;
  }
  /// Apply parameters the caller has validated (MixerParams::validate_into and, for the
  /// default X, arm_length > 0): what a controller's set_params does after checking its
  /// whole parameter tree, so the layout is not analysed twice on its stack.
  QUAVCTL_LAYOUT_NOINLINE void apply(const MixerParams<T>& p, T arm_length) noexcept {
    if (p.layout.count == 0) {
      alloc_.set_paper_x(arm_length, p.k_m / p.k_f, p.f_min, p.f_max);
    } else {
      alloc_.apply_layout(p.layout);
    }
    p_ = p;
    arm_ = arm_length;
  }
  /// The parameters in use.
  const MixerParams<T>& params() const noexcept { return p_; }
  /// The allocation in use (effectiveness, pseudo-inverse, derived limits).
  const ControlAllocator<T>& allocator() const noexcept { return alloc_; }
  /// The number of motors of the layout in use (4 for the default X).
  int count() const noexcept { return alloc_.count(); }

  /// Motor thrusts for U1..U4 without limits (the inverse of to_inputs()).
  Thrusts to_thrusts(const Vec4& u) const noexcept { return alloc_.to_thrusts(u); }
  /// U1..U4 produced by motor thrusts f.
  Vec4 to_inputs(const Thrusts& f) const noexcept { return alloc_.to_inputs(f); }

  /// Desaturate U1..U4 in place to what the motors can produce; returns the flags.
  /// `thrusts` receives the motor thrusts.
  std::uint32_t mix(Vec4& u, Thrusts& thrusts) const noexcept { return alloc_.allocate(u, thrusts); }

 private:
  MixerParams<T> p_{};
  T arm_ = T(0.25);
  ControlAllocator<T> alloc_{};
};

using MixerParamsd = MixerParams<double>;
using MixerParamsf = MixerParams<float>;
using MotorMixerd = MotorMixer<double>;
using MotorMixerf = MotorMixer<float>;

}  // namespace quavctl
