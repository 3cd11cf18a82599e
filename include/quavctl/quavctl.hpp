// quavctl/quavctl.hpp - umbrella header of the quavctl flight-control library.
// Header-only, C++17, on Eigen 3.4; templated on the scalar (float or double).
#pragma once

#include "quavctl/version.hpp"
#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/vehicle_params.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/tracking_differentiator.hpp"
#include "quavctl/position_asmc.hpp"
#include "quavctl/desired_attitude.hpp"
#include "quavctl/attitude_types.hpp"
#include "quavctl/attitude_arsmc.hpp"
#include "quavctl/memoryless_attitude_law.hpp"
#include "quavctl/attitude_smc.hpp"
#include "quavctl/attitude_bsmc.hpp"
#include "quavctl/actuator_limits.hpp"
#include "quavctl/motor_mixer.hpp"
#include "quavctl/cascade.hpp"
#include "quavctl/frames.hpp"
#include "quavctl/autopilot_interface.hpp"
