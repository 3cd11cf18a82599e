// quavctl/sim/measurement.hpp - what the controller sees: the state of a sensor point
// off the centre of mass, with seeded Gaussian noise, delayed, and corrected back to
// the CoM with the offset the autopilot was told.
//
// The paper assumes perfect, instantaneous measurement at the CoM and names input delay
// as future work (Section V). In order, per controller period:
//  1. the sensor point: the true CoM state moved to `sensor_offset` r (body FLU, from the
//     CoM): p_s = p + R r, v_s = v + R (w x r) (sensor_offset.hpp); angles, rates unchanged;
//     `offset_channels` (a diagnostic, default both) moves only the position (1) or only the
//     velocity (2), to break one of the two paths the offset closes through the controller
//     (docs/vehicles.md, "The untold offset's limit cycle");
//  2. noise per group (position, velocity, angles, rates) with its own standard deviation;
//     the generator is a portable splitmix64 with Box-Muller, so a seed gives the same
//     noise on every platform;
//  3. the delay: `delay` whole controller periods, or `delay_s` seconds (any length up to
//     kMaxDelay periods: between two stored periods the state is interpolated linearly,
//     so 5 ms at 500 Hz is 2.5 periods); a fixed-capacity ring buffer;
//  4. the correction an autopilot applies when told its sensor's position (PX4's
//     EKF2_IMU_POS_*): p = p_s - R r_c, v = v_s - R (w x r_c) with r_c = `offset_correction`
//     (zero: the autopilot assumes the sensor is at the CoM).
// With every field zero the controller sees the true state (bit for bit).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/plant.hpp"
#include "quavctl/sensor_offset.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// The sensor model: offset of the sensor point, noise per group, delay, and the offset
/// the autopilot corrects for (header comment). All zero: the true state.
template <class T>
struct MeasurementParams {
  static constexpr int kMaxDelay = 64;  ///< longest delay, in controller periods
  T pos_std = T(0);    ///< [m]
  T vel_std = T(0);    ///< [m/s]
  T att_std = T(0);    ///< [rad]
  T rate_std = T(0);   ///< [rad/s]
  std::uint64_t seed = 1;  ///< seed of the noise generator (NormalRng)
  int delay = 0;       ///< controller periods, [0, kMaxDelay]
  T delay_s = T(0);    ///< [s], instead of `delay` (at most kMaxDelay controller periods)
  Eigen::Matrix<T, 3, 1> sensor_offset = Eigen::Matrix<T, 3, 1>::Zero();      ///< sensor point from the CoM, body FLU [m]
  Eigen::Matrix<T, 3, 1> offset_correction = Eigen::Matrix<T, 3, 1>::Zero();  ///< the offset the autopilot subtracts [m]
  /// Which of the sensor point's quantities `sensor_offset` moves: 1 the position, 2 the
  /// velocity, 3 both (the physical sensor); a diagnostic that breaks one path of the loop.
  int offset_channels = 3;

  /// The delay in controller periods of length dt_c (fractional with delay_s).
  T delay_periods(T dt_c) const noexcept { return delay_s > T(0) ? delay_s / dt_c : T(delay); }

  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "measurement") const noexcept {
    ValidationReport r;
    r.nonnegative(prefix, "delay_s", delay_s);
    if (delay_s > T(0) && delay != 0) r.add(prefix, "delay_s", "0 when delay (periods) is set", double(delay_s));
    r.finite_each(prefix, "sensor_offset", sensor_offset);
    r.finite_each(prefix, "offset_correction", offset_correction);
    r.nonnegative(prefix, "pos_std", pos_std);
    r.nonnegative(prefix, "vel_std", vel_std);
    r.nonnegative(prefix, "att_std", att_std);
    r.nonnegative(prefix, "rate_std", rate_std);
    if (delay < 0 || delay > kMaxDelay) r.add(prefix, "delay", "[0, 64]", double(delay));
    if (offset_channels < 1 || offset_channels > 3)
      r.add(prefix, "offset_channels", "{1 position, 2 velocity, 3 both}", double(offset_channels));
    return r;
  }
};

/// Portable seeded normal variates (splitmix64 + Box-Muller).
class NormalRng {
 public:
  /// A generator started from `seed` (the same sequence on every platform).
  explicit NormalRng(std::uint64_t seed) noexcept : s_(seed) {}
  /// The next standard normal variate (mean 0, variance 1).
  double operator()() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0;
    while (u1 <= 0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 6.283185307179586 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double uniform() noexcept {  // [0, 1)
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * (1.0 / 9007199254740992.0);
  }
  std::uint64_t s_;
  double spare_ = 0;
  bool has_spare_ = false;
};

/// What the controller sees each period: the true CoM state moved to the sensor point,
/// noisy, delayed and corrected back to the CoM (MeasurementParams).
template <class T>
class Measurement {
 public:
  using State = typename Plant<T>::State;  ///< the 12 states of eq. (4) (layout quavctl::idx)

  /// p: the sensor model; dt_c: the controller period [s], which turns delay_s into periods
  /// (clamped to [0, kMaxDelay] periods: SimConfig::validate() rejects a longer one).
  explicit Measurement(const MeasurementParams<T>& p, T dt_c = T(1)) noexcept : p_(p), rng_(p.seed) {
    T d = p.delay_periods(dt_c);
    if (!(d >= T(0))) d = T(0);
    if (d > T(MeasurementParams<T>::kMaxDelay)) d = T(MeasurementParams<T>::kMaxDelay);
    whole_ = int(std::floor(d));
    frac_ = d - T(whole_);
    len_ = whole_ + (frac_ > T(0) ? 2 : 1);
    offset_ = !p.sensor_offset.isZero(T(0));
    correct_ = !p.offset_correction.isZero(T(0));
  }

  /// Push the true state of this controller period; returns the measurement the
  /// controller sees (of the sensor point, noisy, delayed, corrected; the first state
  /// until the delay line is filled).
  State operator()(const State& truth) noexcept {
    State m = offset_ ? sensor_state_from_com<T>(truth, p_.sensor_offset) : truth;
    if (offset_ && !(p_.offset_channels & 1)) m.template segment<3>(0) = truth.template segment<3>(0);
    if (offset_ && !(p_.offset_channels & 2)) m.template segment<3>(3) = truth.template segment<3>(3);
    const T sd[4] = {p_.pos_std, p_.vel_std, p_.att_std, p_.rate_std};
    for (int g = 0; g < 4; ++g)
      if (sd[g] > T(0))
        for (int i = 0; i < 3; ++i) m[3 * g + i] += sd[g] * T(rng_());
    if (len_ > 1) m = delayed(m);
    return correct_ ? com_state_from_sensor<T>(m, p_.offset_correction) : m;
  }

 private:
  State delayed(const State& m) noexcept {
    if (count_ == 0)
      for (int k = 0; k < len_; ++k) buf_[k] = m;
    buf_[head_] = m;  // the newest entry
    ++count_;
    const auto ago = [&](int n) -> const State& { return buf_[(head_ - n + len_) % len_]; };
    const State out = frac_ > T(0) ? State((T(1) - frac_) * ago(whole_) + frac_ * ago(whole_ + 1)) : ago(whole_);
    head_ = (head_ + 1) % len_;
    return out;
  }

  MeasurementParams<T> p_;
  NormalRng rng_;
  State buf_[MeasurementParams<T>::kMaxDelay + 2];
  int whole_ = 0, len_ = 1, head_ = 0;
  T frac_ = T(0);
  bool offset_ = false, correct_ = false;
  long count_ = 0;
};

}  // namespace sim
}  // namespace quavctl
