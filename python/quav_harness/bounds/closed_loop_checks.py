"""Checks 5 and 6: rows built from closed-loop runs of the bound C++ ARSMC.

Check 5 (no disturbance): the eps phase against eq. (16) and the e phase against the bound
t_eps + t_e(e(t_eps)) of eqs. (16) + (10). Check 6 (disturbance): the adaptive gains of
(20) until s is held near zero, or, when that takes longer than the run, the quasi-static
model of the slow phase (:func:`quasi_static_duration`). Gains come from
``quavctl.ArsmcParams()`` (Table 2) with explicit overrides.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .closed_loop import AxisTrace, axis_gains, simulate_axis
from .formulas import t_integral_surface, t_ntsm_corrected
from .result import CheckResult, rel_diff

__all__ = [
    "ADAPT_HOLD_TOL",
    "CL_DT",
    "CL_EPS_TOL",
    "CL_TIME_TOL_STEPS",
    "QUASI_STATIC_TOL",
    "S_FALL_RATIO",
    "check_adaptive",
    "check_closed_loop",
    "closed_loop_e_tol",
    "not_importable_rows",
    "quasi_static_duration",
    "simulate_adaptive",
]

#: Closed loop: |eps| threshold [rad]. s stays within ~2e-5 of 0 (dt = 1e-4, floor 1e-3) and
#: eps deviates from its ideal (16) trajectory by about max|s|, so 1e-4 is ~5 x that.
CL_EPS_TOL = 1e-4
#: Closed loop: time tolerance in controller steps (ZOH torque + forward-Euler sigma shift
#: crossing times by O(dt); measured <= 3 steps).
CL_TIME_TOL_STEPS = 20
CL_DT = 1e-4
#: Adaptive runs: |s| must stay below this after the hold time [rad].
ADAPT_HOLD_TOL = 1e-4
#: Slow adaptive phase: the level (fraction of |s(t_quasi)|) whose crossing time is predicted.
S_FALL_RATIO = 0.7
#: Slow adaptive phase: relative tolerance of the quasi-static model (it neglects the
#: omega sig^beta(eps) term of the balance and the b1, b2 terms, each < 1%).
QUASI_STATIC_TOL = 0.05


def closed_loop_e_tol(lam: float, alpha: float, e_dot_floor: float = 1e-3) -> float:
    """|e| tolerance [rad] of check 5: 1e-4, or 3 lam delta^alpha if larger.

    On eps = 0, |e_dot| < delta exactly when |e| < lam delta^alpha; below that the floor of
    (18)-(19) changes the law and eq. (10) no longer describes the motion.
    """
    return max(1e-4, 3.0 * lam * float(e_dot_floor**alpha))


def _first_held(x: np.ndarray, tol: float) -> int | None:
    """First index from which |x| <= tol for the rest of the run (None if never)."""
    bad = np.nonzero(np.abs(x) > tol)[0]
    if len(bad) == 0:
        return 0
    j = int(bad[-1]) + 1
    return j if j < len(x) else None


def not_importable_rows(names: Sequence[str], reason: str, kind: str) -> list[CheckResult]:
    """The rows of the closed-loop checks when the quavctl extension is not importable (each reported, none run)."""
    return [
        CheckResult(
            name=n,
            equation={"closed_loop": "(16), (10) closed loop", "lyapunov": "(23)-(32) closed loop"}.get(
                kind, "(20) closed loop"),
            kind=kind,
            params={},
            predicted_s=math.nan,
            measured_s=math.nan,
            rel_err=math.nan,
            tolerance=math.nan,
            passed=False,
            must_pass=True,
            expected_mismatch=False,
            criterion="needs the quavctl extension",
            note=f"not run: quavctl extension not importable ({reason})",
        )
        for n in names
    ]


def check_closed_loop(axis: str, target: float, label: str, gains: dict[str, float] | None = None) -> list[CheckResult]:
    """Check 5: ARSMC on one axis of eq. (6), no disturbance, from rest towards ``target``.

    Row 1 (eq. 16): the first time |eps| <= CL_EPS_TOL against the time eq. (16) predicts for
    |eps| to fall from |eps0| to CL_EPS_TOL, within CL_TIME_TOL_STEPS steps; |eps| must stay
    below the tolerance afterwards and |s| below it throughout (the premise s = 0 of (13)).
    Row 2 (eq. 10): the time from which |e| <= e_tol for good must not exceed
    t_eps + t_e(e(t_eps)), and must equal t_eps + t_e(e(t_eps)) - t_e(e_tol) within
    CL_TIME_TOL_STEPS steps (the e phase follows corrected (10)).
    """
    g = axis_gains(axis, gains)
    eps0 = -float(target)  # e(0) = 0 - target, e_dot(0) = 0
    t_eps = float(t_integral_surface(eps0, g["omega"], g["beta"]))
    t_final = t_eps + float(t_ntsm_corrected(eps0, g["lam"], g["alpha"])) + 0.5
    tr = simulate_axis(axis, target, t_final=t_final, dt=CL_DT, gains=gains)
    return _closed_loop_rows(tr, label, t_eps)


def _closed_loop_rows(tr: AxisTrace, label: str, t_eps: float) -> list[CheckResult]:
    g = tr.gains
    dt = tr.dt
    tol_t = CL_TIME_TOL_STEPS * dt
    eps0 = float(tr.eps[0])
    tol_eps = CL_EPS_TOL
    params = {"axis": tr.axis, "target_rad": tr.target, "dt": dt, "delta": tr.e_dot_floor} | g
    # --- eq. (16): eps phase
    i_held = _first_held(tr.eps, tol_eps)
    reached = i_held is not None
    i = i_held if i_held is not None else len(tr.t) - 1
    t_meas = float(tr.t[i]) if reached else math.nan
    i_first = int(np.argmax(np.abs(tr.eps) <= tol_eps))
    t_pred_tol = t_eps - float(t_integral_surface(tol_eps, g["omega"], g["beta"]))
    half = int(0.5 * t_eps / dt)
    max_s = float(np.max(np.abs(tr.s)))
    max_s_late = float(np.max(np.abs(tr.s[half:])))
    ok16 = reached and abs(t_meas - t_pred_tol) <= tol_t and max_s_late <= tol_eps
    row16 = CheckResult(
        name=f"eq16_closed_loop[{label}]",
        equation="(16) closed loop",
        kind="closed_loop",
        params=params,
        predicted_s=t_pred_tol,
        measured_s=t_meas,
        rel_err=rel_diff(t_meas, t_pred_tol),
        tolerance=tol_t,
        passed=ok16,
        must_pass=True,
        expected_mismatch=False,
        criterion=(
            f"|measured - predicted| <= {CL_TIME_TOL_STEPS} dt = {tol_t:g} s; |s| <= {tol_eps:g} for "
            "t >= t_eps/2 (the premise s = 0 of (13))"
        ),
        note=(
            f"t from which |eps| <= {tol_eps:g} rad for good vs (16) from |eps0| to that level "
            f"(t_eps to 0 = {t_eps:.6g} s); through {tr.controller_type}"
        ),
        details={
            "eps0": eps0,
            "t_eps_to_zero_s": t_eps,
            "eps_tol_rad": tol_eps,
            "measured_minus_predicted_steps": (t_meas - t_pred_tol) / dt if reached else math.nan,
            "first_crossing_s": float(tr.t[i_first]),
            "max_abs_s": max_s,
            "t_max_abs_s": float(tr.t[int(np.argmax(np.abs(tr.s)))]),
            "max_abs_s_after_half_t_eps": max_s_late,
            "floor_active_fraction": float(np.mean(tr.floor_active)),
            "other_axes_max_abs_e": tr.other_axes_max_abs_e,
            "controller": tr.controller_type,
        },
    )
    # --- eq. (10) after (16): e phase
    tol_e = closed_loop_e_tol(g["lam"], g["alpha"], tr.e_dot_floor)
    k = min(int(round(t_eps / dt)), len(tr.t) - 1)
    e_te = float(tr.e[k])
    t_e = float(t_ntsm_corrected(e_te, g["lam"], g["alpha"]))
    bound = t_eps + t_e
    j = _first_held(tr.e, tol_e)
    t_e_meas = float(tr.t[j]) if j is not None else math.nan
    sharp_applies = abs(e_te) > tol_e
    sharp = bound - float(t_ntsm_corrected(tol_e, g["lam"], g["alpha"])) if sharp_applies else math.nan
    ok10 = j is not None and t_e_meas <= bound and (not sharp_applies or abs(t_e_meas - sharp) <= tol_t)
    row10 = CheckResult(
        name=f"eq10_closed_loop[{label}]",
        equation="(16) + (10) closed loop",
        kind="closed_loop",
        params=params,
        predicted_s=bound,
        measured_s=t_e_meas,
        rel_err=rel_diff(t_e_meas, bound),
        tolerance=tol_t,
        passed=ok10,
        must_pass=True,
        expected_mismatch=False,
        criterion=(f"measured <= t_eps + t_e(e(t_eps)) and |measured - (that - t_e(e_tol))| <= {CL_TIME_TOL_STEPS} dt"),
        note=(f"|e| <= {tol_e:.3g} rad for good vs the bound t_eps + t_e(e(t_eps)), e(t_eps) = {e_te:.4g} rad"),
        details={
            "e_tol_rad": tol_e,
            "e_at_t_eps": e_te,
            "e_dot_at_t_eps": float(tr.e_dot[k]),
            "t_e_of_e_at_t_eps_s": t_e,
            "sharp_prediction_s": sharp,
            "measured_minus_sharp_steps": (t_e_meas - sharp) / dt if sharp_applies else math.nan,
            "final_abs_e": float(abs(tr.e[-1])),
            "controller": tr.controller_type,
        },
    )
    return [row16, row10]


def quasi_static_duration(
    s1: float, s2: float, *, lam: float, alpha: float, k1: float, k2: float, nu: float, eta0: float, e_dot_floor: float
) -> float:
    """Time for |s| to fall from s1 to s2 once e, e_dot ~ 0 under a constant disturbance.

    With e = e_dot = 0 (floor active) the torque balance is |Delta| = b_eff + R(|s|),
    R(s) = G (k1 s + k2 s^nu), G = delta^(1-alpha)/(lam alpha), and (20) gives b0_dot = eta0 |s|
    (b1, b2 frozen), hence ds/dt = -eta0 s / R'(s) and
    T = (G/eta0) [k1 ln(s1/s2) + k2 nu/(1-nu) (s2^(nu-1) - s1^(nu-1))].
    """
    gk = float(e_dot_floor ** (1 - alpha)) / (lam * alpha)
    return gk / eta0 * (k1 * math.log(s1 / s2) + k2 * nu / (1 - nu) * float(s2 ** (nu - 1) - s1 ** (nu - 1)))


def simulate_adaptive(axis: str, target: float, disturbance: float | Callable[[float], float], t_final: float,
                      gains: dict[str, float] | None = None) -> AxisTrace:
    """The run of check 6: ``simulate_axis`` at CL_DT with the disturbance."""
    return simulate_axis(axis, target, t_final=t_final, dt=CL_DT, gains=gains, disturbance=disturbance)


def check_adaptive(
    axis: str,
    target: float,
    label: str,
    *,
    disturbance: float | Callable[[float], float],
    delta_bound: float,
    t_final: float,
    gains: dict[str, float] | None = None,
    t_quasi: float | None = None,
    trace: AxisTrace | None = None,
) -> CheckResult:
    """Check 6: with a disturbance, b_hat grows until s is held near zero.

    Measured: the time from which |s| <= ADAPT_HOLD_TOL for good and b_hat there, beside
    |Delta|'s bound ``delta_bound`` (b0 of (7), with b1 = b2 = 0). Holding s near 0 needs
    b_eff = b0 + b1|e| + b2|e_dot| >= |Delta| - R(tol) (R: what the reaching terms can
    supply at |s| = tol with the floored gain); this is checked at the hold time.
    If s is not held within ``t_final`` and ``t_quasi`` is given, the row instead checks the
    quasi-static model (:func:`quasi_static_duration`) on the slow phase after ``t_quasi``:
    predicted vs measured time for |s| to fall to S_FALL_RATIO of its value, and extrapolates the hold time.
    ``trace``: that run, already simulated (:func:`simulate_adaptive`), to share it with other rows.
    """
    g = axis_gains(axis, gains)
    tr = trace if trace is not None else simulate_adaptive(axis, target, disturbance, t_final, gains)
    dt = tr.dt
    gk = tr.e_dot_floor ** (1 - g["alpha"]) / (g["lam"] * g["alpha"])

    def reach_capacity(s: float) -> float:
        return float(gk * (g["k1"] * s + g["k2"] * s ** g["nu"]))

    b = tr.b_hat
    b_eff = b[:, 0] + b[:, 1] * np.abs(tr.e) + b[:, 2] * np.abs(tr.e_dot)
    j = _first_held(tr.s, ADAPT_HOLD_TOL)
    tol_e = closed_loop_e_tol(g["lam"], g["alpha"], tr.e_dot_floor)
    dist_txt = (disturbance.__doc__ or "callable") if callable(disturbance) else f"{disturbance:g} rad/s^2"
    params = {
        "axis": axis,
        "target_rad": target,
        "dt": dt,
        "delta": tr.e_dot_floor,
        "disturbance": dist_txt,
        "abs_Delta_bound": delta_bound,
        "t_final_s": t_final,
    } | g
    n = len(tr.t)
    details: dict[str, Any] = {
        "b_hat_final": b[-1].tolist(),
        "b_eff_final": float(b_eff[-1]),
        "abs_Delta_bound": delta_bound,
        "max_abs_s": float(np.max(np.abs(tr.s))),
        "final_abs_s": float(abs(tr.s[-1])),
        "final_abs_e": float(abs(tr.e[-1])),
        "e_tol_rad": tol_e,
        "controller": tr.controller_type,
        "b_hat_monotone": bool(np.all(np.diff(b, axis=0) >= -1e-15)),
    }
    je = _first_held(tr.e, tol_e)
    details["t_e_held_s"] = float(tr.t[je]) if je is not None else math.nan
    if j is not None:
        t_hold = float(tr.t[j])
        need = delta_bound - reach_capacity(ADAPT_HOLD_TOL)
        k3 = int(0.75 * n)
        growth = float((b[-1, 0] - b[k3, 0]) / max(b[-1, 0], 1e-300))
        details |= {
            "t_hold_s": t_hold,
            "b_hat_at_hold": b[j].tolist(),
            "b_eff_at_hold": float(b_eff[j]),
            "b_eff_needed_at_tol": need,
            "b0_growth_last_quarter_rel": growth,
        }
        ok = float(b_eff[j]) >= need and growth <= 1e-3 and je is not None and details["b_hat_monotone"]
        return CheckResult(
            name=f"eq20_adaptive_hold[{label}]",
            equation="(19)-(20) closed loop",
            kind="adaptive",
            params=params,
            predicted_s=math.nan,
            measured_s=t_hold,
            rel_err=math.nan,
            tolerance=ADAPT_HOLD_TOL,
            passed=ok,
            must_pass=True,
            expected_mismatch=False,
            criterion=(
                "|s| <= tol for good from measured_s; b_eff there >= |Delta| - R(tol); b0 grows < 0.1% "
                "over the last quarter; |e| <= e_tol for good"
            ),
            note=(
                f"s held from {t_hold:.4g} s; b_hat (b0, b1, b2) = ({b[j, 0]:.4g}, {b[j, 1]:.3g}, {b[j, 2]:.3g}), "
                f"b_eff {b_eff[j]:.4g} vs |Delta| <= {delta_bound:g}; no closed-form time (the k of (29)-(31) "
                "is not a constant)"
            ),
            details=details,
        )
    # not held within the horizon: the slow quasi-static phase
    if t_quasi is None:
        return CheckResult(
            name=f"eq20_adaptive_hold[{label}]",
            equation="(19)-(20) closed loop",
            kind="adaptive",
            params=params,
            predicted_s=math.nan,
            measured_s=math.nan,
            rel_err=math.nan,
            tolerance=ADAPT_HOLD_TOL,
            passed=False,
            must_pass=True,
            expected_mismatch=False,
            criterion="|s| <= tol for good within t_final",
            note="s not held within the horizon",
            details=details,
        )
    k1i = int(round(t_quasi / dt))
    s1 = float(abs(tr.s[k1i]))
    s2 = S_FALL_RATIO * s1
    after = np.nonzero(np.abs(tr.s[k1i:]) <= s2)[0]
    t_half = float(tr.t[k1i + int(after[0])]) if len(after) else math.nan
    pred = t_quasi + quasi_static_duration(
        s1,
        s2,
        lam=g["lam"],
        alpha=g["alpha"],
        k1=g["k1"],
        k2=g["k2"],
        nu=g["nu"],
        eta0=g["eta0"],
        e_dot_floor=tr.e_dot_floor,
    )
    s_end = float(abs(tr.s[-1]))
    common = dict(
        lam=g["lam"], alpha=g["alpha"], k1=g["k1"], k2=g["k2"], nu=g["nu"], eta0=g["eta0"], e_dot_floor=tr.e_dot_floor
    )
    hold_1e3 = float(tr.t[-1]) + quasi_static_duration(s_end, 1e-3, **common) if s_end > 1e-3 else math.nan
    hold_tol = float(tr.t[-1]) + quasi_static_duration(s_end, ADAPT_HOLD_TOL, **common)
    balance = float(b_eff[-1]) + reach_capacity(s_end)
    rel = rel_diff(t_half, pred)
    quasi_ok = bool(np.all(np.abs(tr.e[k1i:]) <= tol_e))
    ok = (
        len(after) > 0
        and abs(rel) <= QUASI_STATIC_TOL
        and quasi_ok
        and abs(balance / delta_bound - 1) <= QUASI_STATIC_TOL
        and float(b_eff[-1]) < delta_bound - reach_capacity(ADAPT_HOLD_TOL)
    )
    details |= {
        "t_quasi_s": t_quasi,
        "s_at_t_quasi": s1,
        "s_level": s2,
        "b_eff_plus_R_final": balance,
        "predicted_hold_1e-3_s": hold_1e3,
        f"predicted_hold_{ADAPT_HOLD_TOL:g}_s": hold_tol,
        "b_eff_needed_for_hold": delta_bound - reach_capacity(ADAPT_HOLD_TOL),
    }
    return CheckResult(
        name=f"eq20_adaptive_slow[{label}]",
        equation="(19)-(20) closed loop",
        kind="adaptive",
        params=params,
        predicted_s=pred,
        measured_s=t_half,
        rel_err=rel,
        tolerance=QUASI_STATIC_TOL,
        passed=ok,
        must_pass=True,
        expected_mismatch=False,
        criterion=(
            f"|e| <= e_tol after t_quasi; time for |s| to fall to {S_FALL_RATIO:g} |s(t_quasi)| within "
            f"{QUASI_STATIC_TOL:.0%} of the quasi-static model; |Delta| = b_eff + R(|s|) within "
            f"{QUASI_STATIC_TOL:.0%} at t_final; b_eff < |Delta| - R(tol) (so s cannot be held yet)"
        ),
        note=(
            f"s NOT held below {ADAPT_HOLD_TOL:g} within {t_final:g} s: b_eff = {b_eff[-1]:.4g} < |Delta| = "
            f"{delta_bound:g}; the floored reaching terms carry the rest at |s| = {s_end:.3g}; "
            f"quasi-static model extrapolates the hold (|s| <= {ADAPT_HOLD_TOL:g}) to t = {hold_tol:.4g} s"
        ),
        details=details,
    )
