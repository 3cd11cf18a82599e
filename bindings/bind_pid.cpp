// bindings/bind_pid.cpp - the PID baseline (include/quavctl/pid_baseline.hpp): PidPositionParams,
// PidAttitudeParams, HoverThrustParams, PidParams, PidController and its outputs.
#include "common.hpp"

namespace quavctl_py {

namespace {
using PidController = quavctl::PidController<double>;
using PidOutput = quavctl::PidOutput<double>;
using PidPositionOutput = quavctl::PidPositionOutput<double>;
using PidAttitudeOutput = quavctl::PidAttitudeOutput<double>;
}  // namespace

void bind_pid(py::module_& m) {
  {
    StructBinder<PidPositionParams> b(m, "PidPositionParams",
                                      "PID baseline, position half (PX4 PositionControl): position P -> velocity PID "
                                      "-> thrust vector (pid_position.hpp).");
    b.field("kp_pos", [](PidPositionParams& s) -> auto& { return s.kp_pos; }, "position P [1/s] (each > 0)")
        .field("kp_vel", [](PidPositionParams& s) -> auto& { return s.kp_vel; }, "velocity P [1/s] (each > 0)")
        .field("ki_vel", [](PidPositionParams& s) -> auto& { return s.ki_vel; }, "velocity I [1/s^2] (each >= 0)")
        .field("kd_vel", [](PidPositionParams& s) -> auto& { return s.kd_vel; },
               "velocity D on the measured acceleration [-] (each >= 0)")
        .field("int_max", [](PidPositionParams& s) -> auto& { return s.int_max; },
               "bound of the velocity integrator [m/s^2] (each > 0)")
        .field("vel_max_xy", [](PidPositionParams& s) -> auto& { return s.vel_max_xy; }, "[m/s] (> 0)")
        .field("vel_max_up", [](PidPositionParams& s) -> auto& { return s.vel_max_up; }, "[m/s] (> 0)")
        .field("vel_max_down", [](PidPositionParams& s) -> auto& { return s.vel_max_down; }, "[m/s] (> 0)");
    b.finish();
  }
  {
    StructBinder<PidAttitudeParams> b(m, "PidAttitudeParams",
                                      "PID baseline, attitude half (PX4 AttitudeControl + RateControl); gains per "
                                      "unit inertia (pid_attitude.hpp).");
    b.field("kp_att", [](PidAttitudeParams& s) -> auto& { return s.kp_att; }, "attitude P [1/s] (each > 0)")
        .field("rate_max", [](PidAttitudeParams& s) -> auto& { return s.rate_max; }, "|rate setpoint| [rad/s] (each > 0)")
        .field("kp_rate", [](PidAttitudeParams& s) -> auto& { return s.kp_rate; }, "rate P [1/s] (each > 0)")
        .field("ki_rate", [](PidAttitudeParams& s) -> auto& { return s.ki_rate; }, "rate I [1/s^2] (each >= 0)")
        .field("kd_rate", [](PidAttitudeParams& s) -> auto& { return s.kd_rate; },
               "rate D on the measured angular acceleration [-] (each >= 0)")
        .field("kff_rate", [](PidAttitudeParams& s) -> auto& { return s.kff_rate; }, "rate feed-forward [1/s] (each >= 0)")
        .field("rate_int_max", [](PidAttitudeParams& s) -> auto& { return s.rate_int_max; },
               "bound of the rate integrator [rad/s^2] (each > 0)");
    b.finish();
  }
  {
    StructBinder<HoverThrustParams> b(m, "HoverThrustParams",
                                      "One-state Kalman filter of the hover thrust (PX4 mc_hover_thrust_estimator; "
                                      "hover_thrust_estimator.hpp).");
    b.field("hover_thrust0", [](HoverThrustParams& s) -> auto& { return s.hover_thrust0; },
            "initial estimate [N], in [th_min, th_max]")
        .field("std0", [](HoverThrustParams& s) -> auto& { return s.std0; }, "initial standard deviation [N] (> 0)")
        .field("process_std", [](HoverThrustParams& s) -> auto& { return s.process_std; },
               "random-walk noise [N/sqrt(s)] (> 0)")
        .field("accel_std", [](HoverThrustParams& s) -> auto& { return s.accel_std; },
               "vertical acceleration noise [m/s^2] (> 0)")
        .field("gate", [](HoverThrustParams& s) -> auto& { return s.gate; }, "innovation gate [std devs] (> 0)")
        .field("th_min", [](HoverThrustParams& s) -> auto& { return s.th_min; }, "lower bound [N] (> 0)")
        .field("th_max", [](HoverThrustParams& s) -> auto& { return s.th_max; }, "upper bound [N] (> th_min)");
    b.finish();
  }
  {
    StructBinder<PidParams> b(m, "PidParams",
                              "The PID baseline (beyond the paper): nominal model, both halves, the hover-thrust "
                              "estimator, derivative filters, and the same limits and mixer as the cascade.");
    b.field("model", [](PidParams& s) -> auto& { return s.model; }, "the vehicle the controller assumes (by reference)")
        .field("position", [](PidParams& s) -> auto& { return s.position; }, "position half (by reference)")
        .field("attitude", [](PidParams& s) -> auto& { return s.attitude; }, "attitude half (by reference)")
        .field("hte", [](PidParams& s) -> auto& { return s.hte; }, "hover-thrust estimator (by reference)")
        .field("hte_enabled", [](PidParams& s) -> auto& { return s.hte_enabled; },
               "estimate the hover thrust (False: hte.hover_thrust0 throughout)")
        .field("accel_lpf_hz", [](PidParams& s) -> auto& { return s.accel_lpf_hz; },
               "cut-off of the measured acceleration filter [Hz] (> 0)")
        .field("dterm_lpf_hz", [](PidParams& s) -> auto& { return s.dterm_lpf_hz; },
               "cut-off of the rate derivative filter [Hz] (> 0)")
        .field("actuator", [](PidParams& s) -> auto& { return s.actuator; }, "thrust, torque and tilt limits")
        .field("mixer", [](PidParams& s) -> auto& { return s.mixer; }, "motor mixing with per-motor limits")
        .field("dt_max", [](PidParams& s) -> auto& { return s.dt_max; }, "longest accepted step [s] (> 0)");
    b.finish();
  }
  {
    StructBinder<PidPositionOutput> b(m, "PidPositionOutput", "Position half of a PidController step.");
    b.field("vel_sp", [](PidPositionOutput& s) -> auto& { return s.vel_sp; }, "velocity setpoint [m/s]", true)
        .field("vel_err", [](PidPositionOutput& s) -> auto& { return s.vel_err; }, "v_sp - v [m/s]", true)
        .field("acc_sp", [](PidPositionOutput& s) -> auto& { return s.acc_sp; }, "acceleration setpoint [m/s^2]", true)
        .field("thrust", [](PidPositionOutput& s) -> auto& { return s.thrust; },
               "thrust vector after the tilt and thrust limits [N], world frame", true)
        .field("vel_int", [](PidPositionOutput& s) -> auto& { return s.vel_int; }, "velocity integrator [m/s^2]", true)
        .field("phi_d", [](PidPositionOutput& s) -> auto& { return s.phi_d; }, "commanded roll [rad]", true)
        .field("theta_d", [](PidPositionOutput& s) -> auto& { return s.theta_d; }, "commanded pitch [rad]", true)
        .field("u1", [](PidPositionOutput& s) -> auto& { return s.u1; }, "collective thrust |F| [N]", true)
        .field("flags", [](PidPositionOutput& s) -> auto& { return s.flags; }, "bit flags", true);
    b.finish(false);
  }
  {
    StructBinder<PidAttitudeOutput> b(m, "PidAttitudeOutput", "Attitude half of a PidController step.");
    b.field("att_err", [](PidAttitudeOutput& s) -> auto& { return s.att_err; }, "commanded - measured angles [rad]", true)
        .field("rate_sp", [](PidAttitudeOutput& s) -> auto& { return s.rate_sp; }, "rate setpoint [rad/s]", true)
        .field("rate_err", [](PidAttitudeOutput& s) -> auto& { return s.rate_err; }, "rate error [rad/s]", true)
        .field("rate_int", [](PidAttitudeOutput& s) -> auto& { return s.rate_int; }, "rate integrator [rad/s^2]", true)
        .field("torque", [](PidAttitudeOutput& s) -> auto& { return s.torque; }, "U2..U4 before the limits [N m]", true)
        .field("flags", [](PidAttitudeOutput& s) -> auto& { return s.flags; }, "bit flags", true);
    b.finish(false);
  }
  {
    StructBinder<PidOutput> b(m, "PidOutput", "Output of PidController.step.");
    b.field("u", [](PidOutput& s) -> auto& { return s.u; }, "U1 [N], U2, U3, U4 [N m]", true)
        .field("u_unlimited", [](PidOutput& s) -> auto& { return s.u_unlimited; }, "before limits and mixing", true)
        .field("motor_thrust", [](PidOutput& s) -> auto& { return s.motor_thrust; }, "per-motor thrusts [N]", true)
        .field("position", [](PidOutput& s) -> auto& { return s.position; }, "position half", true)
        .field("attitude", [](PidOutput& s) -> auto& { return s.attitude; }, "attitude half", true)
        .field("psi_d", [](PidOutput& s) -> auto& { return s.psi_d; }, "yaw setpoint [rad]", true)
        .field("hover_thrust", [](PidOutput& s) -> auto& { return s.hover_thrust; }, "hover thrust used [N]", true)
        .field("hover_thrust_std", [](PidOutput& s) -> auto& { return s.hover_thrust_std; }, "its std dev [N]", true)
        .field("accel", [](PidOutput& s) -> auto& { return s.accel; }, "filtered measured acceleration [m/s^2]", true)
        .field("rate_dot", [](PidOutput& s) -> auto& { return s.rate_dot; }, "filtered rate derivative [rad/s^2]", true)
        .field("flags", [](PidOutput& s) -> auto& { return s.flags; }, "OR of every stage's flags", true);
    b.extra_field("fault");
    b.cls().def_property_readonly("fault", &PidOutput::fault, "True when the step was rejected (safe output).");
    b.finish(false);
  }
  py::class_<PidController>(m, "PidController",
                            "The PID baseline: position P -> velocity PID -> thrust vector -> attitude P -> rate PID.")
      .def(py::init([](const PidParams& p) {
             raise_if(validate_rel(p), "PidParams");
             PidController c;
             c.set_params(p);
             return c;
           }),
           py::arg_v("params", PidParams{}, "PidParams()"))
      .def(
          "set_params",
          [](PidController& c, const PidParams& p) {
            raise_if(validate_rel(p), "PidParams");
            c.set_params(p);
          },
          py::arg("params"), "Validate and apply (resets every internal state); ParamError if invalid.")
      .def_property_readonly(
          "params", [](const PidController& c) { return c.params(); }, "The parameters (a copy).")
      .def("reset", &PidController::reset, "Integrators to zero, hover thrust to hte.hover_thrust0.")
      .def_property_readonly("hover_thrust", &PidController::hover_thrust, "Current hover-thrust estimate [N].")
      .def_property_readonly("m_hat", &PidController::m_hat, "hover_thrust / g [kg].")
      .def(
          "step",
          [](PidController& c, const ArrayIn& x, const Reference& ref, double dt) {
            return c.step(vec_arg<12>(x, "x"), ref, dt);
          },
          py::arg("x"), py::arg("ref"), py::arg("dt"),
          "One control step for the 12-state x and the reference; a non-finite input or a bad dt returns the safe "
          "output (U1 = hover thrust, zero torques) with fault flags.");
}

}  // namespace quavctl_py
