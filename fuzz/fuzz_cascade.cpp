// fuzz/fuzz_cascade.cpp - libFuzzer target for CascadeController::step and set_params.
//
// The input bytes are read as doubles (any bit pattern: NaN, inf, subnormals, huge):
// a parameter perturbation, then a sequence of (state, reference, dt) steps. The
// properties, checked on every step (a violation traps):
//  1. U1..U4 are always finite;
//  2. invalid input (non-finite state, reference or dt, or dt <= 0) gives a fault
//     flag, and the controller's internal state is untouched: the next valid step
//     gives bit for bit the output of a twin controller that never saw the bad step;
//  3. set_params either rejects the parameters (and changes nothing) or accepts them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "quavctl/quavctl.hpp"

namespace {

using namespace quavctl;
using Ctl = CascadeControllerd;
using State = Ctl::State;

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool take(double& v) {
    if (n < sizeof(double)) return false;
    std::memcpy(&v, p, sizeof(double));
    p += sizeof(double);
    n -= sizeof(double);
    return true;
  }
  bool take_byte(std::uint8_t& b) {
    if (n < 1) return false;
    b = *p++;
    --n;
    return true;
  }
};

void require(bool ok) {
  if (!ok) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  CascadeParamsd p;
  std::uint8_t sel = 0;
  double v = 0;
  // parameter perturbation: which field, and its value
  if (in.take_byte(sel) && in.take(v)) {
    switch (sel % 12) {
      case 0: p.asmc.c1 = v; break;
      case 1: p.asmc.r[sel % 3] = v; break;
      case 2: p.arsmc.axis[sel % 3].alpha = v; break;
      case 3: p.arsmc.axis[sel % 3].beta = v; break;
      case 4: p.arsmc.axis[sel % 3].lam = v; break;
      case 5: p.arsmc.e_dot_floor = v; break;
      case 6: p.td.eps = v; break;
      case 7: p.model.inertia[sel % 3] = v; break;
      case 8: p.actuator.enabled = true; p.actuator.tilt_max = v; break;
      case 9: p.mixer.enabled = true; p.mixer.f_max = v; break;
      case 10: p.attitude_law = AttitudeLaw(int(sel / 12) % 3); break;
      default: p.printed = PrintedForms::all_as_printed(); break;
    }
  }
  Ctl a, b;
  const ValidationReport rep = a.set_params(p);
  b.set_params(p);
  if (!rep.ok()) {  // rejected: the controller keeps its defaults
    const CascadeParamsd d;
    require(a.params().asmc.c1 == d.asmc.c1 && a.params().td.eps == d.td.eps &&
            a.params().arsmc.e_dot_floor == d.arsmc.e_dot_floor && a.params().model.inertia == d.model.inertia);
  }

  for (int k = 0; k < 64; ++k) {
    State x;
    Referenced r;
    double dt = 0;
    for (int i = 0; i < 12; ++i)
      if (!in.take(x[i])) return 0;
    double rv[12];
    for (double& e : rv)
      if (!in.take(e)) return 0;
    if (!in.take(dt)) return 0;
    r.p << rv[0], rv[1], rv[2];
    r.v << rv[3], rv[4], rv[5];
    r.a << rv[6], rv[7], rv[8];
    r.psi = rv[9];
    r.psi_dot = rv[10];
    r.psi_ddot = rv[11];
    const bool bad_input = !x.allFinite() || !r.finite() || !(std::isfinite(dt) && dt > 0);
    const auto oa = a.step(x, r, dt);
    require(oa.u.allFinite());
    if (bad_input) {
      require(oa.fault());
      continue;  // b never sees it
    }
    const auto ob = b.step(x, r, dt);
    require(ob.u.allFinite());
    require(std::memcmp(oa.u.data(), ob.u.data(), sizeof(double) * 4) == 0);  // both finite: bit for bit
    require(oa.flags == ob.flags);
  }
  return 0;
}
