// bindings/bind_axis_run.cpp - run_attitude_axis and AxisRun: the single-axis ARSMC closed
// loop of the bounds checks (include/quavctl/sim/attitude_axis_run.hpp), run without the GIL.
#include <string>

#include "common.hpp"
#include "quavctl/sim/attitude_axis_run.hpp"

namespace quavctl_py {

namespace {

using AxisRunSpec = quavctl::sim::AxisRunSpec<double>;
using DistArg = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Python-side record of one run: one float64 array per column, all of length rows.
struct PyAxisRun {
  py::array_t<double> t, e, e_dot, eps, s, sigma, torque, disturbance, floor_active, b_hat;
  double other_axes_max_abs_e = 0.0;
  std::uint32_t flags_seen = 0;
};

constexpr long kMaxSteps = 100000000L;  // 1e8 steps: 10.4 GB of columns

py::array_t<double> column(long n) { return py::array_t<double>(py::ssize_t(n)); }

PyAxisRun run(const ArsmcParams& params, const VehicleParams& vehicle, int axis, double target, double dt, long steps,
              const DistArg& disturbance, const PrintedForms& printed) {
  Issues all = prefixed(validate_rel(params), "params");
  append(all, prefixed(validate_rel(vehicle), "vehicle"));
  const long n_dist = long(disturbance.size());
  if (disturbance.ndim() > 1)
    throw py::value_error("disturbance must be a number or a 1-D array of length 1 or steps, got " +
                          std::to_string(disturbance.ndim()) + " dimensions");
  AxisRunSpec spec;
  spec.axis = axis;
  spec.target = target;
  spec.dt = dt;
  spec.steps = steps;
  spec.disturbance = disturbance.data();
  spec.n_disturbance = n_dist;
  Issues sp = issues_of(spec.validate());
  for (Issue& is : sp) {
    if (is.field == "len(disturbance)") is.range = "1 or steps (= " + std::to_string(steps) + ")";
    if (is.field == "steps") is.range = "[1, 100000000]";
  }
  if (steps > kMaxSteps) sp.push_back({"steps", "[1, 100000000]", double(steps)});
  append(all, sp);
  raise_if(all, "run_attitude_axis arguments");

  quavctl::AttitudeArsmc<double> ctl;
  ctl.set_params(params, vehicle, printed);  // valid: checked above
  ctl.reset();
  const quavctl::Plant<double> plant(vehicle);
  PyAxisRun out;
  out.t = column(steps);
  out.e = column(steps);
  out.e_dot = column(steps);
  out.eps = column(steps);
  out.s = column(steps);
  out.sigma = column(steps);
  out.torque = column(steps);
  out.disturbance = column(steps);
  out.floor_active = column(steps);
  out.b_hat = py::array_t<double>({py::ssize_t(steps), py::ssize_t(3)});
  quavctl::sim::AxisRunBuffers<double> buf;
  buf.t = out.t.mutable_data();
  buf.e = out.e.mutable_data();
  buf.e_dot = out.e_dot.mutable_data();
  buf.eps = out.eps.mutable_data();
  buf.s = out.s.mutable_data();
  buf.sigma = out.sigma.mutable_data();
  buf.torque = out.torque.mutable_data();
  buf.disturbance = out.disturbance.mutable_data();
  buf.floor_active = out.floor_active.mutable_data();
  buf.b_hat = out.b_hat.mutable_data();
  quavctl::sim::AxisRunResult<double> res;
  {
    py::gil_scoped_release release;  // the arrays are new: nobody else can touch them
    res = quavctl::sim::run_attitude_axis(ctl, plant, spec, buf);
  }
  if (res.status == quavctl::sim::AxisRunStatus::kFault) {
    const py::object names = py::module_::import("quavctl._core").attr("flag").attr("names")(res.fault_flags);
    char hex[16];
    std::snprintf(hex, sizeof hex, "%#x", unsigned(res.fault_flags));
    std::string txt;
    for (const py::handle& nm : names) txt += (txt.empty() ? "" : " | ") + nm.cast<std::string>();
    throw std::runtime_error("run_attitude_axis: the controller rejected step " + std::to_string(res.fault_step) +
                             " (t = " + format_value(double(res.fault_step) * dt) + " s), flags = " + hex + " (" +
                             txt + "); steps 0-" + std::to_string(res.fault_step - 1) + " ran");
  }
  if (res.status != quavctl::sim::AxisRunStatus::kOk)  // validated above: cannot happen
    throw std::runtime_error("run_attitude_axis: invalid arguments passed the checks");
  out.other_axes_max_abs_e = res.other_axes_max_abs_e;
  out.flags_seen = res.flags_seen;
  return out;
}

}  // namespace

void bind_axis_run(py::module_& m) {
  py::class_<PyAxisRun>(m, "AxisRun",
                        "A recorded run of run_attitude_axis: row k holds what the controller saw at t = k dt.")
      .def_readonly("t", &PyAxisRun::t, "(n,) k dt [s]")
      .def_readonly("e", &PyAxisRun::e, "(n,) e of (8) on the axis [rad]")
      .def_readonly("e_dot", &PyAxisRun::e_dot, "(n,) e_dot of (8) [rad/s]")
      .def_readonly("eps", &PyAxisRun::eps, "(n,) eps of (9)")
      .def_readonly("s", &PyAxisRun::s, "(n,) s of (11)")
      .def_readonly("sigma", &PyAxisRun::sigma, "(n,) sigma of (12) used in the step")
      .def_readonly("torque", &PyAxisRun::torque, "(n,) the axis torque [N m], held over [t, t + dt)")
      .def_readonly("disturbance", &PyAxisRun::disturbance, "(n,) Delta_i [rad/s^2] applied over [t, t + dt)")
      .def_readonly("floor_active", &PyAxisRun::floor_active, "(n,) 1.0 where |e_dot| < e_dot_floor, else 0.0")
      .def_readonly("b_hat", &PyAxisRun::b_hat, "(n, 3) b0_hat, b1_hat, b2_hat of (20) used in the step")
      .def_readonly("other_axes_max_abs_e", &PyAxisRun::other_axes_max_abs_e,
                    "max |e| [rad] of the two axes with zero reference over the run")
      .def_readonly("flags_seen", &PyAxisRun::flags_seen, "OR of every step's flags")
      .def_property_readonly(
          "rows", [](const PyAxisRun& r) { return r.t.shape(0); }, "number of recorded rows n");

  m.def("run_attitude_axis", &run, py::arg("params"), py::arg("vehicle"), py::arg("axis"), py::arg("target"),
        py::arg("dt"), py::arg("steps"), py::arg("disturbance"), py::arg_v("printed", PrintedForms{}, "PrintedForms()"),
        "The single-axis closed loop of the bounds checks (quavctl/sim/attitude_axis_run.hpp), in C++ without "
        "the GIL: a fresh AttitudeArsmc(params, vehicle, printed) on axis (0 phi, 1 theta, 2 psi) from rest at 0 "
        "towards the constant angle target [rad]; per step k: step() at t = k dt, record, then Plant(vehicle)."
        "rk4_step with the torque held over dt, U1 = m g and Delta_i = disturbance (a number, or one value per "
        "step: shape (1,) or (steps,)) [rad/s^2]. Returns an AxisRun. ParamError (a ValueError) naming every "
        "invalid argument and its allowed range; RuntimeError naming the step and its flags if the controller "
        "rejects a step (a fault).");
}

}  // namespace quavctl_py
