"""``report.md``: every number the paper states beside ours, and why they differ.

``write_report(out_dir, cases, variant, recorded=...)`` takes the flights of
``out_dir/case<N>/<controller>/`` from ``recorded`` (the runner's in-memory recordings,
:mod:`quav_harness.flight.series`) or, for a folder flown earlier, from their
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

from collections.abc import Sequence
from pathlib import Path

from . import paper_values as pv
from .report_divergence import _divergence
from quav_harness.common.markdown import sig as num

from .report_format import _fnum, _max_of
from .report_inputs import gains_from_scenario, load_case_runs, load_scenario_dict
from .report_setup import _header, _setup
from .report_tables import _baseline_table, _case1_table, _case2_table, _table3, _table4
from .report_why import (
    _explain_attitude,
    _explain_case3_attitude,
    _explain_chatter,
    _explain_drops,
    _explain_mass,
    _explain_return,
    _explain_table3,
    _explain_tilt,
    _explain_xy,
    _explain_yaw,
    _explain_z_floor,
)
from quav_harness.flight.series import Recorded, Run, nested_get


REPORT_NAME = "report.md"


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
