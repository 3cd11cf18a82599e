// quavctl/sim/simulator.hpp - closed-loop simulation of Section IV: the plant of eq. (4)
// under the cascade of Fig. 1, with a time-varying mass and disturbances.
//
// The true plant is `plant_model`: kPaper, eq. (4) (plant.hpp, the default, for the
// reproduction), or kRigidBody (rigid_body.hpp, beyond the paper: quaternion attitude,
// body rates, X rotors with first-order speed lag motor_tau and speed limits, built from
// `plant` and `rigid_body`); the rigid body starts with its rotors at the hover speed of
// m(0). Either plant gives the controller, the divergence checks and the recording the
// same 12-element Euler state; the rigid body also counts the plant steps whose rotor
// command was clipped (SimResult::rotor_clip_steps).
// The plant integrates with fixed-step RK4 (default dt = 1e-4 s; mass and
// disturbance sampled at the RK4 stages). The controller runs every
// `control_every` plant steps with dt_c = control_every * dt and its output is held
// between runs (zero-order hold). Every `record_interval` (1 ms by default, a whole
// multiple of dt) one row of `columns()` is recorded (the true state; the `flags`
// column holds the OR of every controller step's flags since the previous row). The
// controller sees the state through `measurement` (sensor point, noise, delay; none by default). The run stops early, with
// `diverged` set and the time and reason recorded, when the state is not finite,
// the position error exceeds max_pos_err, |phi| or |theta| exceeds max_tilt, or a
// rate exceeds max_rate. `controller_kind` selects what flies: the cascade (`controller`)
// or the PID baseline (`pid`, pid_baseline.hpp); the baseline's output is recorded in the
// same columns (phi_cmd/theta_cmd its attitude command, *_ref its attitude command and
// rate setpoint, Ux..Uz its thrust vector, m_hat = T_h / g, dhat = (T_h / g) i_v the
// velocity integrator as a force, e_* and edot_* its attitude and rate errors; columns
// of the sliding-mode laws stay zero). This is simulation code: it allocates its result buffer
// once per run, before the loop.
#pragma once

#include <Eigen/Core>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "quavctl/cascade.hpp"
#include "quavctl/pid_baseline.hpp"
#include "quavctl/plant.hpp"
#include "quavctl/sim/disturbance.hpp"
#include "quavctl/sim/mass_profile.hpp"
#include "quavctl/sim/measurement.hpp"
#include "quavctl/sim/rigid_body.hpp"
#include "quavctl/sim/trajectory.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {
namespace sim {

/// The thresholds beyond which the simulator calls a flight diverged and stops it.
template <class T>
struct DivergenceLimits {
  T max_pos_err = T(10);    ///< [m], any axis
  T max_tilt = T(1.5);      ///< [rad], |phi| or |theta|
  T max_rate = T(100);      ///< [rad/s], any body rate

  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "limits") const noexcept {
    ValidationReport r;
    r.positive(prefix, "max_pos_err", max_pos_err);
    r.positive(prefix, "max_tilt", max_tilt);
    r.positive(prefix, "max_rate", max_rate);
    return r;
  }
};

/// Which controller flies the simulation.
enum class ControllerKind : int { kCascade = 0, kPid = 1 };
/// Which model is the true plant.
enum class PlantModel : int { kPaper = 0, kRigidBody = 1 };

/// One closed-loop flight of Section IV: the true plant, the controller, the reference,
/// mass and disturbance, the step sizes and what the controller sees.
template <class T>
struct SimConfig {
  using State = typename Plant<T>::State;  ///< the 12 states of eq. (4) (layout quavctl::idx)
  VehicleParams<T> plant{};          ///< the true vehicle (its mass is replaced by `mass`)
  CascadeParams<T> controller{};     ///< controller gains, nominal model and printed forms
  ControllerKind controller_kind = ControllerKind::kCascade;  ///< the cascade or the PID baseline
  PidParams<T> pid{};                ///< the PID baseline (used when controller_kind is kPid)
  Trajectory<T> trajectory = Trajectory<T>::case1();  ///< reference p_d(t), psi_d(t) (default: case 1, eq. 50)
  MassProfile<T> mass = MassProfile<T>::case1();      ///< true mass m(t) (default: case 1, eq. 49)
  Disturbance<T> disturbance = Disturbance<T>::sines();  ///< Delta(t) of eq. (4) (default: the project's two sines per channel)
  T dt = T(1e-4);                    ///< plant step [s]
  int control_every = 1;             ///< controller period in plant steps (>= 1)
  T duration = T(30);                ///< [s]
  T record_interval = T(1e-3);       ///< [s], a whole multiple of dt
  bool x0_at_reference = true;       ///< start at rest at p_d(0), level, psi = 0
  State x0 = State::Zero();          ///< used when x0_at_reference is false
  DivergenceLimits<T> limits{};      ///< when the run stops as diverged
  MeasurementParams<T> measurement{};  ///< noise and delay of what the controller sees (none by default)
  PlantModel plant_model = PlantModel::kPaper;  ///< eq. (4), or the rigid body with rotors
  RigidBodyParams<T> rigid_body{};   ///< rotors, motor lag and drag switch of the rigid body (body: `plant`)

  /// Plant steps per recorded row, record_interval / dt rounded.
  int record_every() const noexcept { return int(std::lround(record_interval / dt)); }

  /// The violated constraints of the whole configuration (names "plant.<field>", "controller.<field>", "pid.<field>", ...).
  ValidationReport validate() const noexcept {
    ValidationReport r = plant.validate("plant");
    r.merge(controller.validate(), "controller");
    r.merge(pid.validate(), "pid");
    const int kind = int(controller_kind);
    if (kind < 0 || kind > 1) r.add("", "controller_kind", "{0 cascade, 1 pid}", double(kind));
    const bool pid_flies = controller_kind == ControllerKind::kPid;
    const T dt_max = pid_flies ? pid.dt_max : controller.dt_max;
    r.merge(trajectory.validate());
    r.merge(mass.validate());
    r.merge(disturbance.validate());
    r.merge(limits.validate());
    r.merge(measurement.validate());
    r.merge(rigid_body.validate());
    if (plant_model != PlantModel::kPaper && plant_model != PlantModel::kRigidBody)
      r.add("", "plant_model", "{paper, rigid_body}", double(int(plant_model)));
    if (!(std::isfinite(dt) && dt > T(0) && dt <= T(0.01))) r.add("", "dt", "(0, 0.01]", double(dt));
    if (control_every < 1 || control_every > 1000) r.add("", "control_every", "[1, 1000]", double(control_every));
    else if (std::isfinite(dt) && T(control_every) * dt > dt_max)  // every controller step would fault
      r.add("", "control_every", pid_flies ? "control_every * dt <= pid.dt_max" : "control_every * dt <= controller.dt_max",
            double(control_every));
    else if (!pid_flies && std::isfinite(dt) && T(control_every) * dt > td_dt_max(controller.td.eps))  // the TD's bound
      r.add("", "control_every", "control_every * dt <= controller.td.eps / 4", double(control_every));
    if (!(std::isfinite(duration) && duration > T(0) && duration <= T(36000)))
      r.add("", "duration", "(0, 36000]", double(duration));
    if (std::isfinite(dt) && dt > T(0)) {
      const T ratio = record_interval / dt;
      if (!(std::isfinite(record_interval) && record_interval >= dt &&
            std::abs(ratio - std::round(ratio)) < T(1e-6) * ratio))
        r.add("", "record_interval", "a whole multiple of dt", double(record_interval));
    }
    if (!x0_at_reference) r.finite_each("", "x0", x0);
    if (std::isfinite(dt) && dt > T(0) && control_every >= 1 &&
        measurement.delay_s > T(MeasurementParams<T>::kMaxDelay) * T(control_every) * dt * (T(1) + T(1e-9)))
      r.add("measurement", "delay_s", "[0, 64 controller periods]", double(measurement.delay_s));
    return r;
  }
};

/// Number of recorded columns.
constexpr std::size_t kColumnCount = 77;

/// Names of the recorded columns, in order.
inline const char* const* column_names(std::size_t& n) noexcept {
  static const char* const names[] = {
      "t",
      "x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r",
      "x_d", "y_d", "z_d", "vx_d", "vy_d", "vz_d", "ax_d", "ay_d", "az_d", "psi_d",
      "phi_cmd", "theta_cmd",
      "phi_ref", "theta_ref", "psi_ref", "phi_ref_dot", "theta_ref_dot", "psi_ref_dot",
      "U1", "U2", "U3", "U4", "Ux", "Uy", "Uz",
      "m", "m_hat", "dhat_x", "dhat_y", "dhat_z",
      "s_x", "s_y", "s_z",
      "e_phi", "e_theta", "e_psi", "edot_phi", "edot_theta", "edot_psi",
      "eps_phi", "eps_theta", "eps_psi", "s_phi", "s_theta", "s_psi",
      "sigma_phi", "sigma_theta", "sigma_psi",
      "b0_phi", "b1_phi", "b2_phi", "b0_theta", "b1_theta", "b2_theta", "b0_psi", "b1_psi", "b2_psi",
      "dist_x", "dist_y", "dist_z", "dist_phi", "dist_theta", "dist_psi",
      "flags"};
  static_assert(sizeof(names) / sizeof(names[0]) == kColumnCount, "kColumnCount must match the column list");
  n = sizeof(names) / sizeof(names[0]);
  return names;
}

/// The recording and the counts of one run of Simulator.
template <class T>
struct SimResult {
  std::vector<T> data;              ///< row-major, rows() x cols()
  std::size_t n_cols = 0;           ///< columns per row (those of column_names())
  bool diverged = false;            ///< the run stopped early (divergence_time, divergence_reason say when and why)
  T divergence_time = T(-1);        ///< [s], -1 when not diverged
  const char* divergence_reason = "";  ///< why it diverged ("" when it did not)
  std::size_t fault_steps = 0;      ///< controller steps that returned the safe output
  std::uint32_t flags_seen = 0;     ///< OR of every controller step's flags
  std::size_t control_steps = 0;    ///< controller steps taken
  std::size_t torque_sat_steps = 0; ///< controller steps with a torque limited (SAT_U2..U4 or MOTOR_SAT)
  std::size_t plant_steps = 0;      ///< plant steps taken
  std::size_t rotor_clip_steps = 0; ///< rigid body: plant steps with a rotor command clipped (0 for eq. 4)

  /// The number of recorded rows.
  std::size_t rows() const noexcept { return n_cols ? data.size() / n_cols : 0; }
};

/// The closed loop of Section IV: the plant of eq. (4) (or the rigid body) under the cascade
/// of Fig. 1 or the PID baseline, with m(t) and Delta(t), recorded every record_interval.
template <class T>
class Simulator {
 public:
  using State = typename Plant<T>::State;  ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Input = typename Plant<T>::Input;  ///< U1 [N], U2..U4 [N m]
  using Dist = typename Plant<T>::Disturbance;  ///< Delta of eq. (4): x, y, z [m/s^2], phi, theta, psi [rad/s^2]

  /// Validate the configuration; nothing runs on invalid input.
  ValidationReport configure(const SimConfig<T>& cfg) {
    ValidationReport r = cfg.validate();
    if (r.ok()) cfg_ = cfg;
    configured_ = r.ok();
    return r;
  }
  /// The configuration of the last successful configure().
  const SimConfig<T>& config() const noexcept { return cfg_; }

  /// Number of recorded columns (the length of one row).
  static constexpr std::size_t kCols = kColumnCount;

  /// Run the configured flight. Requires a successful configure().
  SimResult<T> run() const {
    SimResult<T> res;
    const long n_steps = configured_ ? long(std::lround(cfg_.duration / cfg_.dt)) : 0;
    const int rec_every = configured_ ? cfg_.record_every() : 1;
    res.data.reserve(std::size_t(n_steps / rec_every + 2) * kCols);
    run_rows(res, [&res](const T* row) { res.data.insert(res.data.end(), row, row + kCols); });
    return res;
  }

  /// Run the configured flight, handing each recorded row (kCols values, the order of
  /// column_names()) to sink(const T* row) instead of storing it; `res` gets everything
  /// but the data (which stays empty). Lets a caller reduce a flight without holding it.
  template <class Sink>
  void run_rows(SimResult<T>& res, Sink&& sink) const {
    res.n_cols = kCols;
    if (!configured_) {
      res.diverged = true;
      res.divergence_reason = "not configured";
      return;
    }
    const SimConfig<T>& c = cfg_;
    Plant<T> plant(c.plant);
    const bool use_pid = c.controller_kind == ControllerKind::kPid;
    const bool rigid = c.plant_model == PlantModel::kRigidBody;
    RigidBody<T> body;
    CascadeController<T> ctl;
    PidController<T> pid;
    if (use_pid) pid.set_params(c.pid);
    else ctl.set_params(c.controller);

    const long n_steps = long(std::lround(c.duration / c.dt));
    const int rec_every = c.record_every();
    T row[kCols];

    State x = c.x0;
    if (c.x0_at_reference) {
      const Reference<T> r0 = c.trajectory(T(0));
      x.setZero();
      x.template segment<3>(idx::pos) = r0.p;
    }
    if (rigid) {
      body.set_params(c.plant, c.rigid_body);  // both validated by configure()
      body.reset(x, c.mass(T(0)));
      x = body.euler_state();
    }
    // RK4 samples the environment at t, t + dt/2 and t + dt; the last sample of a
    // step is the first of the next one, so it is kept (saves a third of the work).
    int stage = 0;
    long k_env = 0;
    T m_end = T(0);
    Dist d_end = Dist::Zero();
    auto env = [&](T tt, T& m, Dist& d) {
      if (stage == 0 && k_env > 0) {
        m = m_end;
        d = d_end;
      } else {
        m = c.mass(tt);
        d = c.disturbance(tt);
      }
      if (stage == 2) {
        m_end = m;
        d_end = d;
      }
      stage = (stage + 1) % 3;
    };
    const T dtc = T(c.control_every) * c.dt;
    Measurement<T> sensor(c.measurement, dtc);
    // the controller's output, read where the controller holds it (valid until its next
    // step: no copy per control step); the PID's, converted, in pid_out
    CascadeOutput<T> pid_out;
    const CascadeOutput<T>* out = &pid_out;
    std::uint32_t flags_since_row = 0;  // the flags column is the OR since the last row
    for (long k = 0; k <= n_steps; ++k) {
      k_env = k;
      const T t = T(k) * c.dt;
      const Reference<T> ref = c.trajectory(t);
      if (k % c.control_every == 0) {
        if (use_pid) {
          pid_out = as_recorded(pid.step(sensor(x), ref, dtc), c.pid.model.gravity);
          out = &pid_out;
        } else {
          out = &ctl.step(sensor(x), ref, dtc);
        }
        if (out->fault()) ++res.fault_steps;
        ++res.control_steps;
        if (out->flags & (flag::kSatU2 | flag::kSatU3 | flag::kSatU4 | flag::kMotorSat)) ++res.torque_sat_steps;
        res.flags_seen |= out->flags;
        flags_since_row |= out->flags;
      }
      const char* why = check(x, ref, c.limits);
      if (why) {
        res.diverged = true;
        res.divergence_time = t;
        res.divergence_reason = why;
        record(row, t, x, ref, *out, flags_since_row, c);
        sink(static_cast<const T*>(row));
        break;
      }
      if (k % rec_every == 0 || k == n_steps) {
        record(row, t, x, ref, *out, flags_since_row, c);
        sink(static_cast<const T*>(row));
        flags_since_row = 0;
      }
      if (k == n_steps) break;
      if (rigid) {
        body.step(out->u, t, c.dt, env);
        x = body.euler_state();
      } else {
        x = plant.rk4_step(x, out->u, t, c.dt, env);
      }
      ++res.plant_steps;
    }
    if (rigid) res.rotor_clip_steps = std::size_t(body.clip_steps());
  }

 private:
  /// The PID baseline's output in the recorded columns (see the header comment).
  static CascadeOutput<T> as_recorded(const PidOutput<T>& p, T g) noexcept {
    CascadeOutput<T> o;
    o.u = p.u;
    o.u_unlimited = p.u_unlimited;
    o.motor_thrust = p.motor_thrust;
    o.flags = p.flags;
    o.command.phi_d = p.position.phi_d;
    o.command.theta_d = p.position.theta_d;
    o.command.u1 = p.position.u1;
    o.attitude_ref.angle << p.position.phi_d, p.position.theta_d, p.psi_d;
    o.attitude_ref.rate = p.attitude.rate_sp;
    o.position.force = p.position.thrust;
    o.position.m_hat = p.hover_thrust / g;
    o.position.delta_hat = (p.hover_thrust / g) * p.position.vel_int;
    o.attitude.e = -p.attitude.att_err;
    o.attitude.e_dot = -p.attitude.rate_err;
    o.attitude.torque = p.attitude.torque;
    return o;
  }

  static const char* check(const State& x, const Reference<T>& ref, const DivergenceLimits<T>& lim) noexcept {
    if (!x.allFinite()) return "non-finite state";
    if (((x.template segment<3>(idx::pos) - ref.p).cwiseAbs().array() > lim.max_pos_err).any())
      return "position error above limits.max_pos_err";
    if (std::abs(x[idx::phi]) > lim.max_tilt || std::abs(x[idx::theta]) > lim.max_tilt)
      return "tilt above limits.max_tilt";
    if ((x.template segment<3>(idx::rate).cwiseAbs().array() > lim.max_rate).any())
      return "body rate above limits.max_rate";
    return nullptr;
  }

  /// Fill one row (kCols values) in the order of column_names().
  static void record(T* row, T t, const State& x, const Reference<T>& ref, const CascadeOutput<T>& o,
                     std::uint32_t flags, const SimConfig<T>& c) {
    struct Row {
      T* p;
      void push_back(T v) noexcept { *p++ = v; }
    } d{row};
    d.push_back(t);
    for (int i = 0; i < 12; ++i) d.push_back(x[i]);
    for (int i = 0; i < 3; ++i) d.push_back(ref.p[i]);
    for (int i = 0; i < 3; ++i) d.push_back(ref.v[i]);
    for (int i = 0; i < 3; ++i) d.push_back(ref.a[i]);
    d.push_back(ref.psi);
    d.push_back(o.command.phi_d);
    d.push_back(o.command.theta_d);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude_ref.angle[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude_ref.rate[i]);
    for (int i = 0; i < 4; ++i) d.push_back(o.u[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.position.force[i]);
    d.push_back(c.mass(t));
    d.push_back(o.position.m_hat);
    for (int i = 0; i < 3; ++i) d.push_back(o.position.delta_hat[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.position.s[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude.e[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude.e_dot[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude.eps[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude.s[i]);
    for (int i = 0; i < 3; ++i) d.push_back(o.attitude.sigma[i]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) d.push_back(o.attitude.b_hat(i, j));
    const Dist dist = c.disturbance(t);
    for (int i = 0; i < 6; ++i) d.push_back(dist[i]);
    d.push_back(T(flags));
    assert(d.p == row + kCols);
  }

  SimConfig<T> cfg_{};
  bool configured_ = false;
};

}  // namespace sim
}  // namespace quavctl
