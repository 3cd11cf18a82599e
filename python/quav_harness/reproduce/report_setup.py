"""The report's first sections: the header (the variant that ran) and the setup (step, disturbance,
initial state, mass profiles, controllers, gains)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from . import paper_values as pv
from .explanations import Gains, mass_ramps, mass_steps
from quav_harness.common.markdown import sig as num, table as _table
from quav_harness.flight.series import Run, nested_get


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
