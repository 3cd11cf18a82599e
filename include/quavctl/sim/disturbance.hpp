// quavctl/sim/disturbance.hpp - the disturbances Delta_j of eq. (4), one SineSeries per
// channel (x, y, z in m/s^2; phi, theta, psi in rad/s^2), times a scale factor.
//
// The paper's Fig. 3 is not available; sines() and bias_sines() are the project's
// defaults (docs/scenarios.md). A band-limited random disturbance is a SineSeries
// with random frequencies and phases, built by the Python harness from a seed.
#pragma once

#include <Eigen/Core>

#include "quavctl/math.hpp"
#include "quavctl/sim/sine_series.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// The disturbances Delta_j of eq. (4), one SineSeries per channel times a common scale.
template <class T>
struct Disturbance {
  using Vec6 = Eigen::Matrix<T, 6, 1>;  ///< Delta_x, _y, _z [m/s^2], Delta_phi, _theta, _psi [rad/s^2]
  SineSeries<T> channel[6] = {};  ///< x, y, z, phi, theta, psi
  T scale = T(1);                 ///< factor on every channel (0 turns the disturbance off)

  /// The six disturbances at time t [s]: scale times each channel's series.
  Vec6 operator()(T t) const noexcept {
    Vec6 d;
    for (int j = 0; j < 6; ++j) d[j] = scale * channel[j].value(t);
    return d;
  }

  /// Default: two sines per channel.
  static Disturbance sines() noexcept {
    const T pi = pi_v<T>();
    Disturbance d;
    d.channel[0].add(T(0.2), T(0.5), T(0));
    d.channel[0].add(T(0.1), T(2.1), T(0.3));
    d.channel[1].add(T(0.2), T(0.7), pi / 2);
    d.channel[1].add(T(0.1), T(1.9), T(1.1));
    d.channel[2].add(T(0.3), T(0.9), T(0));
    d.channel[2].add(T(0.1), T(3.1), T(0.7));
    d.channel[3].add(T(0.5), T(1.3), T(0));
    d.channel[3].add(T(0.2), T(4.7), T(0.2));
    d.channel[4].add(T(0.5), T(1.1), pi / 2);
    d.channel[4].add(T(0.2), T(5.3), T(0.4));
    d.channel[5].add(T(0.3), T(0.9), T(0));
    d.channel[5].add(T(0.1), T(3.7), T(0.9));
    return d;
  }

  /// sines() at half amplitude plus constant biases (+0.1, -0.1, +0.2, +0.2, -0.2, +0.1).
  static Disturbance bias_sines() noexcept {
    Disturbance d = sines();
    const T bias[6] = {T(0.1), T(-0.1), T(0.2), T(0.2), T(-0.2), T(0.1)};
    for (int j = 0; j < 6; ++j) {
      d.channel[j].offset = bias[j];
      for (int k = 0; k < d.channel[j].n_terms; ++k) d.channel[j].terms[k].amp /= T(2);
    }
    return d;
  }

  /// No disturbance: every channel empty (zero).
  static Disturbance none() noexcept { return Disturbance{}; }

  /// The violated constraints of every channel and of scale (names "<prefix>.<channel>.<field>", "<prefix>.scale").
  ValidationReport validate(const char* prefix = "disturbance") const noexcept {
    static const char* names[6] = {"x", "y", "z", "phi", "theta", "psi"};
    ValidationReport r;
    for (int j = 0; j < 6; ++j) r.merge(channel[j].validate(names[j]), prefix);
    r.finite_value(prefix, "scale", scale);
    return r;
  }
};

}  // namespace sim
}  // namespace quavctl
