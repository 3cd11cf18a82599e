// Minimal autopilot-style loop on quavctl: a 1 kHz controller task and a 10 kHz plant.
//
// The plant (eq. 4) integrates with RK4 at 10 kHz; every 10 plant steps the
// controller samples the state, computes U1..U4 and holds them (zero-order hold),
// as a flight controller's rate-monotonic loop would. The mission is the paper's
// case 1 (trajectory eq. 50, load eq. 49: 2 kg -> 1 kg between 5 s and 25 s).
// Built twice, with the scalar AUTOPILOT_SCALAR = float and = double.
//
// Exit status: 0 when the run stays finite, fault-free, and the tracking error stays
// below these thresholds; 1 otherwise: max |p - p_d| after 5 s below 0.25 m (the mass
// ramp alone costs ~0.2 m of z lag with Table 2's gains; measured 0.177 m), final
// |p - p_d| below 0.20 m (measured 0.11 m), max |phi|, |theta| below 0.1 rad (measured
// 0.006 rad), final |psi - psi_d| below 0.01 rad.
// Rate: 1 kHz. At 500 Hz the loop stays bounded but the roll loop limit-cycles while
// the yaw settles (measured max tilt 0.14 rad, max |p - p_d| 0.34 m): pass
// -DAUTOPILOT_CONTROL_HZ=500 to see it (the thresholds then fail).
#include <quavctl/quavctl.hpp>

#include <cmath>
#include <cstdio>

#ifndef AUTOPILOT_SCALAR
#define AUTOPILOT_SCALAR double
#endif
#ifndef AUTOPILOT_CONTROL_HZ
#define AUTOPILOT_CONTROL_HZ 1000
#endif

namespace {

template <class T>
quavctl::Reference<T> mission(T t) {
  quavctl::Reference<T> r;
  r.p << T(0.2) * std::cos(t / 4), T(0.2) * std::sin(t / 8), T(0.5) + T(0.4) * std::sin(t);
  r.v << -T(0.05) * std::sin(t / 4), T(0.025) * std::cos(t / 8), T(0.4) * std::cos(t);
  r.a << -T(0.0125) * std::cos(t / 4), -T(0.003125) * std::sin(t / 8), -T(0.4) * std::sin(t);
  r.psi = quavctl::pi_v<T>() / 6;
  return r;
}

template <class T>
T payload_mass(T t) {
  return t < T(5) ? T(2) : (t < T(25) ? T(2) - T(0.05) * (t - T(5)) : T(1));
}

template <class T>
int fly(const char* name) {
  using Plant = quavctl::Plant<T>;
  constexpr int kPlantHz = 10000, kControlHz = AUTOPILOT_CONTROL_HZ, kRatio = kPlantHz / kControlHz;
  constexpr double kDuration = 30.0;
  const T dt_plant = T(1) / T(kPlantHz), dt_ctl = T(1) / T(kControlHz);

  quavctl::CascadeController<T> controller;
  const quavctl::ValidationReport rep = controller.set_params(quavctl::CascadeParams<T>{});
  if (!rep.ok()) {
    for (std::size_t i = 0; i < rep.size(); ++i) std::printf("bad parameter %s: %g not in %s\n", rep[i].field, rep[i].value, rep[i].range);
    return 1;
  }
  Plant plant;
  typename Plant::State x = Plant::State::Zero();
  x.template segment<3>(quavctl::idx::pos) = mission(T(0)).p;
  typename Plant::Input u = Plant::Input::Zero();

  long faults = 0;
  double max_err_after5 = 0, max_tilt = 0;
  const long steps = long(kDuration * kPlantHz + 0.5);
  for (long k = 0; k < steps; ++k) {
    const T t = T(double(k) / kPlantHz);
    if (k % kRatio == 0) {  // controller task
      const quavctl::CascadeOutput<T> out = controller.step(x, mission(t), dt_ctl);
      if (out.fault()) ++faults;
      u = out.u;
    }
    x = plant.rk4_step(x, u, t, dt_plant, [](T tt, T& m, typename Plant::Disturbance& d) {
      m = payload_mass(tt);
      d.setZero();
    });
    if (!x.allFinite()) {
      std::printf("[%s] state not finite at t = %.4f s\n", name, double(t));
      return 1;
    }
    const double tn = double(k + 1) / kPlantHz;
    const double err = double((x.template segment<3>(quavctl::idx::pos) - mission(T(tn)).p).norm());
    if (tn > 5.0 && err > max_err_after5) max_err_after5 = err;
    max_tilt = std::fmax(max_tilt, std::fmax(std::fabs(double(x[quavctl::idx::phi])), std::fabs(double(x[quavctl::idx::theta]))));
  }
  const quavctl::Reference<T> end = mission(T(kDuration));
  const auto e = (x.template segment<3>(quavctl::idx::pos) - end.p).eval();
  const double final_err = double(e.norm());
  const double psi_err = std::fabs(double(quavctl::wrap_pi(x[quavctl::idx::psi] - end.psi)));
  std::printf("[%s] %d Hz control, %d Hz plant, %.0f s: final error x %+.4f y %+.4f z %+.4f m (|e| %.4f), "
              "psi %.2e rad; max |e| after 5 s %.4f m, max tilt %.4f rad, m_hat %.3f kg, faults %ld\n",
              name, kControlHz, kPlantHz, kDuration, double(e[0]), double(e[1]), double(e[2]), final_err, psi_err,
              max_err_after5, max_tilt, double(controller.m_hat()), faults);
  const bool ok = faults == 0 && max_err_after5 < 0.25 && final_err < 0.20 && max_tilt < 0.1 && psi_err < 0.01;
  std::printf("[%s] %s\n", name, ok ? "PASS" : "FAIL: tracking error above threshold");
  return ok ? 0 : 1;
}

}  // namespace

#define AUTOPILOT_STR2(x) #x
#define AUTOPILOT_STR(x) AUTOPILOT_STR2(x)

int main() { return fly<AUTOPILOT_SCALAR>(AUTOPILOT_STR(AUTOPILOT_SCALAR)); }
