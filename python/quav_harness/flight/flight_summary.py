"""A recorded flight as the C++ flight summary: the dict ``quavctl.simulate_batch(configs,
summary=params)`` returns, for one flight, reduced from its recorded columns.

The tuning objective (:func:`quav_harness.tune.objective.measure_summary`) and the outcome of a
robustness flight (:func:`quav_harness.studies.robustness.classify_summary`) are computed once, on
the summary, which the batch simulator reduces while it flies (every field is defined in
``quavctl/sim/flight_summary.hpp``). A flight that was recorded instead (``quavctl.simulate``, or
synthetic columns in a test) is judged by the same functions through :func:`summary_of_recording`
or :func:`summary_of_result`: this module is the only place a recording becomes those numbers.
``tests/python/test_batch.py`` checks it against the C++ reduction, field by field, on real
flights (payload steps, a yaw step, measurement noise, a divergence).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["MAX_STEPS", "summary_of_recording", "summary_of_result"]

#: Payload steps a summary keeps (``FlightSummary::kMaxSteps``); more are counted in ``steps_dropped``.
MAX_STEPS = 32
#: Edge tolerances of the summary's windows [s] (the after-settle rows, the payload-step windows, the torque rows).
_TOL, _TORQUE_TOL = 1e-9, 1e-12

Array = npt.NDArray[np.float64]


def _wrap(a: Array) -> Array:
    """The C++ summary's wrap: numpy's mod (the divisor's sign), then minus pi."""
    return np.asarray(np.mod(a + math.pi, 2.0 * math.pi) - math.pi, dtype=float)


def _nmax(a: Array, axis: int | None = None) -> Any:
    """numpy's max (NaN propagates, as in the summary), -inf over no row."""
    if a.shape[0] == 0:
        return np.full(a.shape[1:], -math.inf) if axis == 0 else -math.inf
    return np.max(a, axis=axis)


def _meta(res: Any) -> dict[str, Any]:
    """What the simulator reports beside the rows (``put_meta`` of the batch binding)."""
    return {"diverged": bool(res.diverged),
            "divergence_time": float(res.divergence_time) if res.diverged else math.nan,
            "divergence_reason": str(res.divergence_reason) if res.diverged else "",
            "fault_steps": int(res.fault_steps), "flags_seen": int(res.flags_seen),
            "plant_steps": int(res.plant_steps), "rotor_clip_steps": int(res.rotor_clip_steps),
            "control_steps": int(res.control_steps), "torque_sat_steps": int(res.torque_sat_steps)}


def summary_of_result(res: Any, params: Any) -> dict[str, Any]:
    """:func:`summary_of_recording` of a ``quavctl.SimResult``, with its divergence, faults and flags."""
    names = list(res.columns)
    data = np.asarray(res.data, dtype=float).reshape(-1, len(names))
    return summary_of_recording({n: data[:, j] for j, n in enumerate(names)}, params, _meta(res))


def summary_of_recording(cols: Mapping[str, Any], params: Any, meta: Mapping[str, Any] | None = None
                         ) -> dict[str, Any]:
    """The summary of one recorded flight, shaped as ``simulate_batch``'s for a batch of one.

    ``cols``: the simulator's columns (at least t, x..z, x_d..z_d, phi, theta, psi, phi_cmd,
    theta_cmd, psi_d, m, m_hat, dist_z, U1..U4); ``params``: the ``quavctl.SummaryParams`` (or
    anything with its fields); ``meta``: the flight's divergence and counters (default: a flight
    that did not diverge, no fault, no flag).
    """
    c = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    t = c["t"]
    n = t.size
    e = np.column_stack([c["x"] - c["x_d"], c["y"] - c["y_d"], c["z"] - c["z_d"]]).reshape(n, 3)
    ae = np.abs(e)
    norm = np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2 + e[:, 2] ** 2)
    ea = np.abs(np.column_stack([_wrap(c["phi"] - c["phi_cmd"]), _wrap(c["theta"] - c["theta_cmd"]),
                                 _wrap(c["psi"] - c["psi_d"])])).reshape(n, 3)
    m, merr = c["m"], np.abs(c["m_hat"] - c["m"])
    u = np.column_stack([c[f"U{k}"] for k in range(1, 5)]).reshape(n, 4)

    jumps = np.nonzero(np.abs(np.diff(m)) > float(params.mass_step_min))[0] + 1
    kept = jumps[:MAX_STEPS]
    late = t >= float(params.settle_s) - _TOL
    quiet = late.copy()
    step_ez = np.full(MAX_STEPS, math.nan)
    for j, k in enumerate(kept):
        w = (t >= t[k] - _TOL) & (t <= t[k] + float(params.event_window_s) + _TOL)
        quiet &= ~w
        step_ez[j] = _nmax(ae[w, 2])
    step_t, step_dm = np.full(MAX_STEPS, math.nan), np.full(MAX_STEPS, math.nan)
    step_t[: kept.size] = t[kept]
    step_dm[: kept.size] = np.abs(m[kept] - m[kept - 1])

    yaw_step, t10, t90, overshoot = math.nan, math.nan, math.nan, -math.inf
    if n:
        psi, psi_d = c["psi"], c["psi_d"]
        yaw_step = float(psi_d[0] - psi[0])
        sgn = 1.0 if yaw_step > 0 else (-1.0 if yaw_step < 0 else 0.0)
        if yaw_step != 0:
            frac = sgn * (psi - psi[0]) / abs(yaw_step)
            hit10, hit90 = np.nonzero(frac >= 0.1)[0], np.nonzero(frac >= 0.9)[0]
            t10 = float(t[hit10[0]]) if hit10.size else math.nan
            t90 = float(t[hit90[0]]) if hit90.size else math.nan
        overshoot = float(np.max(sgn * (psi - psi_d)))

    tl = t >= float(params.torque_skip_s) - _TORQUE_TOL
    db = np.asarray(params.chatter_deadband, dtype=float)
    reversals = []
    for j in range(3):
        d = np.diff(u[tl, 1 + j])
        s = np.sign(d[np.abs(d) > db[j]])
        reversals.append(int(np.count_nonzero(s[1:] != s[:-1])))

    f = {
        "t_end": t[-1] if n else math.nan, "rows": n, "final_err_norm": norm[-1] if n else math.nan,
        "max_abs_pos_err": _nmax(ae, 0), "max_abs_mass_err": _nmax(merr),
        "nonfinite_u": bool(n and not np.all(np.isfinite(u))), "peak_abs_u": _nmax(np.abs(u), 0),
        "max_u1": _nmax(u[:, 0]), "m0": m[0] if n else math.nan,
        "rows_after_settle": int(np.count_nonzero(late)), "max_err_norm_after_settle": _nmax(norm[late]),
        "max_abs_pos_err_after_settle": _nmax(ae[late], 0),
        "rms_pos_err_after_settle": np.sqrt(np.mean(e[late] ** 2, axis=0)) if np.any(late) else np.full(3, math.nan),
        "max_abs_att_err_after_settle": _nmax(ea[late], 0), "max_abs_mass_err_after_settle": _nmax(merr[late]),
        "rows_quiet": int(np.count_nonzero(quiet)), "max_abs_pos_err_quiet": _nmax(ae[quiet], 0),
        "max_abs_att_err_quiet": _nmax(ea[quiet], 0), "max_abs_mass_err_quiet": _nmax(merr[quiet]),
        "max_abs_m_dist_z_quiet": _nmax(np.abs(m[quiet] * c["dist_z"][quiet])),
        "n_steps": int(kept.size), "steps_dropped": int(jumps.size - kept.size),
        "step_t": step_t, "step_dm": step_dm, "step_max_abs_ez": step_ez,
        "yaw_const_ref": bool(n and np.all(c["psi_d"] == c["psi_d"][0])), "yaw_step": yaw_step,
        "yaw_t10": t10, "yaw_t90": t90, "yaw_overshoot": overshoot,
        "rows_torque": int(np.count_nonzero(tl)), "peak_abs_torque_late": _nmax(np.abs(u[tl, 1:]), 0),
        "chatter_reversals": np.asarray(reversals, dtype=np.int64),
        "torque_span_s": float(t[tl][-1] - t[tl][0]) if np.any(tl) else 0.0,
    }
    base = {"diverged": False, "divergence_time": math.nan, "divergence_reason": "", "fault_steps": 0,
            "flags_seen": 0, "plant_steps": 0, "rotor_clip_steps": 0, "control_steps": 0, "torque_sat_steps": 0}
    out: dict[str, Any] = {k: np.asarray([v]) for k, v in {**f, **base, **dict(meta or {})}.items()}
    out["divergence_reason"] = np.asarray(out["divergence_reason"], dtype=str)
    return out
