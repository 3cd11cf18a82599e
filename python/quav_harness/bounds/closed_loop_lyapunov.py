"""Eq. (32) along real closed-loop runs: the Lyapunov function (23) from the recorded signals.

For an :class:`~quav_harness.bounds.closed_loop.AxisTrace` with a disturbance bounded by
``delta_bound`` (b0 of (7), b1 = b2 = 0):

    V(t) = s^2/2 + sum_j (b_hat_j - b_j)^2 / (2 eta_j),   b = (delta_bound, 0, 0).

This is the paper's (23), V = s^2/2 + sum_j p_j b_tilde_j^2 / 2, with p_j = 1/eta_j: the case
p_j eta_j - 1 = 0 of (26)-(28), the one for which the adaptive cross terms cancel exactly.

What the consistent laws guarantee. On (6) under (18)-(21) (the consistent forms of NOTES.md:
adaptive term -J b_eff sign(s), floor delta on |e_dot|^(1-alpha)),

    s_dot = -r R(s) + (1 - r) omega sig^beta(eps) + mu (Delta - b_eff sign(s)),
    R(s) = k1 s + k2 sig^nu(s),  r = (|e_dot| / max(|e_dot|, delta))^(alpha-1),
    mu = lam alpha |e_dot|^(alpha-1),  b_eff = b0_hat + b1_hat |e| + b2_hat |e_dot|,

and (20) gives sum_j (b_hat_j - b_j) b_hat_j_dot / eta_j = (b_eff - b0) |s|, so

    V_dot = -r s R(s) + (1 - r) omega s sig^beta(eps) + mu (Delta s - b_eff |s|) + (b_eff - b0) |s|
          <= -r s R(s) + (1 - r) omega s sig^beta(eps) + (1 - mu) (b_eff - b0) |s|    (|Delta| <= b0, mu <= 1).

The paper's (25) has mu = 1 (it drops the factor lam alpha |e_dot|^(alpha-1) that (17) puts
in front of Delta and of the adaptive term, which (19) does not divide by) and r = 1; then
V_dot <= -s R(s) <= 0 for all t. With mu < 1 the last term is <= 0 only while b_eff <= b0.
So the claim checked here is V_dot <= 0 on the *reaching interval* [0, t_r]:

* ``t_r``, the reaching time: the first sample at which the adaptive bound b_eff reaches b0,
  the bound of |Delta| (from then on the adaptive term covers any admissible Delta and s can
  be held; b_hat does not converge to b, so V does not reach 0: V(t_r) > 0). If b_eff stays
  below b0 the interval is the whole run and the reaching is not complete (``reached`` False).
* After t_r, V_dot > 0 is expected (b_hat overshoots b0 while mu < 1): V passes its minimum
  and rises to the plateau it keeps once s is held; reported in ``details``, not checked.
* While the floor is active (|e_dot| < delta, r < 1) the derivation gives no sign; the runs
  start there (e_dot(0) = 0), and the check covers it too (it holds: b0 |s| dominates).

V_dot from the samples. The forward difference V_dot_k = (V_{k+1} - V_k)/dt of a quadratic V
splits exactly into a first-order part, [s_k ds_k + sum_j (b_hat_jk - b_j) db_jk / eta_j] / dt
(the discrete s s_dot + sum_j b_tilde_j b_hat_j_dot / eta_j of (24)), and a second-order part
q_k = [ds_k^2 + sum_j db_jk^2 / eta_j] / (2 dt) >= 0 (O(dt): it is what makes V_dot(0) > 0 when
s(0) = 0 by (13)). The criterion is V_dot_k <= q_k + ``LYAP_ROUNDOFF_TOL``. The zero-order
hold of the torque and RK4 leave the first-order part <= 0 to the last sample in every run of
the suite (the largest after t = 0 is -2.3e-7); a wrong sign in the adaptive law or torque
makes it ~+1e-2 (tests/python/test_bounds.py).

The effective k(t) = -V_dot / V^(1/2) of (31) over (0, t_r] is reported (at t = 0 it is <= 0:
s(0) = 0, so V_dot(0) = 0 in continuous time and no constant k > 0 satisfies (31) there), and
the integrated form of (31)-(32) with the smallest k the run had on [dt, t_r]:
t_r <= dt + 2 (V(dt)^(1/2) - V(t_r)^(1/2)) / k_min. k(t) is proportional to |s| near s = 0, so
it is far from constant (NOTES.md, (25)-(31)) and the bound is far above t_r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .closed_loop import AxisTrace
from .closed_loop_checks import ADAPT_HOLD_TOL, _first_held
from .formulas import FloatArray
from .result import CheckResult, rel_diff

__all__ = ["LYAP_ROUNDOFF_TOL", "LyapunovTrace", "check_lyapunov_closed_loop", "lyapunov_trace"]

#: V_dot_k may exceed its second-order part q_k by this [1/s units of V]: rounding of
#: (V_{k+1} - V_k)/dt, ~eps V / dt <= 6e-13 for V <= 0.25 at dt = 1e-4 (measured <= 2e-15).
LYAP_ROUNDOFF_TOL = 1e-12


@dataclass
class LyapunovTrace:
    """V of (23) along a trace and its forward differences (length n - 1, sample k to k + 1)."""

    t: FloatArray
    V: FloatArray
    V_dot: FloatArray  #: (V_{k+1} - V_k) / dt
    V_dot_first: FloatArray  #: its first-order part (the discrete form of (24))
    second: FloatArray  #: its second-order part q_k >= 0
    k: FloatArray  #: -V_dot / V^(1/2) of (31)
    b_eff: FloatArray  #: b0_hat + b1_hat |e| + b2_hat |e_dot| (n,)
    mu: FloatArray  #: lam alpha |e_dot|^(alpha-1) (n,), the factor of Delta and b_eff in s_dot
    V_dot_model: FloatArray  #: V_dot of the continuous-time s dynamics, from the signals (n,)


def _sig(x: FloatArray, a: float) -> FloatArray:
    out: FloatArray = np.sign(x) * np.abs(x) ** a
    return out


def lyapunov_trace(tr: AxisTrace, delta_bound: float) -> LyapunovTrace:
    """V(t) = s^2/2 + sum_j (b_hat_j - b_j)^2 / (2 eta_j), b = (delta_bound, 0, 0), along ``tr``."""
    g = tr.gains
    eta = np.array([g["eta0"], g["eta1"], g["eta2"]])
    if not (np.all(eta > 0) and math.isfinite(delta_bound) and delta_bound > 0):
        raise ValueError(f"V of (23) needs eta_j > 0 and delta_bound > 0, got eta = {eta.tolist()}, "
                         f"delta_bound = {delta_bound!r}")
    dt = tr.dt
    b = np.array([delta_bound, 0.0, 0.0])
    s, bh = tr.s, tr.b_hat
    V = 0.5 * s**2 + np.sum((bh - b) ** 2 / (2 * eta), axis=1)
    ds, db = np.diff(s), np.diff(bh, axis=0)
    first = (s[:-1] * ds + np.sum((bh[:-1] - b) * db / eta, axis=1)) / dt
    second = (ds**2 + np.sum(db**2 / eta, axis=1)) / (2 * dt)
    V_dot = np.diff(V) / dt
    with np.errstate(divide="ignore", invalid="ignore"):
        k = -V_dot / np.sqrt(V[:-1])
    aed = np.abs(tr.e_dot)
    b_eff = bh[:, 0] + bh[:, 1] * np.abs(tr.e) + bh[:, 2] * aed
    alpha = g["alpha"]
    mu = g["lam"] * alpha * aed ** (alpha - 1)
    r = (aed / np.maximum(aed, tr.e_dot_floor)) ** (alpha - 1)
    reach = g["k1"] * s + g["k2"] * _sig(s, g["nu"])
    model = (-r * s * reach + (1 - r) * g["omega"] * s * _sig(tr.eps, g["beta"])
             + mu * (tr.disturbance * s - b_eff * np.abs(s)) + (b_eff - delta_bound) * np.abs(s))
    return LyapunovTrace(t=tr.t, V=V, V_dot=V_dot, V_dot_first=first, second=second, k=k, b_eff=b_eff, mu=mu,
                         V_dot_model=model)


def check_lyapunov_closed_loop(tr: AxisTrace, label: str, *, delta_bound: float,
                               params: dict[str, Any] | None = None) -> CheckResult:
    """The row ``eq32_closed_loop[label]``: V_dot <= 0 on [0, t_r] and (32) with the run's own k.

    Pass: V_dot_k <= q_k + LYAP_ROUNDOFF_TOL for every sample of [0, t_r]; mu <= 1 there (the
    premise of the derivation); k_min > 0 on [dt, t_r] and t_r <= dt + 2 (V(dt)^(1/2) -
    V(t_r)^(1/2)) / k_min. See the module docstring for t_r and q_k.
    """
    ly = lyapunov_trace(tr, delta_bound)
    dt, t, V = tr.dt, tr.t, ly.V
    n = len(t)
    hit = np.nonzero(ly.b_eff >= delta_bound)[0]
    reached = len(hit) > 0
    ir = int(hit[0]) if reached else n - 1
    if ir < 2:
        raise ValueError(f"the reaching interval of {label!r} has {ir} steps; it needs at least 2")
    tol = LYAP_ROUNDOFF_TOL
    vd, q = ly.V_dot[:ir], ly.second[:ir]
    excess = vd - q
    ok_vdot = bool(np.all(excess <= tol))
    i_max = int(np.argmax(vd))
    i_exc = int(np.argmax(excess))
    mu_max = float(np.max(ly.mu[: ir + 1]))
    ks = ly.k[1:ir]  # from t = dt: k(0) <= 0 (s(0) = 0)
    j_min = int(np.argmin(ks))
    k_min, k_max, k_med = float(ks[j_min]), float(np.max(ks)), float(np.median(ks))
    sq1, sqr = math.sqrt(float(V[1])), math.sqrt(float(V[ir]))
    bound = float(t[1]) + 2.0 * (sq1 - sqr) / k_min if k_min > 0 else math.inf
    t_r = float(t[ir])
    ok = ok_vdot and mu_max <= 1.0 and k_min > 0 and t_r <= bound
    # after t_r (not checked): V passes its minimum and rises to its plateau
    after = ly.V_dot[ir:] - ly.second[ir:]
    i_vmin = int(np.argmin(V))
    j_hold = _first_held(tr.s, ADAPT_HOLD_TOL)
    model_err = ly.V_dot_first[:ir] - ly.V_dot_model[:ir]
    model_scale = float(np.max(np.abs(ly.V_dot_model[:ir])))
    details: dict[str, Any] = {
        "reached": reached,
        "t_r_s": t_r,
        "b_eff_at_t_r": float(ly.b_eff[ir]),
        "abs_Delta_bound": delta_bound,
        "V0": float(V[0]),
        "V_at_dt": float(V[1]),
        "V_at_t_r": float(V[ir]),
        "V_min": float(V[i_vmin]),
        "t_V_min_s": float(t[i_vmin]),
        "V_end": float(V[-1]),
        "max_V_dot": float(vd[i_max]),
        "t_max_V_dot_s": float(t[i_max]),
        "floor_active_at_max_V_dot": bool(tr.floor_active[i_max]),
        "second_order_at_max_V_dot": float(q[i_max]),
        "max_second_order": float(np.max(q)),
        "max_V_dot_minus_second_order": float(excess[i_exc]),
        "t_max_V_dot_minus_second_order_s": float(t[i_exc]),
        "max_V_dot_minus_second_order_after_t0": float(np.max(excess[1:])),
        "fraction_V_dot_le_0": float(np.mean(vd <= 0)),
        "fraction_V_dot_le_tol": float(np.mean(excess <= tol)),
        "floor_active_fraction": float(np.mean(tr.floor_active[:ir])),
        "mu_max": mu_max,
        "k_at_0": float(ly.k[0]),
        "k_at_dt": float(ly.k[1]),
        "k_min": k_min,
        "t_k_min_s": float(t[1 + j_min]),
        "k_median": k_med,
        "k_max": k_max,
        "t_k_max_s": float(t[1 + int(np.argmax(ks))]),
        "k_max_over_min": k_max / k_min if k_min > 0 else math.inf,
        "k_exact_constant": 2.0 * (sq1 - sqr) / (t_r - float(t[1])),
        "bound_s": bound,
        "V_dot_model_max_abs_err_rel": float(np.max(np.abs(model_err))) / model_scale if model_scale > 0 else math.nan,
        "after_t_r_fraction_V_dot_gt_tol": float(np.mean(after > tol)) if len(after) else math.nan,
        "after_t_r_max_V_dot": float(np.max(ly.V_dot[ir:])) if len(after) else math.nan,
        "t_s_held_s": float(t[j_hold]) if j_hold is not None else math.nan,
        "controller": tr.controller_type,
    }
    p = {"axis": tr.axis, "target_rad": tr.target, "dt": dt, "delta": tr.e_dot_floor, "abs_Delta_bound": delta_bound,
         "p_j": "eta_j"} | (params or {}) | tr.gains
    reach_txt = (f"b_eff reaches {delta_bound:g} at t_r = {t_r:.4g} s" if reached else
                 f"b_eff stays below {delta_bound:g} (reaches {float(ly.b_eff[ir]):.3g}): the interval is the whole run")
    note = (
        f"V_dot <= its 2nd-order part on [0, t_r] ({reach_txt}): max V_dot {details['max_V_dot']:.3g} at "
        f"t = {details['t_max_V_dot_s']:.4g} s (its 2nd-order part {details['second_order_at_max_V_dot']:.3g}); "
        f"k = -V_dot/V^(1/2) from {k_min:.3g} (t = {details['t_k_min_s']:.3g} s) to {k_max:.3g}, median {k_med:.3g}, "
        f"x{details['k_max_over_min']:.3g}: not a constant; (32) with k_min: {bound:.4g} s"
    )
    if reached:
        note += (f"; after t_r V rises from its minimum {details['V_min']:.3g} (t = {details['t_V_min_s']:.3g} s) to "
                 f"{details['V_end']:.3g}: V_dot > tol at {details['after_t_r_fraction_V_dot_gt_tol']:.0%} of the later "
                 f"samples, (1 - mu)(b_eff - b0)|s| > 0 (mu <= {mu_max:.2f})")
    return CheckResult(
        name=f"eq32_closed_loop[{label}]",
        equation="(23)-(32) closed loop",
        kind="lyapunov",
        params=p,
        predicted_s=bound,
        measured_s=t_r,
        rel_err=rel_diff(t_r, bound),
        tolerance=tol,
        passed=ok,
        must_pass=True,
        expected_mismatch=False,
        criterion=(
            "on [0, t_r] (t_r: first b_eff >= |Delta|'s bound): V_dot_k <= q_k + tol (q_k: the 2nd-order part of the "
            "one-step difference of V) and mu = lam alpha |e_dot|^(alpha-1) <= 1; t_r <= dt + "
            "2 (V(dt)^(1/2) - V(t_r)^(1/2)) / k_min, k_min = min of -V_dot/V^(1/2) on [dt, t_r] (> 0)"
        ),
        note=note,
        details=details,
    )
