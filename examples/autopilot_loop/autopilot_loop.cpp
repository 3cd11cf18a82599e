// The integrator's reference: quavctl inside a PX4-style autopilot loop.
//
// What runs, and in which frames:
//  - the vehicle: quavctl::sim::RigidBody (Newton-Euler, quaternion attitude, four rotors
//    with a first-order speed lag of 20 ms, see kRotorLag), in double at 5 kHz; the paper's case 1 (mass
//    2 kg -> 1 kg between 5 s and 25 s, eq. 49; the sines disturbance of Fig. 3).
//  - the "estimator" publishes what PX4 publishes: vehicle_local_position (x, y, z, vx,
//    vy, vz in NED: x North, y East, z Down), vehicle_attitude.q (rotation FRD body ->
//    NED world, [w, x, y, z]) and vehicle_angular_velocity.xyz (gyro rates in FRD:
//    x Forward, y Right, z Down).
//  - the setpoint: a PX4 trajectory setpoint in NED (position, velocity, acceleration,
//    yaw 0 North, clockwise): case 1's path (eq. 50) flown with yaw pi/3 (= pi/6 in ENU).
//  - quavctl's state is ENU/FLU with ZYX Euler angles and Euler rates
//    (autopilot_interface.hpp: state_from_ned, reference_from_ned).
//  - two tasks at their own rates (split_rate.hpp): the position task at 100 Hz
//    (PositionAsmc -> eq. 3 -> tilt/thrust limits) and the attitude task at 500 Hz
//    (TDs -> ARSMC -> torque limits); the attitude task holds the latest command.
//  - the autopilot's status goes back into both tasks' updates (AutopilotStatus): the
//    saturation the setpoints were clamped with (PX4's control_allocator_status) and the
//    landed / disarmed freeze (frozen while not armed).
//  - the output is PX4's vehicle_thrust_setpoint.xyz and vehicle_torque_setpoint.xyz
//    (FRD, normalised by the vehicle's 39.2 N and (1, 1, 0.3) N m), from U1..U4 by
//    body_wrench_frd (inverse dynamics: the body moment that gives the Euler
//    accelerations the controller's model assumes) and normalized_setpoint. The
//    "allocator" turns them back into thrust and FLU moments for the rigid body, whose
//    own mixer clips the rotor speeds.
// Gains: the shipped tuned preset (python/quav_harness/scenario/presets/paper-vehicle-tuned.toml,
// tuned with 20-50 ms of rotor lag in the loop, mass-scaled adaptation rates), copied below
// with its actuator limits; the rotors lag by 20 ms (kRotorLag), a realistic motor. The
// instant-actuator gains (paper-vehicle-ideal.toml) diverge here (docs/rigid-body.md).
// Built twice (controller scalar AUTOPILOT_SCALAR = float, double). Each build flies case 1
// twice: single-rate (both tasks at 500 Hz) and split-rate (position 100 Hz, attitude
// 500 Hz). Exit status 0 when both runs are finite and fault-free and the split-rate run's
// max |p - p_d| after 5 s and final |p - p_d| are within 20 % of the single-rate run's
// (the acceptance of issue 10; the final error, sub-mm, with 2 mm of slack), and the single-rate run's errors are below the
// thresholds of check() (measured values beside them); 1 otherwise.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <cmath>
#include <cstdio>

#ifndef AUTOPILOT_SCALAR
#define AUTOPILOT_SCALAR double
#endif

namespace {

using quavctl::frames::Vec3;
constexpr double kRotorLag = 0.02;  ///< rotor-speed time constant [s] (see the header comment)

/// paper-vehicle-tuned.toml, [controller.*]
template <class T>
quavctl::CascadeParams<T> tuned_preset() {
  quavctl::CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.u1_min = T(0);
  p.actuator.u1_max = T(39.2);
  p.actuator.torque_max << T(1), T(1), T(0.3);
  p.actuator.tilt_max = T(1);
  p.asmc.c1 = T(9.35286477);
  p.asmc.r << T(1.8455088), T(1.8455088), T(0.480710546);
  p.asmc.beta1 << T(2.59999237), T(2.59999237), T(0.128676967);
  p.asmc.beta2 << T(3.23287064), T(3.23287064), T(3.23287064);
  p.asmc.scale_rates_by_mass = true;
  p.td.eps = T(0.0602503734);
  p.arsmc.e_dot_floor = T(0.000931679327);
  for (int i = 0; i < 2; ++i)  // roll and pitch share their gains
    p.arsmc.axis[i] = {T(0.706609877), T(1.31770386), T(0.734806581), T(0.481154545), T(153.992881), T(0.651058199), T(0.842575689), T(0.550876112), T(0.0626054725), T(0.110303725)};
  p.arsmc.axis[2] = {T(0.375969503), T(1.12612397), T(0.685676144), T(3.55808267), T(29.4609075), T(5.66541294), T(0.800043384), T(0.0111641124), T(0.256226906), T(5.51665557)};
  return p;
}

/// The PX4 topics the controller reads (float on a flight computer).
template <class T>
struct Px4State {
  Vec3<T> position_ned, velocity_ned;  ///< vehicle_local_position [m, m/s]
  Eigen::Quaternion<T> q_ned_frd;      ///< vehicle_attitude.q (FRD -> NED)
  Vec3<T> gyro_frd;                    ///< vehicle_angular_velocity.xyz [rad/s]
};

/// The "estimator": the rigid body's true state (ENU world, FLU body) as PX4 publishes it.
template <class T>
Px4State<T> publish(const quavctl::sim::RigidBody<double>& body) {
  using namespace quavctl::frames;
  const auto& b = body.body();
  const Eigen::Quaterniond q_enu_flu(b[6], b[7], b[8], b[9]);
  Px4State<T> s;
  s.position_ned = enu_to_ned(Vec3<double>(b.segment<3>(0))).cast<T>();
  s.velocity_ned = enu_to_ned(Vec3<double>(b.segment<3>(3))).cast<T>();
  s.q_ned_frd = attitude_enu_to_ned(q_enu_flu).cast<T>();
  s.gyro_frd = flu_to_frd(Vec3<double>(b.segment<3>(10))).cast<T>();
  return s;
}

/// The trajectory setpoint in NED: case 1's path (given in ENU by sim::Trajectory), yaw pi/3.
template <class T>
quavctl::Reference<T> setpoint(double t) {
  using namespace quavctl::frames;
  const quavctl::Reference<double> enu = quavctl::sim::Trajectory<double>::case1()(t);
  const Vec3<T> p = enu_to_ned(enu.p).cast<T>(), v = enu_to_ned(enu.v).cast<T>(), a = enu_to_ned(enu.a).cast<T>();
  const T yaw_ned = T(yaw_enu_to_ned(enu.psi));  // pi/2 - pi/6 = pi/3
  return quavctl::reference_from_ned<T>(p, v, a, yaw_ned);
}

struct Result {
  double max_err_after5 = 0, final_err = 0, max_tilt = 0, psi_err = 0;
  long faults = 0;
  bool finite = true;
};

template <class T>
Result fly(int position_hz, int attitude_hz) {
  constexpr int kPlantHz = 5000;
  constexpr double kDuration = 30.0;
  const int pos_every = kPlantHz / position_hz, att_every = kPlantHz / attitude_hz;
  const T dt_pos = T(1) / T(position_hz), dt_att = T(1) / T(attitude_hz);

  const quavctl::CascadeParams<T> params = tuned_preset<T>();
  quavctl::PositionTask<T> position_task;
  quavctl::AttitudeTask<T, quavctl::ArsmcAttitudeLoop<T>> attitude_task;  // the ARSMC alone: no comparison law stored
  Result res;
  if (!position_task.set_params(params).ok() || !attitude_task.set_params(params).ok()) {
    res.finite = false;
    return res;
  }
  quavctl::SetpointLimits<T> limits;  // the vehicle's ceilings the setpoints are normalised by
  limits.thrust_max = params.actuator.u1_max;
  limits.torque_max = params.actuator.torque_max;

  quavctl::sim::RigidBody<double> vehicle;  // the paper's vehicle, thrust-to-weight 2
  quavctl::sim::RigidBodyParams<double> rotors;
  rotors.motor_tau = kRotorLag;
  if (!vehicle.set_params(quavctl::VehicleParams<double>{}, rotors).ok()) {
    res.finite = false;
    return res;
  }
  const quavctl::sim::MassProfile<double> mass = quavctl::sim::MassProfile<double>::case1();
  const quavctl::sim::Disturbance<double> dist = quavctl::sim::Disturbance<double>::sines();
  quavctl::Plantd::State x0 = quavctl::Plantd::State::Zero();
  x0.segment<3>(quavctl::idx::pos) = quavctl::sim::Trajectory<double>::case1()(0).p;
  vehicle.reset(x0, mass(0));

  // what the autopilot knows: armed (in flight here), the allocator's saturation (AutopilotStatus)
  const bool armed = true;
  quavctl::AutopilotStatus status;
  quavctl::AttitudeCommand<T> command;  // position task -> attitude task (held between runs)
  quavctl::NormalizedSetpoint<T> out;   // attitude task -> allocator (held between runs)
  out.thrust << T(0), T(0), T(-mass(0) * 9.8 / 39.2);
  const long steps = long(kDuration * kPlantHz + 0.5);
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) / kPlantHz;
    if (k % pos_every == 0) {  // ---- position task ----
      const Px4State<T> s = publish<T>(vehicle);
      const quavctl::ControllerState<T> cs = quavctl::state_from_ned(s.position_ned, s.velocity_ned, s.q_ned_frd, s.gyro_frd);
      const quavctl::PositionTaskOutput<T> o = position_task.step(cs.x, setpoint<T>(t), dt_pos, status);
      if (o.fault()) ++res.faults;
      command = o.command;
    }
    if (k % att_every == 0) {  // ---- attitude task ----
      const Px4State<T> s = publish<T>(vehicle);
      const quavctl::ControllerState<T> cs = quavctl::state_from_ned(s.position_ned, s.velocity_ned, s.q_ned_frd, s.gyro_frd);
      const quavctl::AttitudeTaskOutput<T> o = attitude_task.step(cs.x, command, dt_att, status);
      if (o.fault() || (cs.flags & quavctl::flag::kFaultMask)) ++res.faults;
      const Vec3<T> eta = cs.x.template segment<3>(quavctl::idx::att), eta_dot = cs.x.template segment<3>(quavctl::idx::rate);
      out = quavctl::normalized_setpoint(quavctl::body_wrench_frd<T>(o.u, eta, eta_dot, params.model.inertia), limits);
      // the "allocator's" saturation (control_allocator_status): the clamped axes of the
      // normalised setpoints, back to both tasks at their next update (anti-windup)
      status.saturation = out.flags & quavctl::flag::kSatMask;
      status.frozen = !armed;
    }
    // ---- allocator and vehicle: normalised FRD setpoints -> thrust [N] and FLU moments ----
    const quavctl::BodyWrench<T> w = quavctl::wrench_from_normalized(out, limits);
    quavctl::Plantd::Input u;
    u << -double(w.thrust[2]), quavctl::frames::frd_to_flu(Vec3<double>(w.moment.template cast<double>()));
    vehicle.step(u, t, 1.0 / kPlantHz, [&](double tt, double& m, quavctl::Plantd::Disturbance& d) {
      m = mass(tt);
      d = dist(tt);
    });
    const quavctl::Plantd::State xs = vehicle.euler_state();
    if (!xs.allFinite()) {
      res.finite = false;
      return res;
    }
    const double tn = double(k + 1) / kPlantHz;
    const double err = (xs.segment<3>(quavctl::idx::pos) - quavctl::sim::Trajectory<double>::case1()(tn).p).norm();
    if (tn > 5.0) res.max_err_after5 = std::fmax(res.max_err_after5, err);
    res.max_tilt = std::fmax(res.max_tilt, std::fmax(std::fabs(xs[quavctl::idx::phi]), std::fabs(xs[quavctl::idx::theta])));
    res.final_err = err;
    res.psi_err = std::fabs(quavctl::wrap_pi(xs[quavctl::idx::psi] - quavctl::pi_v<double>() / 6));
  }
  return res;
}

void print(const char* name, const char* what, const Result& r) {
  std::printf("[%s] %-34s max |e| after 5 s %.4f m, final |e| %.4f m, max tilt %.4f rad, final |psi err| %.2e rad, faults %ld%s\n",
              name, what, r.max_err_after5, r.final_err, r.max_tilt, r.psi_err, r.faults, r.finite ? "" : ", NOT FINITE");
}

}  // namespace

#define AUTOPILOT_STR2(x) #x
#define AUTOPILOT_STR(x) AUTOPILOT_STR2(x)

int main() {
  using T = AUTOPILOT_SCALAR;
  const char* name = AUTOPILOT_STR(AUTOPILOT_SCALAR);
  const Result single = fly<T>(500, 500), split = fly<T>(100, 500);
  print(name, "single-rate (position, attitude 500 Hz)", single);
  print(name, "split-rate (position 100, attitude 500 Hz)", split);
  const bool ok = single.finite && split.finite && single.faults == 0 && split.faults == 0 &&
                  split.max_err_after5 <= 1.2 * single.max_err_after5 && split.final_err <= 1.2 * single.final_err + 2e-3 &&
                  single.max_err_after5 < 0.0197 /* measured 0.0188 */ && single.max_tilt < 0.040 /* 0.0382 */ &&
                  single.psi_err < 5e-6 /* 3.1e-6 */;
  std::printf("[%s] %s\n", name, ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
