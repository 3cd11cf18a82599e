"""Flight metrics from the recorded columns (numpy arrays in, plain floats out).

All functions take a mapping ``column name -> 1-D array`` on a common time
grid ``t`` (the simulator's recording; see ``quavctl.SimResult.columns``).
Errors are measured minus desired: position against ``x_d, y_d, z_d``; roll and
pitch against the commanded angles of eq. (3) (``phi_cmd``, ``theta_cmd``);
yaw against ``psi_d``. Angle differences are wrapped to (-pi, pi].

Windows ``[a, b]`` include both ends (with a 1e-9 s tolerance). A window
metric is ``None`` when the recording ended before the window starts (a run
that diverged early); otherwise it is computed over the recorded part of the
window. Means are plain averages over the recorded samples (a uniform 1 ms
grid, except for the last row of a diverged run, which is the divergence time).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "ERROR_COLUMNS",
    "TOL",
    "wrap_angle",
    "derived_errors",
    "window_mask",
    "max_abs_in_window",
    "StepInfo",
    "step_response",
    "psi_rise_time",
    "mass_error_after_steps",
    "compute_metrics",
    "mean_abs",
    "rms",
    "bang_bang_rise_time",
    "mass_events",
    "MASS_STEP_KG",
]

Array = npt.NDArray[np.float64]

#: Derived error columns appended to timeseries.csv, in order.
ERROR_COLUMNS: tuple[str, ...] = ("ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd")
TOL = 1e-9  # [s] tolerance of window edges
POS_AXES = ("x", "y", "z")
ATT_AXES = ("phi", "theta", "psi")
_ATT_ERR = {"phi": "e_phi_cmd", "theta": "e_theta_cmd", "psi": "e_psi_cmd"}
_POS_ERR = {"x": "ex", "y": "ey", "z": "ez"}

#: Windows of the windowed metrics [s].
AFTER = 5.0
ATT_WINDOW = (25.0, 30.0)
Z_WINDOWS: tuple[tuple[float, float], ...] = ((10.0, 13.0), (20.0, 23.0))


def _arr(cols: Mapping[str, Any], name: str) -> Array:
    try:
        a = np.asarray(cols[name], dtype=float)
    except KeyError:
        raise ValueError(f"column {name!r} is missing from the recording") from None
    if a.ndim != 1:
        raise ValueError(f"column {name!r} must be 1-D, got shape {a.shape}")
    return a


def wrap_angle(a: npt.ArrayLike) -> Array:
    """Angles wrapped to (-pi, pi]."""
    x = np.asarray(a, dtype=float)
    w = np.mod(x + math.pi, 2.0 * math.pi) - math.pi
    w = np.where(w == -math.pi, math.pi, w)
    return np.asarray(w, dtype=float)


def _roughness(t: np.ndarray, cols: Mapping[str, np.ndarray]) -> float | None:
    """Mean |dU/dt| of the roll and pitch torques [N m/s]: how hard the law works the motors."""
    if t.size < 2:
        return None
    dt = np.diff(t)
    ok = dt > 0
    rough = [np.mean(np.abs(np.diff(_arr(cols, k))[ok] / dt[ok])) for k in ("U2", "U3")]
    return float(np.mean(rough))


def derived_errors(cols: Mapping[str, Any]) -> dict[str, Array]:
    """The columns of :data:`ERROR_COLUMNS`: ex, ey, ez [m]; e_phi_cmd, e_theta_cmd, e_psi_cmd [rad]."""
    return {
        "ex": _arr(cols, "x") - _arr(cols, "x_d"),
        "ey": _arr(cols, "y") - _arr(cols, "y_d"),
        "ez": _arr(cols, "z") - _arr(cols, "z_d"),
        "e_phi_cmd": wrap_angle(_arr(cols, "phi") - _arr(cols, "phi_cmd")),
        "e_theta_cmd": wrap_angle(_arr(cols, "theta") - _arr(cols, "theta_cmd")),
        "e_psi_cmd": wrap_angle(_arr(cols, "psi") - _arr(cols, "psi_d")),
    }


def window_mask(t: npt.ArrayLike, lo: float, hi: float = math.inf) -> npt.NDArray[np.bool_]:
    """Samples with lo <= t <= hi (1e-9 s tolerance)."""
    tt = np.asarray(t, dtype=float)
    return np.asarray((tt >= lo - TOL) & (tt <= hi + TOL), dtype=bool)


def max_abs_in_window(t: npt.ArrayLike, y: npt.ArrayLike, lo: float, hi: float = math.inf) -> float | None:
    """max |y| over lo <= t <= hi; None when no sample lies in the window."""
    m = window_mask(t, lo, hi)
    if not np.any(m):
        return None
    return float(np.max(np.abs(np.asarray(y, dtype=float)[m])))


@dataclass(frozen=True)
class StepInfo:
    """Step-response measures of a recorded step (:func:`step_response`)."""

    #: 10 % to 90 % of the step [s]; None when the response never reached 90 %
    rise_time: float | None
    #: the largest excursion past the final value, in the units of y (0 when there is none)
    overshoot: float
    #: the same in % of the step
    overshoot_pct: float
    #: when the response entered, for good, the band of ``settling`` x the step around the final value [s]
    #: (None when it never did)
    settling_time: float | None
    #: when the response first reached 90 % of the step [s] (None: never)
    t_90: float | None


def step_response(t: npt.ArrayLike, y: npt.ArrayLike, y_final: float, y_start: float | None = None,
                  settling: float = 0.02) -> StepInfo | None:
    """Rise time (10-90 %), overshoot and settling time of the step ``y_start`` (default y[0]) -> ``y_final``.

    All three from python-control's ``step_info(y - y_start, T=t, yfinal=y_final - y_start,
    RiseTimeLimits=(0.1, 0.9), SettlingTimeThreshold=settling)``: it measures the levels as
    fractions of ``yfinal`` from zero and takes the first sample at or past each level; the
    shift by ``y_start`` makes them the measures of the step whatever y starts at. None when
    the step is zero or there are fewer than two samples; a response that never reaches 90 %
    has no rise or settling time and no overshoot.
    """
    tt = np.asarray(t, dtype=float)
    yy = np.asarray(y, dtype=float)
    if tt.size < 2 or yy.size != tt.size:
        return None
    y0 = float(yy[0]) if y_start is None else float(y_start)
    step = float(y_final) - y0
    if not math.isfinite(step) or abs(step) < 1e-12:
        return None
    rel = yy - y0
    hit = np.flatnonzero(np.sign(step) * (rel - 0.9 * step) >= 0)
    if hit.size == 0:
        return StepInfo(None, 0.0, 0.0, None, None)  # step_info's rise time would raise IndexError
    import control

    info = control.step_info(rel, T=tt, yfinal=step, RiseTimeLimits=(0.1, 0.9), SettlingTimeThreshold=settling)
    pct = float(info["Overshoot"])
    settle = float(info["SettlingTime"])
    return StepInfo(rise_time=_opt(float(info["RiseTime"])), overshoot=pct / 100.0 * abs(step), overshoot_pct=pct,
                    settling_time=settle if math.isfinite(settle) else None, t_90=float(tt[hit[0]]))


def psi_rise_time(t: npt.ArrayLike, psi: npt.ArrayLike, psi_final: float, psi_start: float | None = None
                  ) -> float | None:
    """Yaw rise time, 10 % to 90 % of the step from ``psi_start`` (default psi[0]) to ``psi_final``
    (:func:`step_response`, python-control's ``step_info``); None when the response never
    reaches 90 % or the step is zero."""
    info = step_response(t, psi, psi_final, psi_start)
    return None if info is None else info.rise_time


def yaw_step(t: npt.ArrayLike, psi: npt.ArrayLike, psi_d: npt.ArrayLike) -> StepInfo | None:
    """The yaw step of a flight whose yaw reference is constant: :func:`step_response` of psi from
    psi(0) to that psi_d. None when psi_d varies (a tracking flight has no step to measure) or
    the step is under 1e-6 rad. The one rule behind every yaw rise of the studies and the tuner."""
    ref = np.asarray(psi_d, dtype=float)
    yy = np.asarray(psi, dtype=float)
    if ref.size == 0 or yy.size == 0 or float(np.ptp(ref)) >= 1e-12 or abs(float(ref[-1] - yy[0])) <= 1e-6:
        return None
    return step_response(t, yy, float(ref[-1]))


def mean_abs(v: npt.ArrayLike) -> float:
    """mean(|v|) of finite samples, also where the plain sum overflows (a 1e308 m trajectory):
    then computed on v / max|v| (the plain mean otherwise, so the usual values are unchanged)."""
    a = np.abs(np.asarray(v, dtype=float))
    with np.errstate(over="ignore"):
        m = float(np.mean(a))
    if math.isinf(m) and a.size and np.all(np.isfinite(a)):
        top = float(np.max(a))
        m = float(np.mean(a / top)) * top
    return m


def rms(v: npt.ArrayLike) -> float:
    """sqrt(mean(v^2)) of finite samples, also where v^2 overflows (as :func:`mean_abs`)."""
    a = np.asarray(v, dtype=float)
    with np.errstate(over="ignore"):
        r = float(np.sqrt(np.mean(a ** 2)))
    if math.isinf(r) and a.size and np.all(np.isfinite(a)):
        top = float(np.max(np.abs(a)))
        r = float(np.sqrt(np.mean((a / top) ** 2))) * top
    return r


def _opt(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def compute_metrics(
    cols: Mapping[str, Any],
    *,
    duration: float,
    diverged: bool = False,
    divergence_time: float | None = None,
) -> dict[str, Any]:
    """The metrics of one flight (see module doc and docs/scenarios.md).

    ``cols`` holds at least t, x..r, x_d, y_d, z_d, psi_d, phi_cmd, theta_cmd, U1..U4,
    m, m_hat; the error columns are derived here if absent.
    """
    t = _arr(cols, "t")
    if t.size == 0:
        raise ValueError("the recording is empty: no metrics can be computed")
    used = ["t", *POS_AXES, *ATT_AXES, "x_d", "y_d", "z_d", "psi_d", "phi_cmd", "theta_cmd",
            "U1", "U2", "U3", "U4", "m", "m_hat"]
    arrays = {k: _arr(cols, k) for k in used}
    for k, a in arrays.items():
        if a.size != t.size:
            raise ValueError(f"column {k!r} has {a.size} samples, t has {t.size}")
    finite = np.all(np.isfinite(np.vstack(list(arrays.values()))), axis=0)
    dropped = int(np.count_nonzero(~finite))
    if dropped:
        # a run that ended on a non-finite state: its last row(s) carry NaN/inf
        arrays = {k: a[finite] for k, a in arrays.items()}
        if arrays["t"].size == 0:
            raise ValueError("the recording has no finite row: no metrics can be computed")
    cols = arrays
    t = arrays["t"]
    n = t.size
    err = derived_errors(cols)
    t_end = float(t[-1])
    complete = (not diverged) and t_end >= duration - 1e-6

    def win_max(name: str, lo: float, hi: float = math.inf, factor: float = 1.0) -> float | None:
        v = max_abs_in_window(t, err[name] if name in err else _arr(cols, name), lo, hi)
        return None if v is None else v * factor

    deg = 180.0 / math.pi
    m_err = _arr(cols, "m_hat") - _arr(cols, "m")
    psi = _arr(cols, "psi")
    psi_d = _arr(cols, "psi_d")
    out: dict[str, Any] = {
        "diverged": bool(diverged),
        "divergence_time_s": _opt(divergence_time) if diverged else None,
        "complete": bool(complete),
        "t_end_s": t_end,
        "n_samples": int(n),
        "non_finite_rows_dropped": dropped,
        "metrics_over": (f"the recorded part [0, {t_end:g}] s: the run diverged" if diverged
                         else f"[0, {t_end:g}] s"),
        "max_abs_pos_err_after_5s_m": {a: win_max(_POS_ERR[a], AFTER) for a in POS_AXES},
        "max_abs_att_err_after_5s_deg": {a: win_max(_ATT_ERR[a], AFTER, factor=deg) for a in ATT_AXES},
        "max_abs_att_err_25_30s_deg": {a: win_max(_ATT_ERR[a], *ATT_WINDOW, factor=deg) for a in ATT_AXES},
        "max_abs_mass_err_after_5s_kg": max_abs_in_window(t, m_err, AFTER),
        "max_abs_mass_err_kg": float(np.max(np.abs(m_err))),
        "max_abs_pos_err_m": {a: float(np.max(np.abs(err[_POS_ERR[a]]))) for a in POS_AXES},
        "mean_abs_pos_err_m": {a: mean_abs(err[_POS_ERR[a]]) for a in POS_AXES},
        "mean_abs_pos_m": {a: mean_abs(_arr(cols, a)) for a in POS_AXES},
        "mean_abs_ref_pos_m": {a: mean_abs(_arr(cols, f"{a}_d")) for a in POS_AXES},
        "rms_pos_err_after_5s_m": {
            a: (rms(err[_POS_ERR[a]][window_mask(t, AFTER)]) if np.any(window_mask(t, AFTER)) else None)
            for a in POS_AXES
        },
        "psi_rise_time_s": psi_rise_time(t, psi, float(psi_d[-1])),
        "theta_max_rad": float(np.max(_arr(cols, "theta"))),
        "theta_min_rad": float(np.min(_arr(cols, "theta"))),
        "phi_max_rad": float(np.max(_arr(cols, "phi"))),
        "phi_min_rad": float(np.min(_arr(cols, "phi"))),
        "max_abs_z_err_m": {f"{lo:g}-{hi:g}": win_max("ez", lo, hi) for lo, hi in Z_WINDOWS},
        "peak_abs_U1_N": float(np.max(np.abs(_arr(cols, "U1")))),
        "peak_abs_U2_Nm": float(np.max(np.abs(_arr(cols, "U2")))),
        "peak_abs_U3_Nm": float(np.max(np.abs(_arr(cols, "U3")))),
        "peak_abs_U4_Nm": float(np.max(np.abs(_arr(cols, "U4")))),
        # beyond the paper (the baseline comparison): mass-estimate error and torque roughness
        "rms_mass_err_after_5s_kg": (rms(m_err[window_mask(t, AFTER)]) if np.any(window_mask(t, AFTER))
                                     else None),
        "torque_roughness_Nm_per_s": _roughness(t, cols),
    }
    return out


def bang_bang_rise_time(inertia: float, torque: float, step: float, lo: float = 0.1, hi: float = 0.9) -> float:
    """10-90 % rise time of the fastest rest-to-rest rotation through ``step`` rad with |U| <= torque.

    Full torque for half the time, full reverse torque for the other half: T = 2 sqrt(step J / U);
    the response passes lo*step at sqrt(2 lo step J / U) and, by symmetry, hi*step at
    T - sqrt(2 (1 - hi) step J / U).
    """
    if not (inertia > 0 and torque > 0 and step != 0):
        raise ValueError("inertia, torque must be > 0 and step non-zero")
    a = torque / inertia
    s = abs(step)
    total = 2.0 * math.sqrt(s / a)
    return (total - math.sqrt(2.0 * (1.0 - hi) * s / a)) - math.sqrt(2.0 * lo * s / a)


#: a change of the recorded mass larger than this between two samples is a step [kg]
MASS_STEP_KG = 0.05


def mass_events(t: npt.ArrayLike, m: npt.ArrayLike, step_kg: float = MASS_STEP_KG
                ) -> tuple[list[int], list[tuple[int, int]]]:
    """The mass steps and ramps of a recorded mass: the one detector of the harness.

    Returns ``(steps, ramps)``: ``steps`` the sample indices ``i`` with |m[i+1] - m[i]| > step_kg
    (the step is at t[i+1]); ``ramps`` the index spans ``(a, b)`` over which the mass changes
    steadily (rate above 1e-4 kg/s, no step), samples a..b on the ramp.
    """
    tt = np.asarray(t, dtype=float)
    mm = np.asarray(m, dtype=float)
    if mm.size < 2:
        return [], []
    dm = np.diff(mm)
    dt = np.diff(tt)
    steps = [int(i) for i in np.flatnonzero(np.abs(dm) > step_kg)]
    rate = np.divide(dm, dt, out=np.zeros_like(dm), where=dt > 0)
    moving = (np.abs(rate) > 1e-4) & (np.abs(dm) <= step_kg)
    edges = np.diff(np.concatenate(([0], moving.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return steps, [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def mass_error_after_steps(t: npt.ArrayLike, m: npt.ArrayLike, m_hat: npt.ArrayLike,
                           after_s: float = 3.0, step_kg: float = MASS_STEP_KG) -> float | None:
    """Worst |m_hat - m| from ``after_s`` after each payload step to the next step (or the end).

    The recovery figure of issue 9 (m_hat within 0.3 kg of the truth 3 s after each mass
    change); None when the recorded mass has no step.
    """
    tt = np.asarray(t, dtype=float)
    mm = np.asarray(m, dtype=float)
    err = np.abs(np.asarray(m_hat, dtype=float) - mm)
    steps, _ = mass_events(tt, mm, step_kg)
    if not steps:
        return None
    starts = [float(tt[i + 1]) for i in steps]
    worst = 0.0
    for k, tk in enumerate(starts):
        hi = starts[k + 1] if k + 1 < len(starts) else math.inf
        w = (tt >= tk + after_s) & (tt < hi)
        if np.any(w):
            worst = max(worst, float(np.max(err[w])))
    return worst
