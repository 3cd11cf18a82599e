// quavctl/cascade.hpp - the cascaded controller of Fig. 1: reference -> TD -> ASMC
// -> desired attitude (eq. 3) -> TD -> attitude loop -> U1..U4.
//
// The cascade is the two tasks of split_rate.hpp stepped in sequence at one rate, plus the
// optional motor mixer; it only wires them and passes the saturation back:
//   PositionTask: position reference (analytic derivatives, or through a TD when
//     td_on_position) -> PositionAsmc (36)-(40), (48) : U_x, U_y, U_z
//     -> desired_attitude (3), measured psi, tilt limit, thrust limit : phi_d, theta_d, U1
//   AttitudeTask: a TD per commanded angle (5) : (angle, rate, accel) references
//     (psi_d from the reference, or through a TD when td_on_yaw; the TD's input is
//     unwrapped, so a +-pi wrap of psi_d does not reach it as a 2 pi step)
//     -> attitude law: ARSMC (9)-(21), or the comparison SMC / backstepping SMC
//     (attitude_loop.hpp: the template parameter Loop; SelectableAttitudeLoop picks one
//     at run time, ArsmcAttitudeLoop stores only the ARSMC: ArsmcCascadeController)
//     -> torque limits : U2, U3, U4
//   then the motor mixer (when enabled), whose saturation flags go back to both tasks.
// TDs follow "use, then advance": the reference used at time t is the TD state at
// t, and the TD then integrates its input over [t, t + dt]. A TD starts at its
// input's first value with zero derivatives. The attitude TDs take the commanded
// angles after the tilt limit (phi_d computed with the limited theta_d).
// output() computes the command (U1..U4 and every diagnostic) without advancing any
// state, update() then advances them; step() = output() + update(). output_lean() and
// step_lean() are the same step for a flight loop: U1..U4, motor thrusts and flags
// (LeanOutput) without copying every stage's diagnostics into the output (the tasks keep
// them: position_task().last(), attitude_task().last()). The inputs are checked once per
// step (by the position task; the attitude task takes them as checked), constants are
// folded at set_params, and only the TDs in use advance.
// Beyond the paper (Section V leaves saturation to future work): a tilt limit on
// phi_d, theta_d; collective-thrust and torque limits; an X-configuration motor
// mixer with per-motor limits (motor_mixer.hpp); and anti-windup: while U1 is
// limited or the tilt limit binds, the ASMC estimates move at `windup_scale` of
// their rate; while an axis torque is limited, that axis's b_hat does, and its
// sigma is re-seated by eq. (13) (s = 0 through the current state) instead of
// integrating (12), so the recursive surface does not wind up. update(AutopilotStatus)
// adds the allocator's saturation to the internal limits' and freezes every estimate
// while landed or disarmed (split_rate.hpp).
// All limits are off by default (the paper's unlimited actuator).
// Each step computes every stage first and commits internal states (TDs, ASMC
// estimates, sigma, b_hat) only when the whole output is finite.
// Faults: a non-finite state or reference, or dt <= 0 or > dt_max, returns the safe output
// (U1 = m_hat g, within the thrust limits; zero torques) with the fault flags and
// leaves every internal state as it was; so does a step whose laws overflow.
// output()'s state_flags (ControllerState::flags of autopilot_interface.hpp) reach the
// output's flags: kEulerSingular is reported, a fault bit rejects the step.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "quavctl/actuator_limits.hpp"
#include "quavctl/attitude_arsmc.hpp"
#include "quavctl/attitude_bsmc.hpp"
#include "quavctl/attitude_loop.hpp"
#include "quavctl/attitude_smc.hpp"
#include "quavctl/attitude_types.hpp"
#include "quavctl/desired_attitude.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/in_place.hpp"
#include "quavctl/motor_mixer.hpp"
#include "quavctl/state.hpp"
#include "quavctl/position_asmc.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/split_rate.hpp"
#include "quavctl/tracking_differentiator.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"
#include "quavctl/math.hpp"

namespace quavctl {

/// Everything the cascade of Fig. 1 is configured with: the nominal model, the gains of each
/// loop, the TDs, the printed-form switches, the attitude law and the limits beyond the paper.
template <class T>
struct CascadeParams {
  VehicleParams<T> model{};   ///< the vehicle the controller assumes (nominal)
  AsmcParams<T> asmc{};       ///< position loop gains, eqs. (35)-(48) and Table 2
  ArsmcParams<T> arsmc{};     ///< ARSMC attitude gains, eqs. (8)-(21) and Table 2
  SmcParams<T> smc{};         ///< gains of the comparison SMC (attitude_smc.hpp)
  BsmcParams<T> bsmc{};       ///< gains of the comparison backstepping SMC (attitude_bsmc.hpp)
  TdParams<T> td{};           ///< tracking differentiators of eq. (5), one per commanded angle
  PrintedForms printed{};     ///< all false: the consistent forms
  AttitudeLaw attitude_law = AttitudeLaw::kArsmc;  ///< the law that closes the attitude loop (SelectableAttitudeLoop)
  bool td_on_position = false;  ///< derive p_d's derivatives with TDs instead of taking them
  bool td_on_yaw = false;       ///< derive psi_d's derivatives with a TD
  T uz_min = T(0);              ///< floor of the commanded vertical force U_z [N] (>= 0; 0: 0.05 model.mass, 0.1 N at 2 kg)
  ActuatorLimits<T> actuator{}; ///< thrust, torque and tilt limits (off by default)
  MixerParams<T> mixer{};       ///< motor mixing with per-motor limits (off by default)
  T windup_scale = T(0);        ///< adaptation rate factor while saturated, in [0, 1] (0 freezes)
  T dt_max = T(0.1);            ///< longest accepted step [s]; a longer dt, or one above td.eps / 4 (td_dt_max), is a fault (kBadDt)

  /// Append the violated constraints to r; names are relative to CascadeParams
  /// ("asmc.c1", "uz_min"), under `prefix` when it is not empty ("controller.asmc.c1").
  /// One report for the whole tree: the stack holds one name buffer, no nested reports.
  void validate_into(ValidationReport& r, const char* prefix = "") const noexcept {
    char b[ParamIssue::kNameLen];
    model.validate_into(r, ValidationReport::join(b, prefix, "model"));
    asmc.validate_into(r, ValidationReport::join(b, prefix, "asmc"));
    asmc.validate_with_model_into(r, model, b);
    arsmc.validate_into(r, ValidationReport::join(b, prefix, "arsmc"));
    smc.validate_into(r, ValidationReport::join(b, prefix, "smc"));
    bsmc.validate_into(r, ValidationReport::join(b, prefix, "bsmc"));
    td.validate_into(r, ValidationReport::join(b, prefix, "td"));
    printed.validate_into(r, ValidationReport::join(b, prefix, "printed"));
    if (!(is_finite(uz_min) && uz_min >= T(0))) r.add(prefix, "uz_min", "[0, inf) (0: 0.05 model.mass)", double(uz_min));
    actuator.validate_into(r, ValidationReport::join(b, prefix, "actuator"));
    mixer.validate_into(r, ValidationReport::join(b, prefix, "mixer"));
    r.positive(prefix, "dt_max", dt_max);
    if (!(windup_scale >= T(0) && windup_scale <= T(1))) r.add(prefix, "windup_scale", "[0, 1]", double(windup_scale));
    const int law = int(attitude_law);
    if (law < 0 || law > 2) r.add(prefix, "attitude_law", "{0 arsmc, 1 smc, 2 bsmc}", double(law));
  }
  /// The violated constraints as a report of their own (names as validate_into()).
  ValidationReport validate() const noexcept {
    ValidationReport r;
    validate_into(r);
    return r;
  }
  /// The U_z floor in use: uz_min, or 0.05 model.mass [N] when it is 0.
  T uz_floor() const noexcept { return uz_min > T(0) ? uz_min : T(0.05) * model.mass; }
  /// These parameters with every "relative to the vehicle" default filled in from model.mass
  /// (AsmcParams::for_vehicle(), uz_floor()): what a controller runs with and reports.
  CascadeParams<T> resolved() const noexcept {
    CascadeParams<T> c = *this;
    c.resolve_in_place();
    return c;
  }
  /// resolved() without a copy of the whole tree (a set_params() frame stays small: the
  /// mixer's layout alone is most of a CascadeParams).
  void resolve_in_place() noexcept {
    const T uz = uz_floor();
    asmc.resolve_for(model);
    uz_min = uz;
  }
};

/// One step of the cascade as a flight loop needs it: the command and the flags, without the
/// diagnostics (output_lean(), step_lean()). The diagnostics of the same step stay available
/// through position_task().last() and attitude_task().last().
template <class T>
struct LeanOutput {
  using Vec4 = Eigen::Matrix<T, 4, 1>;   ///< U1 [N], U2..U4 [N m]
  Vec4 u = Vec4::Zero();                 ///< U1 [N], U2, U3, U4 [N m]
  RotorVector<T> motor_thrust = RotorVector<T>::Zero(4);  ///< per-motor thrusts [N] (size N) when the mixer is enabled
  std::uint32_t flags = 0;               ///< OR of every stage's flags (quavctl::flag)
  /// True when the step was rejected and the safe output returned (flag::kFaultMask).
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// One step of the cascade: the command U1..U4 and every stage's diagnostics.
template <class T>
struct CascadeOutput {
  using Vec4 = Eigen::Matrix<T, 4, 1>;   ///< U1 [N], U2..U4 [N m]
  Vec4 u = Vec4::Zero();                 ///< U1 [N], U2, U3, U4 [N m]
  PositionReference<T> position_ref{};   ///< position reference used (TD outputs if td_on_position)
  AsmcOutput<T> position{};              ///< s_x,s_y,s_z, U_x,U_y,U_z, m_hat, Delta_hat
  DesiredAttitude<T> command{};          ///< eq. (3): commanded phi_d, theta_d and U1
  AttitudeReference<T> attitude_ref{};   ///< TD outputs the attitude law tracked
  AttitudeOutput<T> attitude{};          ///< e, e_dot, eps, s, sigma, b_hat
  Vec4 u_unlimited = Vec4::Zero();       ///< U1..U4 before limits and mixing
  RotorVector<T> motor_thrust = RotorVector<T>::Zero(4);  ///< per-motor thrusts [N] (size N) when the mixer is enabled
  std::uint32_t flags = 0;               ///< OR of every stage's flags (quavctl::flag)
  /// True when the step was rejected and the safe output returned (flag::kFaultMask).
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// The cascade. `Loop` is the attitude law (attitude_loop.hpp): by default any of the three,
/// chosen by CascadeParams::attitude_law; ArsmcAttitudeLoop<T> stores only the ARSMC.
template <class T, class Loop = SelectableAttitudeLoop<T>>
class CascadeController {
 public:
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< 3-vector in the scalar T
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1..U4 vector

  /// The default parameters (Tables 1 and 2): every member starts as set_params() with
  /// CascadeParams<T>{} leaves it (tests/cpp/test_cascade.cpp checks it), so construction
  /// holds no report or parameter copy on the caller's stack.
  CascadeController() noexcept { p_.resolve_in_place(); }

  /// Validate and apply; invalid parameters leave the controller as it was.
  ValidationReport set_params(const CascadeParams<T>& p) noexcept {
    ValidationReport r;
    set_params_into(r, p);
    return r;
  }
  /// As set_params(), with the issues appended to r: the whole call holds no report of its
  /// own (the caller's may be static), so its stack stays small (scripts/check_stack.sh).
  bool set_params_into(ValidationReport& r, const CascadeParams<T>& p) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    validate_attitude_law<Loop>(r, p.attitude_law);
    if (r.size() + r.dropped() != before) return false;
    apply(p, r);
    return true;
  }
  /// The parameters in use: the "relative to the vehicle" defaults filled in (resolved()).
  const CascadeParams<T>& params() const noexcept { return p_; }

  /// Back to the initial estimates; TDs and sigma re-initialize on the next step.
  void reset() noexcept {
    pos_.reset();
    att_.reset();
    pending_ = false;
  }
  /// Re-arm: the TDs and sigma re-initialize on the next step; m_hat, Delta_hat and b_hat
  /// are kept (the vehicle is the one that flew).
  void rearm() noexcept {
    pos_.rearm();
    att_.rearm();
    pending_ = false;
  }
  /// m_hat := m (PositionTask::seed_mass); from a hover thrust [N]: seed_hover_thrust().
  std::uint32_t seed_mass(T m) noexcept { return pos_.seed_mass(m); }
  /// m_hat from a hover thrust [N]: m_hat = thrust / g (PositionTask::seed_hover_thrust).
  std::uint32_t seed_hover_thrust(T thrust) noexcept { return pos_.seed_hover_thrust(thrust); }

  /// The ASMC's mass estimate m_hat [kg] of (38).
  T m_hat() const noexcept { return pos_.m_hat(); }
  /// The ASMC's disturbance estimates Delta_hat_x, _y, _z of (38) [N].
  const Vec3& delta_hat() const noexcept { return pos_.delta_hat(); }
  /// The outer task: reference -> ASMC -> eq. (3) -> tilt and thrust limits.
  const PositionTask<T>& position_task() const noexcept { return pos_; }
  /// The inner task: attitude TDs -> attitude law -> torque limits.
  const AttitudeTask<T, Loop>& attitude_task() const noexcept { return att_; }

  /// The command for this step: U1..U4 and every diagnostic, before any internal state
  /// advances (what an autopilot writes to the motors first). Changes no internal state;
  /// update() then advances the states with what this call computed. The reference stays
  /// valid until the next call of output(), step() or set_params(). `state_flags`: the
  /// flags of the state conversion (ControllerState::flags), OR-ed into the output's.
  /// output_lean() plus a copy of every stage's diagnostics: the same U1..U4 and flags.
  const CascadeOutput<T>& output(const State& x, const Reference<T>& ref, T dt,
                                 std::uint32_t state_flags = 0) noexcept {
    const LeanOutput<T>& c = output_lean(x, ref, dt, state_flags);
    CascadeOutput<T>& out = out_;
    if (input_fault_) {
      reset_in_place(out);
    } else {
      const PositionTaskOutput<T>& po = pos_.out_;
      const AttitudeTaskOutput<T>& ao = att_.out_;
      out.position_ref = po.position_ref;
      out.position = po.position;
      out.command = po.desired;
      out.attitude_ref = ao.attitude_ref;
      out.attitude = ao.attitude;
      out.u_unlimited = ao.u_unlimited;
      out.u_unlimited[0] = po.desired.u1;
    }
    mirror(out, c);
    return out;
  }

  /// The command for this step without the diagnostics (LeanOutput: U1..U4, the motor
  /// thrusts, the flags): what a flight loop needs, with no copy of the stages' outputs.
  /// Otherwise as output(); update() follows it the same way.
  const LeanOutput<T>& output_lean(const State& x, const Reference<T>& ref, T dt,
                                   std::uint32_t state_flags = 0) noexcept {
    pending_ = false;
    LeanOutput<T>& c = lean_;
    const PositionTaskOutput<T>& po = pos_.output(x, ref, dt);  // the one input check of the step
    const std::uint32_t in_flags = (po.flags & (flag::kNonFiniteState | flag::kNonFiniteReference | flag::kBadDt)) |
                                   (state_flags & flag::kFaultMask);
    input_fault_ = in_flags != 0;
    if (input_fault_) {
      c.flags = in_flags | state_flags;
      return safe(c);
    }
    att_.accept(po.command);
    const AttitudeTaskOutput<T>& ao = att_.compute(x, po.command, dt, true);  // x, dt checked; the command is finite

    // limits (applied by the tasks) and mixing
    c.u = ao.u;
    std::uint32_t sat_flags = 0;
    if (p_.mixer.enabled) sat_flags |= mixer_.mix(c.u, c.motor_thrust);
    c.flags = po.flags | ao.flags | sat_flags | state_flags;
    if (!all_finite(c.u) || c.fault()) {
      c.flags |= flag::kNonFiniteOutput;
      return safe(c);
    }
    pending_ = true;
    pending_sat_ = sat_flags;
    return c;
  }

  /// Advance every internal state (TDs, ASMC estimates with anti-windup, sigma, b_hat)
  /// over the dt of the last output() or output_lean(), with what it computed; once per
  /// output. When a TD's next state would not be finite nothing advances and
  /// kNonFiniteOutput is returned (step() then sends the safe output). Returns the flags the
  /// update added (also OR-ed into the last output's flags); 0 with nothing pending.
  /// `status`: the allocator's saturation and the landed / disarmed freeze (split_rate.hpp).
  std::uint32_t update(const AutopilotStatus& status = {}) noexcept {
    if (!pending_) return 0;
    pending_ = false;
    // the TDs' next states must be finite; then commit everything at once
    const bool pos_ok = pos_.prepare();
    const bool att_ok = att_.prepare();
    if (!(pos_ok && att_ok)) {
      pos_.pending_ = att_.pending_ = false;
      lean_.flags |= flag::kNonFiniteOutput;
      out_.flags |= flag::kNonFiniteOutput;
      return flag::kNonFiniteOutput;
    }
    AutopilotStatus s = status;
    s.saturation |= pending_sat_;  // the mixer's, passed back to both tasks
    const std::uint32_t fl = pos_.commit(s) | att_.commit(s);
    lean_.flags |= fl;
    out_.flags |= fl;
    return fl;
  }

  /// output() then update(): one full control step. A step whose TD update would
  /// overflow returns the safe output with kNonFiniteOutput and advances nothing.
  const CascadeOutput<T>& step(const State& x, const Reference<T>& ref, T dt) noexcept {
    return step(x, ref, dt, AutopilotStatus{});
  }
  /// step() with the autopilot's status and the state conversion's flags.
  const CascadeOutput<T>& step(const State& x, const Reference<T>& ref, T dt, const AutopilotStatus& status,
                               std::uint32_t state_flags = 0) noexcept {
    output(x, ref, dt, state_flags);
    if (update(status) & flag::kNonFiniteOutput) mirror(out_, safe(lean_));
    return out_;
  }
  /// output_lean() then update(): step() without the diagnostics, the same U1..U4 and flags.
  const LeanOutput<T>& step_lean(const State& x, const Reference<T>& ref, T dt, const AutopilotStatus& status = {},
                                 std::uint32_t state_flags = 0) noexcept {
    output_lean(x, ref, dt, state_flags);
    if (update(status) & flag::kNonFiniteOutput) safe(lean_);
    return lean_;
  }

 private:
  /// p is valid (checked by the caller); the components check their parts again into r,
  /// which therefore stays as it was.
  QUAVCTL_LAYOUT_NOINLINE void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {
    p_ = p;
    p_.resolve_in_place();
    pos_.apply(p, r);
    att_.apply(p, r);
    mixer_.apply(p.mixer, p.model.arm_length);  // validated with p (CascadeParams::validate_into)
    reset_in_place(out_);
    reset_in_place(lean_);
    reset();
  }

  /// Hover thrust from the current mass estimate, zero torques, through the same
  /// limits and mixer as a normal output.
  LeanOutput<T>& safe(LeanOutput<T>& c) const noexcept {
    c.u << hover_unlimited(), T(0), T(0), T(0);
    p_.actuator.apply(c.u);
    if (p_.mixer.enabled) mixer_.mix(c.u, c.motor_thrust);
    return c;
  }
  /// The safe output's thrust before the limits: m_hat g [N].
  T hover_unlimited() const noexcept { return pos_.m_hat() * p_.model.gravity; }
  /// The full output's command fields from the lean one. A faulted output is the safe one
  /// (every path to safe() sets a fault bit, no other does), whose U before its limits is the
  /// hover thrust and zero torques.
  void mirror(CascadeOutput<T>& out, const LeanOutput<T>& c) const noexcept {
    out.u = c.u;
    out.motor_thrust = c.motor_thrust;
    out.flags = c.flags;
    if (c.fault()) {
      out.u_unlimited.setZero();
      out.u_unlimited[0] = hover_unlimited();
    }
  }

  CascadeParams<T> p_{};  ///< resolved in the constructor, in place: no parameter temporary on its stack
  PositionTask<T> pos_{};
  AttitudeTask<T, Loop> att_{};
  MotorMixer<T> mixer_{};
  CascadeOutput<T> out_{};  ///< the last output()
  LeanOutput<T> lean_{};    ///< the last output_lean(), or output()'s command
  std::uint32_t pending_sat_ = 0;
  bool pending_ = false;
  bool input_fault_ = false;  ///< the last output rejected its inputs (its diagnostics are zero)
};

using LeanOutputd = LeanOutput<double>;
using LeanOutputf = LeanOutput<float>;
using CascadeParamsd = CascadeParams<double>;
using CascadeParamsf = CascadeParams<float>;
using CascadeControllerd = CascadeController<double>;
using CascadeControllerf = CascadeController<float>;
/// The cascade with the ARSMC only (no comparison laws stored): the flight build's.
template <class T>
using ArsmcCascadeController = CascadeController<T, ArsmcAttitudeLoop<T>>;
using ArsmcCascadeControllerd = ArsmcCascadeController<double>;
using ArsmcCascadeControllerf = ArsmcCascadeController<float>;
using Referenced = Reference<double>;
using Referencef = Reference<float>;

}  // namespace quavctl
