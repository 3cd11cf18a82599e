// quavctl/flags.hpp - diagnostic and fault flags reported by every step().
#pragma once

#include <cmath>
#include <cstdint>
#include "quavctl/math.hpp"

namespace quavctl {

/// Bit flags in the `flags` field of every controller output.
namespace flag {
constexpr std::uint32_t kNonFiniteState = 1u << 0;      ///< state had NaN/inf: step rejected
constexpr std::uint32_t kNonFiniteReference = 1u << 1;  ///< reference had NaN/inf: step rejected
constexpr std::uint32_t kBadDt = 1u << 2;               ///< dt <= 0, > dt_max or not finite: step rejected
constexpr std::uint32_t kUzGuard = 1u << 3;             ///< eq. (3): U_z below uz_min, raised to it
constexpr std::uint32_t kEdotFloorPhi = 1u << 4;        ///< |e_dot| < delta: floor of eqs. (18)-(19) active
constexpr std::uint32_t kEdotFloorTheta = 1u << 5;      ///< as kEdotFloorPhi, pitch axis
constexpr std::uint32_t kEdotFloorPsi = 1u << 6;        ///< as kEdotFloorPhi, yaw axis
constexpr std::uint32_t kNonFiniteOutput = 1u << 7;     ///< a law produced NaN/inf: safe output sent
constexpr std::uint32_t kSatU1 = 1u << 8;               ///< collective thrust limited
constexpr std::uint32_t kSatU2 = 1u << 9;               ///< roll torque limited
constexpr std::uint32_t kSatU3 = 1u << 10;              ///< pitch torque limited
constexpr std::uint32_t kSatU4 = 1u << 11;              ///< yaw torque limited
constexpr std::uint32_t kTiltLimit = 1u << 12;          ///< commanded phi_d or theta_d limited
constexpr std::uint32_t kAdaptClamp = 1u << 13;         ///< an adaptive estimate hit its projection bound
constexpr std::uint32_t kMotorSat = 1u << 14;           ///< a motor thrust hit its limit in the mixer
constexpr std::uint32_t kEulerSingular = 1u << 15;      ///< |theta| beyond EulerGuard::theta_max (frames.hpp); reported, not a fault
constexpr std::uint32_t kVelLimit = 1u << 16;           ///< PID baseline: velocity setpoint limited
constexpr std::uint32_t kRateLimit = 1u << 17;          ///< PID baseline: body-rate setpoint limited
constexpr std::uint32_t kInvalidLimits = 1u << 18;      ///< normalized_setpoint: limits or battery scale invalid (validate() names them)
constexpr std::uint32_t kSatMask = kSatU1 | kSatU2 | kSatU3 | kSatU4;  ///< any of the channel limits kSatU1..kSatU4
/// Any flag that means the step was rejected and the safe output was returned.
constexpr std::uint32_t kFaultMask = kNonFiniteState | kNonFiniteReference | kBadDt | kNonFiniteOutput;
}  // namespace flag

/// Fault flags for a step's inputs: a state with all_finite(), a reference with
/// finite(), and the step dt (finite and > 0). Zero means the inputs are usable.
template <class State, class Reference, class T>
inline std::uint32_t input_faults(const State& x, const Reference& ref, T dt) noexcept {
  std::uint32_t f = 0;
  if (!all_finite(x)) f |= flag::kNonFiniteState;
  if (!ref.finite()) f |= flag::kNonFiniteReference;
  if (!(is_finite(dt) && dt > T(0))) f |= flag::kBadDt;
  return f;
}

}  // namespace quavctl
