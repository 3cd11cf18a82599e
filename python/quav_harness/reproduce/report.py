"""``report.md``: every number the paper states beside ours, and why they differ.

``write_report(out_dir, cases, variant, recorded=...)`` takes the flights of
``out_dir/case<N>/<controller>/`` from ``recorded`` (the runner's in-memory recordings,
:mod:`quav_harness.reproduce.series`) or, for a folder flown earlier, from their
``{timeseries.csv, metrics.json}``; with ``case<N>/scenario.json`` (the effective scenario
the harness wrote) it writes ``out_dir/report.md`` with

1. a header naming the variant that ran;
2. the setup (step, disturbance, initial state, mass profiles, controllers, gains);
3. paper-versus-ours tables for case 1, case 2, Table 3 and Table 4;
4. the explanations of the differences, each a prediction from the gains next to a
   measurement computed here from the run's own recorded columns
   (:mod:`quav_harness.reproduce.explanations`);
5. divergence: which runs diverged, when and why; for the as-printed variant, short
   case-1 flights with one printed form at a time (:mod:`quav_harness.reproduce.attribution`);
6. the figures, linked relative to ``out_dir``.

With ``tuned_dir`` (``quav-harness reproduce --gains both``: the same cases flown with
the tuned preset in ``out_dir/tuned/case<N>/``) the case 1, case 2 and Table 4 tables get
a column for the tuned gains beside the paper's claim and ours with Table 2's gains; with
``gains_note`` (``--gains tuned``) the header says which gains flew.

Nothing but the paper's stated values (:mod:`quav_harness.reproduce.paper_values`) is typed in:
every "ours" number comes from the run directory. The report is deterministic for a
given run directory.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from quav_harness.common.numbers import number_text

from . import paper_values as pv
from .attribution import Attribution, FormFlight
from .explanations import (
    AttitudeSplit,
    Gains,
    angle_extremes,
    attitude_split,
    chatter,
    distance_start_to_end,
    mass_estimate,
    mass_ramps,
    mass_recoveries,
    mass_steps,
    surface_pull,
    table3_measure,
    yaw_rise,
    z_drops,
    z_ramp_floor,
)
from .series import Recorded, Run, controllers_in, load_run, nested_get

REPORT_NAME = "report.md"

#: Columns the report reads from each timeseries.csv (others are not parsed).
REPORT_COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "z", "vx", "vy", "vz", "x_d", "y_d", "z_d", "vx_d", "vy_d", "vz_d", "ax_d", "ay_d", "az_d",
    "phi", "theta", "psi", "psi_d", "phi_cmd", "theta_cmd", "phi_ref", "theta_ref", "psi_ref",
    "m", "m_hat", "dhat_z", "s_x", "s_y", "s_z", "eps_psi", "s_phi", "s_theta", "s_psi",
    "dist_x", "dist_y", "dist_z", "dist_phi", "dist_theta", "dist_psi",
    "ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd",
    "e_phi", "e_theta", "e_psi", "edot_phi", "edot_theta", "edot_psi", "U2", "U3", "U4", "flags",
    "b0_phi", "b1_phi", "b2_phi", "b0_theta", "b1_theta", "b2_theta", "b0_psi", "b1_psi", "b2_psi",
)

FIGURES: tuple[tuple[str, str], ...] = (
    ("fig_trajectory3d.png", "3D trajectory against the reference"),
    ("fig_trajectory_xy.png", "x-y view"),
    ("fig_position.png", "x, y, z against the reference"),
    ("fig_pos_err.png", "position tracking errors"),
    ("fig_att_err.png", "attitude errors against the commanded angles"),
    ("fig_attitude.png", "attitude angles and commands"),
    ("fig_mass_err.png", "mass-estimate error, mass and estimate"),
    ("fig_inputs.png", "control inputs U1..U4"),
)

CASE_CONTROLLERS: dict[int, tuple[str, ...]] = {1: ("asmc-arsmc",), 2: ("asmc-arsmc",),
                                                3: (*pv.CONTROLLERS, pv.BASELINE)}


# --------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------


def num(v: Any, digits: int = 4) -> str:
    """``v`` with ``digits`` significant digits (``n/a`` for None/NaN)."""
    return number_text(v, f".{digits}g")


def fixed(v: Any, decimals: int) -> str:
    """``v`` with ``decimals`` decimals (``n/a`` for None/NaN)."""
    return number_text(float(v) if v is not None else None, f".{decimals}f")


def _ratio(ours: float | None, paper: float) -> str:
    if ours is None or not math.isfinite(ours) or paper == 0:
        return "n/a"
    return f"{ours / paper:.3g}x"


def _see(anchor: str) -> str:
    """', see [a](#a)' for each ';'-separated section title in ``anchor``."""
    titles = [a.strip() for a in anchor.split(";") if a.strip()]
    if not titles:
        return ""
    return ", see " + " and ".join(f"[{a}](#{a.lower().replace(' ', '-')})" for a in titles)


def _verdict(ours: float | None, paper: float, rel: float = 0.1, anchor: str = "") -> str:
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if abs(ours - paper) <= rel * abs(paper):
        return "agrees (within 10 %)"
    return f"differs ({_ratio(ours, paper)}){_see(anchor)}"


_agree_verdict = _verdict  # the rows' default judge (a local _verdict may switch to _claim_verdict)


def _claim_verdict(ours: float | None, claim: float, anchor: str = "") -> str:
    """A stated maximum (error, rise time) read as a bound: met at or below it."""
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if ours <= claim:
        return f"meets the claim ({_ratio(ours, claim)})"
    return f"misses the claim ({_ratio(ours, claim)})"


def _bound_verdict(ours: float | None, bound: float, anchor: str = "") -> str:
    if ours is None or not math.isfinite(ours):
        return "not measured"
    if ours < bound:
        return "meets the bound"
    return f"exceeds the bound ({_ratio(ours, bound)}){_see(anchor)}"


def _cell(text: str) -> str:
    """A table cell: a literal '|' (as in |x|) must not end the cell."""
    return text.replace("|", "\\|")


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return out


def _fnum(v: Any) -> float | None:
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _max_of(d: Any, keys: Sequence[str]) -> float | None:
    if not isinstance(d, Mapping):
        return None
    vals = [_fnum(d.get(k)) for k in keys]
    got = [v for v in vals if v is not None]
    return max(got) if got else None


# --------------------------------------------------------------------------------------
# Inputs: runs, effective scenario, gains
# --------------------------------------------------------------------------------------


def load_case_runs(out_dir: Path, case: int, recorded: Recorded | None = None) -> dict[str, Run]:
    case_dir = out_dir / f"case{case}"
    order = CASE_CONTROLLERS.get(case, pv.CONTROLLERS)
    return {c: load_run(case_dir, c, REPORT_COLUMNS, recorded) for c in controllers_in(case_dir, order, recorded)}


def load_scenario_dict(out_dir: Path, case: int) -> tuple[dict[str, Any] | None, str]:
    """The effective scenario of a case: ``case<N>/scenario.json``, else the shipped TOML."""
    p = out_dir / f"case{case}" / "scenario.json"
    if p.is_file():
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
            if isinstance(d, dict):
                return d, f"case{case}/scenario.json"
        except (OSError, ValueError):
            pass
    if case in (1, 2, 3):
        try:
            from quav_harness.scenario.files import builtin_scenario
            from quav_harness.scenario.schema import scenario_to_dict

            return scenario_to_dict(builtin_scenario(case)), f"the shipped scenarios/case{case}.toml"
        except Exception:  # noqa: BLE001 - fall back to Table 2 below
            pass
    return None, ""


def gains_from_scenario(d: Mapping[str, Any] | None, source: str) -> Gains:
    """The explanation gains; Table 2 for anything the scenario does not say."""
    t2 = pv.TABLE2

    def get(*keys: str) -> Any:
        return nested_get(d, *keys) if d is not None else None

    def pick(value: Any, default: float) -> float:
        f = _fnum(value)
        return default if f is None else f

    def axes(key: str, default: tuple[float, float, float]) -> tuple[float, float, float]:
        return (pick(get("controller", "arsmc", "phi", key), default[0]),
                pick(get("controller", "arsmc", "theta", key), default[1]),
                pick(get("controller", "arsmc", "psi", key), default[2]))

    r = get("controller", "asmc", "r") or [None, None, None]
    b1 = get("controller", "asmc", "beta1") or [None, None, None]
    b2 = get("controller", "asmc", "beta2") or [None, None, None]
    model_g = get("controller", "model", "gravity")
    return Gains(
        g=pick(model_g if model_g is not None else get("vehicle", "gravity"), pv.GRAVITY),
        c1=pick(get("controller", "asmc", "c1"), t2.c1),
        r_x=pick(r[0], t2.r_x), r_y=pick(r[1], t2.r_y), r_z=pick(r[2], t2.r_z),
        beta_z1=pick(b1[2], t2.beta_z1), beta_z2=pick(b2[2], t2.beta_z2),
        lambda_psi=pick(get("controller", "arsmc", "psi", "lam"), t2.lambda_psi),
        alpha_psi=pick(get("controller", "arsmc", "psi", "alpha"), t2.alpha_psi),
        beta_psi=pick(get("controller", "arsmc", "psi", "beta"), t2.beta_psi),
        omega_psi=pick(get("controller", "arsmc", "psi", "omega"), t2.omega_psi),
        source=source or "Table 2 of the paper (no scenario found)",
        eta0=axes("eta0", (0.5, 0.5, 0.1)),
        k1=axes("k1", (0.5, 0.5, 0.5)),
        k2=axes("k2", (0.5, 0.5, 0.5)),
    )


# --------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------


def _header(variant: str, cases: Sequence[int], runs: Mapping[int, Mapping[str, Run]]) -> list[str]:
    seen = sorted({str(r.metrics.get("variant")) for rs in runs.values() for r in rs.values()
                   if r.metrics.get("variant") is not None})
    lines = [
        f"# Reproduction report: variant `{variant}`",
        "",
        "Paper: *ASMC and ARSMC Cascaded Controller Design for QUAVs With Time-Varying Load and "
        "Unknown Disturbances*, Section IV (Figs. 4-14, Tables 3-4).",
        "",
    ]
    if variant == "as-printed":
        lines.append("**Variant `as-printed`:** every control law exactly as the paper prints it "
                     "(all `quavctl.PrintedForms` switches on; see `docs/paper-errata.md`).")
    else:
        lines.append("**Variant `consistent`:** the control laws in the form that agrees with the paper's own "
                     "proofs (`docs/paper-errata.md`); no printed-form switch is on.")
    if seen and seen != [variant]:
        lines += ["", f"Warning: the runs' metrics.json record the variant(s) {', '.join(seen)}, "
                      f"not `{variant}`."]
    lines += ["", f"Cases: {', '.join(str(c) for c in cases)}. Every 'ours' number below is read or computed "
                  "from this directory's `case<N>/<controller>/metrics.json` and `timeseries.csv`.", ""]
    return lines


def _setup(cases: Sequence[int], runs: Mapping[int, Mapping[str, Run]],
           scen: Mapping[int, tuple[dict[str, Any] | None, str]], gains: Mapping[int, Gains]) -> list[str]:
    lines = ["## Setup", ""]
    rows = []
    for case in cases:
        rs = runs.get(case, {})
        if not rs:
            rows.append([str(case), "not run", "", "", "", ""])
            continue
        first = next(iter(rs.values()))
        m, ts = first.metrics, first.series
        d, _ = scen.get(case, (None, ""))
        dt = m.get("dt", nested_get(d, "sim", "dt") if d else None)
        dur = m.get("duration_s", nested_get(d, "sim", "duration") if d else None)
        dist = m.get("disturbance") or (nested_get(d, "disturbance") if d else None) or {}
        kind = dist.get("kind", "?") if isinstance(dist, Mapping) else "?"
        scale = dist.get("scale", 1.0) if isinstance(dist, Mapping) else 1.0
        amps = []
        for ch, unit in (("x", ""), ("y", ""), ("z", " m/s^2"), ("phi", ""), ("theta", ""), ("psi", " rad/s^2")):
            a = ts.get(f"dist_{ch}")
            if a is not None and a.size:
                amps.append(f"{ch} {num(float(abs(a).max()), 3)}{unit}")
        init = (f"p(0) = ({num(ts['x'][0], 3)}, {num(ts['y'][0], 3)}, {num(ts['z'][0], 3)}) m, "
                f"v(0) = ({num(ts['vx'][0], 3)}, {num(ts['vy'][0], 3)}, {num(ts['vz'][0], 3)}) m/s, "
                f"(phi, theta, psi)(0) = ({num(ts['phi'][0], 3)}, {num(ts['theta'][0], 3)}, {num(ts['psi'][0], 3)}) rad; "
                f"reference velocity at t = 0: ({num(ts['vx_d'][0], 3)}, {num(ts['vy_d'][0], 3)}, "
                f"{num(ts['vz_d'][0], 3)}) m/s; m_hat(0) = {num(ts['m_hat'][0], 3)} kg")
        steps = [f"step {num(s.m_before, 3)} -> {num(s.m_after, 3)} kg at {num(s.t, 4)} s" for s in mass_steps(ts)]
        ramps = [f"ramp {num(r.m_dot, 3)} kg/s over {num(r.t0, 3)}-{num(r.t1, 3)} s" for r in mass_ramps(ts)]
        ctl = ", ".join(f"`{c}` ({pv.controller_label(c)})" for c in rs)
        rows.append([
            str(case),
            f"dt = {num(dt)} s, {num(dur)} s flight",
            f"`{kind}` x {num(scale, 3)}; max |Delta|: " + ", ".join(amps),
            init,
            "; ".join(steps + ramps) or "constant",
            ctl,
        ])
    lines += _table(["Case", "Step", "Disturbance", "Initial state (recorded)", "Mass (recorded)", "Controllers"],
                    rows)
    lines.append("")
    for case in cases:
        g = gains.get(case)
        if g is None:
            continue
        lines.append(f"Case {case} gains used by the explanations (from {g.source}): c1 = {num(g.c1)}, "
                     f"r = ({num(g.r_x)}, {num(g.r_y)}, {num(g.r_z)}), beta_z1 = {num(g.beta_z1)}, "
                     f"beta_z2 = {num(g.beta_z2)}, psi: lambda = {num(g.lambda_psi)}, alpha = {num(g.alpha_psi)}, "
                     f"beta = {num(g.beta_psi)}, omega = {num(g.omega_psi)}; g = {num(g.g)} m/s^2.")
        lines.append("")
    lines += ["The paper gives no initial state, no initial estimates, no disturbance signals (Fig. 3 is missing) "
              "and neither laws nor gains of its comparison controllers 1 and 2; the values above are the "
              "project's choices (`docs/scenarios.md`).", ""]
    return lines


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
    from .metrics import bang_bang_rise_time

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


# --- explanations -----------------------------------------------------------------------


def _explain_table3(runs: Mapping[str, Run]) -> list[str]:
    lines = ["### Table 3", ""]
    rows = []
    ref_any = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        t3 = table3_measure(r.series)
        ref_any = ref_any or t3
        p = pv.TABLE3[c]
        rows.append([pv.controller_label(c), "paper Table 3", fixed(p.x_bar, 4), fixed(p.y_bar, 4), fixed(p.z_bar, 3)])
        rows.append(["", "reference (54): mean |x_d|, |y_d|, |z_d|", *(num(v) for v in t3.mean_abs_ref)])
        rows.append(["", "ours: mean |x|, |y|, |z|", *(num(v) for v in t3.mean_abs_pos)])
        rows.append(["", "ours: mean |e_x|, |e_y|, |e_z|", *(num(v) for v in t3.mean_abs_err)])
    if ref_any is None:
        return []
    p3 = pv.TABLE3["asmc-arsmc"]
    r3 = runs.get("asmc-arsmc")
    t3 = table3_measure(r3.series) if r3 is not None else ref_any
    dev_ref = max(abs(a - b) for a, b in zip(t3.mean_abs_ref, p3.as_tuple(), strict=True))
    ratio_z = p3.z_bar / t3.mean_abs_err[2] if t3.mean_abs_err[2] > 0 else math.inf
    lines += [
        "Table 3 is titled \"mean absolute errors\", but its numbers are the mean |x|, |y|, |z| of the "
        f"trajectory itself. Over the recorded {num(t3.t0, 3)}-{num(t3.t1, 3)} s, the reference of eq. (54), "
        f"read from the CSV's x_d, y_d, z_d, has mean |x_d|, |y_d|, |z_d| = {num(t3.mean_abs_ref[0])}, "
        f"{num(t3.mean_abs_ref[1])}, {num(t3.mean_abs_ref[2])} m: within {num(dev_ref, 2)} m of the paper's "
        f"controller-3 row ({fixed(p3.x_bar, 4)}, {fixed(p3.y_bar, 4)}, {fixed(p3.z_bar, 3)}). "
        f"Our controller 3 flies mean |x|, |y|, |z| = {num(t3.mean_abs_pos[0])}, {num(t3.mean_abs_pos[1])}, "
        f"{num(t3.mean_abs_pos[2])} m, while its mean absolute errors are {num(t3.mean_abs_err[0])}, "
        f"{num(t3.mean_abs_err[1])}, {num(t3.mean_abs_err[2])} m (the paper's z_bar is {num(ratio_z, 3)} times "
        "our mean |e_z|). A mean z *error* of 7.5 m would mean the vehicle never left the ground while the "
        "reference climbed 15 m. We therefore compare the paper's column with our mean |position|.",
        "",
        *_table(["Controller", "Quantity", "x [m]", "y [m]", "z [m]"], rows),
        "",
    ]
    return lines


def _explain_z_floor(run: Run, gains: Gains) -> list[str]:
    zf = z_ramp_floor(run.series, gains)
    if zf is None:
        return []
    g, bz2, rz = gains.g, gains.beta_z2, gains.r_z
    need = abs(zf.ramp.m_dot) / (g * pv.CASE1_MAX_POS_ERR_M)
    w0, w1 = zf.window
    return [
        "### z error floor",
        "",
        f"Case 1's recorded mass falls at m' = {num(zf.ramp.m_dot)} kg/s over {num(zf.ramp.t0, 3)}-"
        f"{num(zf.ramp.t1, 3)} s (least-squares slope of the CSV's m). The mass law (38), "
        "m_hat' = -beta_z2 s_z Ubar_a with Ubar_a ~ g, makes m_hat follow only if "
        f"s_z ~ |m'| / (beta_z2 g) = {num(zf.s_z_pred)} m/s; on the surface s_z = e_z' + r_z e_z this drives "
        f"e_z towards **|m'| / (beta_z2 g r_z) = {num(abs(zf.ramp.m_dot))} / ({num(bz2)} * {num(g)} * {num(rz)}) = "
        f"{num(zf.floor_pred)} m**. The disturbance estimate (Delta_hat_z' = beta_z1 s_z) moves the same thrust, "
        f"which refines this to s_z = |m'| g / (beta_z2 g^2 + beta_z1) = {num(zf.s_z_pred_refined)} m/s and a floor "
        f"of {num(zf.floor_pred_refined)} m, approached with the time constant 1/r_z = {num(1 / rz)} s: by the end "
        f"of the ramp e_z should be ~{num(zf.e_z_end_pred)} m.",
        "",
        *_table(["Quantity", "Predicted", "Measured"], [
            [f"s_z, mean over {num(w0)}-{num(w1)} s [m/s]", f"{num(zf.s_z_pred)} (refined {num(zf.s_z_pred_refined)})",
             num(zf.s_z_mean)],
            ["level e_z is driven to, s_z / r_z [m]", f"{num(zf.floor_pred)} (refined {num(zf.floor_pred_refined)})",
             num(zf.floor_from_s_z)],
            [f"e_z, mean over {num(w0)}-{num(w1)} s [m]", "rising towards the floor", num(zf.e_z_mean)],
            ["e_z, last second of the ramp [m]", num(zf.e_z_end_pred), num(zf.e_z_end)],
            ["max abs e_z on the ramp [m]", f"paper: {num(pv.CASE1_MAX_POS_ERR_M)}", num(zf.max_abs_e_z_ramp)],
        ]),
        "",
        f"The paper's 0.02 m is out of reach with Table 2's gains whatever the disturbance: it needs "
        f"r_z beta_z2 >= |m'| / (g * 0.02 m) = {num(need, 3)}, against {num(rz * bz2, 3)} here.",
        "",
    ]


def _explain_drops(run: Run, gains: Gains) -> list[str]:
    drops = z_drops(run.series, gains)
    if not drops:
        return []
    rec = {round(r.step.t, 6): r for r in mass_recoveries(run.series)}
    rows = []
    for d in drops:
        r = rec.get(round(d.step.t, 6))
        rows.append([
            f"{num(d.step.t, 4)} s: {num(d.step.m_before, 3)} -> {num(d.step.m_after, 3)} kg",
            f"{num(d.rise_pred)} (refined {num(d.rise_pred_refined)})",
            num(d.int_s_z),
            num(d.e_z_before),
            f"{num(d.e_z_peak)} at {num(d.t_peak, 4)} s",
            num(d.rise),
            num(d.max_abs_e_z),
            num(d.dm_hat),
            num(d.ubar_weighted),
            "n/a" if r is None else f"{num(r.max_abs_err, 3)} kg; within {num(100 * r.frac, 2)} % of the drop after "
            + ("n/a" if r.recovery_time is None else f"{num(r.recovery_time, 3)} s"),
        ])
    d0 = drops[0]
    worst = max(drops, key=lambda d: d.int_s_z)
    why = ""
    if math.isfinite(worst.ubar_weighted) and worst.int_s_z > 1.1 * worst.rise_pred:
        law = abs(worst.dm_hat) / (gains.beta_z2 * worst.ubar_weighted)
        zetas = ", ".join(f"{num(d.zeta_pred, 2)} after the {num(d.step.t, 4)} s drop ({num(d.step.m_after, 3)} kg)"
                          for d in drops)
        why = ("The small-signal prediction takes Ubar_a = g and an m_hat that moves by exactly |Delta m|. After the "
               f"{num(worst.step.t, 4)} s drop neither holds. m_hat started {num(worst.m_hat_err_before, 3)} kg from m "
               f"and ended the window {num(worst.m_hat_err_after, 3)} kg from it, so it moved {num(worst.dm_hat)} kg "
               f"for a {num(worst.step.dm, 3)} kg drop. And Ubar_a = g + zdd_d - r_z e_z' - c1 s_z falls below g while "
               f"s_z is large (s_z-weighted mean {num(worst.ubar_weighted)} m/s^2): the lighter the vehicle, the less "
               "damped the adaptation loop m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0, with damping ratio "
               f"c1 sqrt(m) / (2 sqrt(beta_z2 g^2 + beta_z1)) = {zetas}, and the higher s_z peaks. With these "
               f"measured values the mass law gives int s_z dt = |Delta m_hat| / (beta_z2 Ubar_a) = {num(law)} m, as "
               f"measured ({num(worst.int_s_z)} m).")
    return [
        "### Mass drops",
        "",
        f"A drop of |Delta m| must move m_hat by the same amount: |Delta m| = beta_z2 g int s_z dt, so "
        f"int s_z dt = |Delta m| / (beta_z2 g) = {num(d0.rise_pred)} m for {num(abs(d0.step.dm), 3)} kg. The "
        "adaptation loop m s'' + m c1 s' + (beta_z2 g^2 + beta_z1) s = 0 settles in about 8 / c1 = "
        f"{num(d0.settle_pred, 3)} s, much faster than 1/r_z = {num(1 / gains.r_z)} s, so e_z rises by about that much before decaying: a 0.5 kg drop adds about "
        f"{num(d0.rise_pred)} m of z error (refined with beta_z1: {num(d0.rise_pred_refined)} m). The paper "
        f"reports {num(pv.CASE2_MAX_Z_ERR_M)} m. Measured over the 3 s after each drop:",
        "",
        *_table(["Drop", "Predicted rise [m]", "int s_z dt [m]", "e_z before [m]", "e_z peak [m]",
                 "Measured rise [m]", "max abs e_z [m]", "m_hat change [kg]", "s_z-weighted Ubar_a [m/s^2]",
                 "mass-estimate error"], rows),
        "",
        *([why.strip(), ""] if why else []),
    ]


def _explain_yaw(runs: Mapping[str, Run], gains: Gains, case: int) -> list[str]:
    r3 = runs.get("asmc-arsmc")
    if r3 is None:
        return []
    paper_t = pv.TABLE4["asmc-arsmc"].t_psi
    y = yaw_rise(r3.series, gains, paper_t)
    rows = []
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        yc = yaw_rise(r.series, gains, paper_t)
        rows.append([pv.controller_label(c), fixed(pv.TABLE4[c].t_psi, 2), num(yc.rise_time), num(yc.t_90),
                     num(_fnum(r.metrics.get("psi_rise_time_s")))])
    return [
        "### Yaw rise time",
        "",
        ("" if case == 3 else f"Table 4 is for case 3, which was not run; case {case} has the same psi_d and psi "
         "gains. ") +
        f"In case {case}, psi_d = pi/6 and the vehicle starts at psi = {num(r3.series['psi'][0], 3)}, so "
        f"eps_psi(0) = {num(y.eps0)} rad (the CSV's eps_psi at t = 0). Eq. (13) makes s_psi(0) = 0; on the ideal "
        "sliding surface eps' = -omega sig^beta(eps), which reaches zero at eq. (16) "
        f"**t_eps = |eps0|^(1-beta) / (omega (1-beta)) = {num(y.t_eps_pred)} s** with beta_psi = "
        f"{num(gains.beta_psi)}, omega_psi = {num(gains.omega_psi)}; e_psi follows eps through the NTSM surface "
        f"(corrected eq. (10) from e0 = eps0: {num(y.t_e_pred)} s), so the yaw cannot settle faster. Measured "
        f"10-90 % rise time of controller 3: **{num(y.rise_time)} s** (psi reaches 90 % of the step at "
        f"{num(y.t_90)} s; yaw error at 5 s: {num(y.psi_err_at_5s_deg, 3)} deg). The paper's {fixed(paper_t, 2)} s "
        f"would need omega_psi ~ {num(y.omega_for_paper, 3)} by eq. (16) (with beta_psi = {num(gains.beta_psi)}), "
        f"{num(y.omega_for_paper / gains.omega_psi, 3)} times Table 2's value: Table 4's t_psi is inconsistent "
        "with (13) and (16) under Table 2's psi gains. Controllers 1 and 2 use the project's own SMC/BSMC gains "
        "(the paper gives none), so their rise times are not comparable with the paper's.",
        "",
        *_table(["Controller", "Paper t_psi [s]", "Ours, 10-90 % from the CSV [s]", "Ours, 90 % reached at [s]",
                 "metrics.json psi_rise_time_s [s]"], rows),
        "",
    ]


def _explain_xy(run: Run, gains: Gains) -> list[str]:
    rows = []
    pulls = [surface_pull(run.series, a, r) for a, r in (("x", gains.r_x), ("y", gains.r_y), ("z", gains.r_z))]
    for p in pulls:
        if p is None:
            continue
        rows.append([p.axis, num(p.r), num(p.tau), f"{num(100 * p.pull_fraction_pred, 3)} %", num(p.max_abs_err),
                     num(p.max_abs_pull), num(p.max_abs_int_s)])
    if not rows:
        return []
    px = pulls[0]
    assert px is not None
    return [
        "### x and y time constant",
        "",
        f"On the surfaces (36), e' = -r e + s. With r_x = r_y = {num(gains.r_x)} 1/s the surface pulls an x or y "
        f"error back with the time constant **1/r = {num(px.tau)} s**: over {num(px.t0, 3)}-{num(px.t1, 3)} s it can "
        f"remove at most 1 - exp(-r T) = {num(100 * px.pull_fraction_pred, 3)} % of an error, so e_x is essentially "
        "the running integral of s_x (the velocity-level residual that disturbances and adaptation leave). "
        "Measured from the CSV, e(t) - e(t0) = int s dt - r int e dt splits into the two columns on the right: "
        f"the surface term moved e_x by at most {num(px.max_abs_pull)} m, while int s_x dt reached "
        f"{num(px.max_abs_int_s)} m and |e_x| {num(px.max_abs_err)} m (z, with r_z = {num(gains.r_z)}, for contrast).",
        "",
        *_table(["Axis", "r [1/s]", "1/r [s]", "removable share after t0", "max abs e [m]",
                 "max abs r int e dt [m]", "max abs int s dt [m]"], rows),
        "",
    ]


def _explain_attitude(run: Run, case: int, gains: Gains) -> list[str]:
    splits: list[AttitudeSplit] = [s for s in (attitude_split(run.series, a) for a in ("phi", "theta", "psi"))
                                   if s is not None]
    if not splits:
        return []
    rows = [[s.axis, num(s.max_err_cmd_deg), num(s.max_err_ref_deg), num(s.max_td_lag_deg),
             num(s.max_cmd_rate_deg_s), num(s.max_dist, 3)] for s in splits]
    late = run.metrics.get("max_abs_att_err_25_30s_deg") or {}
    y = yaw_rise(run.series, gains, pv.TABLE4["asmc-arsmc"].t_psi)
    by = {s.axis: s for s in splits}
    pt = [by[a] for a in ("phi", "theta") if a in by]
    worst = max(pt, key=lambda s: s.max_err_cmd_deg) if pt else None
    text = [f"The paper claims 0.03 deg once the vehicle tracks (case {case}). Measured after 5 s:"]
    if worst is not None:
        ax_i = ("phi", "theta", "psi").index(worst.axis)
        flight_s = float(run.series.t[-1] - run.series.t[0])
        share = "the attitude law's own error" if worst.max_err_ref_deg >= worst.max_td_lag_deg else "the TD's lag"
        text.append(
            f"the largest roll/pitch error against the commanded angle is {num(worst.max_err_cmd_deg)} deg "
            f"({worst.axis}), {num(worst.max_err_cmd_deg / pv.CASE1_MAX_ATT_ERR_DEG, 3)} times the claim. It splits "
            f"into the attitude law's error against the TD output it tracks ({num(worst.max_err_ref_deg)} deg) and the "
            f"TD's lag behind the command ({num(worst.max_td_lag_deg)} deg); the larger part is {share}. "
            f"The commanded {worst.axis} moves at up to {num(worst.max_cmd_rate_deg_s, 3)} deg/s and the "
            f"{worst.axis} disturbance reaches {num(worst.max_dist, 3)} rad/s^2. The proof (25)-(27) rests on Lemma 1, "
            "b_hat >= b: the adaptive bound b0_hat + b1_hat |e| + b2_hat |e_dot| of (19) must dominate |Delta|. "
            f"Measured, it reaches only {num(worst.bound_max, 3)} rad/s^2 ({worst.axis}; "
            f"{num(worst.bound_end, 3)} at the end): b0_hat grows at {num(worst.b0_rate, 3)} rad/s^3 on average, "
            f"as eq. (20) b0_hat' = eta0 |s| predicts with eta0 = {num(gains.eta0[ax_i])} and the measured mean "
            f"|s_{worst.axis}| = {num(worst.mean_abs_s, 3)} ({num(gains.eta0[ax_i] * worst.mean_abs_s, 3)} rad/s^3). "
            f"Reaching the disturbance's {num(worst.max_dist, 3)} rad/s^2 would take "
            f"~{num(worst.max_dist / worst.b0_rate, 3)} s at that rate"
            + (f", beyond the {num(flight_s, 3)} s flight" if worst.max_dist / worst.b0_rate > flight_s else "")
            + ". Until then the disturbance is opposed only by the reaching terms k1 s + k2 sig^nu(s) "
            f"(k1 = {num(gains.k1[ax_i])}, k2 = {num(gains.k2[ax_i])}), which leave the "
            f"{num(worst.max_err_ref_deg)} deg measured against the TD output."
            if math.isfinite(worst.b0_rate) and worst.b0_rate > 0 else
            f"{worst.axis} disturbance reaches {num(worst.max_dist, 3)} rad/s^2.")
    if "psi" in by:
        text.append(
            f"The yaw error after 5 s is {num(by['psi'].max_err_cmd_deg)} deg; eq. (16) gives t_eps = "
            f"{num(y.t_eps_pred)} s" + (" > 5 s: the yaw is still converging (see [Yaw rise time](#yaw-rise-time))"
                                        if y.t_eps_pred > 5.0 else "")
            + f". Over 25-30 s the errors are phi {num(late.get('phi'))}, theta {num(late.get('theta'))}, "
            f"psi {num(late.get('psi'))} deg (metrics.json).")
    return ["### Attitude error", "", " ".join(text), "",
            *_table(["Axis", "max abs (angle - command) [deg]", "max abs (angle - TD output) [deg]",
                     "max abs (TD output - command) [deg]", "max abs command rate [deg/s]",
                     "max abs disturbance [rad/s^2]"], rows), ""]


def _explain_case3_attitude(runs: Mapping[str, Run], scen: Mapping[str, Any] | None) -> list[str]:
    if len(runs) < 2:
        return []
    rows = []
    best: tuple[float, str] | None = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        a5 = r.metrics.get("max_abs_att_err_after_5s_deg") or {}
        a25 = r.metrics.get("max_abs_att_err_25_30s_deg") or {}
        pt = _max_of(a5, ("phi", "theta"))
        if pt is not None and (best is None or pt < best[0]):
            best = (pt, c)
        sp = attitude_split(r.series, "phi")
        if c == "asmc-arsmc":
            rej = f"adaptive bound of (19), measured max {num(sp.bound_max, 3) if sp else 'n/a'}"
        else:
            eta = nested_get(scen, "controller", "smc" if c == "asmc-smc" else "bsmc", "eta") if scen else None
            rej = f"fixed switching gain eta = {num(eta[0]) if isinstance(eta, list) and eta else 'n/a'}"
        rows.append([pv.controller_label(c), num(a5.get("phi")), num(a5.get("theta")), num(a25.get("phi")),
                     num(a25.get("theta")), f"{rej}; max abs Delta_phi {num(sp.max_dist, 3) if sp else 'n/a'}"])
    if best is None:
        return []
    verdict = ("As the paper claims, controller 3 has the smallest roll/pitch errors." if best[1] == "asmc-arsmc" else
               f"Contrary to the paper's claim that controller 3 tracks the angles best, the smallest roll/pitch error "
               f"after 5 s is {pv.controller_label(best[1])}'s ({num(best[0])} deg).")
    return [
        "### Case 3 attitude comparison",
        "",
        f"{verdict} Our comparison controllers reject the disturbance with a fixed switching gain larger than "
        "|Delta| (the project's choice: the paper gives their laws and gains nowhere), whereas the ARSMC's adaptive "
        "bound starts at zero and stays below |Delta| for the whole flight (see [Attitude error](#attitude-error)); "
        "the price of the fixed gain is a torque that chatters at the control rate (see [Chattering](#chattering)).",
        "",
        *_table(["Controller", "max abs phi err after 5 s [deg]", "max abs theta err after 5 s [deg]",
                 "max abs phi err 25-30 s [deg]", "max abs theta err 25-30 s [deg]",
                 "disturbance rejection [rad/s^2]"], rows),
        "",
    ]


def _explain_chatter(runs: Sequence[tuple[int, Run]]) -> list[str]:
    rows = []
    notes = []
    for case, r in runs:
        ch = chatter(r.series)
        if ch is None:
            continue
        flags = ", ".join(f"{k} {num(100 * v, 3)} %" for k, v in ch.flag_share.items()) or "none"
        rows.append([str(case), pv.controller_label(r.controller), *(num(v, 3) for v in ch.roughness),
                     *(num(v, 3) for v in ch.rms), flags])
        limits = [k for k in ch.flag_share if k.endswith("limited") or k in ("adaptive estimate clamped",
                                                                                "motor saturated", "U_z guard")]
        if limits:
            notes.append(f"case {case} `{r.controller}`: " + ", ".join(limits))
    if not rows:
        return []
    rough_list = []
    for case, r in runs:
        ch = chatter(r.series)
        if ch is None:
            continue
        bad = [u for u, v in zip(("U2", "U3", "U4"), ch.roughness, strict=True) if v > 0.5]
        smooth = [u for u, v in zip(("U2", "U3", "U4"), ch.roughness, strict=True) if v < 0.2]
        part = f"case {case} {pv.controller_label(r.controller)}: "
        part += ("chatters in " + ", ".join(bad) if bad else "no chattering torque")
        part += ("; smooth " + ", ".join(smooth)) if smooth else ""
        rough_list.append(part)
    verdict = "Measured: " + "; ".join(rough_list) + " (roughness > 0.5 counts as chattering, < 0.2 as smooth)."
    lim = ("Actuator, tilt and adaptation limits were active in: " + "; ".join(notes) + "." if notes else
           "No actuator, tilt, adaptation or U_z limit was active in any of these flights, so the limits of the "
           "library do not shape these results.")
    return [
        "### Chattering",
        "",
        "The paper says the integral surface decreases the chattering. Roughness below is rms(sample-to-sample "
        "change) / standard deviation of each torque over t >= 10 s on the 1 ms recording: near 0 for a smooth "
        "torque, about 1.4 for a sign that flips every sample. " + verdict + " A discontinuous sign(s) term that "
        "switches at the control rate is what holds an SMC's angle error at hundredths of a degree in an ideal "
        "simulation; on a vehicle it would excite the motors. " + lim,
        "",
        *_table(["Case", "Controller", "U2 roughness", "U3 roughness", "U4 roughness", "U2 std [N m]",
                 "U3 std [N m]", "U4 std [N m]", "flags raised (share of samples)"], rows),
        "",
    ]


def _explain_mass(runs1: Run | None, runs2: Run | None, gains: Gains) -> list[str]:
    lines = ["### Mass estimate", ""]
    if runs1 is not None:
        me = mass_estimate(runs1.series, gains.g)
        if me is not None:
            lines.append(
                f"Case 1: max |m_hat - m| after 5 s = **{num(me.max_abs_err)} kg** at t = {num(me.t_max, 4)} s "
                f"(paper: < {num(pv.CASE1_MASS_ERR_BOUND_KG)} kg; mean m_hat - m after 5 s = {num(me.mean_err, 3)} kg). "
                "m_hat and Delta_hat_z enter the thrust only as m_hat Ubar_a - Delta_hat_z (regressor ~ (g, -1)), so "
                "they are not separately identifiable: part of the mass change and of the z disturbance "
                "(which is also a force m Delta_z) is carried by Delta_hat_z. The thrust-equivalent estimate "
                f"m_hat - Delta_hat_z / g misses m by at most {num(me.max_abs_err_equiv)} kg after 5 s. Over the "
                f"whole flight the largest error is {num(me.max_abs_err_all)} kg at t = {num(me.t_max_all, 3)} s.")
            lines.append("")
    if runs2 is not None:
        recs = mass_recoveries(runs2.series)
        if recs:
            parts = [f"at {num(r.step.t, 4)} s the error is {num(r.max_abs_err, 3)} kg (the drop itself is "
                     f"{num(abs(r.step.dm), 3)} kg: an estimate cannot jump), back within {num(100 * r.frac, 2)} % of "
                     "the drop after " + ("n/a" if r.recovery_time is None else f"{num(r.recovery_time, 3)} s")
                     for r in recs]
            lines.append("Case 2 (Fig. 11: \"a serious estimating error at the dropping time\"): " + "; ".join(parts)
                         + ".")
            lines.append("")
    return lines if len(lines) > 2 else []


def _explain_tilt(runs: Mapping[str, Run], gains: Gains) -> list[str]:
    rows = []
    first = None
    for c in pv.CONTROLLERS:
        r = runs.get(c)
        if r is None:
            continue
        p = pv.TABLE4[c]
        for axis, pmax, pmin in (("theta", p.theta_max, p.theta_min), ("phi", p.phi_max, p.phi_min)):
            ex = angle_extremes(r.series, axis, gains.g)
            first = first or ex
            rows.append([pv.controller_label(c), axis, f"{fixed(pmax, 4)} / {fixed(pmin, 4)}",
                         f"{num(ex.max)} at {num(ex.t_max, 3)} s / {num(ex.min)} at {num(ex.t_min, 3)} s",
                         f"{num(ex.cmd_max)} / {num(ex.cmd_min)}; max abs {num(ex.cmd_absmax)} at "
                         f"{num(ex.t_cmd_absmax, 3)} s", num(ex.max_first_2s), num(ex.max_after_2s)])
            if c == "asmc-arsmc" and axis == "theta":
                first = ex
    if first is None:
        return []
    any_run = next(iter(runs.values())).series
    ours_max = max(max(abs(angle_extremes(r.series, a, gains.g).max), abs(angle_extremes(r.series, a, gains.g).min))
                   for r in runs.values() for a in ("theta", "phi"))
    paper_abs = [abs(v) for row in pv.TABLE4.values() for v in (row.theta_max, row.theta_min, row.phi_max, row.phi_min)]
    paper_lo, paper_hi = min(paper_abs), max(paper_abs)
    v0 = (float(any_run["vx_d"][0]), float(any_run["vy_d"][0]), float(any_run["vz_d"][0]))
    return [
        "### Table 4 tilt extremes",
        "",
        f"The reference (54) itself needs at most atan(max |a_d,xy| / g) = {num(first.ref_tilt, 3)} rad of tilt. "
        f"The vehicle starts at rest while (54) moves at ({num(v0[0], 3)}, {num(v0[1], 3)}, {num(v0[2], 3)}) m/s: "
        f"at the start the position loop commands up to {num(first.cmd_absmax, 3)} rad of pitch (controller 3, "
        f"t = {num(first.t_cmd_absmax, 3)} s), but the command falls back within a second and the pitch reaches only "
        f"{num(first.max_first_2s, 3)} rad in the first 2 s; afterwards the disturbance and the mass events keep "
        f"|theta| below {num(first.max_after_2s, 3)} rad. Our largest |theta| or |phi| over the three controllers "
        f"is {num(ours_max, 3)} rad, where the paper reports {num(paper_lo, 3)}-{num(paper_hi, 3)} rad "
        f"({num(math.degrees(paper_lo), 2)}-{num(math.degrees(paper_hi), 2)} deg) for a reference that needs "
        f"{num(first.ref_tilt, 3)} rad; such excursions need a start far from the reference or a much rougher "
        "transient than ours. The paper gives "
        "neither its initial state nor its comparison controllers' laws and gains, so controllers 1 and 2 here "
        "are the project's SMC/BSMC, not the paper's.",
        "",
        *_table(["Controller", "Angle", "Paper max / min [rad]", "Ours max / min [rad]",
                 "Ours commanded [rad]", "Ours max abs, 0-2 s [rad]", "Ours max abs after 2 s [rad]"], rows),
        "",
    ]


def _explain_return(run: Run) -> list[str]:
    d, d_ref = distance_start_to_end(run.series)
    return [
        "### Case 1 end point",
        "",
        "The paper says the vehicle returns to its starting point over 25-30 s; trajectory (50) does not: "
        f"|p_d(t_end) - p_d(0)| = {num(d_ref, 3)} m, and our vehicle ends {num(d, 3)} m from where it started.",
        "",
    ]


# --- divergence ---------------------------------------------------------------------------


def _divergence(variant: str, runs: Mapping[int, Mapping[str, Run]], attribution: bool | None,
                dt: float) -> list[str]:
    lines = ["## Divergence", ""]
    diverged = [(case, c, r) for case, rs in runs.items() for c, r in rs.items() if r.diverged]
    if not diverged:
        lines.append("No run diverged: every flight stayed within the divergence limits for its whole duration.")
    else:
        rows = []
        for case, c, r in diverged:
            t_div = r.divergence_time
            rows.append([str(case), f"`{c}`", f"diverged at t = {num(t_div)} s" if t_div is not None else "diverged",
                         str(r.metrics.get("divergence_reason") or "n/a")])
        lines += [f"{len(diverged)} run(s) diverged; each is plotted up to the divergence and its metrics cover "
                  "only the recorded part.", "", *_table(["Case", "Controller", "When", "Reason"], rows)]
    lines.append("")
    do_attr = (variant == "as-printed") if attribution is None else attribution
    if not do_attr:
        return lines
    try:
        from .attribution import attribute_printed_forms

        att = attribute_printed_forms(dt=dt, duration=3.0)
    except Exception as exc:  # noqa: BLE001 - the report is still useful without it
        lines += [f"Printed-form attribution flights were not run: {type(exc).__name__}: {exc}", ""]
        return lines
    lines += _attribution_section(att)
    return lines


def _attribution_section(att: Attribution) -> list[str]:
    dur = num(att.duration)

    def row(label: str, f: FormFlight) -> list[str]:
        return [label, "yes" if f.diverged else "no", num(f.divergence_time) if f.diverged else "-",
                f.reason or "-", num(f.max_tilt_deg, 3), num(f.max_pos_err_m, 3)]

    head = ["Printed forms on", "Diverges", "At t [s]", "Reason", "max tilt [deg]", "max position error [m]"]
    rows = [row(f"`{f.switch}` alone", f) for f in att.singles]
    rows += [row("all (as printed)", att.all_on), row("none (consistent)", att.none_on)]
    loo_rows = [row(f"all but `{f.switch}`", f) for f in att.leave_one_out]
    bad = att.diverging_singles
    saved = [f for f in att.leave_one_out if not f.diverged]
    pairs = att.diverging_pairs
    summary = []
    if bad:
        summary.append("Alone, " + ", ".join(f"`{f.switch}` (at t = {num(f.divergence_time)} s)" for f in bad)
                       + f" diverge{'s' if len(bad) == 1 else ''} within {dur} s; every other printed form alone "
                       f"stays within the limits for {dur} s.")
    else:
        summary.append(f"No printed form alone diverges within {dur} s.")
    if att.all_on.diverged:
        summary.append(f"With every printed form on the flight diverges at t = {num(att.all_on.divergence_time)} s.")
    if saved:
        summary.append("Switching off " + " or ".join(f"`{f.switch}`" for f in saved)
                       + " alone is enough to keep the as-printed controller within the limits.")
    else:
        summary.append("Switching off any single printed form is not enough: every 'all but one' flight still "
                       "diverges, so more than one printed form diverges on its own or in combination.")
    if pairs:
        summary.append("Among the forms that are harmless alone, these pairs diverge together: "
                       + ", ".join(f"`{f.switch}` (at t = {num(f.divergence_time)} s, {f.reason})" for f in pairs)
                       + ".")
    elif att.pairs:
        summary.append(f"No pair of the forms that are harmless alone diverges within {dur} s "
                       f"({len(att.pairs)} pairs flown).")
    for f in att.fixes:
        off = " and ".join(f"`{n}`" for n in f.switch.split(" + "))
        summary.append(f"Every printed form except {off}: " + (
            f"still diverges at t = {num(f.divergence_time)} s ({f.reason})." if f.diverged else
            f"stays within the limits for {dur} s (max tilt {num(f.max_tilt_deg, 3)} deg, max position error "
            f"{num(f.max_pos_err_m, 3)} m)."))
    if any(not f.diverged for f in att.fixes):
        causes = [f"`{f.switch}`" for f in bad] + [f"the pair `{f.switch}`" for f in pairs]
        summary.append(f"The as-printed divergence within {dur} s therefore comes from " + " and from ".join(causes)
                       + f"; the remaining printed forms, even all together, stay within the limits for {dur} s "
                       "(they change the tracking, see the max tilt and position error columns).")
    return [
        "### Which printed forms cause it",
        "",
        f"Case 1, controller 3, {dur} s flights at dt = {num(att.dt)} s, with the consistent controller and only the "
        "listed printed forms switched on (`docs/paper-errata.md` describes each switch).",
        "",
        " ".join(summary),
        "",
        *_table(head, rows),
        "",
        "Every printed form but one:",
        "",
        *_table(head, loo_rows),
        "",
    ]


def _figures(out_dir: Path, cases: Sequence[int]) -> list[str]:
    lines = ["## Figures", ""]
    for case in cases:
        case_dir = out_dir / f"case{case}"
        present = [(f, cap) for f, cap in FIGURES if (case_dir / f).is_file()]
        if not present:
            continue
        lines += [f"### Case {case}", ""]
        for f, cap in present:
            kind = f.removeprefix("fig_").removesuffix(".png")
            n = pv.figure_number(case, kind)
            paper = f" (paper Fig. {n})" if n is not None else ""
            lines += [f"![case {case}: {cap}](case{case}/{f})", "", f"*Case {case}: {cap}{paper}.*", ""]
    if len(lines) == 2:
        lines += ["No figures were found.", ""]
    return lines


# --------------------------------------------------------------------------------------
# Entry point
# --------------------------------------------------------------------------------------


def build_report(out_dir: Path, cases: list[int], variant: str, attribution: bool | None = None,
                 tuned_dir: Path | None = None, gains_note: str | None = None, tuned_label: str | None = None,
                 recorded: Recorded | None = None) -> str:
    """The report text (see module doc); ``attribution`` None = only for the as-printed variant.

    ``tuned_dir``: a folder with ``case<N>/`` flown with tuned gains (a column in the case tables);
    ``gains_note``: say in the header which gains flew when they are not Table 2's;
    ``recorded``: the flights of this process, by folder (the others are read from their files).
    """
    out_dir = Path(out_dir)
    runs: dict[int, dict[str, Run]] = {case: load_case_runs(out_dir, case, recorded) for case in cases}
    scen = {case: load_scenario_dict(out_dir, case) for case in cases}
    gains = {case: gains_from_scenario(*scen[case]) for case in cases}

    lines = _header(variant, cases, runs)
    if gains_note:
        lines += [f"**Gains:** {gains_note} (not the paper's Table 2); the explanations below use the gains "
                  "that flew.", ""]
    tuned_runs: dict[int, dict[str, Run]] = {}
    if tuned_dir is not None:
        tuned_runs = {case: load_case_runs(Path(tuned_dir), case, recorded) for case in cases
                      if (Path(tuned_dir) / f"case{case}").is_dir()}
        if tuned_runs:
            lines += [f"**Tuned gains:** the case 1, case 2 and Table 4 tables add a column for the same cases flown "
                      f"with {tuned_label or 'the tuned preset'} (`{Path(tuned_dir).name}/case<N>/`); every other "
                      "section is about the Table 2 runs.", ""]
    lines += _setup(cases, runs, scen, gains)

    lines += ["## Paper versus ours", ""]
    r1 = runs.get(1, {}).get("asmc-arsmc")
    r2 = runs.get(2, {}).get("asmc-arsmc")
    r3s = runs.get(3, {})
    if r1 is not None:
        lines += _case1_table(r1, tuned_runs.get(1, {}).get("asmc-arsmc"))
    if r2 is not None:
        lines += _case2_table(r2, tuned_runs.get(2, {}).get("asmc-arsmc"))
    if r3s:
        lines += _table3(r3s)
        jz = 8e-3
        if tuned_runs.get(3):
            d3, _ = load_scenario_dict(Path(tuned_dir or out_dir), 3)
            inertia = nested_get(d3, "vehicle", "inertia") if d3 else None
            jz = _fnum(inertia[2]) or jz if isinstance(inertia, list) and len(inertia) == 3 else jz
        lines += _table4(r3s, tuned_runs.get(3) or None, jz)
        lines += _baseline_table(r3s)
    for case in cases:
        if case not in (1, 2, 3) and runs.get(case):
            lines += [f"### Case {case} (user scenario: no paper values)", ""]
            for c, r in runs[case].items():
                pos = r.metrics.get("max_abs_pos_err_after_5s_m") or {}
                lines.append(f"- `{c}`: max position error after 5 s = {num(_max_of(pos, 'xyz'))} m")
            lines.append("")

    lines += ["## Why the numbers differ", "",
              "Each paragraph gives a prediction from the gains that flew and the measurement from the run's "
              "own recorded columns (computed by `quav_harness.reproduce.explanations` when this report was written).", ""]
    ok1 = r1 if r1 is not None and not r1.diverged else None
    ok2 = r2 if r2 is not None and not r2.diverged else None
    ok3 = {c: r for c, r in r3s.items() if not r.diverged}
    skipped: list[tuple[str, list[Run]]] = []
    if r3s:
        lines += _explain_table3(ok3) if ok3 else []
        if len(ok3) < len(r3s):
            skipped.append(("Table 3" if not ok3 else "Table 3, diverged runs",
                            [r for r in r3s.values() if r.diverged]))
    if ok1 is not None:
        lines += _explain_z_floor(ok1, gains[1])
    elif r1 is not None:
        skipped.append(("z error floor", [r1]))
    if ok2 is not None:
        lines += _explain_drops(ok2, gains[2])
    elif r2 is not None:
        skipped.append(("Mass drops", [r2]))
    if "asmc-arsmc" in ok3:
        lines += _explain_yaw(ok3, gains[3], 3)
    elif ok1 is not None and not r3s:
        lines += _explain_yaw({"asmc-arsmc": ok1}, gains[1], 1)
    elif r3s or r1 is not None:
        skipped.append(("Yaw rise time", [r for r in (r3s.get("asmc-arsmc"), r1) if r is not None and r.diverged]))
    if ok1 is not None:
        lines += _explain_xy(ok1, gains[1])
        lines += _explain_attitude(ok1, 1, gains[1])
    elif r1 is not None:
        skipped += [("x and y time constant", [r1]), ("Attitude error", [r1])]
    if ok1 is not None or ok2 is not None:
        g = gains.get(1) or gains.get(2)
        assert g is not None
        lines += _explain_mass(ok1, ok2, g)
    elif r1 is not None or r2 is not None:
        skipped.append(("Mass estimate", [r for r in (r1, r2) if r is not None]))
    if ok3:
        lines += _explain_case3_attitude(ok3, scen.get(3, (None, ""))[0])
        lines += _explain_tilt(ok3, gains[3])
    if len(ok3) < len(r3s):
        skipped.append(("Table 4 tilt extremes" if not ok3 else "Table 4 tilt extremes, diverged runs",
                        [r for r in r3s.values() if r.diverged]))
    flown = [(1, ok1)] if ok1 is not None else []
    flown += [(2, ok2)] if ok2 is not None else []
    flown += [(3, r) for r in ok3.values()]
    lines += _explain_chatter(flown)
    if ok1 is not None:
        lines += _explain_return(ok1)
    for title, rs in skipped:
        who = ", ".join(f"`{r.controller}` (case {r.metrics.get('case', '?')}) at t = {num(r.divergence_time)} s"
                        for r in rs)
        lines += [f"### {title}", "", f"Not evaluated for the run(s) that diverged: {who}; their recordings end "
                  "before the windows this explanation needs. See [Divergence](#divergence).", ""]

    dt = None
    for case_runs in runs.values():
        for r in case_runs.values():
            dt = dt or _fnum(r.metrics.get("dt"))
    lines += _divergence(variant, runs, attribution, dt or 1e-4)
    lines += _figures(out_dir, cases)
    return "\n".join(lines).rstrip() + "\n"


def write_report(out_dir: Path, cases: list[int], variant: str, attribution: bool | None = None,
                 tuned_dir: Path | None = None, gains_note: str | None = None, tuned_label: str | None = None,
                 recorded: Recorded | None = None) -> Path:
    """Write ``out_dir/report.md``; return its path (``tuned_dir``, ``gains_note``, ``recorded``: see build_report)."""
    out_dir = Path(out_dir)
    text = build_report(out_dir, cases, variant, attribution, tuned_dir, gains_note, tuned_label, recorded)
    path = out_dir / REPORT_NAME
    path.write_text(text, encoding="utf-8")
    return path
