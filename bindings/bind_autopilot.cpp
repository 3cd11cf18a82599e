// bindings/bind_autopilot.cpp - frames.hpp and autopilot_interface.hpp for Python: PX4
// (NED/FRD, q = [w, x, y, z]) <-> the controller's ENU/FLU 12-state, the CoM state from the
// sensor point, trajectory setpoints with PX4's NaN semantics, body wrenches and PX4's
// normalised setpoints, so no Python caller converts a quaternion by hand.
#include "common.hpp"
#include "quavctl/autopilot_interface.hpp"
#include "quavctl/frames.hpp"

namespace quavctl_py {

namespace {
namespace fr = quavctl::frames;
using Quatd = Eigen::Quaterniond;

Quatd quat_arg(const ArrayIn& q, const char* name) {
  const Eigen::Matrix<double, 4, 1> v = vec_arg<4>(q, name);
  return Quatd(v[0], v[1], v[2], v[3]);  // [w, x, y, z]
}
py::array_t<double> wxyz(const Quatd& q) { return to_numpy(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())); }
py::tuple state_tuple(const quavctl::ControllerState<double>& s) { return py::make_tuple(to_numpy(s.x), s.flags); }
}  // namespace

void bind_autopilot(py::module_& m) {
  m.def("ned_to_enu", [](const ArrayIn& v) { return to_numpy(fr::ned_to_enu(Vec3(vec_arg<3>(v, "v")))); }, py::arg("v"),
        "World vector NED -> ENU (its own inverse: also ENU -> NED).");
  m.def("frd_to_flu", [](const ArrayIn& v) { return to_numpy(fr::frd_to_flu(Vec3(vec_arg<3>(v, "v")))); }, py::arg("v"),
        "Body vector FRD -> FLU (its own inverse: also FLU -> FRD).");
  m.def("attitude_ned_to_enu", [](const ArrayIn& q) { return wxyz(fr::attitude_ned_to_enu(quat_arg(q, "q"))); },
        py::arg("q"), "PX4's q (FRD -> NED, [w, x, y, z]) -> the FLU -> ENU quaternion [w, x, y, z].");
  m.def("attitude_enu_to_ned", [](const ArrayIn& q) { return wxyz(fr::attitude_enu_to_ned(quat_arg(q, "q"))); },
        py::arg("q"), "FLU -> ENU quaternion [w, x, y, z] -> PX4's FRD -> NED q [w, x, y, z].");
  m.def("yaw_ned_to_enu", [](double yaw) { return fr::yaw_ned_to_enu(yaw); }, py::arg("yaw"),
        "PX4 yaw (0 North, clockwise) -> ENU yaw (0 East, counter-clockwise), wrapped.");
  m.def("quaternion_from_euler", [](const ArrayIn& eta) { return wxyz(fr::quaternion_from_euler(Vec3(vec_arg<3>(eta, "eta")))); },
        py::arg("eta"), "ZYX angles (phi, theta, psi) -> unit quaternion [w, x, y, z] of Rz(psi) Ry(theta) Rx(phi).");
  m.def(
      "body_rates_from_euler",
      [](const ArrayIn& eta, const ArrayIn& eta_dot) {
        return to_numpy(fr::body_rates_from_euler(Vec3(vec_arg<3>(eta, "eta")), Vec3(vec_arg<3>(eta_dot, "eta_dot"))));
      },
      py::arg("eta"), py::arg("eta_dot"), "Body rates w = E(eta) eta_dot (3,) of ZYX angles and their rates.");
  m.def(
      "euler_rates_from_body",
      [](const ArrayIn& eta, const ArrayIn& w) {
        const fr::EulerRates<double> r = fr::euler_rates_from_body(Vec3(vec_arg<3>(eta, "eta")), Vec3(vec_arg<3>(w, "w")));
        return py::make_tuple(to_numpy(r.eta_dot), r.flags);
      },
      py::arg("eta"), py::arg("w"),
      "Euler rates eta_dot = E(eta)^-1 w, guarded beyond 85 deg of pitch -> (eta_dot (3,), flags: EULER_SINGULAR).");
  m.def(
      "euler_from_quaternion",
      [](const ArrayIn& q) {
        const fr::EulerAngles<double> a = fr::euler_from_quaternion(quat_arg(q, "q"));
        return py::make_tuple(to_numpy(a.eta), a.flags);
      },
      py::arg("q"), "Quaternion [w, x, y, z] (either sign) -> (ZYX angles (3,), flags: EULER_SINGULAR, NON_FINITE_STATE).");
  m.def(
      "state_from_ned",
      [](const ArrayIn& p, const ArrayIn& v, const ArrayIn& q, const ArrayIn& w) {
        return state_tuple(quavctl::state_from_ned<double>(vec_arg<3>(p, "p"), vec_arg<3>(v, "v"), quat_arg(q, "q"),
                                                           vec_arg<3>(w, "w")));
      },
      py::arg("p"), py::arg("v"), py::arg("q"), py::arg("w"),
      "PX4 state (vehicle_local_position NED p, v; vehicle_attitude.q [w, x, y, z]; gyro FRD w) -> "
      "(the controller's 12-state, flags).");
  m.def(
      "state_from_enu",
      [](const ArrayIn& p, const ArrayIn& v, const ArrayIn& q, const ArrayIn& w) {
        return state_tuple(quavctl::state_from_enu<double>(vec_arg<3>(p, "p"), vec_arg<3>(v, "v"), quat_arg(q, "q"),
                                                           vec_arg<3>(w, "w")));
      },
      py::arg("p"), py::arg("v"), py::arg("q"), py::arg("w"),
      "ENU p, v; FLU -> ENU q [w, x, y, z]; gyro FLU w -> (the controller's 12-state, flags).");
  m.def(
      "state_from_ned_at_sensor",
      [](const ArrayIn& p, const ArrayIn& v, const ArrayIn& q, const ArrayIn& w, const ArrayIn& r) {
        return state_tuple(quavctl::state_from_ned_at_sensor<double>(vec_arg<3>(p, "p"), vec_arg<3>(v, "v"),
                                                                     quat_arg(q, "q"), vec_arg<3>(w, "w"),
                                                                     vec_arg<3>(r, "r_flu")));
      },
      py::arg("p"), py::arg("v"), py::arg("q"), py::arg("w"), py::arg("r_flu"),
      "state_from_ned for an estimate of the sensor point r_flu (body FLU, from the CoM): the CoM's 12-state "
      "(p - R r, v - R (w x r)) and flags.");
  m.def(
      "state_from_enu_at_sensor",
      [](const ArrayIn& p, const ArrayIn& v, const ArrayIn& q, const ArrayIn& w, const ArrayIn& r) {
        return state_tuple(quavctl::state_from_enu_at_sensor<double>(vec_arg<3>(p, "p"), vec_arg<3>(v, "v"),
                                                                     quat_arg(q, "q"), vec_arg<3>(w, "w"),
                                                                     vec_arg<3>(r, "r_flu")));
      },
      py::arg("p"), py::arg("v"), py::arg("q"), py::arg("w"), py::arg("r_flu"),
      "state_from_enu for an estimate of the sensor point r_flu: the CoM's 12-state and flags.");
  m.def(
      "reference_from_setpoint",
      [](const ArrayIn& position, const ArrayIn& velocity, const ArrayIn& acceleration, double yaw, double yawspeed,
         const ArrayIn& x) {
        quavctl::TrajectorySetpoint<double> sp;
        sp.position = vec_arg<3>(position, "position");
        sp.velocity = vec_arg<3>(velocity, "velocity");
        sp.acceleration = vec_arg<3>(acceleration, "acceleration");
        sp.yaw = yaw;
        sp.yawspeed = yawspeed;
        const quavctl::SetpointReference<double> r = quavctl::reference_from_setpoint(sp, vec_arg<12>(x, "x"));
        return py::make_tuple(r.ref, r.not_controlled);
      },
      py::arg("position"), py::arg("velocity"), py::arg("acceleration"), py::arg("yaw"), py::arg("yawspeed"), py::arg("x"),
      "PX4 trajectory_setpoint (NED; NaN = not controlled, per component) and the current 12-state x -> "
      "(Reference, not_controlled bits): NaN position -> x's, NaN velocity/acceleration/yawspeed -> 0, NaN yaw -> x's.");
  m.def(
      "body_wrench_frd",
      [](const ArrayIn& u, const ArrayIn& eta, const ArrayIn& eta_dot, const ArrayIn& inertia, bool inverse_dynamics) {
        const quavctl::BodyWrench<double> b = quavctl::body_wrench_frd<double>(
            vec_arg<4>(u, "u"), vec_arg<3>(eta, "eta"), vec_arg<3>(eta_dot, "eta_dot"), vec_arg<3>(inertia, "inertia"),
            inverse_dynamics ? quavctl::MomentMap::kInverseDynamics : quavctl::MomentMap::kDirect);
        return py::make_tuple(to_numpy(b.thrust), to_numpy(b.moment));
      },
      py::arg("u"), py::arg("eta"), py::arg("eta_dot"), py::arg("inertia"), py::arg("inverse_dynamics") = true,
      "U1..U4 at attitude eta, Euler rates eta_dot -> (thrust (0, 0, -U1), moment) in FRD [N, N m].");
  m.def(
      "body_moments",
      [](const ArrayIn& u, const ArrayIn& eta, const ArrayIn& eta_dot, const ArrayIn& inertia, bool inverse_dynamics) {
        return to_numpy(quavctl::body_moments<double>(vec_arg<4>(u, "u"), vec_arg<3>(eta, "eta"), vec_arg<3>(eta_dot, "eta_dot"),
                                                      vec_arg<3>(inertia, "inertia"),
                                                      inverse_dynamics ? quavctl::MomentMap::kInverseDynamics
                                                                       : quavctl::MomentMap::kDirect));
      },
      py::arg("u"), py::arg("eta"), py::arg("eta_dot"), py::arg("inertia"), py::arg("inverse_dynamics") = true,
      "U2..U4 -> body moments in FLU [N m] (inverse dynamics of the controller's Euler model, or direct).");
  m.def(
      "normalized_setpoint",
      [](const ArrayIn& thrust, const ArrayIn& moment, double thrust_max, const ArrayIn& torque_max, double battery_scale) {
        quavctl::BodyWrench<double> w;
        w.thrust = vec_arg<3>(thrust, "thrust");
        w.moment = vec_arg<3>(moment, "moment");
        quavctl::SetpointLimits<double> lim;
        lim.thrust_max = thrust_max;
        lim.torque_max = vec_arg<3>(torque_max, "torque_max");
        raise_if(issues_of(lim.validate()), "SetpointLimits");
        const quavctl::NormalizedSetpoint<double> sp = quavctl::normalized_setpoint(w, lim, battery_scale);
        return py::make_tuple(to_numpy(sp.thrust), to_numpy(sp.torque), sp.flags);
      },
      py::arg("thrust"), py::arg("moment"), py::arg("thrust_max"), py::arg("torque_max"), py::arg("battery_scale") = 1.0,
      "FRD wrench -> PX4's vehicle_thrust_setpoint.xyz, vehicle_torque_setpoint.xyz (times the battery scale, "
      "clamped; flags SAT_U1..SAT_U4, NON_FINITE_OUTPUT per part, INVALID_LIMITS). ParamError on invalid limits.");
}

}  // namespace quavctl_py
