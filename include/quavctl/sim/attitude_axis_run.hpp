// quavctl/sim/attitude_axis_run.hpp - the single-axis closed loop of the bounds checks:
// the ARSMC (attitude_arsmc.hpp) on one axis of eq. (6) through the plant of eq. (4).
//
// A verification loop, not flight code: it exists so that the finite-time checks of
// eqs. (10), (16), (19)-(20) and (32) (python/quav_harness/bounds, docs/bounds.md) can run
// ~1e6 controller steps without a Python call per step. Per step k, t = k dt:
//   1. out = ctl.step(x, ref, dt), ref.angle[axis] = target, every other angle, all rates
//      and accelerations zero (the attitude reference is constant);
//   2. if out.flags has a fault bit (flag::kFaultMask) the run stops: nothing of step k
//      is recorded, AxisRunResult says which step and which flags;
//   3. row k is recorded (the values the controller saw at step k, see AxisRunBuffers);
//   4. x = plant.rk4_step(x, (m g, torque), m, d, dt): the torque held over dt (zero-order
//      hold), U1 = m g with the plant's own mass and gravity, d = 0 except
//      d[3 + axis] = Delta_i(k), sampled once per step (constant over the RK4 stages).
// The state starts at rest at 0. The caller configures and resets the controller (sigma
// is then seated by eq. (13) on the first step) and provides every output buffer, so
// nothing here allocates or throws; bad arguments are reported by AxisRunSpec::validate()
// and by AxisRunResult::status.
#pragma once

#include <cmath>
#include <cstdint>

#include "quavctl/attitude_arsmc.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/math.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// What to run: axis, constant target, step, number of steps and the disturbance Delta_i.
template <class T>
struct AxisRunSpec {
  int axis = 0;                     ///< 0 phi, 1 theta, 2 psi
  T target = T(0);                  ///< constant reference angle of that axis [rad]
  T dt = T(1e-4);                   ///< controller and plant step [s]
  long steps = 0;                   ///< n >= 1 steps (rows)
  const T* disturbance = nullptr;   ///< Delta_i [rad/s^2]: n_disturbance values
  long n_disturbance = 0;           ///< 1 (constant) or steps (one value per step)

  /// Every violated constraint (names as given, e.g. "dt", "disturbance[3]"); checks the
  /// disturbance values too (finite), which costs one pass over them.
  ValidationReport validate(const char* prefix = "") const noexcept {
    ValidationReport r;
    if (!(axis >= 0 && axis <= 2)) r.add(prefix, "axis", "{0, 1, 2}", double(axis));
    if (!is_finite(target)) r.add(prefix, "target", "(-inf, inf)", double(target));
    r.positive(prefix, "dt", dt);
    if (steps < 1) r.add(prefix, "steps", "[1, inf)", double(steps));
    if (disturbance == nullptr || !(n_disturbance == 1 || n_disturbance == steps)) {
      r.add(prefix, "len(disturbance)", "1 or steps", double(n_disturbance));
    } else {
      for (long k = 0; k < n_disturbance; ++k)
        if (!is_finite(disturbance[k])) {
          r.add_elem(prefix, "disturbance", k < 999 ? int(k) : 999, "(-inf, inf)", double(disturbance[k]));
          break;
        }
    }
    return r;
  }
};

/// Caller-provided columns, each of `steps` values (b_hat: 3 per step, row-major b0, b1, b2);
/// a null pointer skips that column. Row k holds what the controller saw at step k.
template <class T>
struct AxisRunBuffers {
  T* t = nullptr;             ///< k dt [s]
  T* e = nullptr;             ///< e of (8)
  T* e_dot = nullptr;         ///< e_dot of (8)
  T* eps = nullptr;           ///< eps of (9)
  T* s = nullptr;             ///< s of (11)
  T* sigma = nullptr;         ///< sigma of (12) used in the step
  T* torque = nullptr;        ///< U of (21) on the axis [N m], held over [t, t + dt)
  T* disturbance = nullptr;   ///< Delta_i applied over [t, t + dt) [rad/s^2]
  T* floor_active = nullptr;  ///< 1 where |e_dot| < delta (flag kEdotFloor* of the axis), else 0
  T* b_hat = nullptr;         ///< (steps, 3): b0_hat, b1_hat, b2_hat used in the step (20)
};

enum class AxisRunStatus : int {
  kOk = 0,         ///< every step recorded
  kBadSpec = 1,    ///< AxisRunSpec::validate() failed: nothing run
  kFault = 2,      ///< the controller rejected step fault_step (fault_flags): rows [0, fault_step) recorded
};

/// What a single-axis run did: how it ended, how many rows it recorded, the flags it saw.
template <class T>
struct AxisRunResult {
  AxisRunStatus status = AxisRunStatus::kOk;  ///< how the run ended (kFault: see fault_step, fault_flags)
  long rows = 0;                    ///< rows recorded
  long fault_step = -1;             ///< the rejected step (kFault), else -1
  std::uint32_t fault_flags = 0;    ///< that step's flags (kFault)
  std::uint32_t flags_seen = 0;     ///< OR of the flags of every recorded step
  T other_axes_max_abs_e = T(0);    ///< max |e| over the recorded steps of the two axes at zero reference
  /// True when the run completed every step (status kOk).
  bool ok() const noexcept { return status == AxisRunStatus::kOk; }
};

/// Run `spec.steps` steps of the closed loop described at the top of this file.
template <class T>
AxisRunResult<T> run_attitude_axis(AttitudeArsmc<T>& ctl, const Plant<T>& plant, const AxisRunSpec<T>& spec,
                                   const AxisRunBuffers<T>& out) noexcept {
  AxisRunResult<T> res;
  if (!spec.validate().ok()) {
    res.status = AxisRunStatus::kBadSpec;
    return res;
  }
  using State = typename Plant<T>::State;
  using Input = typename Plant<T>::Input;
  using Dist = typename Plant<T>::Disturbance;
  const int ax = spec.axis;
  const int o1 = ax == 0 ? 1 : 0, o2 = ax == 2 ? 1 : 2;  // the other two axes
  const T mass = plant.params().mass;
  State x = State::Zero();
  AttitudeReference<T> ref;
  ref.angle[ax] = spec.target;
  Input u = Input::Zero();
  u[0] = mass * plant.params().gravity;
  Dist d = Dist::Zero();
  const std::uint32_t floor_bit = flag::kEdotFloorPhi << ax;
  const bool constant = spec.n_disturbance == 1;
  for (long k = 0; k < spec.steps; ++k) {
    const T t = T(k) * spec.dt;
    const AttitudeOutput<T> o = ctl.step(x, ref, spec.dt);
    if (o.flags & flag::kFaultMask) {
      res.status = AxisRunStatus::kFault;
      res.fault_step = k;
      res.fault_flags = o.flags;
      return res;
    }
    const T dk = spec.disturbance[constant ? 0 : k];
    if (out.t) out.t[k] = t;
    if (out.e) out.e[k] = o.e[ax];
    if (out.e_dot) out.e_dot[k] = o.e_dot[ax];
    if (out.eps) out.eps[k] = o.eps[ax];
    if (out.s) out.s[k] = o.s[ax];
    if (out.sigma) out.sigma[k] = o.sigma[ax];
    if (out.torque) out.torque[k] = o.torque[ax];
    if (out.disturbance) out.disturbance[k] = dk;
    if (out.floor_active) out.floor_active[k] = (o.flags & floor_bit) ? T(1) : T(0);
    if (out.b_hat)
      for (int j = 0; j < 3; ++j) out.b_hat[3 * k + j] = o.b_hat(ax, j);
    const T other = std::abs(o.e[o1]) > std::abs(o.e[o2]) ? std::abs(o.e[o1]) : std::abs(o.e[o2]);
    if (other > res.other_axes_max_abs_e) res.other_axes_max_abs_e = other;
    res.flags_seen |= o.flags;
    res.rows = k + 1;
    u.template tail<3>() = o.torque;
    d[3 + ax] = dk;
    x = plant.rk4_step(x, u, mass, d, spec.dt);
  }
  return res;
}

}  // namespace sim
}  // namespace quavctl
