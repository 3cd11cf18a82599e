#!/usr/bin/env python3
"""The claims/robustness front of the paper's vehicle (docs/robustness.md, "Claims against robustness").

    python scripts/claims_front.py [--out docs/img/claims_front.png] [--samples 200] [--seed 2024]

Along the one knob that trades them, the attitude TD's eps, on the tuned gains
(paper-vehicle-tuned.toml) with sigma of (12) bounded (sigma_max = 1, as shipped) and, for
contrast, the shipped gains with sigma unbounded (the paper's law), and paper-vehicle-robust
(eps 0.1 with roll/pitch k1 80): per point

- the worst case-1 claim ratio with 20 ms of rotor lag: max over 250, 500 and 1000 Hz control
  (plant step 1e-4 s) of max(position / 0.02 m, attitude / 0.03 deg, mass / 0.08 kg) after 5 s
  (<= 1 meets every claim; docs/rigid-body.md's measures);
- the ARSMC's fly rate in the robustness study's draws (quav-harness robustness --preset ...
  --motor-tau-max 0.05, --samples, --seed; the draws and classification of
  quav_harness.studies.robustness).

Prints a markdown table and draws the front (fly rate against worst claim ratio).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from quav_harness.scenario.files import builtin_preset_path, load_partial
from quav_harness.scenario.writer import dumps_toml
from quav_harness.studies.rigid_body import Flight, fly
from quav_harness.studies.robustness import StudySettings, draw_samples, fly_draws
from quav_harness.tune.space import merge_overlays

CLAIMS = (0.02, 0.03, 0.08)  # case 1 after 5 s: position [m], attitude [deg], mass [kg]
TUNED_EPS = 0.06025037338074514


def point(label: str, overlay: dict, folder: Path, samples: int, seed: int) -> dict:
    tuned = builtin_preset_path("paper-vehicle-tuned")
    path = folder / f"{label}.toml"
    path.write_text(dumps_toml(merge_overlays(load_partial(tuned), overlay)), encoding="utf-8")
    ratios = []
    for rate in (250.0, 500.0, 1000.0):
        f = fly(Flight(str(path), "1", "rigid_body", 0.02, rate), 1e-4, None)
        if f["div"] is not None:
            ratios.append(float("inf"))
            continue
        ratios.append(max(f["pos"] / CLAIMS[0], f["att"] / CLAIMS[1], f["mass"] / CLAIMS[2]))
    st = StudySettings(samples=samples, seed=seed, controllers=("asmc-arsmc",), preset=str(path), motor_tau_max=0.05)
    recs = fly_draws({}, draw_samples(samples, seed, 0.05), st, "asmc-arsmc", threads=2)
    flies = sum(r.outcome == "flies" for r in recs)
    div = sum(r.outcome == "diverges" for r in recs)
    return {"label": label, "worst_claim": max(ratios), "flies": flies, "diverges": div, "n": samples}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/img/claims_front.png"))
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args(argv)
    pts = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        pts.append(point("sigma-unbounded", {"controller": {"arsmc": {"sigma_max": 0.0}}}, folder, args.samples,
                         args.seed))
        for eps in (TUNED_EPS, 0.07, 0.08, 0.09, 0.1):
            pts.append(point(f"td-eps-{eps:.3g}", {"controller": {"td": {"eps": eps}}}, folder, args.samples,
                             args.seed))
            print(f"claims_front: {pts[-1]}", file=sys.stderr, flush=True)
        pts.append(point("paper-vehicle-robust", {"controller": {"td": {"eps": 0.1}, "arsmc": {
            "phi": {"k1": 80.0}, "theta": {"k1": 80.0}}}}, folder, args.samples, args.seed))
    print(f"| point | worst case-1 claim ratio (20 ms lag, 250-1000 Hz) | ARSMC flies ({args.samples} draws, "
          f"seed {args.seed}) | diverges |")
    print("|---|---|---|---|")
    for p in pts:
        print(f"| {p['label']} | {p['worst_claim']:.3f} | {p['flies']}/{p['n']} = {100 * p['flies'] / p['n']:.0f} % "
              f"| {p['diverges']} |")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    xs = [p["worst_claim"] for p in pts[1:-1]]
    ys = [100 * p["flies"] / p["n"] for p in pts[1:-1]]
    ax.plot(xs, ys, "o-", label="tuned gains, sigma_max = 1, TD eps varied")
    r = pts[-1]
    ax.plot([r["worst_claim"]], [100 * r["flies"] / r["n"]], "s", color="C2", label="paper-vehicle-robust")
    for p, x, y in zip(pts[1:-1], xs, ys):
        ax.annotate(p["label"].replace("td-eps-", "eps "), (x, y), textcoords="offset points", xytext=(6, -10),
                    fontsize=8)
    u = pts[0]
    ax.plot([u["worst_claim"]], [100 * u["flies"] / u["n"]], "x", color="C3", ms=9,
            label="tuned gains, sigma unbounded (the paper's law)")
    ax.axvline(1.0, color="0.5", ls="--", lw=1)
    ax.axhline(95.0, color="0.5", ls=":", lw=1)
    ax.set_xlabel("worst case-1 claim ratio, 20 ms rotor lag, 250-1000 Hz (<= 1 meets the claims)")
    ax.set_ylabel(f"ARSMC flies [% of {args.samples} draws, seed {args.seed}]")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"claims_front: wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
