// quavctl/cascade.hpp - the cascaded controller of Fig. 1: reference -> TD -> ASMC
// -> desired attitude (eq. 3) -> TD -> attitude loop -> U1..U4.
//
// One object integrates every internal state (TDs of eq. 5, the ASMC estimates of
// eq. 38, sigma of eq. 12 and b_hat of eq. 20) over the dt given to step().
// Signal flow, one way:
//   position reference (analytic derivatives, or through a TD when td_on_position)
//   -> PositionAsmc (36)-(40), (48)            : U_x, U_y, U_z
//   -> desired_attitude (3), measured psi      : phi_d, theta_d, U1
//   -> a TD per commanded angle (5)            : (angle, rate, accel) references
//      (psi_d from the reference, or through a TD when td_on_yaw; the TD's input is
//      unwrapped, so a +-pi wrap of psi_d does not reach it as a 2 pi step)
//   -> attitude law: ARSMC (9)-(21), or the comparison SMC / backstepping SMC
//      (attitude_loop.hpp: the template parameter Loop; SelectableAttitudeLoop picks one
//      at run time, ArsmcAttitudeLoop stores only the ARSMC: ArsmcCascadeController)
//   -> U2, U3, U4.
// TDs follow "use, then advance": the reference used at time t is the TD state at
// t, and the TD then integrates its input over [t, t + dt]. A TD starts at its
// input's first value with zero derivatives. The attitude TDs take the commanded
// angles after the tilt limit (phi_d computed with the limited theta_d).
// output() computes the command (U1..U4 and every diagnostic) without advancing any
// state, update() then advances them; step() = output() + update(). The inputs are
// checked once per step, constants are folded at set_params, and only the TDs in use
// advance.
// Beyond the paper (Section V leaves saturation to future work): a tilt limit on
// phi_d, theta_d; collective-thrust and torque limits; an X-configuration motor
// mixer with per-motor limits (motor_mixer.hpp); and anti-windup: while U1 is
// limited or the tilt limit binds, the ASMC estimates move at `windup_scale` of
// their rate; while an axis torque is limited, that axis's b_hat does, and its
// sigma is re-seated by eq. (13) (s = 0 through the current state) instead of
// integrating (12), so the recursive surface does not wind up.
// All limits are off by default (the paper's unlimited actuator).
// Each step computes every stage first and commits internal states (TDs, ASMC
// estimates, sigma, b_hat) only when the whole output is finite.
// Faults: a non-finite state or reference, or dt <= 0 or > dt_max, returns the safe output
// (U1 = m_hat g, within the thrust limits; zero torques) with the fault flags and
// leaves every internal state as it was; so does a step whose laws overflow.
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
#include "quavctl/tracking_differentiator.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"
#include "quavctl/math.hpp"

namespace quavctl {

template <class T>
struct CascadeParams {
  VehicleParams<T> model{};   ///< the vehicle the controller assumes (nominal)
  AsmcParams<T> asmc{};
  ArsmcParams<T> arsmc{};
  SmcParams<T> smc{};
  BsmcParams<T> bsmc{};
  TdParams<T> td{};
  PrintedForms printed{};     ///< all false: the consistent forms
  AttitudeLaw attitude_law = AttitudeLaw::kArsmc;
  bool td_on_position = false;  ///< derive p_d's derivatives with TDs instead of taking them
  bool td_on_yaw = false;       ///< derive psi_d's derivatives with a TD
  T uz_min = T(0.1);            ///< floor of the commanded vertical force U_z [N] (> 0)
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
    asmc.validate_with_gravity_into(r, model.gravity, b);
    arsmc.validate_into(r, ValidationReport::join(b, prefix, "arsmc"));
    smc.validate_into(r, ValidationReport::join(b, prefix, "smc"));
    bsmc.validate_into(r, ValidationReport::join(b, prefix, "bsmc"));
    td.validate_into(r, ValidationReport::join(b, prefix, "td"));
    printed.validate_into(r, ValidationReport::join(b, prefix, "printed"));
    r.positive(prefix, "uz_min", uz_min);
    actuator.validate_into(r, ValidationReport::join(b, prefix, "actuator"));
    mixer.validate_into(r, ValidationReport::join(b, prefix, "mixer"));
    r.positive(prefix, "dt_max", dt_max);
    if (!(windup_scale >= T(0) && windup_scale <= T(1))) r.add(prefix, "windup_scale", "[0, 1]", double(windup_scale));
    const int law = int(attitude_law);
    if (law < 0 || law > 2) r.add(prefix, "attitude_law", "{0 arsmc, 1 smc, 2 bsmc}", double(law));
  }
  ValidationReport validate() const noexcept {
    ValidationReport r;
    validate_into(r);
    return r;
  }
};

/// Position and yaw reference with derivatives (position loop input).
template <class T>
struct Reference {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  T psi = T(0), psi_dot = T(0), psi_ddot = T(0);
  bool finite() const noexcept {
    return all_finite(p) && all_finite(v) && all_finite(a) && is_finite(psi) && is_finite(psi_dot) &&
           is_finite(psi_ddot);
  }
};

template <class T>
struct CascadeOutput {
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  Vec4 u = Vec4::Zero();                 ///< U1 [N], U2, U3, U4 [N m]
  PositionReference<T> position_ref{};   ///< position reference used (TD outputs if td_on_position)
  AsmcOutput<T> position{};              ///< s_x,s_y,s_z, U_x,U_y,U_z, m_hat, Delta_hat
  DesiredAttitude<T> command{};          ///< eq. (3): commanded phi_d, theta_d and U1
  AttitudeReference<T> attitude_ref{};   ///< TD outputs the attitude law tracked
  AttitudeOutput<T> attitude{};          ///< e, e_dot, eps, s, sigma, b_hat
  Vec4 u_unlimited = Vec4::Zero();       ///< U1..U4 before limits and mixing
  Vec4 motor_thrust = Vec4::Zero();      ///< per-motor thrusts [N] when the mixer is enabled
  std::uint32_t flags = 0;               ///< OR of every stage's flags (quavctl::flag)
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// The cascade. `Loop` is the attitude law (attitude_loop.hpp): by default any of the three,
/// chosen by CascadeParams::attitude_law; ArsmcAttitudeLoop<T> stores only the ARSMC.
template <class T, class Loop = SelectableAttitudeLoop<T>>
class CascadeController {
 public:
  using State = StateVector<T>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;

  /// The default parameters (Tables 1 and 2): every member starts as set_params() with
  /// CascadeParams<T>{} leaves it (tests/cpp/test_cascade.cpp checks it), so construction
  /// holds no report or parameter copy on the caller's stack.
  CascadeController() noexcept = default;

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
  const CascadeParams<T>& params() const noexcept { return p_; }

  /// Back to the initial estimates; TDs and sigma re-initialize on the next step.
  void reset() noexcept {
    asmc_.reset();
    loop_.reset();
    for (auto& td : td_pos_) td.reset();
    for (auto& td : td_att_) td.reset();
    pending_ = false;
  }

  T m_hat() const noexcept { return asmc_.m_hat(); }

  /// The command for this step: U1..U4 and every diagnostic, before any internal state
  /// advances (what an autopilot writes to the motors first). Changes no internal state;
  /// update() then advances the states with what this call computed. The reference stays
  /// valid until the next call of output(), step() or set_params().
  const CascadeOutput<T>& output(const State& x, const Reference<T>& ref, T dt) noexcept {
    pending_ = false;
    CascadeOutput<T>& out = out_;
    std::uint32_t in_flags = input_faults(x, ref, dt);  // the one input check of the step
    if (!(dt <= p_.dt_max && dt <= td_dt_max(p_.td.eps))) in_flags |= flag::kBadDt;  // and the TD's bound
    if (in_flags) {
      reset_in_place(out);
      out.flags = in_flags;
      return safe(out);
    }

    // position reference: analytic, or the current TD states
    PositionReference<T>& pr = out.position_ref;
    pr.p = ref.p;
    pr.v = ref.v;
    pr.a = ref.a;
    if (p_.td_on_position)
      for (int i = 0; i < 3; ++i) current(td_pos_[i], ref.p[i], pr.p[i], pr.v[i], pr.a[i]);
    asmc_.compute_into(x, pr, dt, out.position, pos_rates_, false);

    // eq. (3) with the tilt limit: phi_d from the clamped theta_d (desired_attitude.hpp)
    const Vec3& f = out.position.force;
    out.command = desired_attitude(f[0], f[1], f[2], x[idx::psi], x[idx::theta], p_.uz_min,
                                   printed(p_.printed.eq3_measured_theta), p_.actuator.enabled ? p_.actuator.tilt_max : T(0));
    const std::uint32_t tilt = out.command.flags & flag::kTiltLimit;

    // attitude reference: the current TD states
    AttitudeReference<T>& ar = out.attitude_ref;
    current(td_att_[0], out.command.phi_d, ar.angle[0], ar.rate[0], ar.accel[0]);
    current(td_att_[1], out.command.theta_d, ar.angle[1], ar.rate[1], ar.accel[1]);
    // the yaw TD takes psi_d unwrapped: a +-pi wrap of the reference is no 2 pi step
    const T psi_in = (p_.td_on_yaw && td_att_[2].initialized()) ? yaw_in_ + wrap_pi(ref.psi - yaw_in_) : ref.psi;
    if (p_.td_on_yaw) {
      current(td_att_[2], psi_in, ar.angle[2], ar.rate[2], ar.accel[2]);
    } else {
      ar.angle[2] = ref.psi;
      ar.rate[2] = ref.psi_dot;
      ar.accel[2] = ref.psi_ddot;
    }

    loop_.compute_into(x, ar, dt, out.attitude, att_rates_, false);

    // limits and mixing
    out.u << out.command.u1, out.attitude.torque;
    out.u_unlimited = out.u;
    std::uint32_t sat_flags = p_.actuator.apply(out.u);
    if (p_.mixer.enabled) sat_flags |= mixer_.mix(out.u, out.motor_thrust);
    out.flags = out.position.flags | out.command.flags | out.attitude.flags | sat_flags;
    if (!all_finite(out.u) || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out);
    }
    pending_ = true;
    pending_dt_ = dt;
    pending_sat_ = sat_flags | tilt;
    pending_p_ = ref.p;
    pending_psi_ = psi_in;
    return out;
  }

  /// Advance every internal state (TDs, ASMC estimates with anti-windup, sigma, b_hat)
  /// over the dt of the last output(), with what it computed; once per output(). When a
  /// TD's next state would not be finite nothing advances and kNonFiniteOutput is
  /// returned (step() then sends the safe output). Returns the flags the update added
  /// (also OR-ed into the last output's flags); 0 with nothing pending.
  std::uint32_t update() noexcept {
    if (!pending_) return 0;
    pending_ = false;
    const T dt = pending_dt_;
    // the TDs' next states must be finite; then commit everything at once
    Vec3 pos_next[3], att_next[3];
    bool finite_next = true;
    if (p_.td_on_position)
      for (int i = 0; i < 3; ++i) {
        pos_next[i] = td_pos_[i].next(pending_p_[i], dt);
        finite_next = all_finite(pos_next[i]) && finite_next;
      }
    att_next[0] = td_att_[0].next(out_.command.phi_d, dt);
    att_next[1] = td_att_[1].next(out_.command.theta_d, dt);
    finite_next = all_finite(att_next[0]) && all_finite(att_next[1]) && finite_next;
    if (p_.td_on_yaw) {
      att_next[2] = td_att_[2].next(pending_psi_, dt);
      finite_next = all_finite(att_next[2]) && finite_next;
    }
    if (!finite_next) {
      out_.flags |= flag::kNonFiniteOutput;
      return flag::kNonFiniteOutput;
    }

    // commit: estimates (with anti-windup), sigma and b_hat, the TDs
    std::uint32_t fl = 0;
    const bool pos_sat = (pending_sat_ & flag::kSatU1) || (pending_sat_ & flag::kTiltLimit);
    fl |= asmc_.integrate(pos_rates_, dt, pos_sat ? p_.windup_scale : T(1));
    fl |= loop_.integrate(att_rates_, dt, pending_sat_, p_.windup_scale);
    if (p_.td_on_position)
      for (int i = 0; i < 3; ++i) td_pos_[i].commit(pos_next[i], dt);
    td_att_[0].commit(att_next[0], dt);
    td_att_[1].commit(att_next[1], dt);
    if (p_.td_on_yaw) {
      td_att_[2].commit(att_next[2], dt);
      yaw_in_ = pending_psi_;
    }
    out_.flags |= fl;
    return fl;
  }

  /// output() then update(): one full control step. A step whose TD update would
  /// overflow returns the safe output with kNonFiniteOutput and advances nothing.
  const CascadeOutput<T>& step(const State& x, const Reference<T>& ref, T dt) noexcept {
    output(x, ref, dt);
    if (update() & flag::kNonFiniteOutput) safe(out_);
    return out_;
  }

 private:
  /// p is valid (checked by the caller); the components check their parts again into r,
  /// which therefore stays as it was.
  void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {
    p_ = p;
    asmc_.set_params_into(r, p.asmc, p.model, p.printed);
    loop_.set_params_into(r, p.attitude_law, p.arsmc, p.smc, p.bsmc, p.model, p.printed);
    mixer_.set_params_into(r, p.mixer, p.model.arm_length);
    for (auto& td : td_pos_) td.set_params_into(r, p.td, p.printed);
    for (auto& td : td_att_) td.set_params_into(r, p.td, p.printed);
    reset_in_place(out_);
    reset();
  }

  /// The TD's current (value, rate, accel); an uninitialized TD reads as (v, 0, 0),
  /// the state step() will start it from.
  static void current(const TrackingDifferentiator<T>& td, T v, T& y, T& yd, T& ydd) noexcept {
    if (!td.initialized()) {
      y = v;
      yd = ydd = T(0);
      return;
    }
    y = td.value();
    yd = td.rate();
    ydd = td.reference_accel();  // x3's mean over the last step by default (tracking_differentiator.hpp)
  }

  /// Hover thrust from the current mass estimate, zero torques, through the same
  /// limits and mixer as a normal output.
  CascadeOutput<T>& safe(CascadeOutput<T>& out) const noexcept {
    out.u << asmc_.m_hat() * p_.model.gravity, T(0), T(0), T(0);
    out.u_unlimited = out.u;
    p_.actuator.apply(out.u);
    if (p_.mixer.enabled) mixer_.mix(out.u, out.motor_thrust);
    return out;
  }

  CascadeParams<T> p_{};
  PositionAsmc<T> asmc_{};
  Loop loop_{};
  MotorMixer<T> mixer_{};
  TrackingDifferentiator<T> td_pos_[3];
  TrackingDifferentiator<T> td_att_[3];
  // the last output() and what update() needs of it
  CascadeOutput<T> out_{};
  typename PositionAsmc<T>::Rates pos_rates_{};
  typename Loop::Rates att_rates_{};
  Vec3 pending_p_ = Vec3::Zero();
  T pending_psi_ = T(0), pending_dt_ = T(0);
  T yaw_in_ = T(0);  ///< the last (unwrapped) psi_d fed to the yaw TD
  std::uint32_t pending_sat_ = 0;
  bool pending_ = false;
};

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
