// quavctl/printed_forms.hpp - switches that select the paper's printed (wrong) forms.
//
// Every field defaults to false: the library's consistent form (docs/paper-errata.md).
// Setting a field to true makes the corresponding law behave exactly as printed,
// so its effect can be seen in isolation; all_as_printed() sets them all.
//
// Research forms stay out of flight builds: the printed laws are compiled only where
// QUAVCTL_PRINTED_FORMS is defined (the Python bindings, the tests, the fuzzer define it).
// Without it printed() is the constant false, so the hot path has no printed-form branch,
// and validate_into() reports every field set to true as an issue ("printed.<field>",
// range "false (build without QUAVCTL_PRINTED_FORMS)"), so set_params rejects it.
// Define it (or not) for a whole program: translation units that disagree break the ODR.
#pragma once

#include "quavctl/validation.hpp"

namespace quavctl {

#ifdef QUAVCTL_PRINTED_FORMS
inline constexpr bool kPrintedFormsCompiled = true;
#else
inline constexpr bool kPrintedFormsCompiled = false;
#endif

/// A printed-form switch as the laws read it: the constant false in a flight build.
constexpr bool printed(bool on) noexcept { return kPrintedFormsCompiled && on; }

/// Switches that select the paper's printed forms instead of the consistent ones, one per
/// departure (docs/paper-errata.md); all false by default.
struct PrintedForms {
  bool td_eps_cubed = false;        ///< eq. (5): 4 sig^(3/5)(eps^3 x3) instead of eps^2
  bool ntsm_e_power = false;        ///< eq. (9): lambda |e|^alpha sign(e_dot) instead of lambda sig^alpha(e_dot)
  bool sigma0_stray_omega = false;  ///< eqs. (13)/(14): eps(0) divided by omega twice, so s(0) != 0
  bool eq18_drag_plus = false;      ///< eq. (18): +d k_i i_dot regardless of the plant's drag sign
  bool eq19_plus_sign = false;      ///< eq. (19): +(b0+b1|e|+b2|e_dot|) sign(s) (positive feedback)
  bool eq19_no_inertia = false;     ///< eq. (19): adaptive term not scaled by J_i
  bool eq38_abs_s = false;          ///< eq. (38): Delta_hat_dot = beta_1 |s| (grows forever)
  bool eq38_xy_swap = false;        ///< eq. (38): Delta_x driven by s_y and Delta_y by s_x
  bool asmc_k_for_r = false;        ///< eqs. (38)-(40), (48): drag k_x,k_y,k_z where the gains r_x,r_y,r_z belong
  bool eq3_measured_theta = false;  ///< eq. (3): cos(theta) (measured) in phi_d instead of cos(theta_d)

  /// Every switch set: the paper's laws exactly as printed.
  static constexpr PrintedForms all_as_printed() noexcept {
    PrintedForms p;
    p.td_eps_cubed = p.ntsm_e_power = p.sigma0_stray_omega = p.eq18_drag_plus = true;
    p.eq19_plus_sign = p.eq19_no_inertia = p.eq38_abs_s = p.eq38_xy_swap = true;
    p.asmc_k_for_r = p.eq3_measured_theta = true;
    return p;
  }
  /// True when any printed form is selected.
  bool any() const noexcept {
    return td_eps_cubed || ntsm_e_power || sigma0_stray_omega || eq18_drag_plus || eq19_plus_sign ||
           eq19_no_inertia || eq38_abs_s || eq38_xy_swap || asmc_k_for_r || eq3_measured_theta;
  }

  /// In a build without QUAVCTL_PRINTED_FORMS, every selected printed form is an issue.
  void validate_into(ValidationReport& r, const char* prefix = "printed") const noexcept {
    if (kPrintedFormsCompiled) return;
    if (!any()) return;
    const char* range = "false (build without QUAVCTL_PRINTED_FORMS)";
    if (td_eps_cubed) r.add(prefix, "td_eps_cubed", range, 1.0);
    if (ntsm_e_power) r.add(prefix, "ntsm_e_power", range, 1.0);
    if (sigma0_stray_omega) r.add(prefix, "sigma0_stray_omega", range, 1.0);
    if (eq18_drag_plus) r.add(prefix, "eq18_drag_plus", range, 1.0);
    if (eq19_plus_sign) r.add(prefix, "eq19_plus_sign", range, 1.0);
    if (eq19_no_inertia) r.add(prefix, "eq19_no_inertia", range, 1.0);
    if (eq38_abs_s) r.add(prefix, "eq38_abs_s", range, 1.0);
    if (eq38_xy_swap) r.add(prefix, "eq38_xy_swap", range, 1.0);
    if (asmc_k_for_r) r.add(prefix, "asmc_k_for_r", range, 1.0);
    if (eq3_measured_theta) r.add(prefix, "eq3_measured_theta", range, 1.0);
  }
  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "printed") const noexcept {
    ValidationReport r;
    validate_into(r, prefix);
    return r;
  }
};

}  // namespace quavctl
