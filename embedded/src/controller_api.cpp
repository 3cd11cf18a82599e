// controller_api.cpp - see controller_api.hpp.
#include "controller_api.hpp"

namespace {
fw::Controller g_controllers[2];
}

extern "C" {

fw::Controller& quav_controller(unsigned i) { return g_controllers[i & 1u]; }

const fw::Output& quav_ctl_step(fw::Controller& c, const fw::State& x, const fw::Reference& r, fw::Scalar dt) {
  return c.step_lean(x, r, dt);
}

const fw::FullOutput& quav_ctl_step_full(fw::Controller& c, const fw::State& x, const fw::Reference& r,
                                         fw::Scalar dt) {
  return c.step(x, r, dt);
}

unsigned quav_ctl_set_params(fw::Controller& c, const fw::Params& p) {
  const quavctl::ValidationReport rep = c.set_params(p);
  return unsigned(rep.size() + rep.dropped());
}

fw::State quav_plant_rk4(const fw::Plant& plant, const fw::State& x, const fw::Input& u, fw::Scalar t,
                         fw::Scalar dt) {
  return plant.rk4_step(x, u, t, dt, [](fw::Scalar tt, fw::Scalar& m, fw::Plant::Disturbance& d) {
    m = fw::payload_mass(tt);
    d.setZero();
  });
}

void quav_nop() { __asm__ volatile("" ::: "memory"); }

fw::Scalar quav_libm(int which, fw::Scalar x) {
  switch (which) {
    case 0: return std::sin(x);
    case 1: return std::cos(x);
    case 2: return std::pow(x, fw::Scalar(0.6));
    case 3: return std::cbrt(x);
    case 4: return std::atan(x);
    case 5: return std::fmod(x, fw::Scalar(2) * quavctl::pi_v<fw::Scalar>());
    default: return x;
  }
}

}  // extern "C"
