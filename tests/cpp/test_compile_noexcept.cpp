// Compiled with -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror: the umbrella
// header and every component instantiate without exceptions or RTTI, in float and double.
// Running it performs one closed-loop step per component and checks the outputs are sane.
#include <quavctl/quavctl.hpp>

#include <cstdio>

template class quavctl::Plant<float>;
template class quavctl::Plant<double>;
template class quavctl::TrackingDifferentiator<float>;
template class quavctl::TrackingDifferentiator<double>;
template class quavctl::PositionAsmc<float>;
template class quavctl::PositionAsmc<double>;
template class quavctl::AttitudeArsmc<float>;
template class quavctl::AttitudeArsmc<double>;
// AttitudeSmc and AttitudeBsmc are aliases of MemorylessAttitudeLaw
template class quavctl::MemorylessAttitudeLaw<float, quavctl::SmcParams<float>, quavctl::SmcLaw<float>>;
template class quavctl::MemorylessAttitudeLaw<double, quavctl::SmcParams<double>, quavctl::SmcLaw<double>>;
template class quavctl::MemorylessAttitudeLaw<float, quavctl::BsmcParams<float>, quavctl::BsmcLaw<float>>;
template class quavctl::MemorylessAttitudeLaw<double, quavctl::BsmcParams<double>, quavctl::BsmcLaw<double>>;
template class quavctl::ActuatorLimits<float>;
template class quavctl::ActuatorLimits<double>;
template class quavctl::MotorMixer<float>;
template class quavctl::MotorMixer<double>;
template class quavctl::ControlAllocator<float>;
template class quavctl::ControlAllocator<double>;
template struct quavctl::RotorLayout<float>;
template struct quavctl::RotorLayout<double>;
template class quavctl::CascadeController<float>;
template class quavctl::CascadeController<double>;

template <class T>
int check() {
  using namespace quavctl;
  CascadeController<T> c;
  if (!c.set_params(CascadeParams<T>{}).ok()) return 1;
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  Reference<T> ref;
  ref.p << T(0), T(0), T(1);
  x[idx::z] = T(1);
  for (int k = 0; k < 100; ++k) {
    const CascadeOutput<T> out = c.step(x, ref, T(1e-3));
    if (out.fault()) return 2;
    x = plant.rk4_step(x, out.u, T(2), Plant<T>::Disturbance::Zero(), T(1e-3));
  }
  if (!x.allFinite()) return 3;
  const T mg = T(2) * T(9.8);
  const CascadeOutput<T> out = c.step(x, ref, T(1e-3));
  if (!(out.u[0] > T(0.99) * mg && out.u[0] < T(1.01) * mg)) return 4;
  x[idx::phi] = std::numeric_limits<T>::quiet_NaN();
  if (!c.step(x, ref, T(1e-3)).fault()) return 5;
  TrackingDifferentiator<T> td;
  td.step(T(1), T(1e-3));
  PositionAsmc<T> asmc;
  AttitudeArsmc<T> arsmc;
  AttitudeSmc<T> smc;
  AttitudeBsmc<T> bsmc;
  x.setZero();
  if (asmc.step(x, PositionReference<T>{}, T(1e-3)).flags & flag::kFaultMask) return 6;
  if (arsmc.step(x, AttitudeReference<T>{}, T(1e-3)).flags & flag::kFaultMask) return 7;
  if (smc.step(x, AttitudeReference<T>{}, T(1e-3)).flags & flag::kFaultMask) return 8;
  if (bsmc.step(x, AttitudeReference<T>{}, T(1e-3)).flags & flag::kFaultMask) return 9;
  return 0;
}

int main() {
  const int f = check<float>();
  const int d = check<double>();
  std::printf("quavctl %s without exceptions/RTTI: float %s, double %s\n", QUAVCTL_VERSION_STRING,
              f == 0 ? "ok" : "FAIL", d == 0 ? "ok" : "FAIL");
  return (f == 0 && d == 0) ? 0 : 1 + 10 * f + 100 * d;
}
