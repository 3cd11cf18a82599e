"""The report's "Paper versus ours" tables: case 1, case 2, Table 3, Table 4 and the PID baseline
(with a column for the tuned gains when they flew too)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from . import paper_values as pv
from .report_format import (
    _agree_verdict,
    _bound_verdict,
    _claim_verdict,
    _fnum,
    _max_of,
    _verdict,
)
from quav_harness.common.markdown import fixed, sig as num, table as _table
from quav_harness.flight.series import Run


def _diverged_note(*runs: Run) -> list[str]:
    out = [f"`{r.controller}` diverged at t = {num(r.divergence_time)} s: its numbers cover only the recorded part, "
           "and a window that starts later is n/a (see [Divergence](#divergence))." for r in runs if r.diverged]
    return [" ".join(out), ""] if out else []


def _case1_rows(run: Run, claims: bool = False) -> list[list[str]]:
    """``claims``: judge the stated maxima as bounds (the tuned column) instead of values to agree with."""
    _verdict = _claim_verdict if claims else _agree_verdict
    m = run.metrics
    pos = m.get("max_abs_pos_err_after_5s_m") or {}
    att = m.get("max_abs_att_err_after_5s_deg") or {}
    att_late = m.get("max_abs_att_err_25_30s_deg") or {}
    pos_max = _max_of(pos, "xyz")
    att_pt = _max_of(att, ("phi", "theta"))
    att_all = _max_of(att, ("phi", "theta", "psi"))
    mass5 = _fnum(m.get("max_abs_mass_err_after_5s_kg"))
    mass_all = _fnum(m.get("max_abs_mass_err_kg"))
    rows = [
        ["max position error after 5 s [m]", num(pv.CASE1_MAX_POS_ERR_M),
         f"{num(pos_max)} (x {num(pos.get('x'))}, y {num(pos.get('y'))}, z {num(pos.get('z'))})",
         _verdict(pos_max, pv.CASE1_MAX_POS_ERR_M, anchor="z error floor; x and y time constant")],
        ["max angle error after 5 s [deg]", num(pv.CASE1_MAX_ATT_ERR_DEG),
         f"{num(att_all)} (phi {num(att.get('phi'))}, theta {num(att.get('theta'))}, psi {num(att.get('psi'))})",
         _verdict(att_all, pv.CASE1_MAX_ATT_ERR_DEG, anchor="Attitude error")],
        ["max phi/theta error after 5 s [deg]", num(pv.CASE1_MAX_ATT_ERR_DEG), num(att_pt),
         _verdict(att_pt, pv.CASE1_MAX_ATT_ERR_DEG, anchor="Attitude error")],
        ["max angle error over 25-30 s [deg]", num(pv.CASE1_MAX_ATT_ERR_DEG),
         f"{num(_max_of(att_late, ('phi', 'theta', 'psi')))} (phi {num(att_late.get('phi'))}, "
         f"theta {num(att_late.get('theta'))}, psi {num(att_late.get('psi'))})",
         _verdict(_max_of(att_late, ("phi", "theta", "psi")), pv.CASE1_MAX_ATT_ERR_DEG, anchor="Attitude error")],
        ["mass-estimate error after 5 s [kg]", f"< {num(pv.CASE1_MASS_ERR_BOUND_KG)}", num(mass5),
         _bound_verdict(mass5, pv.CASE1_MASS_ERR_BOUND_KG, anchor="Mass estimate")],
        ["mass-estimate error, whole flight [kg]", f"< {num(pv.CASE1_MASS_ERR_BOUND_KG)}", num(mass_all),
         _bound_verdict(mass_all, pv.CASE1_MASS_ERR_BOUND_KG, anchor="Mass estimate")],
    ]
    return rows


def _with_tuned(rows: list[list[str]], tuned_rows: list[list[str]] | None) -> tuple[list[str], list[list[str]]]:
    """The table header and rows, with the tuned gains' value and verdict appended when given."""
    if tuned_rows is None:
        return ["Quantity", "Paper", "Ours", "Verdict"], rows
    head = ["Quantity", "Paper", "Ours, Table 2 gains", "Verdict", "Ours, tuned gains", "Verdict (tuned)"]
    # the tuned verdicts link nowhere: the explanations are those of the Table 2 run
    return head, [r + [t[2], t[3].split(", see ")[0]] for r, t in zip(rows, tuned_rows, strict=True)]


def _case1_table(run: Run, tuned: Run | None = None) -> list[str]:
    head, rows = _with_tuned(_case1_rows(run), _case1_rows(tuned, claims=True) if tuned is not None else None)
    notes = _diverged_note(run) + (_diverged_note(tuned) if tuned is not None else [])
    return ["### Case 1 (Figs. 4-7)", "", *notes, *_table(head, rows), ""]


def _case2_rows(run: Run, claims: bool = False) -> list[list[str]]:
    _verdict = _claim_verdict if claims else _agree_verdict
    z = run.metrics.get("max_abs_z_err_m") or {}
    rows = []
    for key in sorted(z):
        v = _fnum(z.get(key))
        rows.append([f"max z error over {key} s [m]", num(pv.CASE2_MAX_Z_ERR_M), num(v),
                     _verdict(v, pv.CASE2_MAX_Z_ERR_M, anchor="Mass drops")])
    pos = run.metrics.get("max_abs_pos_err_after_5s_m") or {}
    rows.append(["max z error after 5 s [m]", num(pv.CASE2_MAX_Z_ERR_M), num(_fnum(pos.get("z"))),
                 _verdict(_fnum(pos.get("z")), pv.CASE2_MAX_Z_ERR_M, anchor="Mass drops")])
    return rows


def _case2_table(run: Run, tuned: Run | None = None) -> list[str]:
    head, rows = _with_tuned(_case2_rows(run), _case2_rows(tuned, claims=True) if tuned is not None else None)
    notes = _diverged_note(run) + (_diverged_note(tuned) if tuned is not None else [])
    return ["### Case 2 (Figs. 8-11)", "", *notes, *_table(head, rows), ""]


def _table3(runs: Mapping[str, Run]) -> list[str]:
    rows = []
    for c in pv.CONTROLLERS:
        p = pv.TABLE3[c]
        r = runs.get(c)
        pos = r.metrics.get("mean_abs_pos_m", {}) if r else {}
        err = r.metrics.get("mean_abs_pos_err_m", {}) if r else {}
        for axis, paper, dec in (("x", p.x_bar, 4), ("y", p.y_bar, 4), ("z", p.z_bar, 3)):
            ours_pos = _fnum(pos.get(axis)) if isinstance(pos, Mapping) else None
            ours_err = _fnum(err.get(axis)) if isinstance(err, Mapping) else None
            rows.append([pv.controller_label(c), f"{axis}_bar [m]", fixed(paper, dec), num(ours_pos), num(ours_err),
                         _verdict(ours_pos, paper, anchor="Table 3")])
    return ["### Case 3, Table 3 (\"mean absolute errors\")", "", *_diverged_note(*runs.values()),
            *_table(["Controller", "Quantity", "Paper", "Ours: mean abs position", "Ours: mean abs error",
                     "Paper vs our mean abs position"], rows), ""]


def _table4_rows(runs: Mapping[str, Run], claims: bool = False) -> list[list[str]]:
    rows = []
    keys = (("t_psi", "psi_rise_time_s", "t_psi [s]", 2), ("theta_max", "theta_max_rad", "theta_max [rad]", 4),
            ("theta_min", "theta_min_rad", "theta_min [rad]", 4), ("phi_max", "phi_max_rad", "phi_max [rad]", 4),
            ("phi_min", "phi_min_rad", "phi_min [rad]", 4))
    for c in pv.CONTROLLERS:
        p = pv.TABLE4[c]
        r = runs.get(c)
        for attr, key, label, dec in keys:
            paper = float(getattr(p, attr))
            ours = _fnum(r.metrics.get(key)) if r else None
            anchor = "Yaw rise time" if attr == "t_psi" else "Table 4 tilt extremes"
            # only controller 3's rise time is the paper's performance claim
            judge = _claim_verdict if claims and attr == "t_psi" and c == "asmc-arsmc" else _verdict
            rows.append([pv.controller_label(c), label, fixed(paper, dec), num(ours),
                         judge(ours, paper, anchor=anchor)])
    return rows


def _table4(runs: Mapping[str, Run], tuned: Mapping[str, Run] | None = None, jz: float = 8e-3) -> list[str]:
    rows = _table4_rows(runs)
    head = ["Controller", "Quantity", "Paper", "Ours", "Verdict"]
    notes = _diverged_note(*runs.values())
    extra: list[str] = []
    if tuned:
        trows = _table4_rows(tuned, claims=True)
        head = ["Controller", "Quantity", "Paper", "Ours, Table 2 gains", "Verdict", "Ours, tuned gains",
                "Verdict (tuned)"]
        rows = [r + [t[3], t[4].split(", see ")[0]] for r, t in zip(rows, trows, strict=True)]
        notes += _diverged_note(*tuned.values())
        extra = _yaw_limit_note(tuned, jz)
    return ["### Case 3, Table 4", "", *notes, *_table(head, rows), "", *extra]


def _baseline_table(runs: Mapping[str, Run]) -> list[str]:
    """Case 3 beyond the paper: the three laws and the PID baseline side by side (from the runs)."""
    order = [c for c in (*pv.CONTROLLERS, pv.BASELINE) if c in runs]
    if pv.BASELINE not in runs:
        return []

    def norm3(d: Any) -> float | None:
        if not isinstance(d, Mapping):
            return None
        v = [_fnum(d.get(a)) for a in "xyz"]
        return None if any(x is None for x in v) else math.sqrt(sum(x * x for x in v if x is not None))

    quantities: list[tuple[str, Any]] = [
        ("RMS position error after 5 s, |(x, y, z)| [m]", lambda r: norm3(r.metrics.get("rms_pos_err_after_5s_m"))),
        ("max abs position error after 5 s, worst axis [m]",
         lambda r: _max_of(r.metrics.get("max_abs_pos_err_after_5s_m") or {}, "xyz")),
        ("max abs z error in 10-13 s (the mass step at 10 s) [m]",
         lambda r: _fnum((r.metrics.get("max_abs_z_err_m") or {}).get("10-13"))),
        ("RMS mass-estimate error after 5 s [kg] (PID: T_h / g)",
         lambda r: _fnum(r.metrics.get("rms_mass_err_after_5s_kg"))),
        ("yaw rise time [s]", lambda r: _fnum(r.metrics.get("psi_rise_time_s"))),
        ("torque roughness, mean abs dU2/dt, dU3/dt [N m/s]",
         lambda r: _fnum(r.metrics.get("torque_roughness_Nm_per_s"))),
        ("peak abs roll torque U2 [N m]", lambda r: _fnum(r.metrics.get("peak_abs_U2_Nm"))),
    ]
    head = ["Quantity", *[pv.controller_label(c) for c in order]]
    rows = []
    for label, get in quantities:
        rows.append([label, *[("diverged" if runs[c].diverged else num(get(runs[c]))) for c in order]])
    return ["### Case 3 beyond the paper: the PID baseline", "",
            "The PX4-style cascaded PID (`pid`, docs/controllers.md; gains designed on the linear model by "
            "`quav-harness linear`) flies the same plant, reference, mass profile, disturbance and limits as the "
            "paper's three controllers. Its column is **not in the paper**: there is no paper value to compare with.",
            "", *_diverged_note(*runs.values()), *_table(head, rows), ""]


def _yaw_limit_note(tuned: Mapping[str, Run], jz: float) -> list[str]:
    """The physical limit of the yaw rise time beside the paper's and the tuned controller 3's."""
    from quav_harness.flight.metrics import bang_bang_rise_time

    r = tuned.get("asmc-arsmc")
    if r is None:
        return []
    u4 = 0.3  # N m, the yaw torque bound of the tuning constraints (docs/tuning.md)
    limit = bang_bang_rise_time(jz, u4, pv.PSI_D)
    ours = _fnum(r.metrics.get("psi_rise_time_s"))
    peak = _fnum(r.metrics.get("peak_abs_U4_Nm"))
    return [f"Yaw rise time, 10-90 % of the pi/6 step: the paper's controller 3 claims {fixed(pv.TABLE4['asmc-arsmc'].t_psi, 2)} s; "
            f"the fastest rotation of J_z = {num(jz)} kg m^2 through pi/6 with |U4| <= {num(u4)} N m (bang-bang, "
            f"rest to rest) rises in {num(limit, 3)} s; the tuned ARSMC rises in {num(ours, 3)} s (peak |U4| "
            f"{num(peak, 3)} N m over the whole flight, docs/tuning.md).", ""]
