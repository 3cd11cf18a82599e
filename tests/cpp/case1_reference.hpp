// Paper case 1's reference path, eq. (50), with its analytic derivatives: the one copy the
// controller tests share (the simulator's own is Trajectory<T>::case1()).
#pragma once

#include <quavctl/cascade.hpp>

#include <cmath>

namespace quavctl_test {

/// p_d(t), v_d(t), a_d(t) of eq. (50); psi_d = `psi` (the paper's pi/6 by default).
template <class T>
quavctl::Reference<T> case1_reference(T t, T psi = quavctl::pi_v<T>() / 6) {
  quavctl::Reference<T> r;
  r.p << T(0.2) * std::cos(t / 4), T(0.2) * std::sin(t / 8), T(0.5) + T(0.4) * std::sin(t);
  r.v << -T(0.05) * std::sin(t / 4), T(0.025) * std::cos(t / 8), T(0.4) * std::cos(t);
  r.a << -T(0.0125) * std::cos(t / 4), -T(0.003125) * std::sin(t / 8), -T(0.4) * std::sin(t);
  r.psi = psi;
  return r;
}

}  // namespace quavctl_test
