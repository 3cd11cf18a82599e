"""``quav-harness longflight``: an hour of hover and circling, with and without bounded adaptation.

    quav-harness longflight [--out DIR] [--hours H] [--dt DT] [--seed S] [--jobs J] [--no-figures] [--quiet]

One flight of ``hours`` (default 1) simulated hours, flown twice with the ASMC +
ARSMC controller (the paper's; the only law with b_hat), identical otherwise:

- ``paper``: the paper's adaptive laws (20), (38)/(47) without leakage and with
  the simulator's default projection bounds, which never bind in practice
  (m_hat in [0.1, 100] kg, |Delta_hat| <= 1000 N, b_hat in [0, 1000]);
- ``bounded``: projection m_hat in [1, 4] kg, |Delta_hat_j| <= 5 N, b_hat in [0, 5]
  plus sigma-modification leakage leak_m = leak_delta = 5e-3 1/s and
  leak_b = 1e-2 1/s (:data:`BOUNDED`).

The reference alternates between hover and circling: x_d = R(t) cos(w t),
y_d = R(t) sin(w t), z_d = 1 m, psi_d = pi/6, with R(t) = R0 (1 - cos(W t)) / 2,
R0 = 1 m, w = 0.5 rad/s and W = 2 pi / 600 s: hover (R = 0) at t = 0, 10, 20, ...
min and a full 1 m circle at 0.5 m/s at t = 5, 15, 25, ... min. (R(t) cos(w t)
is a sum of three sines, so the simulator's SineSeries expresses it exactly.)
The true mass is a constant 2 kg (= m_hat0), the disturbance the default
``sines`` preset at scale 1, the measurement noise 0.01 m, 0.025 m/s,
0.0025 rad, 0.025 rad/s (half the robustness study's maximum, seed 1), no delay;
the actuator limits and mixer of the robustness study's 2 kg quad are on
(the shipped preset ``realistic-vehicle.toml``). Each flight is a scenario
(:func:`longflight_scenario`). Plant step 2e-4 s,
controller every 2 steps (0.4 ms), recorded every 0.1 s.

Outputs in ``DIR/longflight/``: ``estimates_<variant>.csv`` (1 s grid: t,
m_hat, Delta_hat, b_hat, position error), ``scenario_<variant>.toml`` (the flight as a
scenario file: ``quav-harness run`` flies it again), ``summary.json``, ``summary.md`` and
``longflight.png`` (b_hat, Delta_hat, m_hat and the tracking error over the flight).

Drift numbers (:func:`drift_table`): for every estimate, the value at the end
of the first 10 min and at the end, the change over the second half of the
flight, and the least-squares slope over the second half [unit per hour].
"""

from __future__ import annotations

import argparse
import csv
import math
import queue
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quav_harness.common.cli_args import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    Interrupted,
    add_jobs,
    add_out,
    add_quiet,
    exit_codes,
    number,
    resolve_jobs,
)
from quav_harness.common.jsonio import write_json
from quav_harness.common.markdown import fixed, number_text, sig, table
from quav_harness.common.palette import AXIS_COLORS, controller_color
from quav_harness.scenario.files import builtin_preset_path
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.writer import scenario_toml

__all__ = [
    "BOUNDED",
    "ESTIMATES",
    "LongFlightSettings",
    "LongFlightResult",
    "longflight_scenario",
    "longflight_config",
    "run_longflight",
    "drift_table",
    "block_errors",
    "plot_longflight",
    "write_outputs",
    "setup_parser",
    "run",
]

FloatArray = npt.NDArray[np.float64]

#: The bounded-adaptation settings of the ``bounded`` variant.
BOUNDED: dict[str, Any] = {
    "asmc.m_hat_min": 1.0,
    "asmc.m_hat_max": 4.0,
    "asmc.delta_hat_max": (5.0, 5.0, 5.0),
    "asmc.leak_m": 5e-3,
    "asmc.leak_delta": 5e-3,
    "arsmc.b_hat_max": 5.0,
    "arsmc.leak_b": 1e-2,
}

#: Recorded columns that are adaptive estimates.
ESTIMATES: tuple[str, ...] = (
    "m_hat", "dhat_x", "dhat_y", "dhat_z",
    "b0_phi", "b1_phi", "b2_phi", "b0_theta", "b1_theta", "b2_theta", "b0_psi", "b1_psi", "b2_psi",
)
VARIANTS: tuple[str, ...] = ("paper", "bounded")


@dataclass(frozen=True)
class LongFlightSettings:
    hours: float = 1.0
    dt: float = 2e-4
    control_every: int = 2
    record_interval: float = 0.1
    radius_m: float = 1.0
    omega: float = 0.5  # circling rate [rad/s]
    period_s: float = 600.0  # hover -> circle -> hover period
    altitude_m: float = 1.0
    pos_std: float = 0.01
    vel_std: float = 0.025
    att_std: float = 0.0025
    rate_std: float = 0.025
    seed: int = 1
    disturbance_scale: float = 1.0

    @property
    def duration(self) -> float:
        return 3600.0 * self.hours


def _trajectory(s: LongFlightSettings) -> dict[str, Any]:
    """The [trajectory] table: hover and circling as sums of sines."""
    r0, w, big_w = s.radius_m, s.omega, 2.0 * math.pi / s.period_s
    half = math.pi / 2
    return {
        # R(t) cos(wt) = R0/2 cos(wt) - R0/4 cos((w-W)t) - R0/4 cos((w+W)t)
        "x": {"terms": [[r0 / 2, w, half], [r0 / 4, w - big_w, -half], [r0 / 4, w + big_w, -half]]},
        # R(t) sin(wt) = R0/2 sin(wt) - R0/4 sin((w+W)t) - R0/4 sin((w-W)t)
        "y": {"terms": [[r0 / 2, w, 0.0], [r0 / 4, w + big_w, math.pi], [r0 / 4, w - big_w, math.pi]]},
        "z": {"offset": s.altitude_m},
        "psi": {"offset": math.pi / 6},
    }


def longflight_scenario(settings: LongFlightSettings, variant: str) -> Scenario:
    """The scenario of one variant (``paper`` or ``bounded``): Table 1-2 defaults, the
    realistic vehicle's limits (``realistic-vehicle.toml``) and the flight above; written to
    ``scenario_<variant>.toml`` so that ``quav-harness run`` flies it again."""
    from quav_harness.studies.robustness import VEHICLE_PRESET

    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r} is not allowed: choose one of {', '.join(VARIANTS)}")
    ctl: dict[str, Any] = {}
    if variant == "bounded":
        for key, value in BOUNDED.items():
            section, name = key.split(".")
            ctl.setdefault(section, {})[name] = list(value) if isinstance(value, tuple) else value
    overlay: dict[str, Any] = {
        "name": f"longflight-{variant}",
        "description": f"quav-harness longflight, variant {variant}: {settings.hours:g} h of hover and circling",
        "controllers": ["asmc-arsmc"],
        "sim": {"dt": settings.dt, "control_every": settings.control_every, "duration": settings.duration,
                "record_interval": settings.record_interval},
        "trajectory": _trajectory(settings),
        "mass": {"preset": "constant", "value": 2.0},
        "disturbance": {"kind": "sines", "scale": settings.disturbance_scale},
        "measurement": {"pos_std": settings.pos_std, "vel_std": settings.vel_std, "att_std": settings.att_std,
                        "rate_std": settings.rate_std, "seed": settings.seed, "delay": 0},
        "controller": ctl,
    }
    base = apply_preset(Scenario(), builtin_preset_path(VEHICLE_PRESET))
    return overlay_scenario(base, overlay, f"longflight {variant}")


def longflight_config(settings: LongFlightSettings, variant: str) -> Any:
    """The ``quavctl.SimConfig`` of one variant (:func:`longflight_scenario`)."""
    return to_sim_config(longflight_scenario(settings, variant), "asmc-arsmc")


@dataclass
class LongFlightResult:
    variant: str
    columns: dict[str, FloatArray]
    diverged: bool
    divergence_time: float | None
    divergence_reason: str
    flags_seen: int
    fault_steps: int
    wall_s: float

    @property
    def t(self) -> FloatArray:
        return self.columns["t"]

    @property
    def err(self) -> FloatArray:
        c = self.columns
        return np.asarray(np.sqrt((c["x"] - c["x_d"]) ** 2 + (c["y"] - c["y_d"]) ** 2 + (c["z"] - c["z_d"]) ** 2))


def _fly(settings: LongFlightSettings, variant: str) -> LongFlightResult:
    import quavctl

    cfg = longflight_config(settings, variant)
    t0 = time.perf_counter()
    res = quavctl.simulate(cfg)
    wall = time.perf_counter() - t0
    names = list(res.columns)
    data = np.asarray(res.data, dtype=float).reshape(-1, len(names))
    cols = {n: data[:, i].copy() for i, n in enumerate(names)}
    return LongFlightResult(variant, cols, bool(res.diverged),
                            float(res.divergence_time or 0.0) if res.diverged else None,
                            str(res.divergence_reason), int(res.flags_seen), int(res.fault_steps), wall)


def run_longflight(settings: LongFlightSettings = LongFlightSettings(), jobs: int | None = None
                   ) -> dict[str, LongFlightResult]:
    """Fly both variants, ``jobs`` at a time (threads: the simulator releases the GIL).

    Ctrl-C raises :class:`~quav_harness.common.cli_args.Interrupted` whose ``partial`` holds
    the variants finished by then. A flight cannot be stopped inside the C++ loop, so the
    threads are daemons: an interrupted command exits without waiting for them.
    """
    workers = resolve_jobs(jobs, len(VARIANTS))
    todo: queue.SimpleQueue[str] = queue.SimpleQueue()
    for v in VARIANTS:
        todo.put(v)
    finished: queue.SimpleQueue[tuple[str, LongFlightResult | None, BaseException | None]] = queue.SimpleQueue()

    def worker() -> None:
        while True:
            try:
                v = todo.get_nowait()
            except queue.Empty:
                return
            try:
                finished.put((v, _fly(settings, v), None))
            except BaseException as exc:  # noqa: BLE001 - handed to the main thread
                finished.put((v, None, exc))

    for i in range(workers):
        threading.Thread(target=worker, name=f"longflight-{i}", daemon=True).start()
    done: dict[str, LongFlightResult] = {}
    try:
        while len(done) < len(VARIANTS):
            try:
                v, res, exc = finished.get(timeout=0.5)
            except queue.Empty:
                continue
            if exc is not None:
                raise exc
            assert res is not None
            done[v] = res
    except KeyboardInterrupt:
        while True:  # start no other flight
            try:
                todo.get_nowait()
            except queue.Empty:
                break
        partial = {v: done[v] for v in VARIANTS if v in done}
        raise Interrupted(partial, f"{len(partial)} of {len(VARIANTS)} flights finished") from None
    return {v: done[v] for v in VARIANTS}


def _slope_per_hour(t: FloatArray, y: FloatArray) -> float:
    if t.size < 2 or np.ptp(t) == 0:
        return math.nan
    a = np.polyfit(t / 3600.0, y, 1)
    return float(a[0])


#: The values of the drift table are means over this window ending at the stated time [s]
#: (Delta_hat and m_hat oscillate with the disturbance; a sample would read the phase).
DRIFT_WINDOW_S = 60.0


def drift_table(res: LongFlightResult) -> dict[str, dict[str, float]]:
    """Per estimate: the DRIFT_WINDOW_S mean ending at t1 = min(10 min, T/6) ("at_10min"), at T/2
    and at the end; the change between the last two ("change_second_half"); the least-squares slope
    over the second half [unit per hour]; min and max over the flight."""
    t = res.t
    end = float(t[-1])
    half = t >= end / 2
    w = min(DRIFT_WINDOW_S, end / 12)

    def mean_before(y: FloatArray, t_end: float) -> float:
        m = (t > t_end - w) & (t <= t_end)
        return float(np.mean(y[m])) if np.any(m) else float(y[int(np.searchsorted(t, t_end)) - 1])

    t1 = min(600.0, end / 6)
    out: dict[str, dict[str, float]] = {}
    for name in ESTIMATES:
        y = res.columns[name]
        a, h, e = mean_before(y, t1), mean_before(y, end / 2), mean_before(y, end)
        out[name] = {
            "at_10min": a,
            "at_half": h,
            "at_end": e,
            "min": float(np.min(y)),
            "max": float(np.max(y)),
            "change_second_half": e - h,
            "slope_second_half_per_h": _slope_per_hour(t[half], y[half]),
        }
    return out


def block_errors(res: LongFlightResult, block_s: float = 600.0) -> list[dict[str, float]]:
    """RMS and max of ||p - p_d|| per block of the flight (10 min by default)."""
    t, e = res.t, res.err
    rows: list[dict[str, float]] = []
    start = 0.0
    while start < t[-1] - 1e-9:
        m = (t >= start) & (t < start + block_s)
        if np.any(m):
            rows.append({"start_s": start, "end_s": min(start + block_s, float(t[-1])),
                         "rms_err_m": float(np.sqrt(np.mean(e[m] ** 2))), "max_err_m": float(np.max(e[m]))})
        start += block_s
    return rows


def _decimate(res: LongFlightResult, every_s: float = 1.0) -> dict[str, FloatArray]:
    t = res.t
    step = max(1, int(round(every_s / max(float(np.median(np.diff(t))) if t.size > 1 else every_s, 1e-12))))
    idx = np.arange(0, t.size, step)
    out = {"t": t[idx]}
    for n in ESTIMATES:
        out[n] = res.columns[n][idx]
    out["err_m"] = res.err[idx]
    return out


def _window_means(res: LongFlightResult, names: Sequence[str], window_s: float
                  ) -> tuple[FloatArray, dict[str, FloatArray]]:
    t = res.t
    dt_rec = float(np.median(np.diff(t))) if t.size > 1 else window_s
    k = max(1, int(round(window_s / dt_rec)))
    n = (t.size // k) * k
    if n == 0:
        return t / 60.0, {name: res.columns[name] for name in names}
    tm = t[:n].reshape(-1, k).mean(axis=1) / 60.0
    return tm, {name: res.columns[name][:n].reshape(-1, k).mean(axis=1) for name in names}


def _window_rms_err(res: LongFlightResult, window_s: float) -> tuple[FloatArray, FloatArray]:
    t, e = res.t, res.err
    dt_rec = float(np.median(np.diff(t))) if t.size > 1 else window_s
    k = max(1, int(round(window_s / dt_rec)))
    n = (t.size // k) * k
    if n == 0:
        return t / 60.0, e
    return t[:n].reshape(-1, k).mean(axis=1) / 60.0, np.sqrt(np.mean(e[:n].reshape(-1, k) ** 2, axis=1))


def plot_longflight(results: dict[str, LongFlightResult], path: Path) -> Path:
    """b0_hat, b2_hat, Delta_hat and m_hat (60 s means), the 10 s RMS tracking error; both variants."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 11), dpi=80)
    FigureCanvasAgg(fig)
    axs = fig.subplots(5, 1, sharex=True)
    styles = {"paper": "-", "bounded": "--"}
    axes_c = {a: AXIS_COLORS[a] for a in ("phi", "theta", "psi")}
    xyz_c = {a: AXIS_COLORS[a] for a in ("x", "y", "z")}
    for v, res in results.items():
        d = _decimate(res, 2.0)
        tm = d["t"] / 60.0
        ls = styles.get(v, ":")
        for ax_name, c in axes_c.items():
            axs[0].plot(tm, d[f"b0_{ax_name}"], ls, color=c, label=f"b0 {ax_name} ({v})")
            axs[1].plot(tm, d[f"b2_{ax_name}"], ls, color=c, label=f"b2 {ax_name} ({v})")
        # Delta_hat and m_hat oscillate with the disturbance: 60 s means show the drift
        tmm, means = _window_means(res, ("dhat_x", "dhat_y", "dhat_z", "m_hat"), 60.0)
        for a, c in xyz_c.items():
            axs[2].plot(tmm, means[f"dhat_{a}"], ls, color=c, label=f"Delta_hat {a} ({v})")
        axs[3].plot(tmm, means["m_hat"], ls, color="k", label=f"m_hat ({v})")
        tme, rms = _window_rms_err(res, 10.0)
        axs[4].plot(tme, rms, ls, color=controller_color(v, VARIANTS.index(v)), label=f"{v}")
    axs[0].set_ylabel("b0_hat [rad/s^2]")
    axs[1].set_ylabel("b2_hat [1/s]")
    axs[2].set_ylabel("Delta_hat [N], 60 s mean")
    axs[3].set_ylabel("m_hat [kg], 60 s mean")
    axs[3].axhline(2.0, color="gray", linewidth=0.8)
    axs[4].set_ylabel("10 s RMS ||p - p_d|| [m]")
    axs[4].set_xlabel("time [min]")
    for ax in axs:
        ax.grid(True, alpha=0.3)
    axs[0].legend(fontsize=7, ncol=2)
    axs[1].legend(fontsize=7, ncol=2)
    axs[2].legend(fontsize=7, ncol=2)
    axs[3].legend(fontsize=7)
    axs[4].legend(fontsize=7)
    hours = results[next(iter(results))].t[-1] / 3600.0
    fig.suptitle(f"Long flight ({hours:.2g} h, hover/circle, noise, default disturbance): solid = paper's laws, "
                 "dashed = projection + leakage", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    return path


def summary_markdown(results: dict[str, LongFlightResult], settings: LongFlightSettings) -> str:
    import quavctl

    lines = [f"{settings.hours:g} h flight, dt = {settings.dt:g} s, controller every {settings.control_every} "
             f"steps, recorded every {settings.record_interval:g} s.", ""]
    for v, r in results.items():
        state = (f"DIVERGED at {r.divergence_time or 0:.1f} s ({r.divergence_reason})" if r.diverged
                 else "no divergence")
        flags = ", ".join(quavctl.flag.names(r.flags_seen)) or "none"
        lines.append(f"- {v}: {state}; fault steps {r.fault_steps}; flags seen: {flags}; wall time {r.wall_s:.1f} s")
    t_early = min(600.0, settings.duration / 6) / 60
    w = min(DRIFT_WINDOW_S, settings.duration / 12)
    lines += ["", f"Estimates as {w:g} s means ending at the stated time; slope: least squares over the second "
                  "half.", ""]
    tables = {v: drift_table(r) for v, r in results.items()}
    lines += table(["estimate", "variant", f"at {t_early:.3g} min", "at half", "at end", "change over 2nd half",
                    "slope 2nd half [/h]"],
                   [[name, v, sig(d["at_10min"]), sig(d["at_half"]), sig(d["at_end"]),
                     number_text(d["change_second_half"], "+.3g"), number_text(d["slope_second_half_per_h"], "+.3g")]
                    for name in ESTIMATES for v in results for d in (tables[v][name],)])
    blocks = {v: block_errors(r) for v, r in results.items()}
    rows: list[list[str]] = []
    for i in range(max(len(b) for b in blocks.values())):
        cells = []
        label = ""
        for v in results:
            if i < len(blocks[v]):
                b = blocks[v][i]
                label = f"{b['start_s'] / 60:.0f}-{b['end_s'] / 60:.0f} min"
                cells.append(f"{fixed(b['rms_err_m'], 3)} / {fixed(b['max_err_m'], 3)}")
            else:
                cells.append("n/a")
        rows.append([label, *cells])
    lines += ["", *table(["block", *(f"{v} RMS / max ||e|| [m]" for v in results)], rows)]
    return "\n".join(lines) + "\n"


def write_outputs(results: dict[str, LongFlightResult], settings: LongFlightSettings, out_dir: Path,
                  wall_s: float, figures: bool = True, command: str = "", interrupted: bool = False
                  ) -> dict[str, Path]:
    """estimates_<variant>.csv, scenario_<variant>.toml, summary.json, summary.md and (figures)
    longflight.png in out_dir.

    ``interrupted``: stopped by Ctrl-C, ``results`` holds the variants finished by then (maybe
    none); summary.md and summary.json say so.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for v, r in results.items():
        d = _decimate(r, 1.0)
        p = out_dir / f"estimates_{v}.csv"
        with p.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(list(d))
            for row in zip(*d.values()):
                w.writerow([f"{x:.9g}" for x in row])
        paths[f"csv_{v}"] = p
    doc = {
        "command": command,
        "settings": {**asdict(settings), "duration_s": settings.duration},
        "bounded": BOUNDED,
        "wall_time_s": wall_s,
        "interrupted": interrupted,
        "variants_planned": list(VARIANTS),
        "variants": {v: {"diverged": r.diverged, "divergence_time": r.divergence_time,
                         "divergence_reason": r.divergence_reason, "flags_seen": r.flags_seen,
                         "fault_steps": r.fault_steps, "wall_s": r.wall_s, "drift": drift_table(r),
                         "blocks": block_errors(r)} for v, r in results.items()},
    }
    p = out_dir / "summary.json"
    write_json(p, doc)
    paths["json"] = p
    for v in VARIANTS:
        p = out_dir / f"scenario_{v}.toml"
        p.write_text(scenario_toml(longflight_scenario(settings, v),
                                   [f"The {v} flight of {command or 'quav-harness longflight'}. Fly it again:",
                                    f"    quav-harness run {p.name}"]), encoding="utf-8")
        paths[f"scenario_{v}"] = p
    p = out_dir / "summary.md"
    md = summary_markdown(results, settings) if results else "No flight finished.\n"
    if interrupted:
        md = (f"**Interrupted** (Ctrl-C) with {len(results)} of {len(VARIANTS)} flights finished"
              + (f" ({', '.join(results)})" if results else "") + ".\n\n" + md)
    p.write_text(md, encoding="utf-8")
    paths["summary_md"] = p
    if figures and results:
        paths["figure"] = plot_longflight(results, out_dir / "longflight.png")
    return paths


def _dt(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and 0 < v <= 1e-3):
        raise argparse.ArgumentTypeError(f"{text} is outside the allowed range (0, 1e-3]")
    ratio = 0.1 / v
    if abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise argparse.ArgumentTypeError(f"{text}: the 0.1 s recording interval must be a whole multiple of it")
    return v


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness longflight``: the arguments (see :func:`run`)."""
    d = LongFlightSettings()
    p.description = ("Fly hover and circling for H simulated hours with measurement noise and the default "
                     "disturbance, with the paper's adaptive laws and with projection bounds + leakage; "
                     "writes DIR/longflight/{estimates_paper.csv,estimates_bounded.csv,summary.json,"
                     "summary.md,longflight.png}. See docs/robustness.md.")
    add_out(p, "longflight/")
    p.add_argument("--hours", type=number(float, 0, 10, lo_closed=False), default=d.hours, metavar="H",
                   help=f"simulated hours (default {d.hours:g})")
    p.add_argument("--dt", type=_dt, default=d.dt, metavar="DT", help=f"plant step [s] (default {d.dt:g})")
    p.add_argument("--seed", type=number(int, 0), default=d.seed, metavar="S",
                   help=f"noise seed (default {d.seed})")
    add_jobs(p, "flights")
    p.add_argument("--no-figures", action="store_true", help="no longflight.png")
    add_quiet(p, "the last line")
    p.epilog = exit_codes(done="done (a diverging flight is a result, not a failure)",
                          interrupted="the flights finished by then are written, marked as interrupted "
                                      "(a flight still in the air is lost: the C++ loop cannot be stopped midway)")


def run(args: argparse.Namespace) -> int:
    """``quav-harness longflight ...``; the exit status (the epilog of :func:`setup_parser`)."""
    settings = LongFlightSettings(hours=args.hours, dt=args.dt, seed=args.seed)
    if not args.quiet:
        print(f"longflight: {settings.hours:g} h ({settings.duration:g} s) x {len(VARIANTS)} variants "
              f"({', '.join(VARIANTS)}), dt = {settings.dt:g} s ...", flush=True)
    t0 = time.perf_counter()
    interrupted = False
    try:
        results = run_longflight(settings, jobs=args.jobs)
    except Interrupted as exc:
        results, interrupted = dict(exc.partial), True
    except KeyboardInterrupt:  # Ctrl-C before run_longflight's own handler was entered: nothing finished
        results, interrupted = {}, True
    wall = time.perf_counter() - t0
    out_dir = args.out / "longflight"
    paths = write_outputs(results, settings, out_dir, wall, figures=not args.no_figures,
                          command=getattr(args, "command_line", "quav-harness longflight"), interrupted=interrupted)
    if interrupted:
        print(f"longflight: interrupted after {wall:.1f} s with {len(results)} of {len(VARIANTS)} flights finished"
              f"{' (' + ', '.join(results) + ')' if results else ''}; written in {out_dir} (marked as interrupted)",
              file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(paths["summary_md"].read_text(encoding="utf-8"), end="")
    print(f"longflight: {len(results)} flights of {settings.duration:g} s in {wall:.1f} s wall time; results in "
          f"{out_dir}", flush=True)
    return EXIT_OK
