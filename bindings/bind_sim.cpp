// bindings/bind_sim.cpp - the closed-loop simulator (include/quavctl/sim): SineSeries,
// Trajectory, MassProfile, Disturbance, DivergenceLimits, PlantModel, RigidBodyParams,
// SimConfig, Simulator, simulate, SimResult; and (its own block at the end) simulate_batch, SummaryParams.
#include <cmath>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <pybind11/native_enum.h>
#include <pybind11/typing.h>

#include "common.hpp"
#include "quavctl/sim/batch.hpp"

namespace quavctl_py {

namespace {

using Simulator = quavctl::sim::Simulator<double>;
using Measurement = quavctl::sim::Measurement<double>;
using Term = std::tuple<double, double, double>;
using ArrayArg = py::array_t<double, py::array::forcecast>;

/// f applied to every element of t; the result has t's shape.
template <class F>
py::array_t<double> map_array(const ArrayArg& t, F&& f) {
  ArrayArg c = ArrayArg::ensure(t);  // no copy for float64
  py::array_t<double> out(std::vector<py::ssize_t>(c.shape(), c.shape() + c.ndim()));
  py::array_t<double, py::array::c_style | py::array::forcecast> src =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(c);
  const double* in = src.data();
  double* o = out.mutable_data();
  for (py::ssize_t i = 0, n = src.size(); i < n; ++i) o[i] = f(in[i]);
  return out;
}

std::vector<Term> get_terms(const SineSeries& s) {
  std::vector<Term> out;
  for (int k = 0; k < s.n_terms; ++k) out.emplace_back(s.terms[k].amp, s.terms[k].omega, s.terms[k].phase);
  return out;
}

void set_terms(SineSeries& s, const std::vector<Term>& terms) {
  if (terms.size() > std::size_t(SineSeries::kMaxTerms))
    raise_if({{"len(terms)", "[0, 8]", double(terms.size())}});
  SineSeries tmp = s;
  tmp.n_terms = 0;
  for (const Term& t : terms) tmp.add(std::get<0>(t), std::get<1>(t), std::get<2>(t));
  raise_if(issues_naming(tmp, "terms"));
  s = tmp;
}

py::array_t<double> get_points(const MassProfile& p) {
  py::array_t<double> a({py::ssize_t(p.n), py::ssize_t(2)});
  auto w = a.mutable_unchecked<2>();
  for (int k = 0; k < p.n; ++k) {
    w(k, 0) = p.t[k];
    w(k, 1) = p.m[k];
  }
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

void set_points(MassProfile& p, const ArrayArg& pts) {
  if (pts.ndim() != 2 || pts.shape(1) != 2) {
    std::string shp = "(";
    for (py::ssize_t d = 0; d < pts.ndim(); ++d) shp += (d ? ", " : "") + std::to_string(pts.shape(d));
    shp += pts.ndim() == 1 ? ",)" : ")";
    throw py::value_error("points must have shape (n, 2) of (t, m) rows, got shape " + shp);
  }
  const py::ssize_t n = pts.shape(0);
  if (n < 1 || n > MassProfile::kMaxPoints) raise_if({{"len(points)", "[1, 32]", double(n)}});
  MassProfile tmp;
  tmp.clear();
  auto r = pts.unchecked<2>();
  for (py::ssize_t k = 0; k < n; ++k) tmp.add(r(k, 0), r(k, 1));
  raise_if(validate_rel(tmp));
  p = tmp;
}

/// The six channels of a Disturbance as a sequence (items by reference).
struct Channels {
  Disturbance* d;
};

int channel_index(py::ssize_t i) {
  if (i < 0) i += 6;
  if (i < 0 || i >= 6) throw py::index_error("channel index out of range (6 channels: x, y, z, phi, theta, psi)");
  return int(i);
}

/// Python-side result: the recorded table as a numpy array that owns the C++ buffer.
struct PySimResult {
  py::array_t<double> data;
  std::vector<std::string> columns;
  bool diverged = false;
  double divergence_time = -1.0;
  std::string divergence_reason;
  std::size_t fault_steps = 0;
  std::uint32_t flags_seen = 0;
  std::size_t control_steps = 0;
  std::size_t torque_sat_steps = 0;
  std::size_t plant_steps = 0;
  std::size_t rotor_clip_steps = 0;

  py::ssize_t index(const std::string& name) const {
    for (std::size_t j = 0; j < columns.size(); ++j)
      if (columns[j] == name) return py::ssize_t(j);
    throw py::value_error("unknown column '" + name + "' (see SimResult.columns)");
  }
  py::array_t<double> column(const std::string& name) const {
    py::object view = data[py::make_tuple(py::slice(py::none(), py::none(), py::none()), index(name))];
    return py::reinterpret_borrow<py::array_t<double>>(view);  // a float64 view of data, no copy
  }
};

std::vector<std::string> column_list() {
  std::size_t n = 0;
  const char* const* names = quavctl::sim::column_names(n);
  return std::vector<std::string>(names, names + n);
}

PySimResult wrap_result(quavctl::sim::SimResult<double>&& res);

/// Run a configured simulator without the GIL and wrap the result.
PySimResult run_released(const Simulator& sim_in) {
  const Simulator sim = sim_in;  // private copy: the caller's object may change meanwhile
  quavctl::sim::SimResult<double> res;
  {
    py::gil_scoped_release release;
    res = sim.run();
  }
  return wrap_result(std::move(res));
}

/// The Python SimResult of a C++ one (the table's buffer moves into the numpy array).
PySimResult wrap_result(quavctl::sim::SimResult<double>&& res) {
  PySimResult out;
  out.columns = column_list();
  const std::size_t cols = res.n_cols, rows = res.rows();
  auto* buf = new std::vector<double>(std::move(res.data));
  py::capsule owner(buf, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  out.data = py::array_t<double>({py::ssize_t(rows), py::ssize_t(cols)},
                                 {py::ssize_t(cols * sizeof(double)), py::ssize_t(sizeof(double))}, buf->data(), owner);
  out.diverged = res.diverged;
  out.divergence_time = res.divergence_time;
  out.divergence_reason = res.divergence_reason ? res.divergence_reason : "";
  out.fault_steps = res.fault_steps;
  out.flags_seen = res.flags_seen;
  out.control_steps = res.control_steps;
  out.torque_sat_steps = res.torque_sat_steps;
  out.plant_steps = res.plant_steps;
  out.rotor_clip_steps = res.rotor_clip_steps;
  return out;
}

Simulator configured(const SimConfig& cfg) {
  raise_if(validate_rel(cfg), "SimConfig");
  Simulator sim;
  sim.configure(cfg);
  return sim;
}

/// Simulator plus whether configure() succeeded (the header keeps that private).
struct PySimulator {
  Simulator sim;
  bool configured = false;
};

}  // namespace

void bind_sim_batch(py::module_& m);  // at the end of this file

void bind_sim(py::module_& m) {
  // ---- SineSeries ----
  {
    StructBinder<SineSeries> b(m, "SineSeries",
                               "f(t) = offset + rate t + sum_k amp_k sin(omega_k t + phase_k), at most 8 terms, with "
                               "analytic derivatives.");
    b.field("offset", [](SineSeries& s) -> auto& { return s.offset; }, "constant term (finite)")
        .field("rate", [](SineSeries& s) -> auto& { return s.rate; }, "linear drift per second (finite)")
        .extra_field("terms");
    b.cls()
        .def(py::init([](double offset, double rate, const std::vector<Term>& terms) {
               SineSeries s;
               s.offset = offset;
               s.rate = rate;
               set_terms(s, terms);
               raise_if(validate_rel(s));
               return s;
             }),
             py::arg("offset") = 0.0, py::arg("rate") = 0.0, py::arg_v("terms", std::vector<Term>{}, "[]"))
        .def_property("terms", &get_terms,
                      py::cpp_function([](SineSeries& s, const std::vector<Term>& t) { set_terms(s, t); },
                                       py::is_method(b.cls()), py::arg("value")),
                      "list of (amp, omega [rad/s], phase [rad]), at most 8")
        .def(
            "add",
            [](SineSeries& s, double amp, double omega, double phase) {
              std::vector<Term> t = get_terms(s);
              t.emplace_back(amp, omega, phase);
              set_terms(s, t);
            },
            py::arg("amp"), py::arg("omega"), py::arg("phase") = 0.0,
            "Append a term; ParamError (a ValueError) when 8 terms are there already.")
        .def(
            "value", [](const SineSeries& s, double t) { return s.value(t); }, py::arg("t"), "f(t).")
        .def(
            "value", [](const SineSeries& s, const ArrayArg& t) { return map_array(t, [&](double x) { return s.value(x); }); },
            py::arg("t"), "f(t) elementwise; the result has t's shape.")
        .def(
            "eval",
            [](const SineSeries& s, double t) {
              double f, fd, fdd;
              s.eval(t, f, fd, fdd);
              return std::make_tuple(f, fd, fdd);
            },
            py::arg("t"), "(f, f', f'') at t.")
        .def(
            "eval",
            [](const SineSeries& s, const ArrayArg& t) {
              auto d1 = [&](double x) { double f, fd, fdd; s.eval(x, f, fd, fdd); return fd; };
              auto d2 = [&](double x) { double f, fd, fdd; s.eval(x, f, fd, fdd); return fdd; };
              return std::make_tuple(map_array(t, [&](double x) { return s.value(x); }), map_array(t, d1),
                                     map_array(t, d2));
            },
            py::arg("t"), "(f, f', f'') elementwise; each has t's shape.");
    b.finish(true, false);
  }

  // ---- Trajectory ----
  {
    StructBinder<Trajectory> b(m, "Trajectory",
                               "Reference p_d(t) = (x, y, z)(t) and psi_d(t), each a SineSeries (by reference).");
    b.field("x", [](Trajectory& s) -> auto& { return s.x; }, "x_d(t) [m]")
        .field("y", [](Trajectory& s) -> auto& { return s.y; }, "y_d(t) [m]")
        .field("z", [](Trajectory& s) -> auto& { return s.z; }, "z_d(t) [m]")
        .field("psi", [](Trajectory& s) -> auto& { return s.psi; }, "psi_d(t) [rad] (default pi/6)");
    b.cls()
        .def_static("case1", &Trajectory::case1, "Eq. (50): x = cos(t/4)/5, y = sin(t/8)/5, z = 1/2 + 0.4 sin t.")
        .def_static("case2", &Trajectory::case2, "Eq. (52): x = sin(pi t/4)/2, y = sin(pi t/8)/2, z = 1/4.")
        .def_static("case3", &Trajectory::case3, "Eq. (54): x = sin(t/2)/2, y = cos(t/2)/2, z = t/2.")
        .def(
            "__call__", [](const Trajectory& tr, double t) { return tr(t); }, py::arg("t"),
            "The Reference (p, v, a, psi, psi_dot, psi_ddot) at time t.");
    b.finish();
  }

  // ---- MassProfile ----
  {
    StructBinder<MassProfile> b(m, "MassProfile",
                                "Vehicle mass m(t), piecewise linear through (t, m) breakpoints, constant outside; "
                                "two breakpoints at the same t make a step.");
    b.extra_field("points");
    b.cls()
        .def_property("points", &get_points, py::cpp_function(&set_points, py::is_method(b.cls()), py::arg("value")),
                      "(n, 2) array of (t [s], m [kg]) rows: 1 to 32 rows, t >= 0 non-decreasing, m > 0")
        .def(
            "__call__", [](const MassProfile& p, double t) { return p(t); }, py::arg("t"), "m(t) [kg].")
        .def(
            "__call__", [](const MassProfile& p, const ArrayArg& t) { return map_array(t, [&](double x) { return p(x); }); },
            py::arg("t"), "m(t) elementwise; the result has t's shape.")
        .def_static("case1", &MassProfile::case1, "Eq. (49): 2 kg to 5 s, then -0.05 kg/s to 1 kg at 25 s (sowing).")
        .def_static("case2", &MassProfile::case2, "Eq. (51): drops of 0.5 kg at 10 s and 20 s.")
        .def_static("case3", &MassProfile::case3, "Eq. (53) as printed: 2 kg to 10 s, step to 1.25 kg, ramp to 1 kg at 20 s.")
        .def_static("case3_text", &MassProfile::case3_text, "Case 3 as the text reads it: 2 kg at 5 s linearly to 1 kg at 20 s.")
        .def_static(
            "constant",
            [](double mass) {
              MassProfile p = MassProfile::constant(mass);
              raise_if(validate_rel(p));
              return p;
            },
            py::arg("m"), "A constant mass m [kg] (> 0).");
    b.finish();
  }

  // ---- Disturbance ----
  py::class_<Channels>(m, "DisturbanceChannels",
                       "The six channels (x, y, z, phi, theta, psi) of a Disturbance; items by reference.")
      .def("__len__", [](const Channels&) { return 6; })
      .def(
          "__getitem__", [](Channels& c, py::ssize_t i) -> SineSeries& { return c.d->channel[channel_index(i)]; },
          py::arg("i"), py::return_value_policy::reference_internal)
      .def(
          "__setitem__", [](Channels& c, py::ssize_t i, const SineSeries& s) { c.d->channel[channel_index(i)] = s; },
          py::arg("i"), py::arg("value"))
      .def(
          "__iter__",
          [](py::object self) -> py::typing::Iterator<SineSeries> {
            py::list items;
            for (int i = 0; i < 6; ++i) items.append(self[py::int_(i)]);
            return py::iter(items);
          },
          "Iterate over the channels (by reference).");
  {
    StructBinder<Disturbance> b(m, "Disturbance",
                                "Disturbances Delta_j of eq. (4): one SineSeries per channel (x, y, z in m/s^2; phi, "
                                "theta, psi in rad/s^2), times scale.");
    const char* names[6] = {"x", "y", "z", "phi", "theta", "psi"};
    const char* docs[6] = {"channel x [m/s^2]", "channel y [m/s^2]", "channel z [m/s^2]",
                           "channel phi [rad/s^2]", "channel theta [rad/s^2]", "channel psi [rad/s^2]"};
    b.field(names[0], [](Disturbance& s) -> auto& { return s.channel[0]; }, docs[0])
        .field(names[1], [](Disturbance& s) -> auto& { return s.channel[1]; }, docs[1])
        .field(names[2], [](Disturbance& s) -> auto& { return s.channel[2]; }, docs[2])
        .field(names[3], [](Disturbance& s) -> auto& { return s.channel[3]; }, docs[3])
        .field(names[4], [](Disturbance& s) -> auto& { return s.channel[4]; }, docs[4])
        .field(names[5], [](Disturbance& s) -> auto& { return s.channel[5]; }, docs[5])
        .field("scale", [](Disturbance& s) -> auto& { return s.scale; }, "factor applied to every channel (finite)");
    b.cls()
        .def_property(
            "channels", py::cpp_function([](Disturbance& d) { return Channels{&d}; }, py::keep_alive<0, 1>()),
            py::cpp_function(
                [](Disturbance& d, const std::vector<SineSeries>& ch) {
                  if (ch.size() != 6)
                    throw py::value_error("channels must be 6 SineSeries (x, y, z, phi, theta, psi), got " +
                                          std::to_string(ch.size()));
                  for (int j = 0; j < 6; ++j) d.channel[j] = ch[std::size_t(j)];
                },
                py::is_method(b.cls()), py::arg("value")),
            "The six channels as a sequence (items by reference; assign 6 to replace).")
        .def(
            "__call__", [](const Disturbance& d, double t) { return to_numpy(d(t)); }, py::arg("t"),
            "Delta(t) (6,): x, y, z [m/s^2], phi, theta, psi [rad/s^2].")
        .def(
            "__call__",
            [](const Disturbance& d, const ArrayArg& t) {
              if (t.ndim() != 1) throw py::value_error("t must be a number or a 1-D array");
              auto tt = t.unchecked<1>();
              py::array_t<double> out({t.shape(0), py::ssize_t(6)});
              auto w = out.mutable_unchecked<2>();
              for (py::ssize_t i = 0; i < t.shape(0); ++i) {
                const Vec6 v = d(tt(i));
                for (int j = 0; j < 6; ++j) w(i, j) = v[j];
              }
              return out;
            },
            py::arg("t"), "Delta at each time of a 1-D t: shape (n, 6).")
        .def_static("sines", &Disturbance::sines, "The project's default: two sines per channel (docs/scenarios.md).")
        .def_static("bias_sines", &Disturbance::bias_sines, "sines() at half amplitude plus constant biases.")
        .def_static("none", &Disturbance::none, "No disturbance.");
    b.finish();
  }

  // ---- limits and config ----
  {
    StructBinder<DivergenceLimits> b(m, "DivergenceLimits", "When a flight counts as diverged (the run stops).");
    b.field("max_pos_err", [](DivergenceLimits& s) -> auto& { return s.max_pos_err; }, "[m], any axis (> 0)")
        .field("max_tilt", [](DivergenceLimits& s) -> auto& { return s.max_tilt; }, "[rad], |phi| or |theta| (> 0)")
        .field("max_rate", [](DivergenceLimits& s) -> auto& { return s.max_rate; }, "[rad/s], any body rate (> 0)");
    b.finish();
  }
  {
    StructBinder<MeasurementParams> b(m, "MeasurementParams",
                                      "What the controller sees: the state of a sensor point off the CoM, with seeded "
                                      "Gaussian noise, delayed, corrected by the offset the autopilot was told "
                                      "(none by default).");
    b.field("pos_std", [](MeasurementParams& s) -> auto& { return s.pos_std; }, "position noise [m] (>= 0)")
        .field("vel_std", [](MeasurementParams& s) -> auto& { return s.vel_std; }, "velocity noise [m/s] (>= 0)")
        .field("att_std", [](MeasurementParams& s) -> auto& { return s.att_std; }, "angle noise [rad] (>= 0)")
        .field("rate_std", [](MeasurementParams& s) -> auto& { return s.rate_std; }, "rate noise [rad/s] (>= 0)")
        .field("seed", [](MeasurementParams& s) -> auto& { return s.seed; }, "noise seed (same noise on every platform)")
        .field("delay", [](MeasurementParams& s) -> auto& { return s.delay; }, "controller periods, in [0, 64]")
        .field("delay_s", [](MeasurementParams& s) -> auto& { return s.delay_s; },
               "delay in seconds instead of periods (>= 0, at most 64 controller periods; interpolated)")
        .field("sensor_offset", [](MeasurementParams& s) -> auto& { return s.sensor_offset; },
               "sensor point from the CoM, body FLU [m]")
        .field("offset_correction", [](MeasurementParams& s) -> auto& { return s.offset_correction; },
               "the sensor offset the autopilot subtracts (PX4 EKF2_IMU_POS) [m]")
        .field("offset_channels", [](MeasurementParams& s) -> auto& { return s.offset_channels; },
               "what sensor_offset moves: 1 the position, 2 the velocity, 3 both (default; a diagnostic "
               "that breaks one path of the loop)");
    b.finish();
  }
  py::class_<Measurement>(m, "Measurement", "The sensor model of the simulator (noise, delay), one call per period.")
      .def(py::init([](const MeasurementParams& p, double dt_c) {
             raise_if(prefixed(validate_rel(p), "measurement"), "MeasurementParams");
             if (!(std::isfinite(dt_c) && dt_c > 0)) throw py::value_error("dt_c: must be in (0, inf), got " + std::to_string(dt_c));
             if (p.delay_periods(dt_c) > MeasurementParams::kMaxDelay)
               throw py::value_error("measurement.delay_s: must be in [0, 64 controller periods], got " +
                                     std::to_string(p.delay_s));
             return Measurement(p, dt_c);
           }),
           py::arg_v("params", MeasurementParams{}, "MeasurementParams()"), py::arg("dt_c") = 1.0)
      .def(
          "__call__", [](Measurement& meas, const ArrayIn& x) { return to_numpy(meas(vec_arg<12>(x, "x"))); },
          py::arg("x"), "Push the true state x (12,); returns what the controller sees (noisy, delayed).");
  py::native_enum<quavctl::sim::ControllerKind>(m, "ControllerKind", "enum.IntEnum", "Which controller flies a SimConfig.")
      .value("cascade", quavctl::sim::ControllerKind::kCascade, "the cascade of Fig. 1 (SimConfig.controller)")
      .value("pid", quavctl::sim::ControllerKind::kPid, "the PID baseline (SimConfig.pid)")
      .finalize();
  py::native_enum<quavctl::sim::PlantModel>(m, "PlantModel", "enum.IntEnum", "Which model is the true plant.")
      .value("paper", quavctl::sim::PlantModel::kPaper, "eq. (4): Euler angles, U1..U4 act instantly (the reproduction)")
      .value("rigid_body", quavctl::sim::PlantModel::kRigidBody,
             "Newton-Euler rigid body, quaternion attitude, X rotors with first-order speed lag and limits")
      .finalize();
  {
    StructBinder<RigidBodyParams> b(m, "RigidBodyParams",
                                    "Rotors of the rigid-body plant (sim/rigid_body.hpp); the body is SimConfig.plant. "
                                    "Defaults: thrust-to-weight 2 for the 2 kg vehicle, motor_tau 20 ms.");
    b.field("k_f", [](RigidBodyParams& s) -> auto& { return s.k_f; }, "rotor thrust coefficient [N/(rad/s)^2] (> 0)")
        .field("k_m", [](RigidBodyParams& s) -> auto& { return s.k_m; },
               "rotor drag-torque coefficient [N m/(rad/s)^2] (> 0)")
        .field("motor_tau", [](RigidBodyParams& s) -> auto& { return s.motor_tau; },
               "rotor-speed time constant [s], in [0, 1] (0: instant rotors)")
        .field("w_min", [](RigidBodyParams& s) -> auto& { return s.w_min; }, "lowest rotor speed [rad/s] (>= 0)")
        .field("w_max", [](RigidBodyParams& s) -> auto& { return s.w_max; }, "highest rotor speed [rad/s] (> w_min)")
        .field("drag", [](RigidBodyParams& s) -> auto& { return s.drag; },
               "apply the vehicle's linear drag (trans_drag, rot_drag)")
        .field("layout", [](RigidBodyParams& s) -> auto& { return s.layout; },
               "the rotors flown (by reference); no rotors: the paper's X of plant.arm_length with k_f, k_m, "
               "motor_tau, w_min, w_max above")
        .field("inertia", [](RigidBodyParams& s) -> auto& { return s.inertia; },
               "full body-frame inertia tensor (3, 3) [kg m^2], symmetric positive definite; zero: "
               "diag(plant.inertia)");
    b.cls().def("max_rotor_thrust", &RigidBodyParams::max_rotor_thrust, "k_f w_max^2 [N], per rotor.");
    b.finish();
  }
  {
    StructBinder<SimConfig> b(m, "SimConfig",
                              "One closed-loop flight: true vehicle, controller, reference, mass profile, "
                              "disturbance, integration and recording settings. Defaults: case 1.");
    b.field("plant", [](SimConfig& s) -> auto& { return s.plant; }, "the true vehicle (its mass is replaced by `mass`)")
        .field("controller", [](SimConfig& s) -> auto& { return s.controller; },
               "controller gains, nominal model and printed forms")
        .field("controller_kind", [](SimConfig& s) -> auto& { return s.controller_kind; },
               "what flies: the cascade (controller) or the PID baseline (pid)")
        .field("pid", [](SimConfig& s) -> auto& { return s.pid; }, "the PID baseline's parameters (by reference)")
        .field("trajectory", [](SimConfig& s) -> auto& { return s.trajectory; }, "reference trajectory")
        .field("mass", [](SimConfig& s) -> auto& { return s.mass; }, "mass profile m(t)")
        .field("disturbance", [](SimConfig& s) -> auto& { return s.disturbance; }, "disturbances Delta(t)")
        .field("dt", [](SimConfig& s) -> auto& { return s.dt; }, "plant RK4 step [s], in (0, 0.01]")
        .field("control_every", [](SimConfig& s) -> auto& { return s.control_every; },
               "controller period in plant steps, in [1, 1000]")
        .field("duration", [](SimConfig& s) -> auto& { return s.duration; }, "[s], in (0, 36000]")
        .field("record_interval", [](SimConfig& s) -> auto& { return s.record_interval; },
               "[s] between recorded rows, a whole multiple of dt")
        .field("x0_at_reference", [](SimConfig& s) -> auto& { return s.x0_at_reference; },
               "start at rest at p_d(0), level, psi = 0 (else at x0)")
        .field("x0", [](SimConfig& s) -> auto& { return s.x0; }, "initial state (12,) when x0_at_reference is False")
        .field("limits", [](SimConfig& s) -> auto& { return s.limits; }, "divergence limits")
        .field("measurement", [](SimConfig& s) -> auto& { return s.measurement; },
               "noise and delay of what the controller sees (none by default)")
        .field("plant_model", [](SimConfig& s) -> auto& { return s.plant_model; },
               "the true plant: PlantModel.paper (eq. 4, default) or PlantModel.rigid_body")
        .field("rigid_body", [](SimConfig& s) -> auto& { return s.rigid_body; },
               "rotors of the rigid-body plant (used when plant_model is rigid_body)");
    b.cls().def("record_every", &SimConfig::record_every, "record_interval / dt, rounded.");
    b.finish();
  }

  // ---- results and running ----
  py::class_<PySimResult>(m, "SimResult", "A recorded flight.")
      .def_readonly("data", &PySimResult::data, "(rows, len(columns)) float64 table, one row per record_interval")
      .def_readonly("columns", &PySimResult::columns, "column names of data")
      .def_property_readonly(
          "rows", [](const PySimResult& r) { return r.data.shape(0); }, "number of recorded rows")
      .def("column", &PySimResult::column, py::arg("name"),
           "One column of data by name (a view); ValueError for an unknown name.")
      .def(
          "as_dict",
          [](const PySimResult& r) {
            py::typing::Dict<py::str, py::array_t<double>> d;
            for (const std::string& c : r.columns) d[py::str(c)] = r.column(c);
            return d;
          },
          "{column name: column} for every column.")
      .def_readonly("diverged", &PySimResult::diverged, "True when the run stopped early")
      .def_property_readonly(
          "divergence_time",
          [](const PySimResult& r) -> std::optional<double> {
            if (!r.diverged) return std::nullopt;
            return r.divergence_time;
          },
          "[s] when the run stopped, None when it did not diverge")
      .def_readonly("divergence_reason", &PySimResult::divergence_reason, "why the run stopped ('' when it did not)")
      .def_readonly("fault_steps", &PySimResult::fault_steps, "controller steps that returned the safe output")
      .def_readonly("flags_seen", &PySimResult::flags_seen, "OR of every controller step's flags")
      .def_readonly("control_steps", &PySimResult::control_steps, "controller steps taken")
      .def_readonly("torque_sat_steps", &PySimResult::torque_sat_steps,
                    "controller steps with a torque limited (SAT_U2..U4 or MOTOR_SAT)")
      .def_readonly("plant_steps", &PySimResult::plant_steps, "plant steps taken")
      .def_readonly("rotor_clip_steps", &PySimResult::rotor_clip_steps,
                    "rigid body: plant steps whose rotor command was clipped to [w_min, w_max] (0 for eq. 4)")
      .def("__repr__", [](const PySimResult& r) {
        std::string s = "SimResult(rows=" + std::to_string(r.data.shape(0)) + ", diverged=" + (r.diverged ? "True" : "False");
        if (r.diverged) s += ", divergence_time=" + format_value(r.divergence_time) + ", reason='" + r.divergence_reason + "'";
        return s + ", fault_steps=" + std::to_string(r.fault_steps) + ", flags_seen=" + std::to_string(r.flags_seen) + ")";
      });

  py::class_<PySimulator>(m, "Simulator", "Runs a validated SimConfig (the plant under the cascade).")
      .def(py::init<>())
      .def(
          "configure",
          [](PySimulator& s, const SimConfig& cfg) {
            s.sim = configured(cfg);
            s.configured = true;
          },
          py::arg("config"), "Validate and keep a copy of config; ParamError (a ValueError) listing every issue if invalid.")
      .def_readonly("configured", &PySimulator::configured, "True after a successful configure()")
      .def_property_readonly(
          "config", [](const PySimulator& s) { return s.sim.config(); }, "The configured SimConfig (a copy).")
      .def(
          "run",
          [](const PySimulator& s) {
            if (!s.configured) throw std::runtime_error("Simulator.run() before a successful configure()");
            return run_released(s.sim);
          },
          "Run the configured flight (the GIL is released meanwhile); RuntimeError before configure().");

  m.def(
      "simulate", [](const SimConfig& cfg) { return run_released(configured(cfg)); }, py::arg("config"),
      "Validate config and run the flight, releasing the GIL while the C++ loop runs (threads can fly in "
      "parallel). ParamError (a ValueError) listing every issue with its dotted name if config is invalid.");
  m.def("column_names", &column_list, "Names of the columns every SimResult records, in order.");
  bind_sim_batch(m);
}


// ---------------------------------------------------------------- batch simulation
// simulate_batch: many flights on a C++ thread pool (quavctl/sim/batch.hpp), the GIL
// released once for the whole batch; full results, stacked columns or summaries.

namespace {

using Summary = quavctl::sim::FlightSummary<double>;
using SummaryParams = quavctl::sim::SummaryParams<double>;
using CResult = quavctl::sim::SimResult<double>;

/// The configurations of a sequence, validated; issues are named configs[i].<field>.
std::vector<Simulator> batch_simulators(const py::sequence& configs) {
  const std::size_t n = py::len(configs);
  std::vector<Simulator> sims(n);
  Issues all;
  for (std::size_t i = 0; i < n; ++i) {
    py::handle item = configs[i];
    const std::string name = "configs[" + std::to_string(i) + "]";
    if (!py::isinstance<SimConfig>(item))
      throw py::type_error(name + " must be a quavctl.SimConfig, got " +
                           py::type::of(item).attr("__name__").cast<std::string>());
    const SimConfig& cfg = item.cast<const SimConfig&>();
    Issues is = prefixed(validate_rel(cfg), name);
    if (is.empty()) sims[i].configure(cfg);
    append(all, is);
  }
  raise_if(all, "simulate_batch configs");
  return sims;
}

template <class V>
py::array_t<V> array1(const std::vector<V>& v) {
  py::array_t<V> a(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// Meta data of each flight (divergence, faults, flags) as arrays in d.
void put_meta(py::dict& d, const std::vector<CResult>& meta) {
  const std::size_t n = meta.size();
  std::vector<bool> div(n);
  std::vector<double> dt(n);
  std::vector<std::int64_t> faults(n);
  std::vector<std::uint32_t> flags(n);
  std::vector<std::int64_t> plant_steps(n), clip_steps(n), control_steps(n), sat_steps(n);
  py::list reasons;
  for (std::size_t i = 0; i < n; ++i) {
    control_steps[i] = std::int64_t(meta[i].control_steps);
    sat_steps[i] = std::int64_t(meta[i].torque_sat_steps);
    plant_steps[i] = std::int64_t(meta[i].plant_steps);
    clip_steps[i] = std::int64_t(meta[i].rotor_clip_steps);
    div[i] = meta[i].diverged;
    dt[i] = meta[i].diverged ? meta[i].divergence_time : std::numeric_limits<double>::quiet_NaN();
    faults[i] = std::int64_t(meta[i].fault_steps);
    flags[i] = meta[i].flags_seen;
    reasons.append(py::str(meta[i].divergence_reason ? meta[i].divergence_reason : ""));
  }
  py::array_t<bool> dv{py::ssize_t(n)};
  for (std::size_t i = 0; i < n; ++i) dv.mutable_data()[i] = div[i];
  d["diverged"] = dv;
  d["divergence_time"] = array1(dt);
  d["divergence_reason"] = py::module_::import("numpy").attr("array")(reasons, py::arg("dtype") = "str");
  d["fault_steps"] = array1(faults);
  d["flags_seen"] = array1(flags);
  d["plant_steps"] = array1(plant_steps);
  d["rotor_clip_steps"] = array1(clip_steps);
  d["control_steps"] = array1(control_steps);
  d["torque_sat_steps"] = array1(sat_steps);
}

/// One summary field of every flight: shape (n,) or (n, k).
template <class V, class Get>
py::array_t<V> gather(const std::vector<Summary>& s, int k, Get get) {
  const py::ssize_t n = py::ssize_t(s.size());
  py::array_t<V> a = k == 0 ? py::array_t<V>(n) : py::array_t<V>({n, py::ssize_t(k)});
  V* w = a.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    if (k == 0) w[i] = V(get(s[std::size_t(i)], 0));
    else
      for (int j = 0; j < k; ++j) w[i * k + j] = V(get(s[std::size_t(i)], j));
  }
  return a;
}

py::dict summary_dict(const std::vector<Summary>& s, const std::vector<CResult>& meta) {
  py::dict d;
  const int S = Summary::kMaxSteps;
  auto f0 = [&](const char* key, double Summary::*m) {
    d[key] = gather<double>(s, 0, [m](const Summary& x, int) { return x.*m; });
  };
  auto i0 = [&](const char* key, long Summary::*m) {
    d[key] = gather<std::int64_t>(s, 0, [m](const Summary& x, int) { return x.*m; });
  };
  auto b0 = [&](const char* key, bool Summary::*m) {
    d[key] = gather<bool>(s, 0, [m](const Summary& x, int) { return x.*m; });
  };
  f0("t_end", &Summary::t_end);
  i0("rows", &Summary::rows);
  f0("final_err_norm", &Summary::final_err_norm);
  d["max_abs_pos_err"] = gather<double>(s, 3, [](const Summary& x, int j) { return x.max_abs_pos_err[j]; });
  f0("max_abs_mass_err", &Summary::max_abs_mass_err);
  b0("nonfinite_u", &Summary::nonfinite_u);
  d["peak_abs_u"] = gather<double>(s, 4, [](const Summary& x, int j) { return x.peak_abs_u[j]; });
  f0("max_u1", &Summary::max_u1);
  f0("m0", &Summary::m0);
  i0("rows_after_settle", &Summary::rows_after_settle);
  f0("max_err_norm_after_settle", &Summary::max_err_norm_after_settle);
  d["max_abs_pos_err_after_settle"] =
      gather<double>(s, 3, [](const Summary& x, int j) { return x.max_abs_pos_err_after_settle[j]; });
  d["rms_pos_err_after_settle"] =
      gather<double>(s, 3, [](const Summary& x, int j) { return x.rms_pos_err_after_settle[j]; });
  d["max_abs_att_err_after_settle"] =
      gather<double>(s, 3, [](const Summary& x, int j) { return x.max_abs_att_err_after_settle[j]; });
  f0("max_abs_mass_err_after_settle", &Summary::max_abs_mass_err_after_settle);
  i0("rows_quiet", &Summary::rows_quiet);
  d["max_abs_pos_err_quiet"] = gather<double>(s, 3, [](const Summary& x, int j) { return x.max_abs_pos_err_quiet[j]; });
  d["max_abs_att_err_quiet"] = gather<double>(s, 3, [](const Summary& x, int j) { return x.max_abs_att_err_quiet[j]; });
  f0("max_abs_mass_err_quiet", &Summary::max_abs_mass_err_quiet);
  f0("max_abs_m_dist_z_quiet", &Summary::max_abs_m_dist_z_quiet);
  d["n_steps"] = gather<std::int64_t>(s, 0, [](const Summary& x, int) { return x.n_steps; });
  d["steps_dropped"] = gather<std::int64_t>(s, 0, [](const Summary& x, int) { return x.steps_dropped; });
  d["step_t"] = gather<double>(s, S, [](const Summary& x, int j) {
    return j < x.n_steps ? x.step_t[j] : std::numeric_limits<double>::quiet_NaN(); });
  d["step_dm"] = gather<double>(s, S, [](const Summary& x, int j) {
    return j < x.n_steps ? x.step_dm[j] : std::numeric_limits<double>::quiet_NaN(); });
  d["step_max_abs_ez"] = gather<double>(s, S, [](const Summary& x, int j) {
    return j < x.n_steps ? x.step_max_abs_ez[j] : std::numeric_limits<double>::quiet_NaN(); });
  b0("yaw_const_ref", &Summary::yaw_const_ref);
  f0("yaw_step", &Summary::yaw_step);
  f0("yaw_t10", &Summary::yaw_t10);
  f0("yaw_t90", &Summary::yaw_t90);
  f0("yaw_overshoot", &Summary::yaw_overshoot);
  i0("rows_torque", &Summary::rows_torque);
  d["peak_abs_torque_late"] = gather<double>(s, 3, [](const Summary& x, int j) { return x.peak_abs_torque_late[j]; });
  d["chatter_reversals"] = gather<std::int64_t>(s, 3, [](const Summary& x, int j) { return x.chatter_reversals[j]; });
  f0("torque_span_s", &Summary::torque_span_s);
  put_meta(d, meta);
  return d;
}

py::object simulate_batch(const py::sequence& configs, int threads, const std::optional<std::vector<std::string>>& columns,
                          const py::object& summary) {
  if (threads < 0 || threads > 1024) raise_if({{"threads", "[0, 1024] (0: every core)", double(threads)}});
  const bool want_summary = !summary.is_none() && !(py::isinstance<py::bool_>(summary) && !summary.cast<bool>());
  if (want_summary && columns) throw py::value_error("simulate_batch: give columns or summary, not both");
  SummaryParams params;
  if (want_summary && !py::isinstance<py::bool_>(summary)) {
    if (!py::isinstance<SummaryParams>(summary))
      throw py::type_error("summary must be True, False, None or a quavctl.SummaryParams, got " +
                           py::type::of(summary).attr("__name__").cast<std::string>());
    params = summary.cast<SummaryParams>();
    raise_if(prefixed(validate_rel(params), "summary"), "simulate_batch summary");
  }
  std::vector<int> cols;
  if (columns) {
    const std::vector<std::string> names = column_list();
    for (std::size_t j = 0; j < columns->size(); ++j) {
      auto it = std::find(names.begin(), names.end(), (*columns)[j]);
      if (it == names.end())
        throw py::value_error("columns[" + std::to_string(j) + "] = '" + (*columns)[j] +
                              "' is not a column (see quavctl.column_names())");
      cols.push_back(int(it - names.begin()));
    }
  }
  const std::vector<Simulator> sims = batch_simulators(configs);
  const unsigned nt = unsigned(threads);
  if (want_summary) {
    std::vector<CResult> meta;
    std::vector<Summary> out;
    {
      py::gil_scoped_release release;
      out = quavctl::sim::summarize_batch(sims, params, meta, nt);
    }
    return summary_dict(out, meta);
  }
  if (columns) {
    std::vector<std::vector<double>> data;
    std::vector<CResult> meta;
    {
      py::gil_scoped_release release;
      quavctl::sim::columns_batch(sims, cols, data, meta, nt);
    }
    const std::size_t n = sims.size(), k = cols.size();
    std::size_t max_rows = 0;
    std::vector<std::int64_t> rows(n);
    for (std::size_t i = 0; i < n; ++i) {
      rows[i] = k ? std::int64_t(data[i].size() / k) : 0;
      max_rows = std::max(max_rows, std::size_t(rows[i]));
    }
    py::array_t<double> arr({py::ssize_t(n), py::ssize_t(max_rows), py::ssize_t(k)});
    double* w = arr.mutable_data();
    std::fill(w, w + n * max_rows * k, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < n; ++i) std::copy(data[i].begin(), data[i].end(), w + i * max_rows * k);
    py::dict d;
    d["data"] = arr;
    d["rows"] = array1(rows);
    d["columns"] = py::cast(*columns);
    put_meta(d, meta);
    return d;
  }
  std::vector<CResult> res;
  {
    py::gil_scoped_release release;
    res = quavctl::sim::run_batch(sims, nt);
  }
  py::list out;
  for (CResult& r : res) out.append(py::cast(wrap_result(std::move(r))));
  return out;
}

}  // namespace

void bind_sim_batch(py::module_& m) {
  {
    StructBinder<SummaryParams> b(m, "SummaryParams",
                                  "What simulate_batch(summary=...) measures: the settle time, payload-step "
                                  "windows and torque counting of the study metrics.");
    b.field("settle_s", [](SummaryParams& s) -> auto& { return s.settle_s; }, "[s] after-settle rows start here (>= 0)")
        .field("event_window_s", [](SummaryParams& s) -> auto& { return s.event_window_s; },
               "[s] window after each payload step (>= 0)")
        .field("mass_step_min", [](SummaryParams& s) -> auto& { return s.mass_step_min; },
               "[kg] a jump of the recorded m between rows larger than this is a payload step (>= 0)")
        .field("torque_skip_s", [](SummaryParams& s) -> auto& { return s.torque_skip_s; },
               "[s] torque peaks and chatter count from here (>= 0)")
        .field("chatter_deadband", [](SummaryParams& s) -> auto& { return s.chatter_deadband; },
               "(3,) [N m] increments of U2, U3, U4 below these are not counted as chatter (>= 0)");
    b.finish();
  }
  m.def("_simulate_batch", &simulate_batch, py::arg("configs"), py::arg("threads") = 0,
        py::arg("columns") = py::none(), py::arg("summary") = py::none(),
        "The C++ side of quavctl.simulate_batch (which see): a list of SimResult, or a dict of stacked "
        "columns, or a dict of summaries.");
}

}  // namespace quavctl_py
