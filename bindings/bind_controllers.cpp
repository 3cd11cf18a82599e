// bindings/bind_controllers.cpp - Plant, TrackingDifferentiator, PositionAsmc, desired_attitude,
// AttitudeArsmc / AttitudeSmc / AttitudeBsmc, Reference, CascadeController, their outputs,
// and the flag constants.
#include "common.hpp"

namespace quavctl_py {

namespace {

using Plant = quavctl::Plant<double>;
using Td = quavctl::TrackingDifferentiator<double>;
using PositionAsmc = quavctl::PositionAsmc<double>;
using AsmcOutput = quavctl::AsmcOutput<double>;
using DesiredAttitude = quavctl::DesiredAttitude<double>;
using AttitudeReference = quavctl::AttitudeReference<double>;
using PositionReference = quavctl::PositionReference<double>;
using AttitudeOutput = quavctl::AttitudeOutput<double>;
using AttitudeArsmc = quavctl::AttitudeArsmc<double>;
using AttitudeSmc = quavctl::AttitudeSmc<double>;
using AttitudeBsmc = quavctl::AttitudeBsmc<double>;
using CascadeController = quavctl::CascadeController<double>;
using CascadeOutput = quavctl::CascadeOutput<double>;
using MotorMixer = quavctl::MotorMixer<double>;
using AttitudeCommand = quavctl::AttitudeCommand<double>;
using PositionTask = quavctl::PositionTask<double>;
using AttitudeTask = quavctl::AttitudeTask<double>;
using PositionTaskOutput = quavctl::PositionTaskOutput<double>;
using AttitudeTaskOutput = quavctl::AttitudeTaskOutput<double>;

const char* const kStateDoc =
    "x is the 12-state (x, y, z, vx, vy, vz, phi, theta, psi, p, q, r) of eq. (4); "
    "angles in rad, rates in rad/s.";

struct FlagNamespace {};

namespace fl = quavctl::flag;
/// Every single-bit flag of flags.hpp, lowest bit first.
const std::pair<const char*, std::uint32_t> kFlagBits[] = {
    {"NON_FINITE_STATE", fl::kNonFiniteState}, {"NON_FINITE_REFERENCE", fl::kNonFiniteReference},
    {"BAD_DT", fl::kBadDt},                    {"UZ_GUARD", fl::kUzGuard},
    {"EDOT_FLOOR_PHI", fl::kEdotFloorPhi},     {"EDOT_FLOOR_THETA", fl::kEdotFloorTheta},
    {"EDOT_FLOOR_PSI", fl::kEdotFloorPsi},     {"NON_FINITE_OUTPUT", fl::kNonFiniteOutput},
    {"SAT_U1", fl::kSatU1},                    {"SAT_U2", fl::kSatU2},
    {"SAT_U3", fl::kSatU3},                    {"SAT_U4", fl::kSatU4},
    {"TILT_LIMIT", fl::kTiltLimit},            {"ADAPT_CLAMP", fl::kAdaptClamp},
    {"MOTOR_SAT", fl::kMotorSat},              {"EULER_SINGULAR", fl::kEulerSingular},
    {"VEL_LIMIT", fl::kVelLimit},              {"RATE_LIMIT", fl::kRateLimit},
    {"INVALID_LIMITS", fl::kInvalidLimits}};

/// Check a controller's parameters (names prefixed as `params_prefix` / "model") and
/// raise ParamError listing them all.
template <class P>
void check_params(const P& p, const char* params_prefix, const VehicleParams* model, const char* what) {
  Issues all = prefixed(validate_rel(p), params_prefix);
  if (model) append(all, prefixed(validate_rel(*model), "model"));
  raise_if(all, what);
}

AttitudeReference attitude_ref(const ArrayIn& angle, const ArrayIn& rate, const ArrayIn& accel) {
  AttitudeReference r;
  r.angle = vec_arg<3>(angle, "angle");
  r.rate = vec_arg<3>(rate, "rate");
  r.accel = vec_arg<3>(accel, "accel");
  return r;
}

template <class C>
void def_attitude_step(py::class_<C>& c) {
  c.def(
      "step",
      [](C& ctl, const ArrayIn& x, const ArrayIn& angle, const ArrayIn& rate, const ArrayIn& accel, double dt) {
        return ctl.step(vec_arg<12>(x, "x"), attitude_ref(angle, rate, accel), dt);
      },
      py::arg("x"), py::arg("angle"), py::arg("rate"), py::arg("accel"), py::arg("dt"),
      (std::string("Torques U2..U4 for state x and the desired attitude (angle, rate, accel), each (3,) "
                   "in (phi, theta, psi) order; integrates internal states over dt. ") +
       kStateDoc)
          .c_str());
}

}  // namespace

void bind_controllers(py::module_& m) {
  // ---- outputs (read-only records) and the reference ----
  {
    StructBinder<AsmcOutput> b(m, "AsmcOutput", "Output of PositionAsmc.step (eqs. 36-48).");
    b.field("force", [](AsmcOutput& s) -> auto& { return s.force; }, "commanded force U_x, U_y, U_z [N]", true)
        .field("s", [](AsmcOutput& s) -> auto& { return s.s; }, "sliding variables s_x, s_y, s_z of (36)", true)
        .field("ubar", [](AsmcOutput& s) -> auto& { return s.ubar; }, "virtual inputs Ubar_b, Ubar_c, Ubar_a [m/s^2]", true)
        .field("m_hat", [](AsmcOutput& s) -> auto& { return s.m_hat; }, "mass estimate used in this step [kg]", true)
        .field("delta_hat", [](AsmcOutput& s) -> auto& { return s.delta_hat; },
               "disturbance estimates used in this step [N]", true)
        .field("flags", [](AsmcOutput& s) -> auto& { return s.flags; }, "bit flags (see quavctl.flag)", true);
    b.finish(false);
  }
  {
    StructBinder<DesiredAttitude> b(m, "DesiredAttitude", "Output of desired_attitude (eq. 3).");
    b.field("phi_d", [](DesiredAttitude& s) -> auto& { return s.phi_d; }, "commanded roll [rad]", true)
        .field("theta_d", [](DesiredAttitude& s) -> auto& { return s.theta_d; }, "commanded pitch [rad]", true)
        .field("u1", [](DesiredAttitude& s) -> auto& { return s.u1; }, "collective thrust U1 [N]", true)
        .field("uz", [](DesiredAttitude& s) -> auto& { return s.uz; }, "U_z used, after the uz_min guard [N]", true)
        .field("flags", [](DesiredAttitude& s) -> auto& { return s.flags; }, "bit flags (UZ_GUARD)", true);
    b.finish(false);
  }
  {
    StructBinder<PositionReference> b(m, "PositionReference", "Position reference used by the outer loop.");
    b.field("p", [](PositionReference& s) -> auto& { return s.p; }, "position [m]", true)
        .field("v", [](PositionReference& s) -> auto& { return s.v; }, "velocity [m/s]", true)
        .field("a", [](PositionReference& s) -> auto& { return s.a; }, "acceleration [m/s^2]", true);
    b.finish(false);
  }
  {
    StructBinder<AttitudeReference> b(m, "AttitudeReference", "Desired attitude with derivatives (TD outputs).");
    b.field("angle", [](AttitudeReference& s) -> auto& { return s.angle; }, "phi, theta, psi [rad]", true)
        .field("rate", [](AttitudeReference& s) -> auto& { return s.rate; }, "their rates [rad/s]", true)
        .field("accel", [](AttitudeReference& s) -> auto& { return s.accel; }, "their accelerations [rad/s^2]", true);
    b.finish(false);
  }
  {
    StructBinder<AttitudeOutput> b(m, "AttitudeOutput", "Output of the attitude laws (ARSMC, SMC, BSMC).");
    b.field("torque", [](AttitudeOutput& s) -> auto& { return s.torque; }, "U2, U3, U4 [N m]", true)
        .field("e", [](AttitudeOutput& s) -> auto& { return s.e; }, "angle errors of (8)", true)
        .field("e_dot", [](AttitudeOutput& s) -> auto& { return s.e_dot; }, "rate errors of (8)", true)
        .field("eps", [](AttitudeOutput& s) -> auto& { return s.eps; },
               "NTSM surface eps of (9) (ARSMC; zero for other laws)", true)
        .field("s", [](AttitudeOutput& s) -> auto& { return s.s; }, "outer sliding variable (11), or s / z2", true)
        .field("sigma", [](AttitudeOutput& s) -> auto& { return s.sigma; },
               "integral states sigma of (12) used in this step (ARSMC)", true)
        .field("b_hat", [](AttitudeOutput& s) -> auto& { return s.b_hat; },
               "(3, 3): rows phi, theta, psi; columns b0, b1, b2 of (20) (ARSMC)", true)
        .field("flags", [](AttitudeOutput& s) -> auto& { return s.flags; }, "bit flags (see quavctl.flag)", true);
    b.finish(false);
  }
  {
    StructBinder<Reference> b(m, "Reference",
                              "Position and yaw reference with derivatives, the input of CascadeController.step. "
                              "Not validated: non-finite values reach the controller (which flags them).");
    b.field("p", [](Reference& s) -> auto& { return s.p; }, "position p_d [m]")
        .field("v", [](Reference& s) -> auto& { return s.v; }, "velocity [m/s]")
        .field("a", [](Reference& s) -> auto& { return s.a; }, "acceleration [m/s^2]")
        .field("psi", [](Reference& s) -> auto& { return s.psi; }, "yaw psi_d [rad]")
        .field("psi_dot", [](Reference& s) -> auto& { return s.psi_dot; }, "yaw rate [rad/s]")
        .field("psi_ddot", [](Reference& s) -> auto& { return s.psi_ddot; }, "yaw acceleration [rad/s^2]");
    b.cls().def("finite", &Reference::finite, "True when every value is finite.");
    b.finish();
  }
  {
    StructBinder<CascadeOutput> b(m, "CascadeOutput", "Output of CascadeController.step.");
    b.field("u", [](CascadeOutput& s) -> auto& { return s.u; }, "U1 [N], U2, U3, U4 [N m]", true)
        .field("position_ref", [](CascadeOutput& s) -> auto& { return s.position_ref; },
               "position reference used (TD outputs if td_on_position)", true)
        .field("position", [](CascadeOutput& s) -> auto& { return s.position; }, "position loop output", true)
        .field("command", [](CascadeOutput& s) -> auto& { return s.command; }, "eq. (3): phi_d, theta_d, U1", true)
        .field("attitude_ref", [](CascadeOutput& s) -> auto& { return s.attitude_ref; },
               "TD outputs the attitude law tracked", true)
        .field("attitude", [](CascadeOutput& s) -> auto& { return s.attitude; }, "attitude loop output", true)
        .field("u_unlimited", [](CascadeOutput& s) -> auto& { return s.u_unlimited; },
               "U1..U4 before limits and mixing", true)
        .field("motor_thrust", [](CascadeOutput& s) -> auto& { return s.motor_thrust; },
               "per-motor thrusts (N,) [N] when the mixer is enabled (else zero)", true)
        .field("flags", [](CascadeOutput& s) -> auto& { return s.flags; }, "OR of every stage's flags", true);
    b.extra_field("fault");
    b.cls().def_property_readonly("fault", &CascadeOutput::fault,
                                  "True when the step was rejected and the safe output (U1 = m_hat g) returned.");
    b.finish(false);
  }

  // ---- flags ----
  {
    py::class_<FlagNamespace> f(m, "flag", "Bit flags in the `flags` field of every output (quavctl/flags.hpp).");
    for (const auto& [name, value] : kFlagBits) f.attr(name) = py::int_(value);
    f.attr("SAT_MASK") = py::int_(quavctl::flag::kSatMask);
    f.attr("FAULT_MASK") = py::int_(quavctl::flag::kFaultMask);
    f.def_static(
        "names",
        [](std::uint32_t flags) {
          std::vector<std::string> out;
          for (const auto& [name, bit] : kFlagBits)
            if (flags & bit) out.emplace_back(name);
          return out;
        },
        py::arg("flags"), "Names of the single-bit flags set in `flags`, lowest bit first.");
  }

  // ---- plant ----
  py::class_<Plant>(m, "Plant", "The quadrotor model of eq. (4) with a fixed-step RK4.")
      .def(py::init([](const VehicleParams& v) {
             check_params(v, "vehicle", nullptr, "VehicleParams");
             return Plant(v);
           }),
           py::arg_v("vehicle", VehicleParams{}, "VehicleParams()"))
      .def_property_readonly(
          "vehicle", [](const Plant& p) { return p.params(); }, "The vehicle (a copy; use set_params to change it).")
      .def(
          "set_params",
          [](Plant& p, const VehicleParams& v) {
            check_params(v, "vehicle", nullptr, "VehicleParams");
            p.set_params(v);
          },
          py::arg("vehicle"), "Replace the vehicle; ParamError (a ValueError) if invalid.")
      .def(
          "derivative",
          [](const Plant& p, const ArrayIn& x, const ArrayIn& u, double mass, const ArrayIn& d) {
            return to_numpy(p.derivative(vec_arg<12>(x, "x"), vec_arg<4>(u, "u"), mass, vec_arg<6>(d, "d")));
          },
          py::arg("x"), py::arg("u"), py::arg("m"), py::arg("d"),
          "dx/dt (12,) of eq. (4) for state x (12,), input u = (U1, U2, U3, U4) (4,), mass m [kg] and "
          "disturbance d (6,) (x, y, z in m/s^2; phi, theta, psi in rad/s^2).")
      .def(
          "rk4_step",
          [](const Plant& p, const ArrayIn& x, const ArrayIn& u, double mass, const ArrayIn& d, double dt) {
            return to_numpy(
                p.rk4_step(vec_arg<12>(x, "x"), vec_arg<4>(u, "u"), mass, vec_arg<6>(d, "d"), dt));
          },
          py::arg("x"), py::arg("u"), py::arg("m"), py::arg("d"), py::arg("dt"),
          "One classical RK4 step of length dt with u, m and d held; returns the new state (12,).");

  // ---- tracking differentiator ----
  py::class_<Td>(m, "TrackingDifferentiator",
                 "Third-order tracking differentiator of eq. (5): x1 tracks v, x2 and x3 estimate v' and v''.")
      .def(py::init([](const TdParams& p, const PrintedForms& f) {
             check_params(p, "td", nullptr, "TdParams");
             Td t;
             t.set_params(p, f);  // p checked above; every form is valid in the bindings' build
             return t;
           }),
           py::arg_v("params", TdParams{}, "TdParams()"), py::arg_v("printed", PrintedForms{}, "PrintedForms()"))
      .def_property_readonly(
          "params", [](const Td& t) { return t.params(); }, "The parameters (a copy).")
      .def(
          "set_params",
          [](Td& t, const TdParams& p, const PrintedForms& f) {
            check_params(p, "td", nullptr, "TdParams");
            t.set_params(p, f);
          },
          py::arg("params"), py::arg_v("printed", PrintedForms{}, "PrintedForms()"),
          "Replace the parameters; ParamError (a ValueError) if invalid.")
      .def(
          "reset", [](Td& t, double v0) { t.reset(v0); }, py::arg("v0"), "Start at v0 with zero derivative estimates.")
      .def(
          "reset", [](Td& t) { t.reset(); }, "Uninitialize: the next step starts at its input.")
      .def(
          "step", [](Td& t, double v, double dt) { return to_numpy(t.step(v, dt)); }, py::arg("v"), py::arg("dt"),
          "Advance over dt with v held (one RK4 step); returns the new (x1, x2, x3).")
      .def_property_readonly(
          "state", [](const Td& t) { return to_numpy(t.state()); }, "(x1, x2, x3): value, rate, acceleration.")
      .def_property_readonly("initialized", &Td::initialized, "False until reset(v0) or the first step.")
      .def_property_readonly("value", &Td::value, "x1")
      .def_property_readonly("rate", &Td::rate, "x2")
      .def_property_readonly("accel", &Td::accel, "x3")
      .def_property_readonly("mean_accel", &Td::mean_accel, "x3's mean over the last step: (x2 after - x2 before) / dt")
      .def_property_readonly("reference_accel", &Td::reference_accel,
                             "the acceleration reference: mean_accel, or accel when params.step_mean_accel is False");

  // ---- position loop ----
  py::class_<PositionAsmc>(m, "PositionAsmc", "Adaptive sliding-mode position loop, eqs. (35)-(48).")
      .def(py::init([](const AsmcParams& p, const VehicleParams& model, const PrintedForms& f) {
             check_params(p, "asmc", &model, "PositionAsmc parameters");
             PositionAsmc c;
             c.set_params(p, model, f);
             return c;
           }),
           py::arg_v("params", AsmcParams{}, "AsmcParams()"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
           py::arg_v("printed", PrintedForms{}, "PrintedForms()"))
      .def(
          "set_params",
          [](PositionAsmc& c, const AsmcParams& p, const VehicleParams& model, const PrintedForms& f) {
            check_params(p, "asmc", &model, "PositionAsmc parameters");
            c.set_params(p, model, f);
          },
          py::arg("params"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
          py::arg_v("printed", PrintedForms{}, "PrintedForms()"),
          "Replace gains, model and switches (resets the estimates); ParamError if invalid.")
      .def_property_readonly(
          "params", [](const PositionAsmc& c) { return c.params(); }, "The gains (a copy).")
      .def("reset", &PositionAsmc::reset, "Estimates back to m_hat0 and delta_hat0.")
      .def(
          "step",
          [](PositionAsmc& c, const ArrayIn& x, const ArrayIn& p, const ArrayIn& v, const ArrayIn& a, double dt) {
            PositionReference r;
            r.p = vec_arg<3>(p, "p");
            r.v = vec_arg<3>(v, "v");
            r.a = vec_arg<3>(a, "a");
            return c.step(vec_arg<12>(x, "x"), r, dt);
          },
          py::arg("x"), py::arg("p"), py::arg("v"), py::arg("a"), py::arg("dt"),
          (std::string("Force command for state x and the reference p, v, a (each (3,)); then an Euler step of "
                       "the adaptive laws over dt. ") +
           kStateDoc)
              .c_str())
      .def_property_readonly("m_hat", &PositionAsmc::m_hat, "Current mass estimate [kg].")
      .def_property_readonly(
          "delta_hat", [](const PositionAsmc& c) { return to_numpy(c.delta_hat()); },
          "Current force-equivalent disturbance estimates [N].");

  m.def(
      "desired_attitude",
      [](double ux, double uy, double uz, double psi, double theta, double uz_min, bool printed) {
        return quavctl::desired_attitude(ux, uy, uz, psi, theta, uz_min, printed);
      },
      py::arg("ux"), py::arg("uy"), py::arg("uz"), py::arg("psi"), py::arg("theta"), py::arg("uz_min"),
      py::arg("printed_measured_theta") = false,
      "Eq. (3): commanded force (ux, uy, uz) [N] and measured yaw psi -> phi_d, theta_d, U1. uz below uz_min "
      "is raised to it (flag UZ_GUARD). theta (measured pitch) is used only with printed_measured_theta.");

  // ---- attitude loops ----
  py::class_<AttitudeArsmc> arsmc(m, "AttitudeArsmc", "Adaptive recursive sliding-mode attitude loop, eqs. (9)-(21).");
  arsmc
      .def(py::init([](const ArsmcParams& p, const VehicleParams& model, const PrintedForms& f) {
             check_params(p, "arsmc", &model, "AttitudeArsmc parameters");
             AttitudeArsmc c;
             c.set_params(p, model, f);
             return c;
           }),
           py::arg_v("params", ArsmcParams{}, "ArsmcParams()"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
           py::arg_v("printed", PrintedForms{}, "PrintedForms()"))
      .def(
          "set_params",
          [](AttitudeArsmc& c, const ArsmcParams& p, const VehicleParams& model, const PrintedForms& f) {
            check_params(p, "arsmc", &model, "AttitudeArsmc parameters");
            c.set_params(p, model, f);
          },
          py::arg("params"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
          py::arg_v("printed", PrintedForms{}, "PrintedForms()"),
          "Replace gains, model and switches (resets the state); ParamError if invalid.")
      .def_property_readonly(
          "params", [](const AttitudeArsmc& c) { return c.params(); }, "The gains (a copy).")
      .def(
          "reset", [](AttitudeArsmc& c) { c.reset(); }, "b_hat to zero; sigma is set by eq. (13) on the next step.")
      .def(
          "reset",
          [](AttitudeArsmc& c, const ArrayIn& b_hat0) -> std::uint32_t {
            return c.reset(mat_arg<3, 3>(b_hat0, "b_hat0"));
          },
          py::arg("b_hat0"),
          "Reset with b_hat = b_hat0 (3, 3): rows phi, theta, psi; columns b0, b1, b2. Entries are projected "
          "into [0, b_hat_max] (non-finite -> 0); returns flag.ADAPT_CLAMP if any was changed, else 0.")
      .def_property_readonly(
          "sigma", [](const AttitudeArsmc& c) { return to_numpy(c.sigma()); }, "Integral states sigma of (12).")
      .def_property_readonly(
          "b_hat", [](const AttitudeArsmc& c) { return to_numpy(c.b_hat()); }, "Adaptive bounds (3, 3) of (20).")
      .def(
          "surface",
          [](const AttitudeArsmc& c, int i, double e, double e_dot) {
            if (i < 0 || i > 2) throw py::index_error("axis index i must be 0 (phi), 1 (theta) or 2 (psi)");
            return c.surface(i, e, e_dot);
          },
          py::arg("i"), py::arg("e"), py::arg("e_dot"), "The NTSM surface eps of eq. (9) for axis i.");
  def_attitude_step(arsmc);

  py::class_<AttitudeSmc> smc(m, "AttitudeSmc", "Comparison controller 1: conventional sliding-mode attitude loop.");
  smc.def(py::init([](const SmcParams& p, const VehicleParams& model) {
            check_params(p, "smc", &model, "AttitudeSmc parameters");
            AttitudeSmc c;
            c.set_params(p, model);
            return c;
          }),
          py::arg_v("params", SmcParams{}, "SmcParams()"), py::arg_v("model", VehicleParams{}, "VehicleParams()"))
      .def(
          "set_params",
          [](AttitudeSmc& c, const SmcParams& p, const VehicleParams& model) {
            check_params(p, "smc", &model, "AttitudeSmc parameters");
            c.set_params(p, model);
          },
          py::arg("params"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
          "Replace gains and model; ParamError if invalid.")
      .def_property_readonly(
          "params", [](const AttitudeSmc& c) { return c.params(); }, "The gains (a copy).")
      .def("reset", &AttitudeSmc::reset, "No-op (the law is memoryless).");
  def_attitude_step(smc);

  py::class_<AttitudeBsmc> bsmc(m, "AttitudeBsmc", "Comparison controller 2: backstepping sliding-mode attitude loop.");
  bsmc.def(py::init([](const BsmcParams& p, const VehicleParams& model) {
             check_params(p, "bsmc", &model, "AttitudeBsmc parameters");
             AttitudeBsmc c;
             c.set_params(p, model);
             return c;
           }),
           py::arg_v("params", BsmcParams{}, "BsmcParams()"), py::arg_v("model", VehicleParams{}, "VehicleParams()"))
      .def(
          "set_params",
          [](AttitudeBsmc& c, const BsmcParams& p, const VehicleParams& model) {
            check_params(p, "bsmc", &model, "AttitudeBsmc parameters");
            c.set_params(p, model);
          },
          py::arg("params"), py::arg_v("model", VehicleParams{}, "VehicleParams()"),
          "Replace gains and model; ParamError if invalid.")
      .def_property_readonly(
          "params", [](const AttitudeBsmc& c) { return c.params(); }, "The gains (a copy).")
      .def("reset", &AttitudeBsmc::reset, "No-op (the law is memoryless).");
  def_attitude_step(bsmc);

  // ---- control allocation ----
  auto thrusts_arg = [](const ArrayIn& a, int n) {
    if (a.cols() != 1 || a.rows() != n)
      throw py::value_error("f must have shape (" + std::to_string(n) + ",), got shape " + shape_text(a));
    Thrusts f(n);
    for (int k = 0; k < n; ++k) f[k] = a(k, 0);
    return f;
  };
  py::class_<ControlAllocator>(m, "ControlAllocator",
                               "U1..U4 to N motor thrusts for a rotor layout: the pseudo-inverse of B and desaturation "
                               "in PX4's airmode-off order (control_allocator.hpp).")
      .def(py::init([](const RotorLayout& l) {
             raise_if(prefixed(validate_rel(l), "layout"), "RotorLayout");
             ControlAllocator a;
             a.set_layout(l);
             return a;
           }),
           py::arg("layout"))
      .def_property_readonly("count", &ControlAllocator::count, "Number of motors N.")
      .def(
          "effectiveness", [](const ControlAllocator& a) { return to_numpy(a.effectiveness()); },
          "B (4, N): U = B f.")
      .def(
          "pseudo_inverse", [](const ControlAllocator& a) { return to_numpy(a.pseudo_inverse()); },
          "P = B^T (B B^T)^-1 (N, 4): f = P U without limits.")
      .def(
          "to_thrusts", [](const ControlAllocator& a, const ArrayIn& u) { return to_numpy(a.to_thrusts(vec_arg<4>(u, "u"))); },
          py::arg("u"), "Motor thrusts (N,) [N] for U1..U4, without limits.")
      .def(
          "to_inputs",
          [thrusts_arg](const ControlAllocator& a, const ArrayIn& f) { return to_numpy(a.to_inputs(thrusts_arg(f, a.count()))); },
          py::arg("f"), "U1..U4 (4,) produced by motor thrusts f (N,).")
      .def(
          "allocate",
          [](const ControlAllocator& a, const ArrayIn& u) {
            Vec4 v = vec_arg<4>(u, "u");
            Thrusts f;
            const std::uint32_t fl = a.allocate(v, f);
            return std::make_tuple(to_numpy(v), to_numpy(f), fl);
          },
          py::arg("u"), "Desaturate U1..U4: returns (achieved u = B f (4,), motor thrusts f (N,), flags).")
      .def("max_thrust", &ControlAllocator::max_thrust, "Largest collective thrust with zero torques [N].")
      .def(
          "authority", [](const ControlAllocator& a, double hover) { return to_numpy(a.authority(hover)); },
          py::arg("hover_thrust"),
          "Roll, pitch, yaw torque [N m] each axis alone can add, both signs, at the hover thrust.")
      .def("actuator_limits", &ControlAllocator::actuator_limits, py::arg("hover_thrust"), py::arg("tilt_max") = 1.0,
           "ActuatorLimits from the layout: U1 in [0, max_thrust()], torque_max = authority(hover_thrust), enabled.");

  // ---- motor mixer ----
  py::class_<MotorMixer>(m, "MotorMixer",
                         "The controllers' motor mixing: the paper's X (default) or MixerParams.layout, through "
                         "ControlAllocator.")
      .def(py::init([](const MixerParams& p, double arm_length) {
             Issues all = prefixed(validate_rel(p), "mixer");
             if (p.layout.count == 0 && !(std::isfinite(arm_length) && arm_length > 0))
               all.push_back({"arm_length", "(0, inf)", arm_length});
             raise_if(all, "MotorMixer parameters");
             MotorMixer mm;
             mm.set_params(p, arm_length);
             return mm;
           }),
           py::arg_v("params", MixerParams{}, "MixerParams()"), py::arg("arm_length") = 0.25)
      .def_property_readonly(
          "params", [](const MotorMixer& mm) { return mm.params(); }, "The parameters (a copy).")
      .def_property_readonly("count", &MotorMixer::count, "Number of motors N.")
      .def_property_readonly(
          "allocator", [](const MotorMixer& mm) { return mm.allocator(); }, "The allocation in use (a copy).")
      .def(
          "to_thrusts", [](const MotorMixer& mm, const ArrayIn& u) { return to_numpy(mm.to_thrusts(vec_arg<4>(u, "u"))); },
          py::arg("u"), "Motor thrusts (N,) [N] for U1..U4, without limits.")
      .def(
          "to_inputs",
          [thrusts_arg](const MotorMixer& mm, const ArrayIn& f) { return to_numpy(mm.to_inputs(thrusts_arg(f, mm.count()))); },
          py::arg("f"), "U1..U4 (4,) produced by motor thrusts f (N,).")
      .def(
          "mix",
          [](const MotorMixer& mm, const ArrayIn& u) {
            Vec4 v = vec_arg<4>(u, "u");
            Thrusts thrusts;
            const std::uint32_t f = mm.mix(v, thrusts);
            return std::make_tuple(to_numpy(v), to_numpy(thrusts), f);
          },
          py::arg("u"), "Desaturate U1..U4: returns (achievable u (4,), motor thrusts (N,), flags).");

  // ---- cascade ----
  py::class_<CascadeController>(m, "CascadeController",
                                "The cascade of Fig. 1: reference -> ASMC -> eq. (3) -> TD -> attitude law -> U1..U4.")
      .def(py::init([](const CascadeParams& p) {
             raise_if(validate_rel(p), "CascadeParams");
             CascadeController c;
             c.set_params(p);
             return c;
           }),
           py::arg_v("params", CascadeParams{}, "CascadeParams()"))
      .def(
          "set_params",
          [](CascadeController& c, const CascadeParams& p) {
            raise_if(validate_rel(p), "CascadeParams");
            c.set_params(p);
          },
          py::arg("params"), "Validate and apply (resets every internal state); ParamError if invalid.")
      .def_property_readonly(
          "params", [](const CascadeController& c) { return c.params(); }, "The parameters (a copy).")
      .def("reset", &CascadeController::reset, "Back to the initial estimates; TDs and sigma restart on the next step.")
      .def("rearm", &CascadeController::rearm,
           "Re-arm: TDs and sigma restart on the next step; m_hat, Delta_hat and b_hat are kept.")
      .def("seed_mass", &CascadeController::seed_mass, py::arg("m"),
           "m_hat := m, projected into [m_hat_min, m_hat_max]; returns flags (ADAPT_CLAMP, NON_FINITE_REFERENCE).")
      .def("seed_hover_thrust", &CascadeController::seed_hover_thrust, py::arg("thrust"),
           "m_hat := thrust / g from a hover thrust [N] (PX4's hover-thrust estimate); returns flags.")
      .def_property_readonly("m_hat", &CascadeController::m_hat, "Current mass estimate [kg].")
      .def(
          "step",
          [](CascadeController& c, const ArrayIn& x, const Reference& ref, double dt, std::uint32_t saturation,
             bool frozen, std::uint32_t state_flags) {
            quavctl::AutopilotStatus st;
            st.saturation = saturation;
            st.frozen = frozen;
            return c.step(vec_arg<12>(x, "x"), ref, dt, st, state_flags);
          },
          py::arg("x"), py::arg("ref"), py::arg("dt"), py::arg("saturation") = 0u, py::arg("frozen") = false,
          py::arg("state_flags") = 0u,
          (std::string("One control step for state x (12,) and the reference; integrates every internal state "
                       "over dt. A non-finite state or reference, or dt <= 0, returns the safe output "
                       "(U1 = m_hat g, zero torques) with fault flags. saturation: the allocator's SAT_U1..SAT_U4 "
                       "(anti-windup as the internal limits); frozen: landed or disarmed (every estimate held); "
                       "state_flags: the state conversion's flags (EULER_SINGULAR reaches the output). ") +
           kStateDoc)
              .c_str());


  // ---- the two tasks of split_rate.hpp: the cascade at two rates (an autopilot's position and
  // attitude tasks); the cascade is these two at one rate ----
  {
    StructBinder<AttitudeCommand> b(m, "AttitudeCommand",
                                    "What the position task hands the attitude task (split_rate.hpp).");
    b.field("phi_d", [](AttitudeCommand& s) -> auto& { return s.phi_d; }, "commanded roll after the tilt limit [rad]")
        .field("theta_d", [](AttitudeCommand& s) -> auto& { return s.theta_d; }, "commanded pitch [rad]")
        .field("u1", [](AttitudeCommand& s) -> auto& { return s.u1; }, "collective thrust after its limit [N]")
        .field("psi", [](AttitudeCommand& s) -> auto& { return s.psi; }, "yaw reference [rad]")
        .field("psi_dot", [](AttitudeCommand& s) -> auto& { return s.psi_dot; }, "yaw rate reference [rad/s]")
        .field("psi_ddot", [](AttitudeCommand& s) -> auto& { return s.psi_ddot; }, "yaw acceleration [rad/s^2]")
        .field("u1_hover", [](AttitudeCommand& s) -> auto& { return s.u1_hover; },
               "the safe output's thrust, m_hat g within the limits [N]")
        .field("flags", [](AttitudeCommand& s) -> auto& { return s.flags; }, "bit flags (see quavctl.flag)");
    b.finish();
  }
  {
    StructBinder<PositionTaskOutput> b(m, "PositionTaskOutput", "Output of PositionTask.step.");
    b.field("command", [](PositionTaskOutput& s) -> auto& { return s.command; }, "the attitude command", true)
        .field("position_ref", [](PositionTaskOutput& s) -> auto& { return s.position_ref; },
               "position reference used", true)
        .field("position", [](PositionTaskOutput& s) -> auto& { return s.position; }, "the ASMC's output", true)
        .field("desired", [](PositionTaskOutput& s) -> auto& { return s.desired; }, "eq. (3) with the tilt limit", true)
        .field("flags", [](PositionTaskOutput& s) -> auto& { return s.flags; }, "bit flags (see quavctl.flag)", true);
    b.finish(false);
  }
  {
    StructBinder<AttitudeTaskOutput> b(m, "AttitudeTaskOutput", "Output of AttitudeTask.step.");
    b.field("u", [](AttitudeTaskOutput& s) -> auto& { return s.u; }, "U1 [N], U2..U4 [N m] after the limits", true)
        .field("u_unlimited", [](AttitudeTaskOutput& s) -> auto& { return s.u_unlimited; }, "before the limits", true)
        .field("attitude_ref", [](AttitudeTaskOutput& s) -> auto& { return s.attitude_ref; },
               "the TD outputs tracked", true)
        .field("attitude", [](AttitudeTaskOutput& s) -> auto& { return s.attitude; }, "the attitude law's output", true)
        .field("flags", [](AttitudeTaskOutput& s) -> auto& { return s.flags; }, "bit flags (see quavctl.flag)", true);
    b.finish(false);
  }
  py::class_<PositionTask>(m, "PositionTask",
                           "The position task (ASMC, eq. 3, thrust and tilt limits) of a split-rate cascade: "
                           "state and reference in, an AttitudeCommand out.")
      .def(py::init([](const CascadeParams& p) {
             raise_if(validate_rel(p), "CascadeParams");
             PositionTask t;
             t.set_params(p);
             return t;
           }),
           py::arg_v("params", CascadeParams{}, "CascadeParams()"))
      .def("reset", &PositionTask::reset, "Back to the initial estimates.")
      .def("rearm", &PositionTask::rearm, "Re-arm: the TDs restart; m_hat and Delta_hat are kept.")
      .def(
          "step",
          [](PositionTask& t, const ArrayIn& x, const Reference& ref, double dt, std::uint32_t saturation, bool frozen) {
            quavctl::AutopilotStatus st;
            st.saturation = saturation;
            st.frozen = frozen;
            return t.step(vec_arg<12>(x, "x"), ref, dt, st);
          },
          py::arg("x"), py::arg("ref"), py::arg("dt"), py::arg("saturation") = 0u, py::arg("frozen") = false,
          "One position step (a copy of the output); saturation and frozen as CascadeController.step.");
  py::class_<AttitudeTask>(m, "AttitudeTask",
                           "The attitude task (the TDs and the attitude law) of a split-rate cascade: state and "
                           "the latest AttitudeCommand in, U1..U4 out.")
      .def(py::init([](const CascadeParams& p) {
             raise_if(validate_rel(p), "CascadeParams");
             AttitudeTask t;
             t.set_params(p);
             return t;
           }),
           py::arg_v("params", CascadeParams{}, "CascadeParams()"))
      .def("reset", &AttitudeTask::reset, "Back to the initial estimates.")
      .def("rearm", &AttitudeTask::rearm, "Re-arm: the TDs and sigma restart; b_hat is kept.")
      .def_property_readonly("yaw_input", &AttitudeTask::yaw_input,
                             "The yaw TD's current input (unwrapped, re-based) [rad].")
      .def(
          "step",
          [](AttitudeTask& t, const ArrayIn& x, const AttitudeCommand& cmd, double dt, std::uint32_t saturation,
             bool frozen) {
            quavctl::AutopilotStatus st;
            st.saturation = saturation;
            st.frozen = frozen;
            return t.step(vec_arg<12>(x, "x"), cmd, dt, st);
          },
          py::arg("x"), py::arg("cmd"), py::arg("dt"), py::arg("saturation") = 0u, py::arg("frozen") = false,
          "One attitude step with the latest command held (a copy of the output).");
}

}  // namespace quavctl_py
