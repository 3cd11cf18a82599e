// quavctl/sim/rigid_body.hpp - a rigid-body multirotor with N rotors (4 to 8) and first-order
// rotor-speed dynamics: the plant that replaces eq. (4) when the actuator matters.
//
// State: position p and velocity v in the world frame (x, y, z up, as eq. 4), attitude
// as a unit quaternion q (body to world; renormalised after every step, so the plant
// has no Euler singularity), body rates omega = (p, q, r) in the body frame (x forward,
// y left, z up), and the N rotor speeds w_k [rad/s]. With R = R(q):
//   p_dot     = v
//   v_dot     = R F_b / m - k_t .* v / m - g e3 + Delta_xyz                (Newton)
//   q_dot     = q (x) (0, omega) / 2
//   J omega_dot = tau - omega x J omega + sd k_r d .* omega + J Delta_ang  (Euler)
//   w_dot_k   = (w_c,k - w_k) / motor_tau_k                               (rotor lag, per rotor)
// The rotors are a RotorLayout (rotor_layout.hpp): rotor k at r_k with thrust axis a_k gives
// f_k = k_f,k w_k^2 along a_k, so F_b = sum f_k a_k and tau = rows 1..3 of B f (r_k x f_k a_k
// plus the drag torque -spin_k (k_m/k_f)_k f_k a_k). RigidBodyParams::layout with count 0
// (the default) is the paper's X of motor_mixer.hpp (RotorLayout::paper_x of
// VehicleParams::arm_length) with the k_f, k_m, motor_tau, w_min, w_max of RigidBodyParams
// for every rotor; a layout of its own gives each rotor its k_f, k_m, motor_tau and speed
// limits sqrt(f_min / k_f), sqrt(f_max / k_f).
// J is the full body-frame inertia tensor RigidBodyParams::inertia (symmetric positive
// definite, checked), or diag(VehicleParams::inertia) when that is zero (the default, the
// paper's vehicle). The controllers' VehicleParams keep the diagonal (the paper's model):
// a vehicle with products of inertia gives the controller the diagonal of its body-frame
// tensor and the plant the whole tensor.
// Input: the controller's U1..U4 (collective thrust [N], body moments [N m]) are
// allocated by the layout's pseudo-inverse (control_allocator.hpp, no desaturation) to
// rotor thrusts f_c,k and speed commands w_c,k = sqrt(max(f_c,k, 0) / k_f,k), clipped to
// [w_min,k, w_max,k]; a clip sets kClipMin / kClipMax and is counted (clip_steps()).
// A non-finite U (or dt) is rejected: the previous command is held, kNonFiniteInput
// (kBadDt) is set. The mass m(t) and Delta(t) come from the environment as in
// Plant::rk4_step: Delta_x,y,z are accelerations (as eq. 4 and the ASMC read them);
// Delta_phi,theta,psi are angular accelerations, applied as body torques J Delta_ang
// (what eq. (4) gives at small angles, where body rates and Euler rates agree). The
// drag terms k_t = VehicleParams::trans_drag (world frame, per axis, as eq. 4) and
// sd k_r d = VehicleParams::rot_drag_gain() (body rates) are on when `drag` is set.
// Integration: classical RK4 for (p, v, q, omega) with the environment sampled at t,
// t + dt/2, t + dt (the calls Plant::rk4_step makes). The command is held over a step,
// so the rotor ODE is linear and solved exactly, w(t + s) = w_c + (w(t) - w_c)
// e^(-s/motor_tau); the RK4 stages use those speeds. motor_tau = 0 is the limit
// w = w_c (instant rotors: thrust and torques follow U exactly unless clipped).
// euler_state() gives the 12-element state of quavctl::idx for the controller: ZYX
// angles from q (psi unwrapped, continuous across +-pi) and Euler rates from the body
// rates, eta_dot = W(eta)^-1 omega (singular only at theta = +-pi/2, in that output).
// Departures from a full vehicle model: the payload changes m but not J (as eq. 4);
// no rotor inertia (no rotor gyroscopic or reaction torque), no blade flapping or
// induced drag, no ground effect.
// Defaults: the paper's vehicle (VehicleParams: 2 kg, Table 1 inertia and arm) with
// k_f = 1e-5 N/(rad/s)^2 and w_max chosen so that 4 k_f w_max^2 = 2 m g = 39.2 N
// (thrust-to-weight 2, hover at 700 rad/s), k_m / k_f = 0.016 m (MixerParams' ratio).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "quavctl/math.hpp"
#include "quavctl/control_allocator.hpp"
#include "quavctl/rotor_layout.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {
namespace sim {

/// Flags returned by RigidBody::step().
namespace rotor_flag {
constexpr std::uint32_t kClipMin = 1u << 0;         ///< a rotor speed command below w_min was raised to it
constexpr std::uint32_t kClipMax = 1u << 1;         ///< a rotor speed command above w_max was lowered to it
constexpr std::uint32_t kNonFiniteInput = 1u << 2;  ///< U had NaN/inf: the previous command was held
constexpr std::uint32_t kBadDt = 1u << 3;           ///< dt <= 0 or not finite: the step was not taken
constexpr std::uint32_t kClipMask = kClipMin | kClipMax;  ///< either rotor speed clip
}  // namespace rotor_flag

/// The rigid body's actuator and inertia beyond VehicleParams: rotor coefficients, speed
/// limits and lag of the default X (or a RotorLayout), the drag switch and the full inertia tensor.
template <class T>
struct RigidBodyParams {
  using Mat3 = Eigen::Matrix<T, 3, 3>;     ///< 3x3 matrix (the inertia tensor)
  T k_f = T(1e-5);                         ///< rotor thrust coefficient [N/(rad/s)^2] (the default X)
  T k_m = T(1.6e-7);                       ///< rotor drag-torque coefficient [N m/(rad/s)^2] (the default X)
  T motor_tau = T(0.02);                   ///< rotor-speed time constant [s]; 0 = instant rotors (the default X)
  T w_min = T(0);                          ///< rotor speed limits [rad/s] (the default X)
  T w_max = std::sqrt(T(9.8) / T(1e-5));   ///< 4 k_f w_max^2 = 39.2 N = 2 m g of the 2 kg vehicle
  bool drag = true;                        ///< apply the vehicle's linear drag (trans_drag, rot_drag)
  RotorLayout<T> layout{};                 ///< count 0: the paper's X with the fields above; else these rotors
  Mat3 inertia = Mat3::Zero();             ///< body-frame tensor [kg m^2]; zero: diag(VehicleParams::inertia)

  /// The thrust of one default-X rotor at w_max, k_f w_max^2 [N].
  T max_rotor_thrust() const noexcept { return k_f * w_max * w_max; }

  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "rigid_body") const noexcept {
    ValidationReport r;
    r.positive(prefix, "k_f", k_f);
    r.positive(prefix, "k_m", k_m);
    if (!(std::isfinite(motor_tau) && motor_tau >= T(0) && motor_tau <= T(1)))
      r.add(prefix, "motor_tau", "[0, 1]", double(motor_tau));
    r.nonnegative(prefix, "w_min", w_min);
    if (!(std::isfinite(w_max) && w_max > w_min)) r.add(prefix, "w_max", "(w_min, inf)", double(w_max));
    if (layout.count != 0) layout.validate_into(r, prefix);
    if (!(inertia.isZero(T(0)) || inertia_ok())) r.add(prefix, "inertia", "symmetric positive definite (or zero)", double(inertia(0, 0)));
    return r;
  }
  /// inertia is finite, symmetric (within 1e-9 of its largest entry) and positive definite
  /// (leading principal minors > 0).
  bool inertia_ok() const noexcept {
    if (!all_finite(inertia)) return false;
    const T scale = inertia.cwiseAbs().maxCoeff();
    if (!((inertia - inertia.transpose()).cwiseAbs().maxCoeff() <= T(1e-9) * scale)) return false;
    const Mat3& J = inertia;
    const T m1 = J(0, 0), m2 = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    const T det = J(0, 0) * (J(1, 1) * J(2, 2) - J(1, 2) * J(2, 1)) - J(0, 1) * (J(1, 0) * J(2, 2) - J(1, 2) * J(2, 0)) +
                  J(0, 2) * (J(1, 0) * J(2, 1) - J(1, 1) * J(2, 0));
    return m1 > T(0) && m2 > T(0) && det > T(0);
  }
};

/// A rigid-body multirotor with N rotors (4 to 8) and first-order rotor-speed lag: quaternion
/// attitude, body rates, the plant that replaces eq. (4) when the actuator matters (header comment).
template <class T>
class RigidBody {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< 3-vector (world or body frame, as named)
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m], or (F, tau_x, tau_y, tau_z)
  using Mat3 = Eigen::Matrix<T, 3, 3>;  ///< 3x3 matrix (rotation, inertia)
  using Rotors = RotorVector<T>;          ///< per-rotor speeds [rad/s] (size N)
  using Body = Eigen::Matrix<T, 13, 1>;  ///< p (0-2), v (3-5), q = (w, x, y, z) (6-9), omega (10-12)
  using State = typename Plant<T>::State;  ///< the 12-element Euler state of eq. (4) the controllers see
  using Input = typename Plant<T>::Input;  ///< the controller's U1 [N], U2..U4 [N m]
  using Disturbance = typename Plant<T>::Disturbance;  ///< Delta of eq. (4): x, y, z [m/s^2], phi, theta, psi [rad/s^2]
  /// Offsets into Body: position p, velocity v, quaternion q = (w, x, y, z), body rates omega.
  ///@{
  static constexpr int kP = 0, kV = 3, kQ = 6, kW = 10;
  ///@}

  RigidBody() noexcept {
    set_params(VehicleParams<T>{}, RigidBodyParams<T>{});
    reset(State::Zero(), vp_.mass);
  }

  /// Vehicle (body) and rotor parameters; keeps the old ones and returns the issues if
  /// either is invalid. Names: "vehicle.*", "rigid_body.*" ("rigid_body.layout.*").
  ValidationReport set_params(const VehicleParams<T>& vp, const RigidBodyParams<T>& rp) noexcept {
    ValidationReport r = vp.validate("vehicle");
    r.merge(rp.validate());
    if (!r.ok()) return r;
    ControlAllocator<T> alloc;
    const bool paper = rp.layout.count == 0;
    const RotorLayout<T>& l = paper ? layout_ : rp.layout;
    if (paper) {
      Rotor<T> like;
      like.k_f = rp.k_f;
      like.k_m = rp.k_m;
      like.motor_tau = rp.motor_tau;
      like.f_min = rp.k_f * rp.w_min * rp.w_min;
      like.f_max = rp.max_rotor_thrust();
      layout_ = RotorLayout<T>::paper_x(vp.arm_length, like);
      alloc.set_paper_x(vp.arm_length, rp.k_m / rp.k_f, like.f_min, like.f_max);
    } else if (!alloc.set_layout_into(r, l, "rigid_body")) {
      return r;
    }
    if (!paper) layout_ = rp.layout;
    alloc_ = alloc;
    n_ = layout_.count;
    planar_ = true;
    for (int k = 0; k < n_; ++k) {
      const Rotor<T>& ro = layout_.rotors[k];
      kf_[k] = ro.k_f;
      tau_[k] = ro.motor_tau;
      w_lo_[k] = paper ? rp.w_min : std::sqrt(ro.f_min / ro.k_f);
      w_hi_[k] = paper ? rp.w_max : std::sqrt(ro.f_max / ro.k_f);
      f_lo_[k] = paper ? rp.k_f * rp.w_min * rp.w_min : ro.f_min;
      f_hi_[k] = paper ? rp.max_rotor_thrust() : ro.f_max;
      planar_ = planar_ && ro.axis[0] == T(0) && ro.axis[1] == T(0) && ro.axis[2] == T(1);
    }
    diagonal_ = rp.inertia.isZero(T(0));
    J_ = diagonal_ ? Mat3(vp.inertia.asDiagonal()) : rp.inertia;
    if (!diagonal_) J_inv_ = inverse3(J_);
    vp_ = vp;
    rp_ = rp;
    return r;
  }
  /// The true vehicle (mass, inertia diagonal, arm, drag, gravity).
  const VehicleParams<T>& vehicle() const noexcept { return vp_; }
  /// The rotor, inertia and drag parameters in use.
  const RigidBodyParams<T>& params() const noexcept { return rp_; }
  /// The rotors flown (the paper's X built from the parameters when layout.count is 0).
  const RotorLayout<T>& layout() const noexcept { return layout_; }
  /// The allocation of U to rotor thrusts (no desaturation).
  const ControlAllocator<T>& allocator() const noexcept { return alloc_; }
  /// The body-frame inertia tensor in use [kg m^2].
  const Mat3& inertia() const noexcept { return J_; }
  /// The number N of rotors flown.
  int rotor_count() const noexcept { return n_; }

  /// Rotor speed that carries `mass` in hover, sqrt(m g / (4 k_f)), within the limits
  /// (rotor 1's, k = 0, for a layout of its own: hover_speeds()).
  T hover_speed(T mass) const noexcept { return hover_speeds(mass)[0]; }
  /// Each rotor's speed in hover with `mass`: f_k = P(k, 0) m g (equal shares on a symmetric layout).
  Rotors hover_speeds(T mass) const noexcept {
    Rotors w(n_);
    if (rp_.layout.count == 0) {
      w.setConstant(sat(std::sqrt(mass * vp_.gravity / (T(4) * rp_.k_f)), rp_.w_min, rp_.w_max));
      return w;
    }
    for (int k = 0; k < n_; ++k)
      w[k] = sat(std::sqrt(std::max(alloc_.pseudo_inverse()(k, 0) * mass * vp_.gravity, T(0)) / kf_[k]), w_lo_[k], w_hi_[k]);
    return w;
  }

  /// Start at the Euler state x (quavctl::idx layout: ZYX angles, Euler rates) with the
  /// rotors at `w0` (size N, clipped into the limits); the clip counter restarts.
  void reset(const State& x, const Rotors& w0) noexcept {
    b_.template segment<3>(kP) = x.template segment<3>(idx::pos);
    b_.template segment<3>(kV) = x.template segment<3>(idx::vel);
    const T ph = x[idx::phi] / 2, th = x[idx::theta] / 2, ps = x[idx::psi] / 2;
    const T cf = std::cos(ph), sf = std::sin(ph), ct = std::cos(th), st = std::sin(th);
    const T cp = std::cos(ps), sp = std::sin(ps);
    b_[kQ + 0] = cf * ct * cp + sf * st * sp;  // q = q_z(psi) q_y(theta) q_x(phi)
    b_[kQ + 1] = sf * ct * cp - cf * st * sp;
    b_[kQ + 2] = cf * st * cp + sf * ct * sp;
    b_[kQ + 3] = cf * ct * sp - sf * st * cp;
    b_.template segment<3>(kW) = body_rates_from_euler(x);
    w_.resize(n_);
    for (int k = 0; k < n_; ++k) w_[k] = sat(k < int(w0.size()) ? w0[k] : T(0), w_lo_[k], w_hi_[k]);
    w_cmd_ = w_;
    psi_ = x[idx::psi];
    psi_raw_ = yaw_raw();
    clip_steps_ = 0;
  }
  /// Start at x with the rotors at the hover speeds of `mass`.
  void reset(const State& x, T mass) noexcept { reset(x, hover_speeds(mass)); }

  /// One step of length dt with U held. `env(t, m, d)` fills the mass and the
  /// disturbance at t (called at t, t + dt/2, t + dt). Returns rotor_flag bits.
  template <class Env>
  std::uint32_t step(const Input& u, T t, T dt, Env&& env) noexcept {
    std::uint32_t fl = 0;
    if (!(std::isfinite(dt) && dt > T(0))) return rotor_flag::kBadDt;
    if (u.allFinite()) {
      const Rotors f = alloc_.to_thrusts(u);
      for (int k = 0; k < n_; ++k) {
        if (f[k] < f_lo_[k]) {  // includes a negative thrust, which no rotor gives
          w_cmd_[k] = w_lo_[k];
          fl |= rotor_flag::kClipMin;
        } else if (f[k] > f_hi_[k]) {
          w_cmd_[k] = w_hi_[k];
          fl |= rotor_flag::kClipMax;
        } else {
          w_cmd_[k] = std::sqrt(f[k] / kf_[k]);
        }
      }
    } else {
      fl |= rotor_flag::kNonFiniteInput;
    }
    if (fl & rotor_flag::kClipMask) ++clip_steps_;
    // exact rotor response to the held command at s = 0, dt/2, dt
    Rotors w_half = w_cmd_, w_end = w_cmd_;
    for (int k = 0; k < n_; ++k) {
      if (tau_[k] > T(0)) {
        const T e_half = std::exp(-dt / (T(2) * tau_[k])), e_end = e_half * e_half;
        w_half[k] = w_cmd_[k] + e_half * (w_[k] - w_cmd_[k]);
        w_end[k] = w_cmd_[k] + e_end * (w_[k] - w_cmd_[k]);
      } else {
        w_[k] = w_cmd_[k];
      }
    }
    T m;
    Disturbance d;
    env(t, m, d);
    const Body k1 = derivative(b_, w_, m, d);
    env(t + dt / 2, m, d);
    const Body k2 = derivative(b_ + (dt / 2) * k1, w_half, m, d);
    const Body k3 = derivative(b_ + (dt / 2) * k2, w_half, m, d);
    env(t + dt, m, d);
    const Body k4 = derivative(b_ + dt * k3, w_end, m, d);
    b_ += (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
    b_.template segment<4>(kQ).normalize();
    w_ = w_end;
    // unwrap yaw: the raw ZYX yaw jumps by 2 pi at +-pi, the state's psi does not
    const T raw = yaw_raw();
    psi_ += wrap_pi(raw - psi_raw_);
    psi_raw_ = raw;
    return fl;
  }

  /// Rotor thrusts k_f,k w_k^2 at speeds w.
  Rotors thrusts(const Rotors& w) const noexcept {
    Rotors f(n_);
    for (int k = 0; k < n_; ++k) f[k] = kf_[k] * w[k] * w[k];
    return f;
  }

  /// d(body)/dt at rotor speeds w, mass m and disturbance d (rotor speeds are inputs here).
  Body derivative(const Body& b, const Rotors& w, T m, const Disturbance& d) const noexcept {
    const Rotors f = thrusts(w);
    const Vec4 u = alloc_.to_inputs(f);  // (thrust along body z, tau_x, tau_y, tau_z)
    const T qw = b[kQ], qx = b[kQ + 1], qy = b[kQ + 2], qz = b[kQ + 3];
    const T ox = b[kW], oy = b[kW + 1], oz = b[kW + 2];
    const Vec3 e3(T(2) * (qx * qz + qw * qy), T(2) * (qy * qz - qw * qx), T(1) - T(2) * (qx * qx + qy * qy));
    Body db;
    db.template segment<3>(kP) = b.template segment<3>(kV);
    Vec3 acc = e3 * (u[0] / m) + d.template head<3>();
    if (!planar_) {  // tilted rotors: the in-plane body force R (F_x, F_y, 0) / m
      T fx = T(0), fy = T(0);
      for (int k = 0; k < n_; ++k) {
        fx += f[k] * layout_.rotors[k].axis[0];
        fy += f[k] * layout_.rotors[k].axis[1];
      }
      const Vec3 e1(T(1) - T(2) * (qy * qy + qz * qz), T(2) * (qx * qy + qw * qz), T(2) * (qx * qz - qw * qy));
      const Vec3 e2(T(2) * (qx * qy - qw * qz), T(1) - T(2) * (qx * qx + qz * qz), T(2) * (qy * qz + qw * qx));
      acc += (e1 * fx + e2 * fy) / m;
    }
    acc[2] -= vp_.gravity;
    if (rp_.drag) acc -= vp_.trans_drag.cwiseProduct(b.template segment<3>(kV)) / m;
    db.template segment<3>(kV) = acc;
    db[kQ + 0] = T(0.5) * (-qx * ox - qy * oy - qz * oz);
    db[kQ + 1] = T(0.5) * (qw * ox + qy * oz - qz * oy);
    db[kQ + 2] = T(0.5) * (qw * oy - qx * oz + qz * ox);
    db[kQ + 3] = T(0.5) * (qw * oz + qx * oy - qy * ox);
    const Vec3 om = b.template segment<3>(kW);
    if (diagonal_) {  // the paper's diagonal J (element-wise, as eq. 4)
      const Vec3& J = vp_.inertia;
      const Vec3 h = J.cwiseProduct(om);
      const Vec3 gyro(om[1] * h[2] - om[2] * h[1], om[2] * h[0] - om[0] * h[2], om[0] * h[1] - om[1] * h[0]);
      Vec3 tau = u.template tail<3>() - gyro + J.cwiseProduct(d.template tail<3>());  // - omega x J omega
      if (rp_.drag) tau += vp_.rot_drag_gain().cwiseProduct(om);
      db.template segment<3>(kW) = tau.cwiseQuotient(J);
    } else {
      const Vec3 h = J_ * om;
      const Vec3 gyro(om[1] * h[2] - om[2] * h[1], om[2] * h[0] - om[0] * h[2], om[0] * h[1] - om[1] * h[0]);
      Vec3 tau = u.template tail<3>() - gyro + J_ * d.template tail<3>();
      if (rp_.drag) tau += vp_.rot_drag_gain().cwiseProduct(om);
      db.template segment<3>(kW) = J_inv_ * tau;
    }
    return db;
  }

  /// The 12-element Euler state (quavctl::idx) the controller's measurement model takes.
  State euler_state() const noexcept {
    State x;
    x.template segment<3>(idx::pos) = b_.template segment<3>(kP);
    x.template segment<3>(idx::vel) = b_.template segment<3>(kV);
    const T qw = b_[kQ], qx = b_[kQ + 1], qy = b_[kQ + 2], qz = b_[kQ + 3];
    const T phi = std::atan2(T(2) * (qw * qx + qy * qz), T(1) - T(2) * (qx * qx + qy * qy));
    const T theta = std::asin(sat(T(2) * (qw * qy - qx * qz), T(-1), T(1)));
    x[idx::phi] = phi;
    x[idx::theta] = theta;
    x[idx::psi] = psi_;
    const T cf = std::cos(phi), sf = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
    const T p = b_[kW], q = b_[kW + 1], r = b_[kW + 2];
    const T a = q * sf + r * cf;
    x[idx::p] = p + a * st / ct;
    x[idx::q] = q * cf - r * sf;
    x[idx::r] = a / ct;
    return x;
  }

  /// Body rates omega = W(eta) eta_dot for an Euler state x (ZYX).
  static Vec3 body_rates_from_euler(const State& x) noexcept {
    const T cf = std::cos(x[idx::phi]), sf = std::sin(x[idx::phi]);
    const T ct = std::cos(x[idx::theta]), st = std::sin(x[idx::theta]);
    const T fd = x[idx::p], td = x[idx::q], pd = x[idx::r];
    return Vec3(fd - pd * st, td * cf + pd * sf * ct, -td * sf + pd * cf * ct);
  }

  /// The 13-element rigid-body state (layout of Body).
  const Body& body() const noexcept { return b_; }
  /// The body rates omega = (p, q, r) [rad/s], body frame.
  Vec3 body_rates() const noexcept { return b_.template segment<3>(kW); }
  /// Rotation body -> world.
  Eigen::Matrix<T, 3, 3> rotation() const noexcept {
    const T qw = b_[kQ], qx = b_[kQ + 1], qy = b_[kQ + 2], qz = b_[kQ + 3];
    Eigen::Matrix<T, 3, 3> R;
    R << T(1) - T(2) * (qy * qy + qz * qz), T(2) * (qx * qy - qw * qz), T(2) * (qx * qz + qw * qy),
        T(2) * (qx * qy + qw * qz), T(1) - T(2) * (qx * qx + qz * qz), T(2) * (qy * qz - qw * qx),
        T(2) * (qx * qz - qw * qy), T(2) * (qy * qz + qw * qx), T(1) - T(2) * (qx * qx + qy * qy);
    return R;
  }
  /// The rotor speeds w_k [rad/s] now.
  const Rotors& rotor_speeds() const noexcept { return w_; }
  /// The rotor speed commands w_c,k [rad/s] of the last step, after the clip to [w_min, w_max].
  const Rotors& rotor_command() const noexcept { return w_cmd_; }
  /// (F, tau_x, tau_y, tau_z) the rotors produce now (F: the thrust along body z).
  Vec4 rotor_inputs() const noexcept { return alloc_.to_inputs(thrusts(w_)); }
  /// Steps whose rotor command was clipped since reset().
  long clip_steps() const noexcept { return clip_steps_; }

 private:
  T yaw_raw() const noexcept {
    const T qw = b_[kQ], qx = b_[kQ + 1], qy = b_[kQ + 2], qz = b_[kQ + 3];
    return std::atan2(T(2) * (qw * qz + qx * qy), T(1) - T(2) * (qy * qy + qz * qz));
  }
  static Mat3 inverse3(const Mat3& J) noexcept {
    Mat3 c;
    c << J(1, 1) * J(2, 2) - J(1, 2) * J(2, 1), J(0, 2) * J(2, 1) - J(0, 1) * J(2, 2), J(0, 1) * J(1, 2) - J(0, 2) * J(1, 1),
        J(1, 2) * J(2, 0) - J(1, 0) * J(2, 2), J(0, 0) * J(2, 2) - J(0, 2) * J(2, 0), J(0, 2) * J(1, 0) - J(0, 0) * J(1, 2),
        J(1, 0) * J(2, 1) - J(1, 1) * J(2, 0), J(0, 1) * J(2, 0) - J(0, 0) * J(2, 1), J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    const T det = J(0, 0) * c(0, 0) + J(0, 1) * c(1, 0) + J(0, 2) * c(2, 0);
    return c / det;
  }

  VehicleParams<T> vp_{};
  RigidBodyParams<T> rp_{};
  RotorLayout<T> layout_{};
  ControlAllocator<T> alloc_{};
  int n_ = 4;
  bool planar_ = true;    ///< every thrust axis is body +z
  bool diagonal_ = true;  ///< J = diag(VehicleParams::inertia)
  T kf_[kMaxRotors] = {}, tau_[kMaxRotors] = {};
  T w_lo_[kMaxRotors] = {}, w_hi_[kMaxRotors] = {}, f_lo_[kMaxRotors] = {}, f_hi_[kMaxRotors] = {};
  Mat3 J_ = Mat3::Zero(), J_inv_ = Mat3::Zero();
  Body b_ = Body::Zero();
  Rotors w_ = Rotors::Zero(4);
  Rotors w_cmd_ = Rotors::Zero(4);
  T psi_ = T(0);      ///< unwrapped yaw
  T psi_raw_ = T(0);  ///< yaw of the quaternion at the last step, in (-pi, pi]
  long clip_steps_ = 0;
};

using RigidBodyParamsd = RigidBodyParams<double>;
using RigidBodyParamsf = RigidBodyParams<float>;
using RigidBodyd = RigidBody<double>;
using RigidBodyf = RigidBody<float>;

}  // namespace sim
}  // namespace quavctl
