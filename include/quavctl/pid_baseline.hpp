// quavctl/pid_baseline.hpp - the PID baseline (beyond the paper): the cascaded P/PID
// structure PX4 flies, on the plant of eq. (4) with the cascade's state, reference,
// actuator limits and mixer, so the two can be compared on equal terms.
//
// Signal flow, one way:
//   measured v, w  -> first differences, low-passed (accel_lpf_hz, dterm_lpf_hz): a_meas, w_dot
//   a_meas,z and the vertical thrust of the previous output (filtered alike)
//                  -> HoverThrustEstimator (hover_thrust_estimator.hpp): T_h
//   reference      -> PidPosition (pid_position.hpp): v_sp, a_sp, F, phi_d, theta_d, U1 = |F|
//   (phi_d, theta_d, psi_d), psi_dot_d -> PidAttitude (pid_attitude.hpp): w_sp -> U2..U4
//   -> actuator limits (actuator_limits.hpp) -> mixer (motor_mixer.hpp) -> U1..U4.
// Anti-windup uses what the limits and the mixer actually cut in this step: the rate
// integrators stop on an axis limited in the direction of its error, the vertical
// velocity integrator while U1 is cut in the direction of e_v,z.
// Faults (as the cascade): a non-finite state or reference, dt <= 0 or > dt_max, or a
// non-finite law output returns the safe output (U1 = T_h, zero torques, through the
// same limits and mixer) with the fault flags and leaves every internal state as it was.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/actuator_limits.hpp"
#include "quavctl/cascade.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/hover_thrust_estimator.hpp"
#include "quavctl/motor_mixer.hpp"
#include "quavctl/pid_attitude.hpp"
#include "quavctl/pid_position.hpp"
#include "quavctl/state.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// Everything the PID baseline is configured with: the nominal model, the position and
/// attitude gains, the hover-thrust estimator, the derivative filters, limits and mixer.
template <class T>
struct PidParams {
  VehicleParams<T> model{};          ///< the vehicle the controller assumes (gravity, inertia, arm)
  PidPositionParams<T> position{};   ///< position half (pid_position.hpp)
  PidAttitudeParams<T> attitude{};   ///< attitude half (pid_attitude.hpp)
  HoverThrustParams<T> hte{};        ///< hover-thrust estimator (hover_thrust_estimator.hpp)
  bool hte_enabled = true;           ///< false: T_h stays hte.hover_thrust0
  T accel_lpf_hz = T(20);            ///< cut-off of the measured acceleration (and thrust) filter [Hz]
  T dterm_lpf_hz = T(30);            ///< cut-off of the rate derivative filter [Hz]
  ActuatorLimits<T> actuator{};      ///< thrust, torque and tilt limits (off by default)
  MixerParams<T> mixer{};            ///< motor mixing with per-motor limits (off by default)
  T dt_max = T(0.1);                 ///< longest accepted step [s]

  /// Append the violated constraints to r, names relative to PidParams under `prefix`
  /// (one report for the whole tree, as CascadeParams::validate_into).
  void validate_into(ValidationReport& r, const char* prefix = "") const noexcept {
    char b[ParamIssue::kNameLen];
    model.validate_into(r, ValidationReport::join(b, prefix, "model"));
    position.validate_into(r, ValidationReport::join(b, prefix, "position"));
    attitude.validate_into(r, ValidationReport::join(b, prefix, "attitude"));
    hte.resolved(model.mass * model.gravity).validate_into(r, ValidationReport::join(b, prefix, "hte"));
    r.positive(prefix, "accel_lpf_hz", accel_lpf_hz);
    r.positive(prefix, "dterm_lpf_hz", dterm_lpf_hz);
    actuator.validate_into(r, ValidationReport::join(b, prefix, "actuator"));
    mixer.validate_into(r, ValidationReport::join(b, prefix, "mixer"));
    r.positive(prefix, "dt_max", dt_max);
  }
  /// The violated constraints as a report of their own (names as validate_into()).
  ValidationReport validate() const noexcept {
    ValidationReport r;
    validate_into(r);
    return r;
  }
};

/// One step of the PID baseline: the command U1..U4 and every stage's diagnostics.
template <class T>
struct PidOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< 3-vector in the scalar T
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1..U4 vector
  Vec4 u = Vec4::Zero();              ///< U1 [N], U2, U3, U4 [N m] sent
  Vec4 u_unlimited = Vec4::Zero();    ///< before the actuator limits and the mixer
  RotorVector<T> motor_thrust = RotorVector<T>::Zero(4);  ///< per-motor thrusts [N] (size N) when the mixer is enabled
  PidPositionOutput<T> position{};    ///< v_sp, e_v, a_sp, F, i_v, phi_d, theta_d, U1
  PidAttitudeOutput<T> attitude{};    ///< e, w_sp, e_w, i_w, torque
  T psi_d = T(0);                     ///< yaw setpoint [rad]
  T hover_thrust = T(0);              ///< T_h used [N]
  T hover_thrust_std = T(0);          ///< its standard deviation [N]
  Vec3 accel = Vec3::Zero();          ///< filtered measured acceleration [m/s^2]
  Vec3 rate_dot = Vec3::Zero();       ///< filtered rate derivative [rad/s^2]
  std::uint32_t flags = 0;            ///< OR of every stage's flags (quavctl::flag)
  /// True when the step was rejected and the safe output returned (flag::kFaultMask).
  bool fault() const noexcept { return (flags & flag::kFaultMask) != 0; }
};

/// The PID baseline (beyond the paper): PX4's cascaded P/PID structure on the plant of eq. (4),
/// with a hover-thrust estimator for the mass, and the cascade's limits and mixer.
template <class T>
class PidController {
 public:
  using State = StateVector<T>;         ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< 3-vector in the scalar T
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1..U4 vector

  /// The default parameters: every member starts as set_params(PidParams<T>{}) leaves it
  /// (tests/cpp/test_pid_baseline.cpp), with no report or parameter copy on the stack.
  PidController() noexcept = default;

  /// Validate and apply the parameters; invalid input keeps the old ones and returns the issues.
  ValidationReport set_params(const PidParams<T>& p) noexcept {
    ValidationReport r;
    set_params_into(r, p);
    return r;
  }
  /// As set_params(), with the issues appended to r (no report of its own); true when applied.
  bool set_params_into(ValidationReport& r, const PidParams<T>& p) noexcept {
    const std::size_t before = r.size() + r.dropped();
    p.validate_into(r);
    if (r.size() + r.dropped() != before) return false;
    apply(p, r);
    return true;
  }
  /// The parameters in use.
  const PidParams<T>& params() const noexcept { return p_; }

  /// Integrators to zero, T_h to hover_thrust0; the derivative filters restart.
  void reset() noexcept {
    pos_.reset();
    att_.reset();
    hte_.reset();
    n_prev_ = 0;
    accel_.setZero();
    rate_dot_.setZero();
    tz_f_ = tz_prev_ = T(0);
  }

  /// The hover-thrust estimate T_h [N].
  T hover_thrust() const noexcept { return hte_.hover_thrust(); }
  /// The mass the hover-thrust estimate implies, T_h / g [kg].
  T m_hat() const noexcept { return hte_.hover_thrust() / p_.model.gravity; }

  /// One control step of dt [s] for the measured state x and the reference ref: the command
  /// and diagnostics, with the integrators, filters and T_h advanced. A faulty input returns the
  /// safe output (U1 = T_h, zero torques) and changes no state.
  PidOutput<T> step(const State& x, const Reference<T>& ref, T dt) noexcept {
    PidOutput<T> out;
    out.flags = input_faults(x, ref, dt);
    if (!(dt <= p_.dt_max)) out.flags |= flag::kBadDt;
    if (out.flags) return safe(out);
    const T g = p_.model.gravity;
    const Vec3 v = x.template segment<3>(idx::vel), w = x.template segment<3>(idx::rate);

    // measured derivatives (first differences, first-order low-pass) and the estimator
    Vec3 accel = accel_, rate_dot = rate_dot_;
    T tz_f = tz_f_;
    HoverThrustEstimator<T> hte = hte_;
    if (n_prev_ > 0) {
      const Vec3 a_raw = (v - v_prev_) / dt, wd_raw = (w - w_prev_) / dt;
      // the filters start at their first sample; the filtered thrust and acceleration
      // pass the same filter, so they stay aligned in time
      const T aa = n_prev_ > 1 ? lpf_gain(p_.accel_lpf_hz, dt) : T(1);
      const T ad = n_prev_ > 1 ? lpf_gain(p_.dterm_lpf_hz, dt) : T(1);
      accel += aa * (a_raw - accel);
      rate_dot += ad * (wd_raw - rate_dot);
      tz_f += aa * (tz_prev_ - tz_f);
      if (p_.hte_enabled && (hte.update(accel[2], tz_f, g, dt) & HoverThrustEstimator<T>::kClamped))
        out.flags |= flag::kAdaptClamp;
    }
    out.accel = accel;
    out.rate_dot = rate_dot;
    out.hover_thrust = hte.hover_thrust();
    out.hover_thrust_std = hte.stddev();

    // position -> thrust vector and attitude command
    out.psi_d = ref.psi;
    out.position = pos_.compute(x.template segment<3>(idx::pos), v, accel, ref.p, ref.v, ref.a, ref.psi,
                                out.hover_thrust, g, p_.actuator);
    // attitude -> rates -> torques
    const Vec3 att_d(out.position.phi_d, out.position.theta_d, ref.psi);
    out.attitude = att_.compute(x.template segment<3>(idx::att), w, rate_dot, att_d, ref.psi_dot);

    // limits and mixing
    out.u << out.position.u1, out.attitude.torque;
    out.u_unlimited = out.u;
    std::uint32_t sat_flags = p_.actuator.apply(out.u);
    if (p_.mixer.enabled) sat_flags |= mixer_.mix(out.u, out.motor_thrust);
    out.flags |= out.position.flags | out.attitude.flags | sat_flags;
    if (!out.u.allFinite() || !out.position.int_err.allFinite() || !out.attitude.rate_err.allFinite() ||
        !accel.allFinite() || !rate_dot.allFinite() || !std::isfinite(tz_f) || out.fault()) {
      out.flags |= flag::kNonFiniteOutput;
      return safe(out);
    }

    // anti-windup from what was actually cut, then commit everything
    const Vec4 cut = out.u_unlimited - out.u;  // > 0: cut from above
    if ((sat_flags & flag::kSatU1) && cut[0] * out.position.vel_err[2] > T(0)) out.position.int_err[2] = T(0);
    pos_.integrate(out.position, dt);
    const Vec3 sign_cut(sgn(cut[1]), sgn(cut[2]), sgn(cut[3]));
    att_.integrate(out.attitude, (sat_flags >> 9) & 7u, sign_cut, dt);
    hte_ = hte;
    accel_ = accel;
    rate_dot_ = rate_dot;
    tz_f_ = tz_f;
    v_prev_ = v;
    w_prev_ = w;
    tz_prev_ = out.u[0] * std::cos(x[idx::phi]) * std::cos(x[idx::theta]);
    if (n_prev_ < 2) ++n_prev_;
    return out;
  }

 private:
  static_assert(flag::kSatU2 == (1u << 9) && flag::kSatU4 == (1u << 11), "torque flags are bits 9-11");

  static T lpf_gain(T hz, T dt) noexcept {
    const T tau = T(1) / (T(2) * pi_v<T>() * hz);
    return dt / (dt + tau);
  }

  /// p is valid (checked by the caller); the components check their parts again into r.
  void apply(const PidParams<T>& p, ValidationReport& r) noexcept {
    p_ = p;
    pos_.set_params_into(r, p.position);
    att_.set_params_into(r, p.attitude, p.model.inertia);
    hte_.set_params_into(r, p.hte, p.model.mass * p.model.gravity);
    mixer_.apply(p.mixer, p.model.arm_length);  // validated with p (PidParams::validate_into)
    reset();
  }

  /// U1 = T_h, zero torques, through the same limits and mixer as a normal output.
  PidOutput<T>& safe(PidOutput<T>& out) const noexcept {
    out.hover_thrust = hte_.hover_thrust();
    out.hover_thrust_std = hte_.stddev();
    out.u << hte_.hover_thrust(), T(0), T(0), T(0);
    out.u_unlimited = out.u;
    p_.actuator.apply(out.u);
    if (p_.mixer.enabled) mixer_.mix(out.u, out.motor_thrust);
    return out;
  }

  PidParams<T> p_{};
  PidPosition<T> pos_{};
  PidAttitude<T> att_{};
  HoverThrustEstimator<T> hte_{};
  MotorMixer<T> mixer_{};
  int n_prev_ = 0;  ///< steps committed so far, saturating at 2 (derivative filters' start)
  Vec3 v_prev_ = Vec3::Zero(), w_prev_ = Vec3::Zero();
  Vec3 accel_ = Vec3::Zero(), rate_dot_ = Vec3::Zero();
  T tz_prev_ = T(0), tz_f_ = T(0);
};

using PidParamsd = PidParams<double>;
using PidParamsf = PidParams<float>;
using PidControllerd = PidController<double>;
using PidControllerf = PidController<float>;

}  // namespace quavctl
