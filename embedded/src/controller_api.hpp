// controller_api.hpp - the library calls the firmware makes, one function each, compiled in
// their own translation unit (controller_api.cpp). The mission calls them across that
// boundary so that each call is a real call: the harness times it, measures its stack, and
// the call-graph check starts from these symbols (unmangled: extern "C").
#pragma once

#include <quavctl/quavctl.hpp>

#ifndef QUAV_SCALAR
#define QUAV_SCALAR float
#endif

namespace fw {
using Scalar = QUAV_SCALAR;
using Controller = quavctl::ArsmcCascadeController<Scalar>;  // the flight build: the ARSMC alone (attitude_loop.hpp)
using Params = quavctl::CascadeParams<Scalar>;
using Plant = quavctl::Plant<Scalar>;
using State = Plant::State;
using Input = Plant::Input;
using Output = quavctl::LeanOutput<Scalar>;       // what the flight loop takes: U1..U4, motor thrusts, flags
using FullOutput = quavctl::CascadeOutput<Scalar>;  // the same step with every stage's diagnostics
using Reference = quavctl::Reference<Scalar>;

/// The mission's payload: 2 kg, dropping to 1.5 kg at t = 1.5 s (a released payload).
inline Scalar payload_mass(Scalar t) { return t < Scalar(1.5) ? Scalar(2) : Scalar(1.5); }
}  // namespace fw

extern "C" {
/// The firmware's controllers (static storage in controller_api.cpp, constructed at start-up
/// with the default parameters): 0 flies, 1 runs the paper's configuration beside it.
fw::Controller& quav_controller(unsigned i);
/// CascadeController::step_lean, the flight loop's step: the output the controller holds
/// (valid until its next step), as the library returns it, so no copy of it sits in the
/// step's stack.
const fw::Output& quav_ctl_step(fw::Controller& c, const fw::State& x, const fw::Reference& r, fw::Scalar dt);
/// CascadeController::step: the same step with every stage's diagnostics copied into the output.
const fw::FullOutput& quav_ctl_step_full(fw::Controller& c, const fw::State& x, const fw::Reference& r,
                                         fw::Scalar dt);
/// CascadeController::set_params; returns the report's issue count (stored + dropped).
/// The report lives in this function's frame, as it would at a firmware call site.
unsigned quav_ctl_set_params(fw::Controller& c, const fw::Params& p);
/// Plant::rk4_step over [t, t + dt] with the mission's payload mass and no disturbance.
fw::State quav_plant_rk4(const fw::Plant& plant, const fw::State& x, const fw::Input& u, fw::Scalar t,
                         fw::Scalar dt);
/// An empty call: the timing overhead the other figures are corrected by.
void quav_nop();
/// One libm call of the scalar type, for its cost: 0 sin, 1 cos, 2 pow(x, 0.6), 3 cbrt,
/// 4 atan, 5 fmod(x, 2 pi); any other `which` returns x (the switch's own cost).
fw::Scalar quav_libm(int which, fw::Scalar x);
}
