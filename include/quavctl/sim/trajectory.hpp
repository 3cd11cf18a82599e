// quavctl/sim/trajectory.hpp - analytic reference p_d(t), psi_d(t) with derivatives.
//
// Each coordinate is a SineSeries. Presets: case1() is eq. (50), case2() eq. (52),
// case3() eq. (54); psi_d = pi/6 in all three (Section IV).
#pragma once

#include "quavctl/cascade.hpp"
#include "quavctl/math.hpp"
#include "quavctl/sim/sine_series.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// The analytic reference p_d(t), psi_d(t) of Section IV, one SineSeries per coordinate.
template <class T>
struct Trajectory {
  /// x_d, y_d, z_d [m] (world ENU) and psi_d [rad] as functions of time.
  ///@{
  SineSeries<T> x{}, y{}, z{}, psi{};
  ///@}

  Trajectory() { psi.offset = pi_v<T>() / 6; }

  /// The reference at time t [s], with the analytic velocity and acceleration.
  Reference<T> operator()(T t) const noexcept {
    Reference<T> r;
    x.eval(t, r.p[0], r.v[0], r.a[0]);
    y.eval(t, r.p[1], r.v[1], r.a[1]);
    z.eval(t, r.p[2], r.v[2], r.a[2]);
    psi.eval(t, r.psi, r.psi_dot, r.psi_ddot);
    return r;
  }

  /// Eq. (50): x = cos(t/4)/5, y = sin(t/8)/5, z = 1/2 + 0.4 sin t.
  static Trajectory case1() noexcept {
    Trajectory tr;
    tr.x.add(T(0.2), T(0.25), pi_v<T>() / 2);
    tr.y.add(T(0.2), T(0.125), T(0));
    tr.z.offset = T(0.5);
    tr.z.add(T(0.4), T(1), T(0));
    return tr;
  }
  /// Eq. (52): x = sin(pi t/4)/2, y = sin(pi t/8)/2, z = 1/4.
  static Trajectory case2() noexcept {
    Trajectory tr;
    tr.x.add(T(0.5), pi_v<T>() / 4, T(0));
    tr.y.add(T(0.5), pi_v<T>() / 8, T(0));
    tr.z.offset = T(0.25);
    return tr;
  }
  /// Eq. (54): x = sin(t/2)/2, y = cos(t/2)/2, z = t/2.
  static Trajectory case3() noexcept {
    Trajectory tr;
    tr.x.add(T(0.5), T(0.5), T(0));
    tr.y.add(T(0.5), T(0.5), pi_v<T>() / 2);
    tr.z.rate = T(0.5);
    return tr;
  }

  /// The violated constraints as a report of their own (names "<prefix>.<coordinate>.<field>").
  ValidationReport validate(const char* prefix = "trajectory") const noexcept {
    ValidationReport r;
    r.merge(x.validate("x"), prefix);
    r.merge(y.validate("y"), prefix);
    r.merge(z.validate("z"), prefix);
    r.merge(psi.validate("psi"), prefix);
    return r;
  }
};

}  // namespace sim
}  // namespace quavctl
