// quavctl/sim/sine_series.hpp - f(t) = offset + rate t + sum_k A_k sin(w_k t + phi_k)
// with analytic first and second derivatives.
//
// Every reference trajectory of Section IV (eqs. 50, 52, 54) and the default
// disturbance signals are of this form (cos(a t) = sin(a t + pi/2)).
// Fixed capacity (kMaxTerms), no heap.
#pragma once

#include <cmath>

#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// One term A sin(omega t + phase) of a SineSeries.
template <class T>
struct SineTerm {
  T amp = T(0);    ///< amplitude
  T omega = T(0);  ///< angular frequency [rad/s]
  T phase = T(0);  ///< phase [rad]
};

/// f(t) = offset + rate t + sum_k A_k sin(omega_k t + phase_k), with analytic first and
/// second derivatives: the form of every reference of Section IV and of the default disturbances.
template <class T>
struct SineSeries {
  static constexpr int kMaxTerms = 8;  ///< term capacity
  T offset = T(0);                     ///< constant part of f
  T rate = T(0);  ///< linear drift per second
  SineTerm<T> terms[kMaxTerms] = {};  ///< the sine terms; the first n_terms are used
  int n_terms = 0;                    ///< terms in use

  /// Append a term; returns false (and changes nothing) when full.
  bool add(T amp, T omega, T phase) noexcept {
    if (n_terms >= kMaxTerms) return false;
    terms[n_terms++] = SineTerm<T>{amp, omega, phase};
    return true;
  }

  /// f(t) at time t [s].
  T value(T t) const noexcept {
    T f = offset + rate * t;
    for (int k = 0; k < n_terms; ++k) f += terms[k].amp * std::sin(terms[k].omega * t + terms[k].phase);
    return f;
  }

  /// f, f', f'' at t.
  void eval(T t, T& f, T& fd, T& fdd) const noexcept {
    f = offset + rate * t;
    fd = rate;
    fdd = T(0);
    for (int k = 0; k < n_terms; ++k) {
      const SineTerm<T>& s = terms[k];
      const T arg = s.omega * t + s.phase;
      const T sn = std::sin(arg), cs = std::cos(arg);
      f += s.amp * sn;
      fd += s.amp * s.omega * cs;
      fdd -= s.amp * s.omega * s.omega * sn;
    }
  }

  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix) const noexcept {
    ValidationReport r;
    r.finite_value(prefix, "offset", offset);
    r.finite_value(prefix, "rate", rate);
    if (n_terms < 0 || n_terms > kMaxTerms) r.add(prefix, "n_terms", "[0, 8]", double(n_terms));
    for (int k = 0; k < n_terms && k < kMaxTerms; ++k) {
      if (!(std::isfinite(terms[k].amp) && std::isfinite(terms[k].omega) && std::isfinite(terms[k].phase)))
        r.add_elem(prefix, "terms", k, "finite amp, omega, phase", double(terms[k].amp));
    }
    return r;
  }
};

}  // namespace sim
}  // namespace quavctl
