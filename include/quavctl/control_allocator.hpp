// quavctl/control_allocator.hpp - U1..U4 to N motor thrusts for any rotor layout, with
// per-motor limits and desaturation (beyond the paper, whose eq. 4 takes U1..U4 directly).
//
// B (4 x N) is the effectiveness matrix of rotor_layout.hpp, U = B f. The allocation is
// the minimum-norm inverse P = B^T (B B^T)^-1 (N x 4, computed when the layout is set,
// fixed storage, no heap), f = P U, so B P = I and each column of P moves one axis only:
// t = P(:, 0) the collective direction, P(:, 1..2) the roll/pitch differential, P(:, 3)
// the yaw differential.
// Desaturation, in order of priority (PX4's "airmode off" order, as motor_mixer.hpp did
// for the square X):
//  1. roll and pitch: rp = P(:,1) U2 + P(:,2) U3 is scaled by the largest s in [0, 1] for
//     which some collective c puts s rp + c t inside [f_min, f_max] on every motor (roll
//     and pitch together, so the torque direction is kept);
//  2. collective thrust: c = U1 clamped into the interval of c that fits s rp (altitude
//     error is recoverable, loss of attitude is not);
//  3. yaw: the largest fraction k in [0, 1] of yw = P(:,3) U4 that still fits.
// f = s rp + c t + k yw; every reduction is flagged per channel (kSatU1..kSatU4) with
// kMotorSat, and U is replaced by what the motors produce, B f.
// For a square X (t = 1/4 on every motor) this is the algorithm motor_mixer.hpp had,
// with the same flags.
// Limits a controller needs, from the layout (RotorLayout::authority):
//   max_thrust()        = min over motors of f_max,k / t_k: the largest collective with zero torques [N];
//   authority(T_h)[j]   = the largest |U_j| (j = roll, pitch, yaw) that axis alone can add,
//                         both signs, at the hover point f_h = t T_h, every motor in
//                         [f_min, f_max]: min_k min(f_max,k - f_h,k, f_h,k - f_min,k) / |P(k, j)| [N m].
// actuator_limits() fills ActuatorLimits (u1 in [0, max_thrust], torque_max = authority)
// from them instead of the fixed 39.2 N / 1 / 1 / 0.3 N m of the 2 kg quad.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "quavctl/actuator_limits.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/rotor_layout.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {

/// U1..U4 to the thrusts of N motors by the minimum-norm inverse of the effectiveness matrix,
/// with per-motor limits and the prioritised desaturation of the header comment.
template <class T>
class ControlAllocator {
 public:
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m]
  using Thrusts = RotorVector<T>;       ///< per-motor thrusts [N] (size N)
  using Effectiveness = Eigen::Matrix<T, 4, Eigen::Dynamic, Eigen::ColMajor, 4, kMaxRotors>;  ///< B, 4 x N: U = B f (fixed storage)
  using PseudoInverse = Eigen::Matrix<T, Eigen::Dynamic, 4, Eigen::ColMajor, kMaxRotors, 4>;  ///< P = B^T (B B^T)^-1, N x 4 (fixed storage)

  /// The paper's X of arm 0.25 m with MixerParams' defaults (what motor_mixer.hpp sets).
  ControlAllocator() noexcept { set_paper_x(T(0.25), T(1.6e-7) / T(1e-5), T(0), T(9.8)); }

  /// Validate and apply a layout; an invalid one leaves the allocator as it was.
  /// Names "<owner>.layout.<field>" (RotorLayout::validate_into).
  ValidationReport set_layout(const RotorLayout<T>& l, const char* owner = "") noexcept {
    ValidationReport r;
    set_layout_into(r, l, owner);
    return r;
  }
  /// As set_layout(), with the issues appended to r; true when applied.
  bool set_layout_into(ValidationReport& r, const RotorLayout<T>& l, const char* owner = "") noexcept {
    const std::size_t before = r.size() + r.dropped();
    l.validate_into(r, owner);
    if (r.size() + r.dropped() != before) return false;
    return apply_layout(l);
  }
  /// Apply a layout the caller has validated; false (nothing usable) if B B^T is singular.
  bool apply_layout(const RotorLayout<T>& l) noexcept {
    n_ = l.count;
    b_.resize(4, n_);
    for (int k = 0; k < n_; ++k) {
      l.column_into(k, &b_(0, k));
      lo_[k] = l.rotors[k].f_min;
      hi_[k] = l.rotors[k].f_max;
    }
    return update_pinv();
  }
  /// The X of motor_mixer.hpp without building a layout (RotorLayout::paper_x's geometry:
  /// motor k at (d/sqrt2)(sx_k, sy_k), spin -1, -1, +1, +1): torque ratio c = k_m / k_f,
  /// equal limits. Arguments are the caller's to check (MotorMixer validates them).
  void set_paper_x(T arm, T c, T f_min, T f_max) noexcept {
    const T a = arm / std::sqrt(T(2));
    static constexpr int kSx[4] = {1, -1, 1, -1}, kSy[4] = {-1, 1, 1, -1}, kSpin[4] = {-1, -1, 1, 1};
    n_ = 4;
    b_.resize(4, 4);
    for (int k = 0; k < 4; ++k) {
      b_(0, k) = T(1);
      b_(1, k) = a * T(kSy[k]);
      b_(2, k) = -(a * T(kSx[k]));
      b_(3, k) = -T(kSpin[k]) * c;
      lo_[k] = f_min;
      hi_[k] = f_max;
    }
    update_pinv();
  }

  /// The number N of motors of the layout in use.
  int count() const noexcept { return n_; }
  /// The effectiveness matrix B (4 x N) of the layout in use.
  const Effectiveness& effectiveness() const noexcept { return b_; }
  /// The allocation P = B^T (B B^T)^-1 (N x 4).
  const PseudoInverse& pseudo_inverse() const noexcept { return p_; }
  /// The lower thrust limit of motor k [N].
  T f_min(int k) const noexcept { return lo_[k]; }
  /// The upper thrust limit of motor k [N].
  T f_max(int k) const noexcept { return hi_[k]; }

  /// Motor thrusts P u, without limits.
  Thrusts to_thrusts(const Vec4& u) const noexcept {
    Thrusts f(n_);
    for (int k = 0; k < n_; ++k) f[k] = p_(k, 0) * u[0] + p_(k, 1) * u[1] + p_(k, 2) * u[2] + p_(k, 3) * u[3];
    return f;
  }
  /// U1..U4 = B f (f of size count()).
  Vec4 to_inputs(const Thrusts& f) const noexcept {
    Vec4 u = Vec4::Zero();
    for (int k = 0; k < n_; ++k)
      for (int i = 0; i < 4; ++i) u[i] += b_(i, k) * f[k];
    return u;
  }

  /// Desaturate U1..U4 in place to what the motors produce (B f); f receives the motor
  /// thrusts (size count()). Returns the kSatU* / kMotorSat flags of the reductions.
  std::uint32_t allocate(Vec4& u, Thrusts& f) const noexcept {
    f.resize(n_);
    T rp[kMaxRotors], yw[kMaxRotors];
    for (int k = 0; k < n_; ++k) {
      rp[k] = p_(k, 1) * u[1] + p_(k, 2) * u[2];
      yw[k] = p_(k, 3) * u[3];
    }
    std::uint32_t fl = 0;
    // 1. roll/pitch: the largest s with an interval of collective that fits s rp (over the
    //    motor pairs; each motor's rp and limits in collective units divided once, not per pair)
    T g[kMaxRotors];
    for (int k = 0; k < n_; ++k) g[k] = rp[k] / p_(k, 0);
    T s = T(1);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j) {
        const T gi = g[i], gj = g[j];
        if (gj > gi) {
          const T room = hi_c_[j] - lo_c_[i];
          if (s * (gj - gi) > room) s = std::max(room, T(0)) / (gj - gi);
        }
      }
    if (s < T(1)) {
      for (int k = 0; k < n_; ++k) rp[k] *= s;
      fl |= flag::kSatU2 | flag::kSatU3 | flag::kMotorSat;
    }
    // 2. collective: clamp into the interval that fits rp
    T cmin = T(0), cmax = T(0);
    for (int k = 0; k < n_; ++k) {
      const T lo = (lo_[k] - rp[k]) / p_(k, 0), hi = (hi_[k] - rp[k]) / p_(k, 0);
      cmin = (k == 0 || lo > cmin) ? lo : cmin;
      cmax = (k == 0 || hi < cmax) ? hi : cmax;
    }
    T c = u[0];
    if (c < cmin || c > cmax) {
      c = sat(c, cmin, cmax);
      fl |= flag::kSatU1 | flag::kMotorSat;
    }
    for (int k = 0; k < n_; ++k) f[k] = rp[k] + c * p_(k, 0);
    // 3. yaw: the largest fraction that fits
    T ky = T(1);
    for (int k = 0; k < n_; ++k) {
      if (yw[k] > T(0) && f[k] + yw[k] > hi_[k]) ky = std::min(ky, (hi_[k] - f[k]) / yw[k]);
      if (yw[k] < T(0) && f[k] + yw[k] < lo_[k]) ky = std::min(ky, (lo_[k] - f[k]) / yw[k]);
    }
    ky = sat(ky, T(0), T(1));
    if (ky < T(1)) fl |= flag::kSatU4 | flag::kMotorSat;
    for (int k = 0; k < n_; ++k) f[k] += ky * yw[k];
    u = to_inputs(f);
    return fl;
  }

  /// Largest collective thrust with zero torques [N].
  T max_thrust() const noexcept {
    T m = T(-1);
    for (int k = 0; k < n_; ++k)
      if (p_(k, 0) > T(0) && (m < T(0) || hi_[k] / p_(k, 0) < m)) m = hi_[k] / p_(k, 0);
    return std::max(m, T(0));
  }
  /// Per-axis torque authority at the hover thrust [N m] (roll, pitch, yaw; see the header).
  Eigen::Matrix<T, 3, 1> authority(T hover_thrust) const noexcept {
    Eigen::Matrix<T, 3, 1> a = Eigen::Matrix<T, 3, 1>::Constant(T(-1));
    for (int k = 0; k < n_; ++k) {
      const T fh = p_(k, 0) * hover_thrust;
      const T room = std::max(std::min(hi_[k] - fh, fh - lo_[k]), T(0));
      for (int j = 0; j < 3; ++j) {
        const T pj = std::abs(p_(k, j + 1));
        if (pj > T(0) && (a[j] < T(0) || room / pj < a[j])) a[j] = room / pj;
      }
    }
    return a.cwiseMax(T(0));
  }
  /// ActuatorLimits from the layout: U1 in [0, max_thrust()], |U2..U4| <= authority(hover),
  /// tilt_max as given; enabled.
  ActuatorLimits<T> actuator_limits(T hover_thrust, T tilt_max = T(1)) const noexcept {
    ActuatorLimits<T> l;
    l.enabled = true;
    l.u1_min = T(0);
    l.u1_max = max_thrust();
    l.torque_max = authority(hover_thrust);
    l.tilt_max = tilt_max;
    return l;
  }

 private:
  /// P = B^T (B B^T)^-1 from b_; false when B B^T is singular. (B B^T)^-1 is formed in
  /// the member g_, not on the stack (scripts/check_stack.sh bounds set_params).
  bool update_pinv() noexcept {
    Eigen::Matrix<T, 4, 4>& g = g_;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        T s = T(0);
        for (int k = 0; k < n_; ++k) s += b_(i, k) * b_(j, k);
        g(i, j) = s;
      }
    if (!RotorLayout<T>::invert_spd4(g)) return false;
    p_.resize(n_, 4);
    for (int k = 0; k < n_; ++k)
      for (int j = 0; j < 4; ++j) {
        T s = T(0);
        for (int i = 0; i < 4; ++i) s += b_(i, k) * g(i, j);
        p_(k, j) = s;
      }
    for (int k = 0; k < n_; ++k) {
      lo_c_[k] = lo_[k] / p_(k, 0);
      hi_c_[k] = hi_[k] / p_(k, 0);
    }
    return true;
  }

  int n_ = 4;
  Effectiveness b_;
  PseudoInverse p_;
  T lo_[kMaxRotors] = {};
  T hi_[kMaxRotors] = {};
  T lo_c_[kMaxRotors] = {};  ///< f_min / P(k, 0): each motor's lower limit in collective units
  T hi_c_[kMaxRotors] = {};  ///< f_max / P(k, 0)
  Eigen::Matrix<T, 4, 4> g_;  ///< (B B^T)^-1 of the layout in use
};

using ControlAllocatord = ControlAllocator<double>;
using ControlAllocatorf = ControlAllocator<float>;

}  // namespace quavctl
