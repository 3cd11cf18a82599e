// Why the TD keeps its 4-stage RK4 (issue 25, item 2): eq. (5) integrated by the shipped
// TrackingDifferentiator (RK4) and by the cheaper discretisations that were candidates,
// driven with v = 0.1 sin(2t) for 30 s (as the table of docs/robustness.md): the fitted
// amplitude of x3 over t in [10, 30] s (ideal 0.4), the RMS of x3 about that fit, and the
// RMS error of the step mean (x2's increment / dt, what the cascade feeds forward by
// default, TdParams::step_mean_accel) against the true -0.4 sin(2t) at mid-step.
//   build/benchmarks/td_schemes            (eps = 0.04 s; docs/embedded.md quotes it)
// Schemes: rk4 (the library), rk3 (Kutta, 3 stages), heun (RK2, 2 stages), semi-implicit
// Euler (1 stage: x3, then x2 with the new x3, then x1), semi-implicit with the z3 damping
// term implicit (1 stage; the scalar equation w + 4h sig^(3/5)(w) = r solved by Newton in
// u = sig^(1/5)(w)). All in double.
#include <quavctl/tracking_differentiator.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace {

using quavctl::sig;

struct Td {
  enum Scheme { kRk4, kRk3, kHeun, kSemiImplicit, kImplicitDamping } scheme;
  double eps;
  double x1 = 0, x2 = 0, x3 = 0, mean = 0;
  quavctl::TrackingDifferentiatord lib;
  Td(Scheme s, double e) : scheme(s), eps(e) {
    quavctl::TdParamsd p;
    p.eps = e;
    lib.set_params(p);
    lib.reset(0.0);
  }
  double k1() const { return 4 * std::pow(2.0, 0.6); }
  double f(double a, double b, double c, double v) const {
    return (-k1() * std::cbrt(a - v + sig(eps * b, 9.0 / 7)) - 4 * sig(eps * eps * c, 0.6)) / (eps * eps * eps);
  }
  static double solve_damped(double r, double c) {  // w + c sig^0.6(w) = r
    if (r == 0) return 0;
    const double ar = std::abs(r);
    double u = std::min(std::pow(ar, 0.2), std::cbrt(ar / c));
    for (int i = 0; i < 8; ++i) {
      const double u2 = u * u;
      u -= (u2 * u2 * u + c * u2 * u - ar) / (5 * u2 * u2 + 3 * c * u2);
    }
    return (r > 0 ? 1 : -1) * u * u * u * u * u;
  }
  void step(double v, double dt) {
    const double b0 = x2;
    switch (scheme) {
      case kRk4:
        lib.step(v, dt);
        x1 = lib.value(), x2 = lib.rate(), x3 = lib.accel(), mean = lib.mean_accel();
        return;
      case kRk3: {
        const double a0 = x1, c0 = x3, h = dt / 2;
        const double d1 = f(a0, b0, c0, v);
        const double a1 = a0 + h * b0, b1 = b0 + h * c0, c1 = c0 + h * d1, d2 = f(a1, b1, c1, v);
        const double a2 = a0 + dt * (-b0 + 2 * b1), b2 = b0 + dt * (-c0 + 2 * c1), c2 = c0 + dt * (-d1 + 2 * d2);
        const double d3 = f(a2, b2, c2, v);
        x1 = a0 + dt / 6 * (b0 + 4 * b1 + b2), x2 = b0 + dt / 6 * (c0 + 4 * c1 + c2), x3 = c0 + dt / 6 * (d1 + 4 * d2 + d3);
        break;
      }
      case kHeun: {
        const double a0 = x1, c0 = x3, d1 = f(a0, b0, c0, v);
        const double a1 = a0 + dt * b0, b1 = b0 + dt * c0, c1 = c0 + dt * d1, d2 = f(a1, b1, c1, v);
        x1 = a0 + dt / 2 * (b0 + b1), x2 = b0 + dt / 2 * (c0 + c1), x3 = c0 + dt / 2 * (d1 + d2);
        break;
      }
      case kSemiImplicit:
        x3 += dt * f(x1, x2, x3, v), x2 += dt * x3, x1 += dt * x2;
        break;
      case kImplicitDamping: {
        const double e2 = eps * eps, h = dt / eps;
        const double r = e2 * x3 - h * k1() * std::cbrt(x1 - v + sig(eps * x2, 9.0 / 7));
        x3 = solve_damped(r, 4 * h) / e2, x2 += dt * x3, x1 += dt * x2;
        break;
      }
    }
    mean = (x2 - b0) / dt;
  }
};

void row(Td::Scheme s, const char* name, double eps, double dt) {
  const int n = int(30 / dt + 0.5);
  double ss = 0, cc = 0, sa = 0, ca = 0;
  Td a(s, eps);
  for (int k = 0; k < n; ++k) {
    const double t = (k + 1) * dt;
    a.step(0.1 * std::sin(2 * (k * dt)), dt);
    if (t < 10) continue;
    const double sn = std::sin(2 * t), cs = std::cos(2 * t);
    sa += sn * a.x3, ca += cs * a.x3, ss += sn * sn, cc += cs * cs;
  }
  const double A = sa / ss, B = ca / cc;
  double res = 0, mres = 0;
  int m = 0;
  Td b(s, eps);
  for (int k = 0; k < n; ++k) {
    const double t = (k + 1) * dt;
    b.step(0.1 * std::sin(2 * (k * dt)), dt);
    if (t < 10) continue;
    const double fit = A * std::sin(2 * t) + B * std::cos(2 * t), ideal = -0.4 * std::sin(2 * (t - dt / 2));
    res += (b.x3 - fit) * (b.x3 - fit), mres += (b.mean - ideal) * (b.mean - ideal), ++m;
  }
  std::printf("| %s | %g | %.4f | %.3f | %.4f | %.4f |\n", name, dt, dt / eps, std::hypot(A, B), std::sqrt(res / m),
              std::sqrt(mres / m));
}

}  // namespace

int main() {
  const double eps = 0.04;
  std::printf("| scheme | dt [s] | dt/eps | x3 fitted amplitude (ideal 0.4) | x3 residual RMS | step-mean RMS error |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  const struct {
    Td::Scheme s;
    const char* name;
  } schemes[] = {{Td::kRk4, "RK4 (4 stages, shipped)"}, {Td::kRk3, "RK3 (3 stages)"}, {Td::kHeun, "Heun (2 stages)"},
                 {Td::kSemiImplicit, "semi-implicit Euler (1)"}, {Td::kImplicitDamping, "semi-implicit, implicit z3 damping (1)"}};
  for (const auto& sc : schemes)
    for (double dt : {1e-4, 4e-4, 1e-3, 2e-3}) row(sc.s, sc.name, eps, dt);
  return 0;
}
