// quavctl/split_rate.hpp - the cascade of Fig. 1 as two tasks that run at their own rates,
// as an autopilot schedules them (position 50-250 Hz, attitude 250 Hz-1 kHz).
//
//   PositionTask (rate f_p): reference -> PositionAsmc (36)-(40), (48) -> eq. (3) with the
//     measured psi -> tilt limit, thrust limit           : AttitudeCommand (phi_d, theta_d, U1)
//   AttitudeTask (rate f_a >= f_p): the latest command, held -> a TD per commanded angle
//     (5) at the attitude dt -> ARSMC (9)-(21) (or the comparison SMC / BSMC) -> torque
//     limits                                             : U2, U3, U4
// The same components, laws and anti-windup as CascadeController (cascade.hpp), split at
// the attitude command: with both tasks stepped every dt, in that order, the outputs are
// the cascade's (tested). The attitude TDs smooth the position task's held command into
// the (angle, rate, accel) references, so a slower position loop costs no steps in the
// attitude references. Differences from the cascade: U1 is limited in the position task
// (it is its output; its estimates freeze at windup_scale while U1 or the tilt limit
// binds, as in the cascade); the motor mixer is not applied (an autopilot allocates
// itself; see autopilot_interface.hpp for PX4's normalised setpoints); td_on_position is
// not supported (validate() reports it). Both tasks take the cascade's parameters.
// Faults: as the cascade's, per task: a non-finite state/reference/command or a bad dt
// returns the safe output (position: level, U1 = m_hat g within the limits; attitude:
// zero torques, U1 of the command or, if it is not finite, the nominal m g) with the fault flags and leaves the task's internal state unchanged.
// No heap; float and double.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/cascade.hpp"

namespace quavctl {

/// What the position task hands the attitude task.
template <class T>
struct AttitudeCommand {
  T phi_d = T(0), theta_d = T(0);  ///< commanded roll, pitch after the tilt limit [rad]
  T u1 = T(0);                     ///< collective thrust after its limit [N]
  T psi = T(0), psi_dot = T(0), psi_ddot = T(0);  ///< yaw reference (from Reference)
  std::uint32_t flags = 0;
  bool finite() const noexcept {
    return std::isfinite(phi_d) && std::isfinite(theta_d) && std::isfinite(u1) && std::isfinite(psi) &&
           std::isfinite(psi_dot) && std::isfinite(psi_ddot);
  }
};

template <class T>
struct PositionTaskOutput {
  AttitudeCommand<T> command{};
  AsmcOutput<T> position{};          ///< s, U_x, U_y, U_z, m_hat, Delta_hat
  DesiredAttitude<T> desired{};      ///< eq. (3) before the tilt and thrust limits
  std::uint32_t flags = 0;
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

template <class T>
struct AttitudeTaskOutput {
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  Vec4 u = Vec4::Zero();                  ///< U1 (from the command) [N], U2..U4 [N m] after limits
  Vec4 u_unlimited = Vec4::Zero();
  AttitudeReference<T> attitude_ref{};    ///< the TD outputs tracked
  AttitudeOutput<T> attitude{};
  std::uint32_t flags = 0;
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// The task-split parameters are the cascade's; td_on_position is not supported.
template <class T>
inline ValidationReport validate_split_rate(const CascadeParams<T>& p) noexcept {
  ValidationReport r;
  p.validate_into(r);
  if (p.td_on_position) r.add("", "td_on_position", "false (split-rate tasks)", 1.0);
  return r;
}

template <class T>
class PositionTask {
 public:
  using State = StateVector<T>;

  PositionTask() noexcept = default;  ///< as set_params(CascadeParams<T>{}) leaves it (tested)
  ValidationReport set_params(const CascadeParams<T>& p) noexcept {
    ValidationReport r = validate_split_rate(p);
    if (r.ok()) apply(p, r);
    return r;
  }
  const CascadeParams<T>& params() const noexcept { return p_; }
  void reset() noexcept { asmc_.reset(); }
  T m_hat() const noexcept { return asmc_.m_hat(); }

  PositionTaskOutput<T> step(const State& x, const Reference<T>& ref, T dt) noexcept {
    PositionTaskOutput<T> out;
    out.flags = input_faults(x, ref, dt);
    if (!(dt <= p_.dt_max)) out.flags |= flag::kBadDt;
    out.command.psi = ref.psi;
    out.command.psi_dot = ref.psi_dot;
    out.command.psi_ddot = ref.psi_ddot;
    if (out.flags) return safe(out);

    PositionReference<T> pr;
    pr.p = ref.p;
    pr.v = ref.v;
    pr.a = ref.a;
    typename PositionAsmc<T>::Rates rates;
    out.position = asmc_.compute(x, pr, dt, rates);
    const Eigen::Matrix<T, 3, 1>& f = out.position.force;
    out.desired = desired_attitude(f[0], f[1], f[2], x[idx::psi], x[idx::theta], p_.uz_min, printed(p_.printed.eq3_measured_theta));
    AttitudeCommand<T>& c = out.command;
    std::uint32_t lim = 0;
    c.phi_d = p_.actuator.limit_tilt(out.desired.phi_d, lim);
    c.theta_d = p_.actuator.limit_tilt(out.desired.theta_d, lim);
    c.u1 = out.desired.u1;
    if (lim) {  // eq. (3) again with the tilt limit: phi_d from the clamped theta_d
      const DesiredAttitude<T> dl = desired_attitude(f[0], f[1], f[2], x[idx::psi], x[idx::theta], p_.uz_min,
                                                     printed(p_.printed.eq3_measured_theta), p_.actuator.tilt_max);
      c.phi_d = dl.phi_d;
      c.theta_d = dl.theta_d;
      c.u1 = dl.u1;
    }
    if (p_.actuator.enabled && (c.u1 < p_.actuator.u1_min || c.u1 > p_.actuator.u1_max)) {
      c.u1 = sat(c.u1, p_.actuator.u1_min, p_.actuator.u1_max);
      lim |= flag::kSatU1;
    }
    out.flags |= out.position.flags | out.desired.flags | lim;
    if (!c.finite() || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out);
    }
    out.flags |= asmc_.integrate(rates, dt, lim ? p_.windup_scale : T(1));
    c.flags = out.flags;
    return out;
  }

 private:
  void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {  // p valid: r stays as it was
    p_ = p;
    asmc_.set_params_into(r, p.asmc, p.model, p.printed);
  }
  PositionTaskOutput<T>& safe(PositionTaskOutput<T>& out) const noexcept {
    out.command.phi_d = out.command.theta_d = T(0);
    Eigen::Matrix<T, 4, 1> u(asmc_.m_hat() * p_.model.gravity, T(0), T(0), T(0));
    p_.actuator.apply(u);
    out.command.u1 = u[0];
    out.command.flags = out.flags;
    return out;
  }

  CascadeParams<T> p_{};
  PositionAsmc<T> asmc_{};
};

/// `Loop`: the attitude law, as in CascadeController (attitude_loop.hpp).
template <class T, class Loop = SelectableAttitudeLoop<T>>
class AttitudeTask {
 public:
  using State = StateVector<T>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;

  AttitudeTask() noexcept = default;  ///< as set_params(CascadeParams<T>{}) leaves it (tested)
  ValidationReport set_params(const CascadeParams<T>& p) noexcept {
    ValidationReport r = validate_split_rate(p);
    validate_attitude_law<Loop>(r, p.attitude_law);
    if (r.ok()) apply(p, r);
    return r;
  }
  const CascadeParams<T>& params() const noexcept { return p_; }
  void reset() noexcept {
    loop_.reset();
    for (auto& td : td_) td.reset();
  }

  AttitudeTaskOutput<T> step(const State& x, const AttitudeCommand<T>& cmd, T dt) noexcept {
    AttitudeTaskOutput<T> out;
    if (!x.allFinite()) out.flags |= flag::kNonFiniteState;
    if (!cmd.finite()) out.flags |= flag::kNonFiniteReference;
    if (!(std::isfinite(dt) && dt > T(0) && dt <= p_.dt_max)) out.flags |= flag::kBadDt;
    if (out.flags) return safe(out, cmd);

    AttitudeReference<T>& ar = out.attitude_ref;
    current(td_[0], cmd.phi_d, ar.angle[0], ar.rate[0], ar.accel[0]);
    current(td_[1], cmd.theta_d, ar.angle[1], ar.rate[1], ar.accel[1]);
    if (p_.td_on_yaw) {
      current(td_[2], cmd.psi, ar.angle[2], ar.rate[2], ar.accel[2]);
    } else {
      ar.angle[2] = cmd.psi;
      ar.rate[2] = cmd.psi_dot;
      ar.accel[2] = cmd.psi_ddot;
    }
    typename Loop::Rates rates;
    loop_.compute_into(x, ar, dt, out.attitude, rates, true);
    out.u << cmd.u1, out.attitude.torque;
    out.u_unlimited = out.u;
    const std::uint32_t sat_flags = p_.actuator.apply(out.u) & ~flag::kSatU1;  // U1: the position task's
    out.flags |= out.attitude.flags | sat_flags;
    if (!out.u.allFinite() || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out, cmd);
    }
    TrackingDifferentiator<T> next[3] = {td_[0], td_[1], td_[2]};
    bool finite_next = next[0].step(cmd.phi_d, dt).allFinite();
    finite_next = next[1].step(cmd.theta_d, dt).allFinite() && finite_next;
    if (p_.td_on_yaw) finite_next = next[2].step(cmd.psi, dt).allFinite() && finite_next;
    if (!finite_next) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out, cmd);
    }
    out.flags |= loop_.integrate(rates, dt, sat_flags, p_.windup_scale);
    for (int i = 0; i < 3; ++i) td_[i] = next[i];
    return out;
  }

 private:
  void apply(const CascadeParams<T>& p, ValidationReport& r) noexcept {  // p valid: r stays as it was
    p_ = p;
    loop_.set_params_into(r, p.attitude_law, p.arsmc, p.smc, p.bsmc, p.model, p.printed);
    for (auto& td : td_) td.set_params_into(r, p.td, p.printed);
    reset();
  }
  static void current(const TrackingDifferentiator<T>& td, T v, T& y, T& yd, T& ydd) noexcept {
    if (!td.initialized()) {
      y = v;
      yd = ydd = T(0);
      return;
    }
    y = td.value();
    yd = td.rate();
    ydd = td.reference_accel();
  }
  AttitudeTaskOutput<T>& safe(AttitudeTaskOutput<T>& out, const AttitudeCommand<T>& cmd) const noexcept {
    // a usable thrust command is kept; without one, the nominal hover thrust
    out.u << (std::isfinite(cmd.u1) ? cmd.u1 : p_.model.mass * p_.model.gravity), T(0), T(0), T(0);
    out.u_unlimited = out.u;
    p_.actuator.apply(out.u);
    return out;
  }

  CascadeParams<T> p_{};
  Loop loop_{};
  TrackingDifferentiator<T> td_[3];
};

using AttitudeCommandd = AttitudeCommand<double>;
using AttitudeCommandf = AttitudeCommand<float>;
using PositionTaskd = PositionTask<double>;
using PositionTaskf = PositionTask<float>;
using AttitudeTaskd = AttitudeTask<double>;
using AttitudeTaskf = AttitudeTask<float>;

}  // namespace quavctl
