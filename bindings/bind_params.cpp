// bindings/bind_params.cpp - parameter structs: VehicleParams, AsmcParams, ArsmcAxisParams,
// ArsmcParams, SmcParams, BsmcParams, TdParams, PrintedForms, AttitudeLaw, Rotor, Px4Rotor,
// RotorLayout, MixerParams, CascadeParams.
#include <pybind11/native_enum.h>

#include "common.hpp"

namespace quavctl_py {

void bind_params(py::module_& m) {
  {
    StructBinder<VehicleParams> b(m, "VehicleParams",
                                  "The vehicle of Table 1 and the model of eq. (4). Units: kg, m, s, rad.");
    b.field("mass", [](VehicleParams& s) -> auto& { return s.mass; }, "m [kg] (> 0); the plant takes m(t) as input")
        .field("inertia", [](VehicleParams& s) -> auto& { return s.inertia; }, "J_x, J_y, J_z [kg m^2] (each > 0)")
        .field("arm_length", [](VehicleParams& s) -> auto& { return s.arm_length; }, "d [m] (> 0)")
        .field("trans_drag", [](VehicleParams& s) -> auto& { return s.trans_drag; },
               "k_x, k_y, k_z [N s/m] (each >= 0)")
        .field("rot_drag", [](VehicleParams& s) -> auto& { return s.rot_drag; },
               "k_phi, k_theta, k_psi [N m s/rad per m of arm] (each >= 0)")
        .field("gravity", [](VehicleParams& s) -> auto& { return s.gravity; }, "g [m/s^2] (> 0)")
        .field("rot_drag_sign", [](VehicleParams& s) -> auto& { return s.rot_drag_sign; },
               "-1: damping rotor drag (physical, default); +1: the sign printed in eq. (4)");
    b.cls().def("rot_drag_gain", [](const VehicleParams& s) { return to_numpy(s.rot_drag_gain()); },
                "rot_drag_sign * arm_length * rot_drag, the rotational drag gain per axis.");
    b.finish();
  }
  {
    StructBinder<AsmcParams> b(m, "AsmcParams", "Gains of the adaptive sliding-mode position loop, eqs. (36)-(48); Table 2.");
    b.field("c1", [](AsmcParams& s) -> auto& { return s.c1; }, "reaching gain c_1 (> 0)")
        .field("r", [](AsmcParams& s) -> auto& { return s.r; }, "surface gains r_x, r_y, r_z of (36) (each > 0)")
        .field("beta1", [](AsmcParams& s) -> auto& { return s.beta1; },
               "disturbance adaptation rates beta_x1, beta_y1, beta_z1 (each >= 0)")
        .field("beta2", [](AsmcParams& s) -> auto& { return s.beta2; },
               "mass adaptation rates beta_x2, beta_y2, beta_z2 (each >= 0; only z is used)")
        .field("m_hat0", [](AsmcParams& s) -> auto& { return s.m_hat0; }, "initial mass estimate [kg] (>= 0; 0, the default: model.mass)")
        .field("delta_hat0", [](AsmcParams& s) -> auto& { return s.delta_hat0; },
               "initial force-equivalent disturbance estimate [N] (finite)")
        .field("m_hat_min", [](AsmcParams& s) -> auto& { return s.m_hat_min; },
               "lower projection bound of m_hat [kg] (>= 0; 0, the default: 0.05 model.mass; not in the paper)")
        .field("m_hat_max", [](AsmcParams& s) -> auto& { return s.m_hat_max; },
               "upper projection bound of m_hat [kg] (> m_hat_min; 0, the default: 50 model.mass)")
        .field("delta_hat_max", [](AsmcParams& s) -> auto& { return s.delta_hat_max; },
               "bound of |Delta_hat_j| [N] (each >= 0; 0, the default: 500 model.mass)")
        .field("leak_m", [](AsmcParams& s) -> auto& { return s.leak_m; },
               "sigma-modification -leak_m (m_hat - m_hat0) [1/s] (>= 0; 0 is the paper's law)")
        .field("leak_delta", [](AsmcParams& s) -> auto& { return s.leak_delta; },
               "sigma-modification -leak_delta Delta_hat [1/s] (>= 0)")
        .field("scale_rates_by_mass", [](AsmcParams& s) -> auto& { return s.scale_rates_by_mass; },
               "adaptation rates times m_hat / m_hat0, so their loop gain does not grow as the payload "
               "is dropped (not in the paper; default False)")
        .field("vel_filter_tau", [](AsmcParams& s) -> auto& { return s.vel_filter_tau; },
               "first-order low-pass time constant of the measured velocity the law reads, per axis [s] "
               "(each >= 0; 0, the default: off, the paper's law)");
    b.finish();
  }
  {
    StructBinder<ArsmcAxisParams> b(m, "ArsmcAxisParams", "ARSMC gains of one attitude axis, eqs. (9)-(20); Table 2.");
    b.field("lam", [](ArsmcAxisParams& s) -> auto& { return s.lam; }, "lambda of (9) (> 0)")
        .field("alpha", [](ArsmcAxisParams& s) -> auto& { return s.alpha; }, "alpha of (9), in (1, 2)")
        .field("beta", [](ArsmcAxisParams& s) -> auto& { return s.beta; }, "beta of (12), in (0, 1)")
        .field("omega", [](ArsmcAxisParams& s) -> auto& { return s.omega; }, "omega of (11) (> 0)")
        .field("k1", [](ArsmcAxisParams& s) -> auto& { return s.k1; }, "linear reaching gain of (19) (> 0)")
        .field("k2", [](ArsmcAxisParams& s) -> auto& { return s.k2; }, "power reaching gain of (19) (> 0)")
        .field("nu", [](ArsmcAxisParams& s) -> auto& { return s.nu; }, "reaching exponent v of (19), in (0, 1)")
        .field("eta0", [](ArsmcAxisParams& s) -> auto& { return s.eta0; }, "adaptation rate of b0 in (20) (>= 0)")
        .field("eta1", [](ArsmcAxisParams& s) -> auto& { return s.eta1; }, "adaptation rate of b1 in (20) (>= 0)")
        .field("eta2", [](ArsmcAxisParams& s) -> auto& { return s.eta2; }, "adaptation rate of b2 in (20) (>= 0)")
        .field("s_layer", [](ArsmcAxisParams& s) -> auto& { return s.s_layer; },
               "boundary layer phi of (19) [rad]: sign(s) -> sat(s/phi) (>= 0; 0 is the paper's law)");
    b.finish();
  }
  {
    StructBinder<ArsmcParams> b(m, "ArsmcParams", "Gains of the adaptive recursive sliding-mode attitude loop (Table 2).");
    b.field("phi", [](ArsmcParams& s) -> auto& { return s.axis[0]; }, "roll axis gains (by reference)")
        .field("theta", [](ArsmcParams& s) -> auto& { return s.axis[1]; }, "pitch axis gains (by reference)")
        .field("psi", [](ArsmcParams& s) -> auto& { return s.axis[2]; }, "yaw axis gains (by reference)")
        .field("e_dot_floor", [](ArsmcParams& s) -> auto& { return s.e_dot_floor; },
               "delta [rad/s], floor of |e_dot| in |e_dot|^(1-alpha) (> 0)")
        .field("b_hat_max", [](ArsmcParams& s) -> auto& { return s.b_hat_max; },
               "projection of every b_hat into [0, b_hat_max] (> 0; not in the paper)")
        .field("leak_b", [](ArsmcParams& s) -> auto& { return s.leak_b; },
               "sigma-modification -leak_b b_hat [1/s] (>= 0; 0 is the paper's law)")
        .field("adapt_dead_zone", [](ArsmcParams& s) -> auto& { return s.adapt_dead_zone; },
               "(20) frozen while |s_i| <= s_layer of axis i (False is the paper's law)")
        .field("sigma_max", [](ArsmcParams& s) -> auto& { return s.sigma_max; },
               "projection of sigma of (12) into [-sigma_max, sigma_max] (>= 0; default 10; 0 unbounded, the paper's law)")
        .field("rate_filter_tau", [](ArsmcParams& s) -> auto& { return s.rate_filter_tau; },
               "first-order low-pass of the measured Euler rates [s] (>= 0; 0, the default, is the paper's law)");
    b.cls().def(
        "axis",
        [](ArsmcParams& s, int i) -> ArsmcAxisParams& {
          if (i < 0 || i > 2) throw py::index_error("axis index must be 0 (phi), 1 (theta) or 2 (psi)");
          return s.axis[i];
        },
        py::arg("i"), py::return_value_policy::reference_internal, "Gains of axis i (0 phi, 1 theta, 2 psi), by reference.");
    b.finish();
  }
  {
    StructBinder<SmcParams> b(m, "SmcParams", "Gains of the comparison sliding-mode attitude loop (docs/controllers.md).");
    b.field("c", [](SmcParams& s) -> auto& { return s.c; }, "surface slope per axis [1/s] (each > 0)")
        .field("k", [](SmcParams& s) -> auto& { return s.k; }, "linear reaching gain per axis [1/s] (each > 0)")
        .field("eta", [](SmcParams& s) -> auto& { return s.eta; }, "switching gain per axis [rad/s^2] (each >= 0)");
    b.finish();
  }
  {
    StructBinder<BsmcParams> b(m, "BsmcParams", "Gains of the comparison backstepping sliding-mode attitude loop.");
    b.field("c1", [](BsmcParams& s) -> auto& { return s.c1; }, "first-step gain per axis [1/s] (each > 0)")
        .field("c2", [](BsmcParams& s) -> auto& { return s.c2; }, "second-step gain per axis [1/s] (each > 0)")
        .field("eta", [](BsmcParams& s) -> auto& { return s.eta; }, "switching gain per axis [rad/s^2] (each >= 0)");
    b.finish();
  }
  {
    StructBinder<TdParams> b(m, "TdParams", "Tracking differentiator of eq. (5).");
    b.field("eps", [](TdParams& s) -> auto& { return s.eps; }, "time scale epsilon [s] (> 0)")
        .field("step_mean_accel", [](TdParams& s) -> auto& { return s.step_mean_accel; },
               "acceleration reference: x3's mean over the last step (True, default) or x3 (False, the paper's "
               "reading; rate-sensitive, docs/rates.md)");
    b.finish();
  }
  {
    StructBinder<PrintedForms> b(m, "PrintedForms",
                                 "Switches that select the paper's printed (inconsistent) forms; all False is the "
                                 "library's consistent form (docs/paper-errata.md).");
    b.field("td_eps_cubed", [](PrintedForms& s) -> auto& { return s.td_eps_cubed; },
            "eq. (5): 4 sig^(3/5)(eps^3 x3) instead of eps^2")
        .field("ntsm_e_power", [](PrintedForms& s) -> auto& { return s.ntsm_e_power; },
               "eq. (9): lambda |e|^alpha sign(e_dot) instead of lambda sig^alpha(e_dot)")
        .field("sigma0_stray_omega", [](PrintedForms& s) -> auto& { return s.sigma0_stray_omega; },
               "eqs. (13)/(14): eps(0) divided by omega twice, so s(0) != 0")
        .field("eq18_drag_plus", [](PrintedForms& s) -> auto& { return s.eq18_drag_plus; },
               "eq. (18): +d k_i i_dot regardless of the plant's drag sign")
        .field("eq19_plus_sign", [](PrintedForms& s) -> auto& { return s.eq19_plus_sign; },
               "eq. (19): +(b0+b1|e|+b2|e_dot|) sign(s) (positive feedback)")
        .field("eq19_no_inertia", [](PrintedForms& s) -> auto& { return s.eq19_no_inertia; },
               "eq. (19): adaptive term not scaled by J_i")
        .field("eq38_abs_s", [](PrintedForms& s) -> auto& { return s.eq38_abs_s; },
               "eq. (38): Delta_hat_dot = beta_1 |s| (grows forever)")
        .field("eq38_xy_swap", [](PrintedForms& s) -> auto& { return s.eq38_xy_swap; },
               "eq. (38): Delta_x driven by s_y and Delta_y by s_x")
        .field("asmc_k_for_r", [](PrintedForms& s) -> auto& { return s.asmc_k_for_r; },
               "eqs. (38)-(40), (48): drag k_x, k_y, k_z where the gains r_x, r_y, r_z belong")
        .field("eq3_measured_theta", [](PrintedForms& s) -> auto& { return s.eq3_measured_theta; },
               "eq. (3): cos(theta) (measured) in phi_d instead of cos(theta_d)");
    b.cls()
        .def_static("all_as_printed", &PrintedForms::all_as_printed, "Every switch on: the laws exactly as printed.")
        .def("any", &PrintedForms::any, "True when any switch is on.")
        .def_static(
            "fields",
            []() {
              std::vector<std::string> out;
              for (const py::handle& n : py::type::of<PrintedForms>().attr("_fields")) out.push_back(n.cast<std::string>());
              return out;
            },
            "Names of the switches, in declaration order.");
    b.finish();
  }

  py::native_enum<quavctl::AttitudeLaw>(m, "AttitudeLaw", "enum.IntEnum", "Which law closes the attitude loop.")
      .value("arsmc", quavctl::AttitudeLaw::kArsmc, "adaptive recursive sliding mode, eqs. (9)-(21)")
      .value("smc", quavctl::AttitudeLaw::kSmc, "conventional sliding mode (comparison controller 1)")
      .value("bsmc", quavctl::AttitudeLaw::kBsmc, "backstepping sliding mode (comparison controller 2)")
      .finalize();

  {
    StructBinder<ActuatorLimits> b(m, "ActuatorLimits",
                                   "Collective-thrust, torque and commanded-tilt limits (not in the paper; off by "
                                   "default).");
    b.field("enabled", [](ActuatorLimits& s) -> auto& { return s.enabled; }, "apply the limits")
        .field("u1_min", [](ActuatorLimits& s) -> auto& { return s.u1_min; }, "[N] (>= 0)")
        .field("u1_max", [](ActuatorLimits& s) -> auto& { return s.u1_max; }, "[N] (> u1_min)")
        .field("torque_max", [](ActuatorLimits& s) -> auto& { return s.torque_max; }, "|U2|, |U3|, |U4| [N m] (each > 0)")
        .field("tilt_max", [](ActuatorLimits& s) -> auto& { return s.tilt_max; }, "|phi_d|, |theta_d| [rad], in (0, pi/2)");
    b.cls().def(
        "apply",
        [](const ActuatorLimits& a, const ArrayIn& u) {
          Vec4 v = vec_arg<4>(u, "u");
          const std::uint32_t f = a.apply(v);
          return std::make_pair(to_numpy(v), f);
        },
        py::arg("u"), "Clamp (U1, U2, U3, U4); returns (clamped u, kSatU* flags).");
    b.finish();
  }
  {
    StructBinder<Rotor> b(m, "Rotor",
                          "One rotor (rotor_layout.hpp): body FLU position from the CoM, thrust axis, spin, "
                          "coefficients, thrust limits and motor lag.");
    b.field("position", [](Rotor& s) -> auto& { return s.position; }, "r_k [m], body FLU, from the CoM (finite)")
        .field("axis", [](Rotor& s) -> auto& { return s.axis; }, "unit thrust direction, body FLU (default +z)")
        .field("spin", [](Rotor& s) -> auto& { return s.spin; },
               "+1 counter-clockwise seen from above (PX4 KM > 0), -1 clockwise")
        .field("k_f", [](Rotor& s) -> auto& { return s.k_f; }, "thrust coefficient [N/(rad/s)^2] (> 0)")
        .field("k_m", [](Rotor& s) -> auto& { return s.k_m; }, "drag-torque coefficient [N m/(rad/s)^2] (> 0)")
        .field("f_min", [](Rotor& s) -> auto& { return s.f_min; }, "lowest thrust [N] (>= 0)")
        .field("f_max", [](Rotor& s) -> auto& { return s.f_max; }, "highest thrust [N] (> f_min)")
        .field("motor_tau", [](Rotor& s) -> auto& { return s.motor_tau; },
               "rotor-speed time constant [s], in [0, 1] (the rigid-body plant's lag)");
    b.cls().def("torque_ratio", &Rotor::torque_ratio, "k_m / k_f [m].");
    b.finish();
  }
  {
    StructBinder<Px4Rotor> b(m, "Px4Rotor",
                             "One rotor as PX4's CA_ROTORn_* parameters give it (FRD body frame): PX, PY, PZ [m], "
                             "AX, AY, AZ (thrust axis), CT [N] (thrust at full command), KM [m] (> 0 CCW).");
    b.field("px", [](Px4Rotor& s) -> auto& { return s.px; }, "CA_ROTORn_PX [m] (forward)")
        .field("py", [](Px4Rotor& s) -> auto& { return s.py; }, "CA_ROTORn_PY [m] (right)")
        .field("pz", [](Px4Rotor& s) -> auto& { return s.pz; }, "CA_ROTORn_PZ [m] (down)")
        .field("ax", [](Px4Rotor& s) -> auto& { return s.ax; }, "CA_ROTORn_AX")
        .field("ay", [](Px4Rotor& s) -> auto& { return s.ay; }, "CA_ROTORn_AY")
        .field("az", [](Px4Rotor& s) -> auto& { return s.az; }, "CA_ROTORn_AZ (default -1: up)")
        .field("ct", [](Px4Rotor& s) -> auto& { return s.ct; }, "CA_ROTORn_CT [N]: thrust at full command")
        .field("km", [](Px4Rotor& s) -> auto& { return s.km; }, "CA_ROTORn_KM [m]: > 0 counter-clockwise");
    b.cls().def("to_rotor", &Px4Rotor::to_rotor, py::arg("k_f") = 1e-5, py::arg("motor_tau") = 0.02,
                "The rotor in quavctl's FLU convention: position (PX, -PY, -PZ), axis (AX, -AY, -AZ) normalised, "
                "f_max = CT, k_m = |KM| k_f, spin = sign(KM).");
    b.finish();
  }
  {
    StructBinder<RotorLayout> b(m, "RotorLayout",
                                "A vehicle's rotors (4 to 8) and their effectiveness matrix B (4 x N): thrust along "
                                "body +z and the torques about the CoM (rotor_layout.hpp). Named layouts follow PX4's "
                                "numbering and spins (docs/allocation.md). No rotors: the owner's default (the paper's X).");
    b.field("min_authority", [](RotorLayout& s) -> auto& { return s.min_authority; },
            "required [max collective thrust N, roll, pitch, yaw torque at hover_thrust N m] (each >= 0)")
        .field("hover_thrust", [](RotorLayout& s) -> auto& { return s.hover_thrust; },
               "[N] where the torque authority is checked (needed when a torque minimum is set)");
    b.extra_field("rotors");
    b.cls().def_property(
        "rotors",
        [](const RotorLayout& l) { return std::vector<Rotor>(l.rotors, l.rotors + l.count); },
        [](RotorLayout& l, const std::vector<Rotor>& rs) {
          const int n = int(rs.size());
          if (!(n == 0 || (n >= 4 && n <= quavctl::kMaxRotors)))
            raise_if({{"rotors", "0 (the owner's default X) or [4, 8] rotors", double(n)}});
          l.count = n;
          for (int k = 0; k < n; ++k) l.rotors[k] = rs[std::size_t(k)];
        },
        "The rotors (a list of copies: assign the whole list to change it), motor 1 first.");
    b.cls()
        .def_property_readonly("count", [](const RotorLayout& l) { return l.count; }, "Number of rotors N.")
        .def(
            "effectiveness",
            [](const RotorLayout& l) {
              Eigen::MatrixXd B(4, l.count);
              for (int k = 0; k < l.count; ++k) B.col(k) = l.column(k);
              return to_numpy(B);
            },
            "B (4, N): row 0 the thrust along body +z, rows 1-3 the torques about the CoM, per newton of each rotor.")
        .def("authority", &RotorLayout::authority, py::arg("hover_thrust"),
             "[max collective thrust N, roll, pitch, yaw torque N m each axis alone can add, both signs, at "
             "hover_thrust]; zeros when the layout is not of rank 4.")
        .def("dependent_axes", &RotorLayout::dependent_axes,
             "Bit j set when axis j (0 thrust, 1 roll, 2 pitch, 3 yaw) cannot be commanded independently.")
        .def_static("paper_x", &RotorLayout::paper_x, py::arg("arm"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "The mixer's historical X (the default): PX4's Quad X positions, spins reversed.")
        .def_static("quad_x", &RotorLayout::quad_x, py::arg("arm"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "PX4 Quad X: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.")
        .def_static("quad_plus", &RotorLayout::quad_plus, py::arg("arm"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "PX4 Quad +: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW.")
        .def_static("quad_rectangle", &RotorLayout::quad_rectangle, py::arg("lx"), py::arg("ly"),
                    py::arg_v("like", Rotor{}, "Rotor()"),
                    "lx (front-rear) by ly (left-right) [m] in Quad X numbering and spins (PX4 Quad Wide).")
        .def_static("quad_h", &RotorLayout::quad_h, py::arg("lx"), py::arg("ly"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "PX4 Quad H: the rectangle with every spin reversed.")
        .def_static("hexa_x", &RotorLayout::hexa_x, py::arg("arm"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "PX4 Hexa X: 1 at 90 deg CW, 2 -90 CCW, 3 -30 CW, 4 150 CCW, 5 30 CCW, 6 -150 CW.")
        .def_static("octo_x", &RotorLayout::octo_x, py::arg("arm"), py::arg_v("like", Rotor{}, "Rotor()"),
                    "PX4 Octo X: 22.5 CW, -157.5 CW, 67.5 CCW, 157.5 CCW, -22.5 CCW, -112.5 CCW, -67.5 CW, 112.5 CW.")
        .def_static(
            "from_px4",
            [](const std::vector<Px4Rotor>& px, double k_f, double motor_tau) {
              const int n = int(px.size());
              if (n < 4 || n > quavctl::kMaxRotors) raise_if({{"rotors", "[4, 8]", double(n)}});
              return RotorLayout::from_px4(px.data(), n, k_f, motor_tau);
            },
            py::arg("rotors"), py::arg("k_f") = 1e-5, py::arg("motor_tau") = 0.02,
            "A layout from an airframe's CA_ROTOR0.. parameters (Px4Rotor list, motor 1 first).");
    b.finish();
  }
  {
    StructBinder<MixerParams> b(m, "MixerParams",
                                "Motor mixing with per-motor thrust limits and desaturation (not in the paper; off by "
                                "default): the paper's X of the model's arm with k_f, k_m, f_min, f_max, or `layout`.");
    b.field("enabled", [](MixerParams& s) -> auto& { return s.enabled; }, "mix and desaturate U1..U4")
        .field("k_f", [](MixerParams& s) -> auto& { return s.k_f; }, "thrust coefficient [N/(rad/s)^2] (> 0; the default X)")
        .field("k_m", [](MixerParams& s) -> auto& { return s.k_m; },
               "drag-torque coefficient [N m/(rad/s)^2] (> 0; the default X)")
        .field("f_min", [](MixerParams& s) -> auto& { return s.f_min; }, "per-motor thrust [N] (>= 0; the default X)")
        .field("f_max", [](MixerParams& s) -> auto& { return s.f_max; }, "per-motor thrust [N] (> f_min; the default X)")
        .field("layout", [](MixerParams& s) -> auto& { return s.layout; },
               "the rotors (by reference); no rotors: the paper's X of model.arm_length with the fields above");
    b.finish();
  }
  {
    StructBinder<CascadeParams> b(m, "CascadeParams",
                                  "Everything the cascade of Fig. 1 needs: nominal model, gains of every loop, TD, "
                                  "printed-form switches and routing options.");
    b.field("model", [](CascadeParams& s) -> auto& { return s.model; }, "the vehicle the controller assumes (by reference)")
        .field("asmc", [](CascadeParams& s) -> auto& { return s.asmc; }, "position loop gains (by reference)")
        .field("arsmc", [](CascadeParams& s) -> auto& { return s.arsmc; }, "ARSMC attitude gains (by reference)")
        .field("smc", [](CascadeParams& s) -> auto& { return s.smc; }, "SMC attitude gains (by reference)")
        .field("bsmc", [](CascadeParams& s) -> auto& { return s.bsmc; }, "BSMC attitude gains (by reference)")
        .field("td", [](CascadeParams& s) -> auto& { return s.td; }, "tracking differentiator (by reference)")
        .field("printed", [](CascadeParams& s) -> auto& { return s.printed; }, "printed-form switches (by reference)")
        .field("attitude_law", [](CascadeParams& s) -> auto& { return s.attitude_law; }, "law of the attitude loop")
        .field("td_on_position", [](CascadeParams& s) -> auto& { return s.td_on_position; },
               "derive p_d's derivatives with TDs instead of taking the reference's")
        .field("td_on_yaw", [](CascadeParams& s) -> auto& { return s.td_on_yaw; }, "derive psi_d's derivatives with a TD")
        .field("uz_min", [](CascadeParams& s) -> auto& { return s.uz_min; },
               "floor of the commanded vertical force U_z [N] (>= 0; 0, the default: 0.05 model.mass)")
        .field("actuator", [](CascadeParams& s) -> auto& { return s.actuator; },
               "thrust, torque and tilt limits (by reference; off by default)")
        .field("mixer", [](CascadeParams& s) -> auto& { return s.mixer; },
               "motor mixing with per-motor limits (by reference; off by default)")
        .field("windup_scale", [](CascadeParams& s) -> auto& { return s.windup_scale; },
               "adaptation rate factor while saturated, in [0, 1] (0 freezes)")
        .field("dt_max", [](CascadeParams& s) -> auto& { return s.dt_max; },
               "longest accepted step [s] (> 0); a longer dt is a fault (BAD_DT)");
    b.finish();
  }
}

}  // namespace quavctl_py
