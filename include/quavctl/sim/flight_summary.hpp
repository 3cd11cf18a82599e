// quavctl/sim/flight_summary.hpp - the metrics a study needs from one flight, reduced
// row by row while the simulator runs (Simulator::run_rows), so a batch of flights
// never holds a recording.
//
// Not in the paper: this is the study harness's measurement of a flight, moved next to
// the simulator. Every quantity is the one the Python harness computes from the full
// recording on the same rows (quav_harness.robustness.classify, quav_harness.
// tuning_objective.measure_flight, quav_harness.metrics.compute_metrics):
//
//   e_p = p - p_d (per axis), ||e_p|| = sqrt(ex^2 + ey^2 + ez^2) (same order of operations);
//   e_att = wrap(phi - phi_cmd), wrap(theta - theta_cmd), wrap(psi - psi_d),
//           wrap(a) = mod(a + pi, 2 pi) - pi with numpy's mod (sign of the divisor);
//   "after settle": rows with t >= settle_s - 1e-9;
//   a payload step: the recorded m jumps by more than mass_step_min between rows; its
//   window is [t_k - 1e-9, t_k + event_window_s + 1e-9]; "quiet" rows are after settle
//   and in no window;
//   yaw (only when psi_d is exactly constant over the flight): step = psi_d - psi(0),
//   10/90 % crossing times of sign(step) (psi - psi(0)) / |step|, overshoot
//   max sign(step) (psi - psi_d);
//   torque peaks and chatter over rows with t >= torque_skip_s - 1e-12: chatter counts
//   sign reversals of the row-to-row increments of U_i larger than chatter_deadband[i].
//
// Maxima propagate NaN (like numpy.max), so a non-finite row is visible in the summary;
// a maximum over no row is -inf (FlightSummary::none), the row counts tell which.
// RMS values are sqrt(sum e^2 / n) summed in row order (numpy's pairwise sum differs in
// the last bits). Simulation code, not flight code: no heap, fixed capacity.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "quavctl/sim/simulator.hpp"
#include "quavctl/validation.hpp"

namespace quavctl {
namespace sim {

/// The windows and thresholds of the flight metrics (header comment).
template <class T>
struct SummaryParams {
  T settle_s = T(5);            ///< [s] start of the "after settle" rows
  T event_window_s = T(3);      ///< [s] window after each payload step
  T mass_step_min = T(0.01);    ///< [kg] a jump of m between rows larger than this is a payload step
  T torque_skip_s = T(0.05);    ///< [s] torque peaks and chatter count from here
  Eigen::Matrix<T, 3, 1> chatter_deadband{T(1e-4), T(1e-4), T(0.3e-4)};  ///< [N m] per U2, U3, U4

  /// The violated constraints as a report of their own (names "<prefix>.<field>").
  ValidationReport validate(const char* prefix = "summary") const noexcept {
    ValidationReport r;
    if (!(std::isfinite(settle_s) && settle_s >= T(0))) r.add(prefix, "settle_s", "[0, inf)", double(settle_s));
    if (!(std::isfinite(event_window_s) && event_window_s >= T(0)))
      r.add(prefix, "event_window_s", "[0, inf)", double(event_window_s));
    if (!(std::isfinite(mass_step_min) && mass_step_min >= T(0)))
      r.add(prefix, "mass_step_min", "[0, inf)", double(mass_step_min));
    if (!(std::isfinite(torque_skip_s) && torque_skip_s >= T(0)))
      r.add(prefix, "torque_skip_s", "[0, inf)", double(torque_skip_s));
    for (int i = 0; i < 3; ++i)
      if (!(std::isfinite(chatter_deadband[i]) && chatter_deadband[i] >= T(0)))
        r.add_elem(prefix, "chatter_deadband", i, "[0, inf)", double(chatter_deadband[i]));
    return r;
  }
};

/// The metrics of one flight, reduced row by row (header comment: each quantity is the
/// Python harness's on the same rows). Position errors in [m], masses in [kg], torques in [N m].
template <class T>
struct FlightSummary {
  static constexpr int kMaxSteps = 32;  ///< payload steps kept; more are counted in steps_dropped and
                                        ///< then miss from the quiet-row windows (the caller reports it)
  static constexpr T nan = std::numeric_limits<T>::quiet_NaN();   ///< quiet NaN: a mean or time that no row defined
  static constexpr T none = -std::numeric_limits<T>::infinity();  ///< a maximum over no row

  // whole flight
  long rows = 0;  ///< rows reduced
  T t_end = nan;  ///< t of the last row [s]
  T final_err_norm = nan;            ///< ||e_p|| at the last row
  T max_abs_pos_err[3] = {none, none, none};  ///< max |e_p| per axis x, y, z [m]
  T max_abs_mass_err = none;          ///< |m_hat - m|
  bool nonfinite_u = false;          ///< a recorded U1..U4 is not finite
  T peak_abs_u[4] = {none, none, none, none};  ///< max |U1| [N], |U2..U4| [N m]
  T max_u1 = none;                             ///< largest U1 [N]
  T m0 = nan;                        ///< m at the first row
  // after settle
  long rows_after_settle = 0;          ///< rows with t >= settle_s
  T max_err_norm_after_settle = none;  ///< max ||e_p|| over those rows [m]
  T max_abs_pos_err_after_settle[3] = {none, none, none};  ///< max |e_p| per axis over those rows [m]
  T rms_pos_err_after_settle[3] = {nan, nan, nan};         ///< RMS e_p per axis over those rows [m]
  T max_abs_att_err_after_settle[3] = {none, none, none};  ///< [rad], wrapped
  T max_abs_mass_err_after_settle = none;                  ///< max |m_hat - m| over those rows [kg]
  // quiet rows (after settle, outside every payload-step window)
  long rows_quiet = 0;                              ///< number of quiet rows: after settle and outside every payload-step window
  T max_abs_pos_err_quiet[3] = {none, none, none};  ///< max |e_p| per axis over the quiet rows [m]
  T max_abs_att_err_quiet[3] = {none, none, none};     ///< [rad], wrapped
  T max_abs_mass_err_quiet = none;                     ///< max |m_hat - m| over the quiet rows [kg]
  T max_abs_m_dist_z_quiet = none;    ///< max |m dist_z| (the mass-estimate floor times g)
  // payload steps
  int n_steps = 0;        ///< payload steps stored (at most kMaxSteps)
  int steps_dropped = 0;  ///< payload steps beyond kMaxSteps, counted only
  T step_t[kMaxSteps] = {};  ///< time of each stored payload step [s]
  T step_dm[kMaxSteps] = {};         ///< |dm| [kg]
  T step_max_abs_ez[kMaxSteps] = {}; ///< max |e_z| over the step's window
  // yaw
  bool yaw_const_ref = false;        ///< psi_d exactly constant over the flight
  T yaw_step = nan;                  ///< psi_d - psi(0)
  ///@{
  T yaw_t10 = nan, yaw_t90 = nan;    ///< first rows at or past 10 % / 90 % (NaN: never)
  ///@}
  T yaw_overshoot = none;             ///< max sign(step) (psi - psi_d) [rad]
  // torques after torque_skip_s
  long rows_torque = 0;                            ///< rows with t >= torque_skip_s
  T peak_abs_torque_late[3] = {none, none, none};  ///< max |U2|, |U3|, |U4| over those rows [N m]
  long chatter_reversals[3] = {0, 0, 0};           ///< sign reversals of the U2..U4 increments beyond chatter_deadband
  T torque_span_s = T(0);            ///< t of the last minus the first late row
};

/// Reduces the rows of one flight into a FlightSummary (call reset() per flight).
template <class T>
class SummaryReducer {
 public:
  /// A reducer with the metric windows p, for the columns of column_names().
  explicit SummaryReducer(const SummaryParams<T>& p = SummaryParams<T>()) : p_(p) { find_columns(); }

  /// Start a new flight: the summary back to no rows.
  void reset() noexcept {
    s_ = FlightSummary<T>();
    first_ = true;
    sq_[0] = sq_[1] = sq_[2] = T(0);
    torque_started_ = false;
    for (int i = 0; i < 3; ++i) {
      n_kept_[i] = 0;
      last_sign_[i] = 0;
    }
  }

  /// The metrics of the rows reduced since reset().
  const FlightSummary<T>& summary() const noexcept { return s_; }

  /// Reduce one recorded row (column_names() layout) into the summary.
  void operator()(const T* row) noexcept {
    FlightSummary<T>& s = s_;
    const T t = row[c_t_];
    const T ex = row[c_x_] - row[c_xd_], ey = row[c_x_ + 1] - row[c_xd_ + 1], ez = row[c_x_ + 2] - row[c_xd_ + 2];
    const T e[3] = {ex, ey, ez};
    const T norm = std::sqrt(ex * ex + ey * ey + ez * ez);
    const T m = row[c_m_], m_err = std::abs(row[c_mhat_] - m);
    const T ea[3] = {std::abs(wrap(row[c_phi_] - row[c_phicmd_])), std::abs(wrap(row[c_phi_ + 1] - row[c_phicmd_ + 1])),
                     std::abs(wrap(row[c_phi_ + 2] - row[c_psid_]))};
    const T psi = row[c_phi_ + 2], psi_d = row[c_psid_];

    if (first_) {
      s.m0 = m;
      psi0_ = psi;
      psi_d0_ = psi_d;
      s.yaw_const_ref = true;
    } else {
      const T dm = m - m_prev_;
      if (std::abs(dm) > p_.mass_step_min) {  // a payload step at this row
        if (s.n_steps < FlightSummary<T>::kMaxSteps) {
          s.step_t[s.n_steps] = t;
          s.step_dm[s.n_steps] = std::abs(dm);
          s.step_max_abs_ez[s.n_steps] = FlightSummary<T>::none;
          ++s.n_steps;
        } else {
          ++s.steps_dropped;
        }
      }
      if (psi_d != psi_d0_) s.yaw_const_ref = false;
    }
    m_prev_ = m;

    ++s.rows;
    s.t_end = t;
    s.final_err_norm = norm;
    for (int i = 0; i < 3; ++i) nanmax(s.max_abs_pos_err[i], std::abs(e[i]));
    nanmax(s.max_abs_mass_err, m_err);
    for (int i = 0; i < 4; ++i) {
      const T u = row[c_u_ + i];
      if (!std::isfinite(u)) s.nonfinite_u = true;
      nanmax(s.peak_abs_u[i], std::abs(u));
    }
    nanmax(s.max_u1, row[c_u_]);

    // windows of the payload steps (the step's own row is in its window)
    bool in_window = false;
    for (int k = 0; k < s.n_steps; ++k)
      if (t >= s.step_t[k] - T(1e-9) && t <= s.step_t[k] + p_.event_window_s + T(1e-9)) {
        nanmax(s.step_max_abs_ez[k], std::abs(ez));
        in_window = true;
      }

    if (t >= p_.settle_s - T(1e-9)) {
      ++s.rows_after_settle;
      nanmax(s.max_err_norm_after_settle, norm);
      for (int i = 0; i < 3; ++i) {
        nanmax(s.max_abs_pos_err_after_settle[i], std::abs(e[i]));
        sq_[i] += e[i] * e[i];
        s.rms_pos_err_after_settle[i] = std::sqrt(sq_[i] / T(s.rows_after_settle));
        nanmax(s.max_abs_att_err_after_settle[i], ea[i]);
      }
      nanmax(s.max_abs_mass_err_after_settle, m_err);
      if (!in_window) {
        ++s.rows_quiet;
        for (int i = 0; i < 3; ++i) {
          nanmax(s.max_abs_pos_err_quiet[i], std::abs(e[i]));
          nanmax(s.max_abs_att_err_quiet[i], ea[i]);
        }
        nanmax(s.max_abs_mass_err_quiet, m_err);
        nanmax(s.max_abs_m_dist_z_quiet, std::abs(m * row[c_distz_]));
      }
    }

    // yaw against the first psi_d (kept only if psi_d never changes)
    const T step = psi_d0_ - psi0_;
    s.yaw_step = step;
    const T sgn = step > T(0) ? T(1) : (step < T(0) ? T(-1) : T(0));
    if (step != T(0)) {
      const T frac = sgn * (psi - psi0_) / std::abs(step);
      if (frac >= T(0.1) && !(s.yaw_t10 == s.yaw_t10)) s.yaw_t10 = t;
      if (frac >= T(0.9) && !(s.yaw_t90 == s.yaw_t90)) s.yaw_t90 = t;
    }
    nanmax(s.yaw_overshoot, sgn * (psi - psi_d));

    // torques after torque_skip_s
    if (t >= p_.torque_skip_s - T(1e-12)) {
      if (!torque_started_) {
        torque_started_ = true;
        t_torque0_ = t;
      }
      ++s.rows_torque;
      s.torque_span_s = t - t_torque0_;
      for (int i = 0; i < 3; ++i) {
        const T u = row[c_u_ + 1 + i];
        nanmax(s.peak_abs_torque_late[i], std::abs(u));
        if (s.rows_torque > 1) {
          const T d = u - u_prev_[i];
          if (std::abs(d) > p_.chatter_deadband[i]) {
            const int sg = d > T(0) ? 1 : (d < T(0) ? -1 : 0);
            if (n_kept_[i] > 0 && sg != last_sign_[i]) ++s.chatter_reversals[i];
            last_sign_[i] = sg;
            ++n_kept_[i];
          }
        }
        u_prev_[i] = u;
      }
    }
    first_ = false;
  }

  /// numpy's float mod (result has the divisor's sign), then minus pi.
  static T wrap(T a) noexcept {
    const T two_pi = T(2) * T(M_PI_VALUE);
    T mod = std::fmod(a + T(M_PI_VALUE), two_pi);
    if (mod != T(0)) {
      if (mod < T(0)) mod += two_pi;
    } else {
      mod = T(0);
    }
    return mod - T(M_PI_VALUE);
  }

 private:
  static constexpr double M_PI_VALUE = 3.141592653589793238462643383279502884;

  // max that propagates NaN like numpy.max (m starts at -inf: "no row yet")
  static void nanmax(T& m, T v) noexcept {
    if (v > m || v != v) m = v;
  }

  void find_columns() noexcept {
    std::size_t n = 0;
    const char* const* names = column_names(n);
    auto at = [&](const char* name) {
      for (std::size_t j = 0; j < n; ++j)
        if (std::strcmp(names[j], name) == 0) return int(j);
      return -1;
    };
    c_t_ = at("t");
    c_x_ = at("x");
    c_xd_ = at("x_d");
    c_phi_ = at("phi");
    c_phicmd_ = at("phi_cmd");
    c_psid_ = at("psi_d");
    c_u_ = at("U1");
    c_m_ = at("m");
    c_mhat_ = at("m_hat");
    c_distz_ = at("dist_z");
  }

  SummaryParams<T> p_;
  FlightSummary<T> s_{};
  int c_t_ = 0, c_x_ = 0, c_xd_ = 0, c_phi_ = 0, c_phicmd_ = 0, c_psid_ = 0, c_u_ = 0, c_m_ = 0, c_mhat_ = 0,
      c_distz_ = 0;
  bool first_ = true;
  T m_prev_ = T(0), psi0_ = T(0), psi_d0_ = T(0);
  T sq_[3] = {T(0), T(0), T(0)};
  bool torque_started_ = false;
  T t_torque0_ = T(0);
  T u_prev_[3] = {T(0), T(0), T(0)};
  int n_kept_[3] = {0, 0, 0};
  int last_sign_[3] = {0, 0, 0};
};

}  // namespace sim
}  // namespace quavctl
