// quavctl/attitude_loop.hpp - the law that closes the cascade's attitude loop: any of the
// three, chosen at run time, or the ARSMC alone, fixed at compile time.
//
//   SelectableAttitudeLoop<T>: ARSMC (9)-(21), the comparison SMC or the backstepping SMC,
//     chosen by CascadeParams::attitude_law (the simulator, the bindings, case 3's
//     comparison). It stores all three.
//   ArsmcAttitudeLoop<T>: the ARSMC only (a flight build stores and runs only the law it
//     flies; attitude_law must be kArsmc, validation names the field otherwise).
//
// Both give CascadeController and AttitudeTask one interface:
//   compute_into(x, ref, dt, out, rates, check_inputs): the torques U2..U4; no state changes
//   integrate(rates, dt, sat_flags, windup_scale): advance sigma (12) and b_hat (20) over dt,
//     with the cascade's anti-windup: while an axis torque is limited (flag::kSatU2 << i in
//     sat_flags) that axis's b_hat moves at windup_scale of its rate and its sigma is
//     re-seated by eq. (13) (s = 0 through the current state) instead of integrating (12).
//     The comparison laws are memoryless: nothing to advance. With `frozen` (landed or
//     disarmed: AutopilotStatus of split_rate.hpp) sigma and b_hat are held exactly: the ARSMC
//     integrates over a zero step (sigma seated by eq. (13) if this is its first step).
//   rearm(): sigma re-initialises by eq. (13) on the next step, b_hat is kept.
// No heap; float and double.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "quavctl/attitude_arsmc.hpp"
#include "quavctl/attitude_bsmc.hpp"
#include "quavctl/attitude_smc.hpp"
#include "quavctl/attitude_types.hpp"
#include "quavctl/flags.hpp"
#include "quavctl/printed_forms.hpp"
#include "quavctl/state.hpp"
#include "quavctl/validation.hpp"
#include "quavctl/vehicle_params.hpp"

namespace quavctl {

/// Which law closes the attitude loop.
enum class AttitudeLaw : int { kArsmc = 0, kSmc = 1, kBsmc = 2 };

namespace detail {

/// The ARSMC's integrate() with the anti-windup of the cascade, from the saturation flags.
template <class T>
std::uint32_t integrate_arsmc(AttitudeArsmc<T>& arsmc, const typename AttitudeArsmc<T>::Rates& rates, T dt,
                              std::uint32_t sat_flags, T windup_scale, bool frozen) noexcept {
  if (frozen) return arsmc.integrate(rates, T(0), Eigen::Matrix<T, 3, 1>::Zero(), 0u);  // sigma, b_hat held
  Eigen::Matrix<T, 3, 1> scale;
  std::uint32_t reseat = 0;
  for (int i = 0; i < 3; ++i) {
    const bool limited = (sat_flags & (flag::kSatU2 << i)) != 0;
    scale[i] = limited ? windup_scale : T(1);
    if (limited) reseat |= 1u << i;
  }
  return arsmc.integrate(rates, dt, scale, reseat);
}

/// sigma re-initialises (eq. 13 on the next step); b_hat is kept.
template <class T>
void rearm_arsmc(AttitudeArsmc<T>& arsmc) noexcept {
  const typename AttitudeArsmc<T>::Mat3 b = arsmc.b_hat();
  arsmc.reset(b);  // b_hat is within [0, b_hat_max] already: nothing is changed
}

}  // namespace detail

/// Append an issue naming "attitude_law" when `Loop` cannot fly `law` (a law outside
/// {0, 1, 2} is CascadeParams::validate_into's to report).
template <class Loop>
void validate_attitude_law(ValidationReport& r, AttitudeLaw law, const char* prefix = "") noexcept {
  const int l = int(law);
  if (l >= 0 && l <= 2 && !Loop::allows(law)) r.add(prefix, "attitude_law", Loop::kLaws, double(l));
}

/// The ARSMC, the SMC and the backstepping SMC; `attitude_law` picks one at run time.
template <class T>
class SelectableAttitudeLoop {
 public:
  using State = StateVector<T>;                    ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Rates = typename AttitudeArsmc<T>::Rates;  ///< the ARSMC's state rates, from compute_into() to integrate()

  /// Whether this loop can fly `law`: every AttitudeLaw.
  static constexpr bool allows(AttitudeLaw) noexcept { return true; }
  static constexpr const char* kLaws = "{0 arsmc, 1 smc, 2 bsmc}";  ///< the laws it flies, for validation messages

  /// The parameters are valid (the cascade checked them); r stays as it was.
  void set_params_into(ValidationReport& r, AttitudeLaw law, const ArsmcParams<T>& arsmc, const SmcParams<T>& smc,
                       const BsmcParams<T>& bsmc, const VehicleParams<T>& model, const PrintedForms& printed) noexcept {
    law_ = law;
    arsmc_.set_params_into(r, arsmc, model, printed);
    smc_.set_params_into(r, smc, model);
    bsmc_.set_params_into(r, bsmc, model);
  }
  /// Clear the ARSMC's sigma and b_hat (the comparison laws are memoryless).
  void reset() noexcept { arsmc_.reset(); }
  /// sigma re-initialises by eq. (13) on the next step; b_hat is kept.
  void rearm() noexcept { detail::rearm_arsmc(arsmc_); }

  /// Torques U2..U4 [N m] of the selected law into `out`; for the ARSMC also the rates of
  /// sigma and b_hat into `rates`. Changes no state (see the header comment).
  void compute_into(const State& x, const AttitudeReference<T>& ref, T dt, AttitudeOutput<T>& out, Rates& rates,
                    bool check_inputs) const noexcept {
    switch (law_) {
      case AttitudeLaw::kSmc: smc_.step_into(x, ref, dt, out); break;
      case AttitudeLaw::kBsmc: bsmc_.step_into(x, ref, dt, out); break;
      default: arsmc_.compute_into(x, ref, dt, out, rates, check_inputs); break;
    }
  }
  /// Advance sigma (12) and b_hat (20) of the ARSMC over dt [s] with the cascade's
  /// anti-windup (header comment); nothing for the memoryless laws. Returns the flags raised (kAdaptClamp when a projection binds).
  std::uint32_t integrate(const Rates& rates, T dt, std::uint32_t sat_flags, T windup_scale,
                          bool frozen = false) noexcept {
    return law_ == AttitudeLaw::kArsmc ? detail::integrate_arsmc(arsmc_, rates, dt, sat_flags, windup_scale, frozen) : 0u;
  }

 private:
  AttitudeLaw law_ = AttitudeLaw::kArsmc;
  AttitudeArsmc<T> arsmc_{};
  AttitudeSmc<T> smc_{};
  AttitudeBsmc<T> bsmc_{};
};

/// The ARSMC alone: what a flight build of the paper's controller stores and runs.
template <class T>
class ArsmcAttitudeLoop {
 public:
  using State = StateVector<T>;                    ///< the 12 states of eq. (4) (layout quavctl::idx)
  using Rates = typename AttitudeArsmc<T>::Rates;  ///< the ARSMC's state rates, from compute_into() to integrate()

  /// Whether this loop can fly `law`: only AttitudeLaw::kArsmc.
  static constexpr bool allows(AttitudeLaw law) noexcept { return law == AttitudeLaw::kArsmc; }
  static constexpr const char* kLaws = "{0 arsmc} (ArsmcAttitudeLoop flies the ARSMC only)";  ///< the laws it flies, for validation messages

  /// Apply the ARSMC gains, nominal model and printed forms (already validated by the cascade);
  /// the SMC and BSMC gains are ignored.
  void set_params_into(ValidationReport& r, AttitudeLaw, const ArsmcParams<T>& arsmc, const SmcParams<T>&,
                       const BsmcParams<T>&, const VehicleParams<T>& model, const PrintedForms& printed) noexcept {
    arsmc_.set_params_into(r, arsmc, model, printed);
  }
  /// Clear sigma and b_hat (sigma is seated by eq. (13) on the next step).
  void reset() noexcept { arsmc_.reset(); }
  /// sigma re-initialises by eq. (13) on the next step; b_hat is kept.
  void rearm() noexcept { detail::rearm_arsmc(arsmc_); }

  /// Torques U2..U4 [N m] of the ARSMC into `out` and the rates of sigma and b_hat into
  /// `rates`. Changes no state.
  void compute_into(const State& x, const AttitudeReference<T>& ref, T dt, AttitudeOutput<T>& out, Rates& rates,
                    bool check_inputs) const noexcept {
    arsmc_.compute_into(x, ref, dt, out, rates, check_inputs);
  }
  /// Advance sigma (12) and b_hat (20) over dt [s] with the cascade's anti-windup (header
  /// comment). Returns the flags raised (kAdaptClamp when a projection binds).
  std::uint32_t integrate(const Rates& rates, T dt, std::uint32_t sat_flags, T windup_scale,
                          bool frozen = false) noexcept {
    return detail::integrate_arsmc(arsmc_, rates, dt, sat_flags, windup_scale, frozen);
  }

 private:
  AttitudeArsmc<T> arsmc_{};
};

}  // namespace quavctl
