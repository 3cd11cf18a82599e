// quavctl/split_rate.hpp - the two tasks the cascade of Fig. 1 is made of, each runnable at
// its own rate as an autopilot schedules them (position 50-250 Hz, attitude 250 Hz-1 kHz).
//
//   PositionTask (rate f_p): reference (analytic derivatives, or a TD per axis when
//     td_on_position) -> PositionAsmc (36)-(40), (48) -> eq. (3) with the measured psi and
//     the tilt limit (desired_attitude.hpp) -> the thrust limit   : AttitudeCommand
//   AttitudeTask (rate f_a >= f_p): the latest command, held -> a TD per commanded angle (5)
//     at the attitude dt (psi_d through a TD when td_on_yaw; that TD's input is unwrapped, so
//     a +-pi wrap of psi_d is no 2 pi step, and re-based by whole turns once it passes
//     +-kYawRebase, so it stays bounded) -> the attitude law (attitude_loop.hpp) -> the
//     torque limits                                               : U1 (the command's), U2..U4
// CascadeController (cascade.hpp) is these two tasks stepped in sequence at one rate, plus the
// optional motor mixer: there is one copy of the step, and the golden replay
// (tests/cpp/test_golden_replay.cpp) checks the composition bit for bit.
// Each task has output() (the command; no state changes) and update() (advance the TDs and
// the estimates with what output() computed); step() = output() + update().
// update(AutopilotStatus) takes what an autopilot knows and the controller does not:
//  - saturation: the allocator's (PX4 control_allocator_status), as flag::kSatU1..kSatU4 for
//    thrust, roll, pitch and yaw torque. It freezes what the internal limits freeze: kSatU1
//    moves the ASMC estimates at windup_scale of their rate (as the thrust limit and the tilt
//    limit do), kSatU2..4 move that axis's b_hat at windup_scale and re-seat its sigma by
//    eq. (13) (as the torque limits do; attitude_loop.hpp);
//  - frozen (landed or disarmed): no adaptation and no integral: m_hat, Delta_hat, sigma and
//    b_hat are held exactly (the TDs still track the command, so the references do not jump
//    at take-off).
// Arming: reset() returns to the initial estimates; rearm() re-initialises the references
// (TDs, sigma by eq. 13 on the next step) and keeps the adaptive estimates; seed_mass() and
// seed_hover_thrust() set m_hat (e.g. from PX4's hover-thrust estimate).
// Safe output (one policy, the cascade's): a fault (non-finite state, reference or command,
// dt <= 0 or > dt_max, or a law that overflows) returns the hover thrust m_hat g within the
// thrust limits and zero torques, with the fault flags, and leaves every internal state as it
// was. The position task hands its m_hat g to the attitude task in AttitudeCommand::u1_hover;
// an attitude task whose command is not finite uses the last finite u1_hover it received
// (m_hat0 g before the first).
// No heap; float and double.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>

#include "quavctl/actuator_limits.hpp"
#include "quavctl/attitude_loop.hpp"
#include "quavctl/attitude_types.hpp"
#include "quavctl/desired_attitude.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/in_place.hpp"
#include "quavctl/math.hpp"
#include "quavctl/position_asmc.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/state.hpp"
#include "quavctl/tracking_differentiator.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

template <class T>
struct CascadeParams;  // cascade.hpp (included at the end of this file)
template <class T, class Loop>
class CascadeController;

/// Position and yaw reference with derivatives (position loop input).
template <class T>
struct Reference {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< world ENU vector
  /// Desired position p_d [m], velocity v_d [m/s] and acceleration a_d [m/s^2], world ENU.
  ///@{
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  ///@}
  /// Desired yaw psi_d [rad] and its first two derivatives [rad/s], [rad/s^2].
  ///@{
  T psi = T(0), psi_dot = T(0), psi_ddot = T(0);
  ///@}
  /// True when every field is finite (the position task rejects the step otherwise).
  bool finite() const noexcept {
    return all_finite(p) && all_finite(v) && all_finite(a) && is_finite(psi) && is_finite(psi_dot) &&
           is_finite(psi_ddot);
  }
};

/// What an autopilot tells the controller each update (all off by default: the paper's case).
struct AutopilotStatus {
  /// The allocator's saturation: flag::kSatU1 (collective thrust), kSatU2, kSatU3, kSatU4
  /// (roll, pitch, yaw torque about the controller's axes) when that axis got less than it
  /// was commanded. Other bits are ignored.
  std::uint32_t saturation = 0;
  /// Landed or disarmed: no adaptation, no integral; m_hat, Delta_hat, sigma, b_hat held.
  bool frozen = false;
};

/// What the position task hands the attitude task.
template <class T>
struct AttitudeCommand {
  ///@{
  T phi_d = T(0), theta_d = T(0);  ///< commanded roll, pitch after the tilt limit [rad]
  ///@}
  T u1 = T(0);                     ///< collective thrust after its limit [N]
  ///@{
  T psi = T(0), psi_dot = T(0), psi_ddot = T(0);  ///< yaw reference (from Reference)
  ///@}
  T u1_hover = T(0);               ///< the safe output's thrust: m_hat g within the thrust limits [N]
  std::uint32_t flags = 0;         ///< the position task's flags (quavctl::flag)
  /// The fields the attitude law uses (u1_hover is the fallback, checked where it is used).
  bool finite() const noexcept {
    return is_finite(phi_d) && is_finite(theta_d) && is_finite(u1) && is_finite(psi) && is_finite(psi_dot) &&
           is_finite(psi_ddot);
  }
};

/// One step of the PositionTask: the attitude command and the position loop's diagnostics.
template <class T>
struct PositionTaskOutput {
  AttitudeCommand<T> command{};         ///< what the attitude task takes
  PositionReference<T> position_ref{};  ///< position reference used (TD outputs if td_on_position)
  AsmcOutput<T> position{};             ///< s, U_x, U_y, U_z, m_hat, Delta_hat
  DesiredAttitude<T> desired{};         ///< eq. (3) with the tilt limit, before the thrust limit
  std::uint32_t flags = 0;              ///< OR of the task's flags (quavctl::flag)
  /// True when the step was rejected and the safe command returned (flag::kFaultMask).
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// One step of the AttitudeTask: U1..U4 and the attitude law's diagnostics.
template <class T>
struct AttitudeTaskOutput {
  using Vec4 = Eigen::Matrix<T, 4, 1>;    ///< U1 [N], U2..U4 [N m]
  Vec4 u = Vec4::Zero();                  ///< U1 (from the command) [N], U2..U4 [N m] after limits
  Vec4 u_unlimited = Vec4::Zero();        ///< U1..U4 before the torque limits and the mixer
  AttitudeReference<T> attitude_ref{};    ///< the TD outputs tracked
  AttitudeOutput<T> attitude{};           ///< e, e_dot, eps, s, sigma, b_hat of the attitude law
  std::uint32_t flags = 0;                ///< OR of the task's flags (quavctl::flag)
  /// True when the step was rejected and the safe output returned (flag::kFaultMask).
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// The tasks take the cascade's parameters; this is CascadeParams::validate().
template <class T>
inline ValidationReport validate_split_rate(const CascadeParams<T>& p) noexcept {
  return p.validate();
}

namespace detail {
/// The TD's current (value, rate, accel); an uninitialized TD reads as (v, 0, 0), the
/// state its first update starts it from.
template <class T>
void td_current(const TrackingDifferentiator<T>& td, T v, T& y, T& yd, T& ydd) noexcept {
  if (!td.initialized()) {
    y = v;
    yd = ydd = T(0);
    return;
  }
  y = td.value();
  yd = td.rate();
  ydd = td.reference_accel();  // x3's mean over the last step by default (tracking_differentiator.hpp)
}
}  // namespace detail

/// Reference -> ASMC -> eq. (3) -> tilt and thrust limits: the attitude command.
template <class T>
class PositionTask {
 public:
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (x, y, z)

  PositionTask() noexcept = default;  ///< as set_params(CascadeParams<T>{}) leaves it (tested)
  /// Validate and apply (the cascade's parameters; what the position loop uses of them).
  ValidationReport set_params(const CascadeParams<T>& p) noexcept {
    ValidationReport r = p.validate();
    if (r.ok()) apply(p, r);
    return r;
  }

  /// Back to the initial estimates (m_hat0, delta_hat0); the TDs re-initialise next step.
  void reset() noexcept {
    asmc_.reset();
    rearm();
  }
  /// The references re-initialise (TDs start at the next input); the estimates are kept.
  void rearm() noexcept {
    for (auto& td : td_) td.reset();
    pending_ = false;
  }
  /// m_hat := m, projected into [m_hat_min, m_hat_max] (kAdaptClamp when it was; a
  /// non-finite m leaves m_hat and returns kNonFiniteReference). Delta_hat is kept.
  std::uint32_t seed_mass(T m) noexcept { return asmc_.seed_mass(m); }
  /// m_hat from a hover thrust [N] (PX4: hover_thrust_estimate.hover_thrust times the
  /// thrust at setpoint 1): m_hat = thrust / g.
  std::uint32_t seed_hover_thrust(T thrust) noexcept { return asmc_.seed_mass(thrust / gravity_); }
  /// The ASMC's mass estimate m_hat [kg] of (38).
  T m_hat() const noexcept { return asmc_.m_hat(); }
  /// The ASMC's disturbance estimates Delta_hat of (38), force-equivalent [N].
  const Vec3& delta_hat() const noexcept { return asmc_.delta_hat(); }
  /// The last output() (the command and the position loop's diagnostics).
  const PositionTaskOutput<T>& last() const noexcept { return out_; }
  /// The safe output's thrust: m_hat g within the thrust limits [N].
  T hover_thrust() const noexcept {
    T u1 = asmc_.m_hat() * gravity_;
    if (actuator_.enabled) u1 = sat(u1, actuator_.u1_min, actuator_.u1_max);
    return u1;
  }

  /// The command for this step; changes no internal state (update() advances them). The
  /// reference stays valid until the next output(), step() or set_params().
  const PositionTaskOutput<T>& output(const State& x, const Reference<T>& ref, T dt) noexcept {
    pending_ = false;
    PositionTaskOutput<T>& out = out_;
    std::uint32_t in_flags = input_faults(x, ref, dt);
    if (!(dt <= dt_max_)) in_flags |= flag::kBadDt;
    if (in_flags) {
      reset_in_place(out);
      out.flags = in_flags;
      return safe(out, ref);
    }
    PositionReference<T>& pr = out.position_ref;
    pr.p = ref.p;
    pr.v = ref.v;
    pr.a = ref.a;
    if (td_on_position_)
      for (int i = 0; i < 3; ++i) detail::td_current(td_[i], ref.p[i], pr.p[i], pr.v[i], pr.a[i]);
    asmc_.compute_into(x, pr, dt, out.position, rates_, false);

    // eq. (3) with the tilt limit: phi_d from the clamped theta_d (desired_attitude.hpp)
    const Vec3& f = out.position.force;
    out.desired = desired_attitude(f[0], f[1], f[2], x[idx::psi], x[idx::theta], uz_min_, printed(eq3_measured_theta_),
                                   tilt_max_);
    AttitudeCommand<T>& c = out.command;
    c.phi_d = out.desired.phi_d;
    c.theta_d = out.desired.theta_d;
    c.u1 = out.desired.u1;
    std::uint32_t lim = 0;
    if (actuator_.enabled && (c.u1 < actuator_.u1_min || c.u1 > actuator_.u1_max)) {
      c.u1 = sat(c.u1, actuator_.u1_min, actuator_.u1_max);
      lim |= flag::kSatU1;
    }
    c.psi = ref.psi;
    c.psi_dot = ref.psi_dot;
    c.psi_ddot = ref.psi_ddot;
    c.u1_hover = hover_thrust();
    out.flags = out.position.flags | out.desired.flags | lim;
    if (!c.finite() || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out, ref);
    }
    c.flags = out.flags;
    pending_ = true;
    pending_dt_ = dt;
    pending_sat_ = out.flags & (flag::kSatU1 | flag::kTiltLimit);
    pending_p_ = ref.p;
    return out;
  }

  /// Advance the estimates (with anti-windup) and the position TDs over the dt of the last
  /// output(); once per output(). A TD whose next state is not finite advances nothing and
  /// returns kNonFiniteOutput. Returns the flags the update added (also OR-ed into the last
  /// output's flags); 0 with nothing pending.
  std::uint32_t update(const AutopilotStatus& status = {}) noexcept {
    if (!prepare()) {
      out_.flags |= flag::kNonFiniteOutput;
      return flag::kNonFiniteOutput;
    }
    return commit(status);
  }

  /// output() then update(). A step whose update would overflow returns the safe output.
  const PositionTaskOutput<T>& step(const State& x, const Reference<T>& ref, T dt,
                                    const AutopilotStatus& status = {}) noexcept {
    output(x, ref, dt);
    if (update(status) & flag::kNonFiniteOutput) {
      Reference<T> r;
      r.psi = out_.command.psi;
      r.psi_dot = out_.command.psi_dot;
      r.psi_ddot = out_.command.psi_ddot;
      safe(out_, r);
    }
    return out_;
  }

 private:
  template <class, class>
  friend class CascadeController;

  /// p is valid (checked by the caller); the components check their parts again into r,
  /// which therefore stays as it was.
  QUAVCTL_LAYOUT_NOINLINE void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {
    asmc_.set_params_into(r, p.asmc, p.model, p.printed);
    for (auto& td : td_) td.set_params_into(r, p.td, p.printed);
    actuator_ = p.actuator;
    gravity_ = p.model.gravity;
    uz_min_ = p.uz_floor();
    tilt_max_ = p.actuator.enabled ? p.actuator.tilt_max : T(0);
    eq3_measured_theta_ = p.printed.eq3_measured_theta;
    windup_scale_ = p.windup_scale;
    dt_max_ = std::min(p.dt_max, td_dt_max(p.td.eps));  // and the TD's bound (tracking_differentiator.hpp)
    td_on_position_ = p.td_on_position;
    reset_in_place(out_);
    reset();
  }

  /// The TDs' next states, checked finite; true when there is something to commit.
  bool prepare() noexcept {
    if (!pending_) return true;
    bool finite_next = true;
    if (td_on_position_)
      for (int i = 0; i < 3; ++i) {
        next_[i] = td_[i].next(pending_p_[i], pending_dt_);
        finite_next = all_finite(next_[i]) && finite_next;
      }
    if (!finite_next) pending_ = false;
    return finite_next;
  }
  std::uint32_t commit(const AutopilotStatus& status) noexcept {
    if (!pending_) return 0;
    pending_ = false;
    const T dt = pending_dt_;
    const bool sat_now = ((pending_sat_ | status.saturation) & (flag::kSatU1 | flag::kTiltLimit)) != 0;
    const T scale = status.frozen ? T(0) : (sat_now ? windup_scale_ : T(1));
    const std::uint32_t fl = asmc_.integrate(rates_, dt, scale);
    if (td_on_position_)
      for (int i = 0; i < 3; ++i) td_[i].commit(next_[i], dt);
    out_.flags |= fl;
    return fl;
  }

  /// Level, hover thrust within the limits, the reference's yaw; the flags kept.
  PositionTaskOutput<T>& safe(PositionTaskOutput<T>& out, const Reference<T>& ref) const noexcept {
    AttitudeCommand<T>& c = out.command;
    c.phi_d = c.theta_d = T(0);
    c.u1 = c.u1_hover = hover_thrust();
    c.psi = ref.psi;
    c.psi_dot = ref.psi_dot;
    c.psi_ddot = ref.psi_ddot;
    c.flags = out.flags;
    return out;
  }

  PositionAsmc<T> asmc_{};
  TrackingDifferentiator<T> td_[3];
  ActuatorLimits<T> actuator_{};
  T gravity_ = VehicleParams<T>{}.gravity;
  T uz_min_ = T(0.1);
  T tilt_max_ = T(0);
  T windup_scale_ = T(0);
  T dt_max_ = T(0.1);
  bool eq3_measured_theta_ = false;
  bool td_on_position_ = false;
  // the last output() and what update() needs of it
  PositionTaskOutput<T> out_{};
  typename PositionAsmc<T>::Rates rates_{};
  Vec3 next_[3];
  Vec3 pending_p_ = Vec3::Zero();
  T pending_dt_ = T(0);
  std::uint32_t pending_sat_ = 0;
  bool pending_ = false;
};

/// The held attitude command -> attitude TDs -> attitude law -> torque limits.
/// `Loop`: the attitude law, as in CascadeController (attitude_loop.hpp).
template <class T, class Loop = SelectableAttitudeLoop<T>>
class AttitudeTask {
 public:
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m]
  /// The yaw TD's input and state are re-based by whole turns beyond this [rad].
  static constexpr T kYawRebase = T(4) * pi_v<T>();

  AttitudeTask() noexcept = default;  ///< as set_params(CascadeParams<T>{}) leaves it (tested)
  /// Validate the cascade's parameters (and that `Loop` can fly attitude_law) and apply what the
  /// attitude task uses of them; invalid input keeps the old ones and returns the issues.
  ValidationReport set_params(const CascadeParams<T>& p) noexcept {
    ValidationReport r = p.validate();
    validate_attitude_law<Loop>(r, p.attitude_law);
    if (r.ok()) apply(p, r);
    return r;
  }

  /// Everything back to the start: b_hat to zero, sigma and the TDs re-initialise.
  void reset() noexcept {
    loop_.reset();
    reset_references();
  }
  /// Re-arm: the TDs and sigma re-initialise (sigma by eq. 13 on the next step); b_hat kept.
  void rearm() noexcept {
    loop_.rearm();
    reset_references();
  }

  /// The command's torques for this step; changes no internal state (update() advances them).
  /// A command equal to the last one is a held command: its yaw is extrapolated with its
  /// psi_dot and psi_ddot over the time it has been held (so a slower position task does not
  /// hand the yaw reference on as a staircase); a new command is taken as it is.
  const AttitudeTaskOutput<T>& output(const State& x, const AttitudeCommand<T>& cmd, T dt) noexcept {
    const bool fresh = !(has_last_ && same_command(cmd, last_));
    accept(cmd);
    std::uint32_t in_flags = 0;
    if (!all_finite(x)) in_flags |= flag::kNonFiniteState;
    if (!cmd.finite()) in_flags |= flag::kNonFiniteReference;
    if (!(is_finite(dt) && dt > T(0) && dt <= dt_max_)) in_flags |= flag::kBadDt;
    if (in_flags) {
      reset_in_place(out_);
      out_.flags = in_flags;
      return safe(out_);
    }
    return compute(x, cmd, dt, fresh);
  }

 private:
  template <class, class>
  friend class CascadeController;

  static bool same_command(const AttitudeCommand<T>& a, const AttitudeCommand<T>& b) noexcept {
    return a.phi_d == b.phi_d && a.theta_d == b.theta_d && a.u1 == b.u1 && a.psi == b.psi && a.psi_dot == b.psi_dot &&
           a.psi_ddot == b.psi_ddot;
  }

  /// A new output() begins: nothing pending, and the command's hover thrust kept if finite.
  void accept(const AttitudeCommand<T>& cmd) noexcept {
    pending_ = false;
    if (is_finite(cmd.u1_hover)) hover_ = cmd.u1_hover;
  }
  /// output() on inputs known to be valid: x and dt checked by the caller, and cmd finite
  /// (the cascade's position task checks all three, and hands on a finite command).
  /// `fresh`: the command is new this step (the cascade's always is), else held.
  const AttitudeTaskOutput<T>& compute(const State& x, const AttitudeCommand<T>& cmd, T dt, bool fresh) noexcept {
    AttitudeTaskOutput<T>& out = out_;
    AttitudeReference<T>& ar = out.attitude_ref;
    detail::td_current(td_[0], cmd.phi_d, ar.angle[0], ar.rate[0], ar.accel[0]);
    detail::td_current(td_[1], cmd.theta_d, ar.angle[1], ar.rate[1], ar.accel[1]);
    // a held command's yaw, extrapolated over the time it has been held
    const T held = fresh ? T(0) : held_;
    T psi = cmd.psi, psi_dot = cmd.psi_dot;
    if (held > T(0)) {
      psi = wrap_pi(cmd.psi + held * (cmd.psi_dot + T(0.5) * held * cmd.psi_ddot));
      psi_dot = cmd.psi_dot + held * cmd.psi_ddot;
    }
    // the yaw TD takes psi_d unwrapped: a +-pi wrap of the reference is no 2 pi step
    const T psi_in = (td_on_yaw_ && td_[2].initialized()) ? yaw_in_ + wrap_pi(psi - yaw_in_) : psi;
    if (td_on_yaw_) {
      detail::td_current(td_[2], psi_in, ar.angle[2], ar.rate[2], ar.accel[2]);
    } else {
      ar.angle[2] = psi;
      ar.rate[2] = psi_dot;
      ar.accel[2] = cmd.psi_ddot;
    }
    loop_.compute_into(x, ar, dt, out.attitude, rates_, false);  // x, dt checked; TD states are finite

    out.u << cmd.u1, out.attitude.torque;
    out.u_unlimited = out.u;
    const std::uint32_t sat_flags = actuator_.apply(out.u);
    out.flags = out.attitude.flags | sat_flags;
    if (!all_finite(out.u) || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out);
    }
    pending_ = true;
    pending_dt_ = dt;
    pending_sat_ = sat_flags;
    pending_phi_ = cmd.phi_d;
    pending_theta_ = cmd.theta_d;
    pending_psi_ = psi_in;
    pending_held_ = held;
    pending_cmd_ = cmd;
    return out;
  }

 public:

  /// Advance sigma, b_hat (with anti-windup) and the TDs over the dt of the last output();
  /// once per output(). As PositionTask::update().
  std::uint32_t update(const AutopilotStatus& status = {}) noexcept {
    if (!prepare()) {
      out_.flags |= flag::kNonFiniteOutput;
      return flag::kNonFiniteOutput;
    }
    return commit(status);
  }

  /// output() then update(). A step whose update would overflow returns the safe output.
  const AttitudeTaskOutput<T>& step(const State& x, const AttitudeCommand<T>& cmd, T dt,
                                    const AutopilotStatus& status = {}) noexcept {
    output(x, cmd, dt);
    if (update(status) & flag::kNonFiniteOutput) safe(out_);
    return out_;
  }

  /// The last output() (U1..U4 and the attitude law's diagnostics). In the cascade: of the
  /// last step whose inputs were valid (a rejected step does not reach the attitude task).
  const AttitudeTaskOutput<T>& last() const noexcept { return out_; }
  /// The yaw TD's current input (unwrapped, re-based; 0 before the first yaw step).
  T yaw_input() const noexcept { return yaw_in_; }

 private:
  QUAVCTL_LAYOUT_NOINLINE void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {  // p valid: r stays as it was
    loop_.set_params_into(r, p.attitude_law, p.arsmc, p.smc, p.bsmc, p.model, p.printed);
    for (auto& td : td_) td.set_params_into(r, p.td, p.printed);
    actuator_ = p.actuator;
    windup_scale_ = p.windup_scale;
    dt_max_ = std::min(p.dt_max, td_dt_max(p.td.eps));  // and the TD's bound (tracking_differentiator.hpp)
    td_on_yaw_ = p.td_on_yaw;
    hover0_ = p.asmc.initial_mass(p.model) * p.model.gravity;
    if (actuator_.enabled) hover0_ = sat(hover0_, actuator_.u1_min, actuator_.u1_max);
    reset_in_place(out_);
    reset();
  }
  void reset_references() noexcept {
    for (auto& td : td_) td.reset();
    yaw_in_ = T(0);
    held_ = T(0);
    has_last_ = false;  // the first command is fresh
    hover_ = hover0_;
    pending_ = false;
  }

  bool prepare() noexcept {
    if (!pending_) return true;
    const T dt = pending_dt_;
    next_[0] = td_[0].next(pending_phi_, dt);
    next_[1] = td_[1].next(pending_theta_, dt);
    bool finite_next = all_finite(next_[0]) && all_finite(next_[1]);
    if (td_on_yaw_) {
      next_[2] = td_[2].next(pending_psi_, dt);
      finite_next = all_finite(next_[2]) && finite_next;
    }
    if (!finite_next) pending_ = false;
    return finite_next;
  }
  std::uint32_t commit(const AutopilotStatus& status) noexcept {
    if (!pending_) return 0;
    pending_ = false;
    const T dt = pending_dt_;
    const std::uint32_t fl = loop_.integrate(rates_, dt, pending_sat_ | status.saturation, windup_scale_, status.frozen);
    td_[0].commit(next_[0], dt);
    td_[1].commit(next_[1], dt);
    last_ = pending_cmd_;
    has_last_ = true;
    held_ = pending_held_ + dt;
    if (td_on_yaw_) {
      yaw_in_ = pending_psi_;
      if (!(std::abs(yaw_in_) <= kYawRebase)) {  // whole turns off input and state alike
        const T turns = std::round(yaw_in_ / (T(2) * pi_v<T>()));
        const T shift = turns * (T(2) * pi_v<T>());
        yaw_in_ -= shift;
        next_[2][0] -= shift;
      }
      td_[2].commit(next_[2], dt);
    }
    out_.flags |= fl;
    return fl;
  }

  /// Hover thrust (the command's m_hat g, else the last one received) and zero torques.
  AttitudeTaskOutput<T>& safe(AttitudeTaskOutput<T>& out) const noexcept {
    out.u << hover_, T(0), T(0), T(0);
    out.u_unlimited = out.u;
    actuator_.apply(out.u);
    return out;
  }

  Loop loop_{};
  TrackingDifferentiator<T> td_[3];
  ActuatorLimits<T> actuator_{};
  T windup_scale_ = T(0);
  T dt_max_ = T(0.1);
  bool td_on_yaw_ = false;
  T hover0_ = T(2) * VehicleParams<T>{}.gravity;  ///< m_hat0 g within the limits (the defaults' value)
  T hover_ = T(2) * VehicleParams<T>{}.gravity;   ///< the last finite u1_hover received
  // the last output() and what update() needs of it
  AttitudeTaskOutput<T> out_{};
  typename Loop::Rates rates_{};
  Vec3 next_[3];
  T pending_dt_ = T(0), pending_phi_ = T(0), pending_theta_ = T(0), pending_psi_ = T(0);
  T yaw_in_ = T(0);  ///< the last (unwrapped) psi_d fed to the yaw TD
  T held_ = T(0), pending_held_ = T(0);  ///< how long the last command has been held [s]
  AttitudeCommand<T> last_{}, pending_cmd_{};
  bool has_last_ = false;
  std::uint32_t pending_sat_ = 0;
  bool pending_ = false;
};

using AttitudeCommandd = AttitudeCommand<double>;
using AttitudeCommandf = AttitudeCommand<float>;
using PositionTaskd = PositionTask<double>;
using PositionTaskf = PositionTask<float>;
using AttitudeTaskd = AttitudeTask<double>;
using AttitudeTaskf = AttitudeTask<float>;

}  // namespace quavctl

#include "quavctl/cascade.hpp"  // CascadeParams, which the tasks' set_params() take
