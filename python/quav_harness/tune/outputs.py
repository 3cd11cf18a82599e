"""What a tuning study writes and prints: best.toml, best.md, trials.csv, summary.json,
pareto.png (:func:`write_outputs`) and the evaluation tables (:func:`evaluation_markdown`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from quav_harness.common.csv_rows import write_csv
from quav_harness.common.jsonio import write_json
from quav_harness.common.markdown import number_text, table
from quav_harness.tune.flights import FlightDiverged, evaluate_gains
from quav_harness.tune.objective import CONSTRAINTS, TERMS, UNITS, Objective, TrialEval
from quav_harness.tune.space import (
    fixed_controller_settings,
    flat_items,
    merge_overlays,
    overlay_from_values,
    preset_toml,
)
from quav_harness.tune.trials import TuneSettings, best_trial, storage_url

__all__ = ['evaluation_markdown', 'write_outputs', 'pareto_front', 'plot_pareto']

# --------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------


def _targets_of(obj: Objective) -> dict[str, float]:
    t = obj.targets
    return {"pos": t.pos_m, "att": t.att_deg, "mass": t.mass_kg, "drop_z": t.drop_z_m_per_kg,
            "yaw_rise": t.yaw_rise_s, "yaw_overshoot": t.yaw_overshoot_deg}


def _limits_of(obj: Objective) -> dict[str, str]:
    c = obj.constraints
    return {"thrust": f"{c.thrust_ratio:g} m0 g", "torque_U2": f"{c.torque_max[0]:g}",
            "torque_U3": f"{c.torque_max[1]:g}", "torque_U4": f"{c.torque_max[2]:g}",
            **{f"chatter_{u}": f"{c.chatter_max_per_s:g}" for u in ("U2", "U3", "U4")},
            "rotor_clip": f"{c.rotor_clip_max:g}",
            "mc_flies": f"{obj.monte_carlo.fly_min:g}",
            "mc_diverges": f"{obj.monte_carlo.diverge_max:g}"}


def evaluation_markdown(ev: TrialEval, objective: Objective, title: str = "") -> str:
    """Tables of one evaluation: each accuracy term and constraint per scenario, against its target."""
    tg = _targets_of(objective)
    lim = _limits_of(objective)
    names = [f.scenario for f in ev.flights]
    lines = [f"### {title}", ""] if title else []
    lines += [f"Objective J = {number_text(ev.objective)}; worst ratio {number_text(ev.worst, '.3g')} ({ev.worst_term}), "
              f"margin {number_text(ev.margin, '+.3f')}; "
              + ("all constraints met" if ev.feasible else
                 f"constraints violated (largest usage {ev.binding_constraint} x{number_text(ev.max_usage, '.3g')})")
              + f"; largest constraint usage {ev.binding_constraint} = {number_text(ev.max_usage, '.3g')}.", ""]
    head = ["Term", "Target"] + names
    rows: list[list[str]] = []
    for k in TERMS:
        row = [f"{k} [{UNITS[k]}]", f"<= {tg[k]:g}" if k in objective.terms else f"({tg[k]:g}, not counted)"]
        for f in ev.flights:
            v = f.values.get(k)
            r = f.ratios.get(k)
            row.append("-" if v is None else number_text(v) + ("" if r is None else (" ok" if r <= 1 else " MISSED")))
        rows.append(row)
    floors = [f.details.get("mass_floor_kg") for f in ev.flights]
    if any(v is not None for v in floors):
        rows.append(["(mass floor m max abs(Delta_z) / g [kg])", "-", *(number_text(v) for v in floors)])
    for k in CONSTRAINTS:
        if k.startswith("mc_") and all(k not in f.constraint_values for f in ev.flights):
            continue  # no Monte Carlo term in this objective
        row = [f"{k} [{UNITS[k]}]", f"{'>=' if k == 'mc_flies' else '<='} {lim[k]}"]
        for f in ev.flights:
            v = f.constraint_values.get(k)
            u = f.usage.get(k)
            row.append(number_text(v) + ("" if u is None else (" ok" if u <= 1 else " VIOLATED")))
        rows.append(row)
    peaks: list[list[float]] = [f.details["peak_torque_incl_start_Nm"] for f in ev.flights
                                if f.details.get("peak_torque_incl_start_Nm") is not None]
    if len(peaks) == len(ev.flights):
        rows.append(["(peak abs U2, U3, U4 including the first 50 ms [N m])", "-",
                     *(", ".join(number_text(v, ".3g") for v in pk) for pk in peaks)])
    lines += table(head, rows)
    lines.append("")
    return "\n".join(lines)


def _trial_rows(study: Any) -> list[dict[str, Any]]:
    from optuna.trial import TrialState

    rows = []
    for tr in study.get_trials(deepcopy=False):
        ua = tr.user_attrs
        row: dict[str, Any] = {"number": tr.number, "state": tr.state.name,
                               "objective": tr.value if tr.state == TrialState.COMPLETE else None,
                               "margin": ua.get("margin"), "worst_term": ua.get("worst_term"),
                               "feasible": ua.get("feasible"), "binding_constraint": ua.get("binding_constraint"),
                               "max_usage": ua.get("max_usage"), "pruned_reason": ua.get("pruned_reason", ""),
                               "duration_s": tr.duration.total_seconds() if tr.duration else None}
        row.update({f"param:{k}": v for k, v in tr.params.items()})
        row.update({k: v for k, v in (ua.get("values") or {}).items()})
        rows.append(row)
    return rows


def _reevaluate(values: Mapping[str, float], settings: TuneSettings) -> TrialEval:
    overlay = overlay_from_values(values, settings.space, settings.scenarios[0].scenario)
    return evaluate_gains(overlay, settings.scenarios, settings.objective, jobs=settings.jobs or os.cpu_count() or 1)


def write_outputs(study: Any, settings: TuneSettings, baseline: Mapping[str, Any] | None, wall_s: float
                  ) -> Path | None:
    """best.toml, best.md, trials.csv, summary.json and pareto.png in settings.out_dir."""
    from optuna.trial import TrialState

    out = settings.out_dir
    out.mkdir(parents=True, exist_ok=True)
    rows = _trial_rows(study)
    write_csv(out / "trials.csv", rows)
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    summary: dict[str, Any] = {
        "study": settings.study_name, "storage": storage_url(settings), "sampler": settings.sampler,
        "command": settings.command, "scenarios": [ts.source for ts in settings.scenarios],
        "n_trials": len(rows), "n_complete": len(complete),
        "n_pruned": sum(1 for r in rows if r["state"] == "PRUNED"), "wall_time_s_this_run": wall_s,
        "baseline": baseline,
    }
    best_path: Path | None = None
    best = best_trial(study)
    if best is not None:
        values = {**best.params}
        overlay = overlay_from_values(values, settings.space, settings.scenarios[0].scenario)
        # the controller settings the scenarios fixed (not searched) go with the gains
        fixed, differing = fixed_controller_settings([ts.scenario for ts in settings.scenarios])
        fixed_keys = sorted(flat_items(fixed))
        header = [f"Tuned gains: study {settings.study_name!r}, trial #{best.number}, J = {best.value:.6g}",
                  "(quav-harness tune; docs/tuning.md). A partial scenario: overlay it on a scenario file with",
                  "`quav-harness run SCENARIO.toml --preset best.toml` or quav_harness.scenario.overlay.apply_preset.",
                  f"Tuned on: {', '.join(ts.source for ts in settings.scenarios)}",
                  f"Command: {settings.command}" if settings.command else "",
                  (f"With the controller settings the tuning scenarios fixed: {', '.join(fixed_keys)}"
                   if fixed_keys else ""),
                  (f"Not written, the tuning scenarios set them differently: {', '.join(differing)}"
                   if differing else "")]
        best_path = out / "best.toml"
        best_path.write_text(preset_toml(merge_overlays(fixed, overlay), [h for h in header if h]), encoding="utf-8")
        summary["best"] = {"number": best.number, "objective": best.value, "params": values,
                           "margin": best.user_attrs.get("margin"), "worst_term": best.user_attrs.get("worst_term"),
                           "feasible": best.user_attrs.get("feasible"),
                           "binding_constraint": best.user_attrs.get("binding_constraint"),
                           "max_usage": best.user_attrs.get("max_usage")}
        md = [f"# Study {settings.study_name!r}: best trial #{best.number}", "",
              f"Scenarios: {', '.join(ts.label for ts in settings.scenarios)}; "
              f"{len(rows)} trials ({len(complete)} complete, {summary['n_pruned']} pruned).", ""]
        try:
            ev = _reevaluate(values, settings)
            md.append(evaluation_markdown(ev, settings.objective, "Best gains"))
        except FlightDiverged as exc:  # pragma: no cover - a completed trial flies again identically
            md.append(f"Re-flying the best gains diverged: {exc}")
        if baseline and not baseline.get("diverged"):
            md += [f"Baseline (the scenarios' own gains): J = {number_text(baseline.get('objective'))}, worst "
                   f"{baseline.get('worst_term')} x{number_text(baseline.get('worst'), '.3g')}.", ""]
        (out / "best.md").write_text("\n".join(md) + "\n", encoding="utf-8")
        try:
            plot_pareto(study, out / "pareto.png", settings.objective)
            summary["pareto"] = str(out / "pareto.png")
        except Exception as exc:  # noqa: BLE001 - the plot is a convenience
            summary["pareto_error"] = f"{type(exc).__name__}: {exc}"
    write_json(out / "summary.json", summary)
    return best_path


def _worst_by_kind(ua: Mapping[str, Any]) -> dict[str, float]:
    """Per term (ratio) and constraint (usage): the worst over the scenarios."""
    out: dict[str, float] = {}
    for src in ("ratios", "usage"):
        for key, v in (ua.get(src) or {}).items():
            if v is None:
                continue
            kind = key.split(":", 1)[1]
            out[kind] = max(out.get(kind, -math.inf), float(v))
    return out


def pareto_front(xs: Sequence[float], ys: Sequence[float]) -> list[int]:
    """Indices of the points not dominated (both coordinates minimised), sorted by x."""
    order = sorted(range(len(xs)), key=lambda i: (xs[i], ys[i]))
    front, best_y = [], math.inf
    for i in order:
        if ys[i] < best_y:
            front.append(i)
            best_y = ys[i]
    return front


def plot_pareto(study: Any, path: Path, objective: Objective) -> Path:
    """Trade-offs in the study: the binding term of the best trial against every other term and constraint."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from optuna.trial import TrialState

    trials = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    data = [_worst_by_kind(t.user_attrs) for t in trials]
    feasible = [bool(t.user_attrs.get("feasible")) for t in trials]
    best = best_trial(study)
    if best is None:
        raise ValueError("no complete trial to plot")
    bdata = _worst_by_kind(best.user_attrs)
    terms = [k for k in TERMS if any(k in d for d in data)]
    binding = max((k for k in terms if k in bdata and k not in objective.hard), key=lambda k: bdata[k])
    others = [k for k in terms if k != binding] + [k for k in CONSTRAINTS if any(k in d for d in data)]
    n = len(others)
    cols = 4
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.4 * rows), squeeze=False)
    for ax, other in zip(axes.ravel(), others, strict=False):
        pts = [(max(d[other], 1e-4), max(d[binding], 1e-4), ok) for d, ok in zip(data, feasible, strict=True)
               if other in d and binding in d]
        if not pts:
            ax.set_visible(False)
            continue
        is_constraint = other in CONSTRAINTS or other in objective.hard
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.scatter([p[0] for p in pts if not p[2]], [p[1] for p in pts if not p[2]], s=5, c="0.82",
                   label="infeasible trials")
        ax.scatter([p[0] for p in pts if p[2]], [p[1] for p in pts if p[2]], s=6, c="0.45", label="feasible trials")
        # against a constraint: the front over every trial (what relaxing the limit would buy);
        # against another target: over the feasible trials
        idx = [i for i, p in enumerate(pts) if is_constraint or p[2]]
        if idx:
            fr = [idx[j] for j in pareto_front([xs[i] for i in idx], [ys[i] for i in idx])]
            ax.plot([xs[i] for i in fr], [ys[i] for i in fr], "o-", ms=3, color="C0", label="Pareto front")
        if other in bdata:
            ax.plot([bdata[other]], [bdata[binding]], "*", ms=12, color="C3", label=f"best #{best.number}")
        ax.axhline(1.0, color="k", lw=0.6, ls="--")
        ax.axvline(1.0, color="k", lw=0.6, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        kind = "usage" if is_constraint else "ratio"
        ax.set_xlabel(f"{other} {kind} (worst scenario)")
        ax.set_ylabel(f"{binding} ratio")
        ax.set_xlim(min(min(xs), 0.5) * 0.8, max(max(xs), 2.0) * 1.2)
        y0 = min(ys)
        ax.set_ylim(min(y0, 0.9) * 0.95, max(2.5 * y0, 1.5 * bdata[binding], 1.2))  # around the front and the best
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes.ravel()[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Study {study.study_name!r}: {binding} (binding in the best trial) against the others; "
                 "ratio = value/target, usage = value/limit, dashed = 1", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


