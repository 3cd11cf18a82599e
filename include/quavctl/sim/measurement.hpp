// quavctl/sim/measurement.hpp - what the controller sees: the true state with seeded
// Gaussian noise, delayed by a whole number of controller periods.
//
// The paper assumes perfect, instantaneous measurement and names input delay as
// future work (Section V). Noise is added per group (position, velocity, angles,
// rates) with its own standard deviation; the generator is a portable splitmix64
// with Box-Muller, so a seed gives the same noise on every platform. The delay is
// a fixed-capacity ring buffer (at most kMaxDelay controller periods).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/plant.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

template <class T>
struct MeasurementParams {
  static constexpr int kMaxDelay = 64;
  T pos_std = T(0);    ///< [m]
  T vel_std = T(0);    ///< [m/s]
  T att_std = T(0);    ///< [rad]
  T rate_std = T(0);   ///< [rad/s]
  std::uint64_t seed = 1;
  int delay = 0;       ///< controller periods, [0, kMaxDelay]

  ValidationReport validate(const char* prefix = "measurement") const noexcept {
    ValidationReport r;
    r.nonnegative(prefix, "pos_std", pos_std);
    r.nonnegative(prefix, "vel_std", vel_std);
    r.nonnegative(prefix, "att_std", att_std);
    r.nonnegative(prefix, "rate_std", rate_std);
    if (delay < 0 || delay > kMaxDelay) r.add(prefix, "delay", "[0, 64]", double(delay));
    return r;
  }
};

/// Portable seeded normal variates (splitmix64 + Box-Muller).
class NormalRng {
 public:
  explicit NormalRng(std::uint64_t seed) noexcept : s_(seed) {}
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

template <class T>
class Measurement {
 public:
  using State = typename Plant<T>::State;

  explicit Measurement(const MeasurementParams<T>& p) noexcept : p_(p), rng_(p.seed) {}

  /// Push the true state of this controller period; returns the measurement the
  /// controller sees (noisy, `delay` periods old; the first state until filled).
  State operator()(const State& truth) noexcept {
    State m = truth;
    const T sd[4] = {p_.pos_std, p_.vel_std, p_.att_std, p_.rate_std};
    for (int g = 0; g < 4; ++g)
      if (sd[g] > T(0))
        for (int i = 0; i < 3; ++i) m[3 * g + i] += sd[g] * T(rng_());
    if (p_.delay == 0) return m;
    if (count_ == 0)
      for (int k = 0; k <= p_.delay; ++k) buf_[k] = m;
    buf_[head_] = m;
    head_ = (head_ + 1) % (p_.delay + 1);
    ++count_;
    return buf_[head_];  // the oldest entry: `delay` pushes ago
  }

 private:
  MeasurementParams<T> p_;
  NormalRng rng_;
  State buf_[MeasurementParams<T>::kMaxDelay + 1];
  int head_ = 0;
  long count_ = 0;
};

}  // namespace sim
}  // namespace quavctl
