// quavctl/low_pass.hpp - the first-order low-pass the laws may put on a measurement.
//
//   y(t_k) = y(t_{k-1}) + (1 - exp(-dt / tau)) (x(t_k) - y(t_{k-1})),   y(t_0) = x(t_0)
//
// the exact discretisation of tau y' = x - y for x held over the step: stable and without
// overshoot for any dt > 0, and tau -> 0 gives y = x. Not in the paper: the ASMC's optional
// velocity filter (AsmcParams::vel_filter_tau) and the ARSMC's optional rate filter
// (ArsmcParams::rate_filter_tau) are this filter, each off (tau = 0) by default.
#pragma once

#include <cmath>

namespace quavctl {

/// One step of the first-order low-pass of time constant tau > 0 over dt > 0 from y to x.
template <class T>
inline T low_pass_step(T y, T x, T dt, T tau) noexcept {
  return y + (T(1) - std::exp(-dt / tau)) * (x - y);
}

}  // namespace quavctl
