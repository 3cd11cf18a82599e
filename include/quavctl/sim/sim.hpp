// quavctl/sim/sim.hpp - umbrella header of the closed-loop simulator (not flight code:
// it allocates its result buffer per run).
#pragma once

#include "quavctl/sim/attitude_axis_run.hpp"
#include "quavctl/sim/disturbance.hpp"
#include "quavctl/sim/mass_profile.hpp"
#include "quavctl/sim/measurement.hpp"
#include "quavctl/sim/rigid_body.hpp"
#include "quavctl/sim/simulator.hpp"
#include "quavctl/sim/sine_series.hpp"
#include "quavctl/sim/trajectory.hpp"
