"""The RotorPy column of issue 9: gains x scenario x motor_tau x control rate on RotorPy.

Usage::

    python -m quav_harness.studies.rotorpy [--out DIR] [--jobs N] [--taus 0,0.02,0.05]
                                         [--rates 1000,500,250] [--gains paper,tuned,ideal]
                                         [--scenarios case1,hover-drop,case2,...]
    python -m quav_harness.studies.rotorpy --check-integrator [--duration 3]

Flies every combination on RotorPy (:mod:`quav_harness.flight.rotorpy_plant`) and, for
reference, on quavctl's own plant (instant actuator, eq. 4) at the same control rate;
writes each flight's folder (``DIR/<gains>/<scenario>/<plant>-tau<ms>-<hz>hz/``) and
``DIR/summary.json`` and ``DIR/summary.md``. RotorPy flights are pure Python, so they
run in processes (``--jobs``), not threads.

``--check-integrator`` flies a hover with a 0.5 kg drop at 2 s (tau_m = 20 ms, 1 kHz) with
RotorPy's integrator at :data:`~quav_harness.flight.rotorpy_plant.INTEGRATOR`, at rtol 1e-9 and
at scipy's defaults, and prints how far the z error and m_hat move.

Scenarios: ``case1`` .. ``case3`` and ``holdout_figure8``, ``holdout_spiral`` are the
shipped files; ``hover-drop`` is a hover at z = 1 m (psi_d = pi/6, the default
disturbance) with a 0.5 kg drop at 5 s, 10 s long. ``paper`` gains are the files' (Table
2); ``tuned`` overlays the shipped preset ``paper-vehicle-tuned.toml`` (tuned with motor
lag in the loop), ``ideal`` the instant-actuator preset ``paper-vehicle-ideal.toml``. The
control rate sets ``sim.control_every`` on the 1e-4 s grid (10, 20, 40 for 1000, 500,
250 Hz).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import json
import math
import time
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from quav_harness.common.cli_args import OneLineParser
from quav_harness.common.markdown import fixed, percent, table
from quav_harness.flight.metrics import mass_error_after_steps, yaw_step
from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_scenario
from quav_harness.scenario.overlay import apply_preset
from quav_harness.scenario.schema import MassSection, Scenario, SeriesSection, TrajectorySection

__all__ = ["scenario", "fly_one", "cli_main"]

SCENARIOS = ("case1", "hover-drop", "case2", "case3", "holdout_figure8", "holdout_spiral")
GAINS = ("paper", "tuned", "ideal")
#: the shipped preset of each named gain set (``paper``: the files' own gains)
PRESET_OF = {"tuned": "paper-vehicle-tuned", "ideal": "paper-vehicle-ideal"}
RECOVER_S = 3.0  # [s] the mass estimate is judged from this long after each payload step
DROP_T = 5.0  # [s] hover-drop: the mass change


def scenario(name: str, gains: str, rate_hz: float) -> Scenario:
    """One study scenario (see the module doc)."""
    if name in ("case1", "case2", "case3"):
        sc = builtin_scenario(int(name[-1]))
    elif name.startswith("holdout_"):
        sc = load_scenario(Path(str(resources.files("quav_harness.scenario").joinpath("cases", f"{name}.toml"))))
    elif name == "hover-drop":
        base = builtin_scenario(2)
        sc = dataclasses.replace(
            base, name="hover-drop",
            description="hover at z = 1 m, 0.5 kg dropped at 5 s",
            trajectory=TrajectorySection(z=SeriesSection(offset=1.0)),
            mass=MassSection(points=((0.0, 2.0), (DROP_T, 2.0), (DROP_T, 1.5))),
            sim=dataclasses.replace(base.sim, duration=10.0))
    else:
        raise ValueError(f"scenario {name!r} is not one of {SCENARIOS}")
    if gains in PRESET_OF:
        sc = apply_preset(sc, builtin_preset_path(PRESET_OF[gains]))
    elif gains != "paper":
        raise ValueError(f"gains {gains!r} is not one of {GAINS}")
    every = 1.0 / (rate_hz * sc.sim.dt)
    if abs(every - round(every)) > 1e-9 * every:
        raise ValueError(f"rate {rate_hz:g} Hz is not a whole number of {sc.sim.dt:g} s steps")
    return dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, control_every=int(round(every))))


def _summary(m: dict[str, Any], ts: Path, name: str) -> dict[str, Any]:
    """The study's figures of one flight from its metrics.json and timeseries.csv."""
    pe = m["max_abs_pos_err_after_5s_m"]
    ae = m["max_abs_att_err_after_5s_deg"]
    data = np.genfromtxt(ts, delimiter=",", names=True)
    vals = [v for v in pe.values() if v is not None]
    att = [ae[a] for a in ("phi", "theta") if ae[a] is not None]
    return {
        "diverged": m["diverged"],
        "divergence_time_s": m["divergence_time_s"],
        "pos_err_after_5s_m": max(vals) if vals else None,
        "att_err_after_5s_deg": max(att) if att else None,
        "psi_err_after_5s_deg": ae["psi"],
        "mass_err_after_5s_kg": m["max_abs_mass_err_after_5s_kg"],
        "mass_err_3s_after_drop_kg": mass_error_after_steps(data["t"], data["m"], data["m_hat"], RECOVER_S),
        "yaw_rise_s": None if (ys := yaw_step(data["t"], data["psi"], data["psi_d"])) is None else ys.rise_time,
        "rotor_clip_fraction": m.get("rotor_clip_fraction"),
        "u1_at_max_fraction": m.get("u1_at_max_fraction"),
        "wall_time_s": m["wall_time_s"],
    }


def fly_one(out: str, gains: str, name: str, plant: str, tau: float, rate_hz: float) -> dict[str, Any]:
    """Fly one combination and return its summary row (runs in a worker process)."""
    from quav_harness.flight import rotorpy_plant
    from quav_harness.flight.runner import Flight, run_flight

    sc = scenario(name, gains, rate_hz)
    tag = f"{plant}-tau{tau * 1e3:g}ms-{rate_hz:g}hz"
    folder = Path(out) / gains / name / tag
    adapter = rotorpy_plant.RotorPyPlant(motor_tau=tau) if plant == "rotorpy" else None
    o = run_flight(Flight(sc, "asmc-arsmc", folder, f"{gains}/{name}/{tag}", sc.case, adapter))
    row = {"gains": gains, "scenario": name, "plant": plant, "motor_tau_s": tau, "rate_hz": rate_hz,
           "folder": str(folder)}
    assert o.timeseries_path is not None  # run_flight writes it by default
    row.update(_summary(o.metrics, o.timeseries_path, name))
    return row


def _priority(j: tuple[str, str, str, str, float, float]) -> tuple[int, float]:
    """Flying order: quavctl's plant (seconds) and the issue's headline (tuned, case 1, 1 kHz)
    first, then what is cheap on RotorPy (flights that diverge early, 250 Hz, the 10 s hover)."""
    _, gains, name, plant, tau, hz = j
    if plant == "quavctl" or (gains, name, hz) == ("tuned", "case1", 1000.0):
        rank = 0
    elif (gains, name) == ("tuned", "case1") and tau > 0:
        rank = 1
    elif (gains, name, hz) == ("tuned", "hover-drop", 1000.0):
        rank = 2
    elif (gains, name, hz) == ("paper", "case1", 250.0):
        rank = 3
    elif (gains, name, hz) == ("paper", "hover-drop", 1000.0):
        rank = 4
    elif hz <= 250.0 or name == "hover-drop":
        rank = 5
    else:
        rank = 6
    return rank, -tau


def _cell(r: dict[str, Any]) -> str:
    if r["diverged"]:
        s = f"**diverges at {fixed(r['divergence_time_s'], 1, '-')} s**"
        clip = r.get("rotor_clip_fraction")
        return s + (f" (rotors clipped {percent(clip)} of the steps)" if clip else "")
    s = (f"{fixed(r['pos_err_after_5s_m'], 3, '-')} m / {fixed(r['att_err_after_5s_deg'], 2, '-')} deg / "
         f"{fixed(r['mass_err_after_5s_kg'], 3, '-')} kg")
    if r.get("mass_err_3s_after_drop_kg") is not None:
        s += f" (m 3 s after steps: {fixed(r['mass_err_3s_after_drop_kg'], 3, '-')} kg)"
    if r.get("yaw_rise_s") is not None:
        s += f", yaw rise {r['yaw_rise_s']:.2f} s"
    clip = r.get("rotor_clip_fraction")
    if clip:
        s += f", clip {percent(clip)}"
    u1 = r.get("u1_at_max_fraction")
    if u1:
        s += f", U1 at max {percent(u1)}"
    return s


def markdown(rows: list[dict[str, Any]]) -> str:
    """The summary table: one line per gains/scenario/rate, one column per plant and motor_tau."""
    taus = sorted({r["motor_tau_s"] for r in rows if r["plant"] == "rotorpy"})
    head = ["gains", "scenario", "rate", "quavctl plant (instant)"] + [f"RotorPy tau_m = {t * 1e3:g} ms" for t in taus]
    keys = sorted({(r["gains"], r["scenario"], r["rate_hz"]) for r in rows},
                  key=lambda k: (GAINS.index(k[0]), SCENARIOS.index(k[1]), -k[2]))
    body = []
    for g, s, hz in keys:
        sel = {(r["plant"], r["motor_tau_s"]): r for r in rows
               if (r["gains"], r["scenario"], r["rate_hz"]) == (g, s, hz)}
        cells = [g, s, f"{hz:g} Hz", _cell(sel[("quavctl", 0.0)]) if ("quavctl", 0.0) in sel else "-"]
        cells += [_cell(sel[("rotorpy", t)]) if ("rotorpy", t) in sel else "-" for t in taus]
        body.append(cells)
    return "\n".join(table(head, body)) + "\n"


def long_markdown(rows: list[dict[str, Any]]) -> str:
    """One line per RotorPy flight: the figures of docs/rigid-body.md's RotorPy table."""
    def f(v: Any, decimals: int) -> str:
        return fixed(v, decimals, "-")

    out = []
    sel = [r for r in rows if r["plant"] == "rotorpy"]
    for r in sorted(sel, key=lambda r: (GAINS.index(r["gains"]), SCENARIOS.index(r["scenario"]), r["motor_tau_s"],
                                        r["rate_hz"])):
        att = [v for v in (r["att_err_after_5s_deg"], r.get("psi_err_after_5s_deg")) if v is not None]
        div = f"at {r['divergence_time_s']:.1f} s" if r["diverged"] else "no"
        out.append([r["gains"], r["scenario"], f"{r['motor_tau_s'] * 1e3:g}", f"{r['rate_hz']:g}",
                    f(r["pos_err_after_5s_m"], 4), f(max(att) if att else None, 4), f(r["mass_err_after_5s_kg"], 4),
                    f(r.get("mass_err_3s_after_drop_kg"), 4), f(r.get("yaw_rise_s"), 3), div,
                    f"{100 * (r.get('rotor_clip_fraction') or 0):.1f}", f"{100 * (r.get('u1_at_max_fraction') or 0):.1f}"])
    return "\n".join(table(["gains", "scenario", "motor_tau [ms]", "rate [Hz]", "pos err [m]", "att err [deg]",
                            "mass err [kg]", "mass err 3 s after steps [kg]", "yaw rise [s]", "diverged",
                            "rotors clipped [% steps]", "U1 on limit [%]"], out)) + "\n"


def resummarize(out: Path) -> list[dict[str, Any]]:
    """The rows of ``out/summary.json`` summarised again from each flight's folder (no flying)."""
    rows = json.loads((out / "summary.json").read_text(encoding="utf-8"))["rows"]
    for r in rows:
        folder = Path(r["folder"])
        m = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
        r.update(_summary(m, folder / "timeseries.csv", r["scenario"]))
    return list(rows)


def _floats(text: str) -> list[float]:
    try:
        out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    if not out or not all(math.isfinite(x) and x >= 0 for x in out):
        raise argparse.ArgumentTypeError(f"{text!r}: give numbers >= 0")
    return out


def _names(allowed: Sequence[str]) -> Any:
    def conv(text: str) -> list[str]:
        out = [x.strip() for x in text.split(",") if x.strip()]
        bad = [x for x in out if x not in allowed]
        if bad or not out:
            raise argparse.ArgumentTypeError(f"{text!r}: choose from {', '.join(allowed)}")
        return out
    return conv


HOVER_CHECK = """
name = "integrator-check"
[sim]
dt = 1e-4
control_every = 10
[trajectory.z]
offset = 1.0
[mass]
points = [[0.0, 2.0], [2.0, 2.0], [2.0, 1.5]]
[controller.actuator]
enabled = true
"""


def check_integrator(duration: float) -> list[dict[str, Any]]:
    """The tolerance check of docs/rotorpy.md: max |ez| after 2 s and the final m_hat per setting."""
    from quav_harness.flight import rotorpy_plant as rp
    from quav_harness.scenario.files import loads_scenario

    sc = loads_scenario(HOVER_CHECK)
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, duration=duration))
    out = []
    for integ in (dict(rp.INTEGRATOR), {"method": "RK45", "rtol": 1e-9, "atol": 1e-11}, {"method": "RK45"}):
        t0 = time.perf_counter()
        cfg = rp.configure(sc, "asmc-arsmc", rp.RotorPyPlant(0.02, integrator=integ))
        r = rp.simulate(cfg)
        c = {n: r.data[:, i] for i, n in enumerate(r.columns)}
        late = c["t"] >= min(2.0, float(c["t"][-1]))
        out.append({"integrator": integ, "max_abs_ez_after_2s_m": float(np.max(np.abs(c["z"] - c["z_d"])[late])),
                    "m_hat_end_kg": float(c["m_hat"][-1]), "wall_time_s": time.perf_counter() - t0,
                    "cpu_ms_per_step": 1e3 * r.extra_metrics["cpu_time_s"] / cfg.n_steps})
    return out


def _write(out: Path, rows: list[dict[str, Any]], wall: float) -> str:
    from quav_harness.flight.runner import write_json

    rows.sort(key=lambda r: (r["gains"], r["scenario"], -r["rate_hz"], r["plant"], r["motor_tau_s"]))
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "summary.json", {"rows": rows, "wall_time_s": wall})
    table = markdown(rows)
    (out / "summary.md").write_text(table + "\n" + long_markdown(rows), encoding="utf-8")
    return table


def cli_main(argv: Sequence[str] | None = None) -> int:
    """``python -m quav_harness.studies.rotorpy ...``: the study of the module doc; returns the exit status."""
    p = OneLineParser(prog="python -m quav_harness.studies.rotorpy", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/rotorpy-study"), metavar="DIR")
    p.add_argument("--jobs", "-j", type=int, default=2, metavar="N")
    p.add_argument("--taus", type=_floats, default=[0.0, 0.02, 0.05], metavar="S,S,...")
    p.add_argument("--rates", type=_floats, default=[1000.0, 500.0, 250.0], metavar="HZ,HZ,...")
    p.add_argument("--gains", type=_names(GAINS), default=list(GAINS), metavar="G,G")
    p.add_argument("--scenarios", type=_names(SCENARIOS), default=["case1", "hover-drop"], metavar="S,S",
                   help=f"from {', '.join(SCENARIOS)} (default case1,hover-drop)")
    p.add_argument("--check-integrator", action="store_true", help="only the integrator tolerance check")
    p.add_argument("--duration", type=float, default=3.0, help="--check-integrator: flight length [s]")
    p.add_argument("--resummarize", action="store_true",
                   help="fly nothing: summarise DIR's flights again from their folders and rewrite its summary")
    a = p.parse_args(argv)
    if a.resummarize:
        if not (a.out / "summary.json").is_file():
            print(f"rotorpy_study: no {a.out / 'summary.json'} to summarise", flush=True)
            return 2
        again = resummarize(a.out)
        wall = float(json.loads((a.out / "summary.json").read_text(encoding="utf-8")).get("wall_time_s", 0.0))
        _write(a.out, again, wall)
        print(long_markdown(again), flush=True)
        return 0
    from quav_harness.flight import rotorpy_plant

    if not rotorpy_plant.available():
        print("rotorpy_study: the optional extra is missing: pip install '.[rotorpy]'", flush=True)
        return 1
    if a.check_integrator:
        res = check_integrator(a.duration)
        for r in res:
            print(f"{r['integrator']}: max |ez| after 2 s = {r['max_abs_ez_after_2s_m']:.10f} m, "
                  f"m_hat(end) = {r['m_hat_end_kg']:.10f} kg ({r['wall_time_s']:.1f} s wall, "
                  f"{r['cpu_ms_per_step']:.2f} ms CPU per 1 ms step)", flush=True)
        for r in res[1:]:
            print(f"against {r['integrator']}: ez moves {abs(r['max_abs_ez_after_2s_m'] - res[0]['max_abs_ez_after_2s_m']):.1e} m, "
                  f"m_hat {abs(r['m_hat_end_kg'] - res[0]['m_hat_end_kg']):.1e} kg", flush=True)
        return 0
    jobs: list[tuple[str, str, str, str, float, float]] = []
    for g in a.gains:
        for s in a.scenarios:
            for hz in a.rates:
                jobs.append((str(a.out), g, s, "quavctl", 0.0, hz))
                jobs.extend((str(a.out), g, s, "rotorpy", tau, hz) for tau in a.taus)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    n_old = 0
    # the summary is rewritten after every flight, so a stopped study leaves what it flew,
    # and a study run again into the same DIR flies only what is missing
    done: set[tuple[Any, ...]] = set()
    summary = a.out / "summary.json"
    if summary.is_file():
        rows.extend(json.loads(summary.read_text(encoding="utf-8")).get("rows", []))
        done = {(r["gains"], r["scenario"], r["plant"], float(r["motor_tau_s"]), float(r["rate_hz"])) for r in rows}
    jobs = [j for j in jobs if j[1:] not in done]
    n_old = len(rows)
    order = sorted(jobs, key=_priority)
    with cf.ProcessPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        futs = {pool.submit(fly_one, *j): j for j in order}
        for fut in cf.as_completed(futs):
            r = fut.result()
            rows.append(r)
            _write(a.out, rows, time.perf_counter() - t0)
            print(f"[{len(rows) - n_old}/{len(jobs)}] {r['gains']}/{r['scenario']}/{r['plant']} tau {r['motor_tau_s']:g} s "
                  f"{r['rate_hz']:g} Hz: {_cell(r)} ({r['wall_time_s']:.1f} s wall)", flush=True)
    table = _write(a.out, rows, time.perf_counter() - t0)
    print(table, flush=True)
    print(f"rotorpy_study: {len(rows)} flights in {time.perf_counter() - t0:.0f} s wall; {a.out}/summary.md",
          flush=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(cli_main())
