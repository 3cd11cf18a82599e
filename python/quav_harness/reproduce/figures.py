"""Figures of a reproduced case: what the paper's Figs. 4-14 show, from our recorded flights.

``plot_case(case_dir, case, controllers)`` reads ``case_dir/<controller>/timeseries.csv``
(and ``metrics.json`` for the divergence time when present) and writes PNGs into
``case_dir``:

=========================  ==========================================  ================
file                       content                                     paper
=========================  ==========================================  ================
fig_trajectory3d.png       3D trajectory, reference dashed             Figs. 4, 8, 12
fig_trajectory_xy.png      x-y view, reference dashed                  Fig. 12 (2D)
fig_position.png           x, y, z against x_d, y_d, z_d               (extra)
fig_pos_err.png            e_x, e_y, e_z                               Figs. 5, 9, 13
fig_att_err.png            phi, theta, psi minus the commanded angles  Figs. 6, 10, 14
fig_attitude.png           phi, theta, psi with the commands dashed    (extra, Table 4)
fig_mass_err.png           m_hat - m, and m, m_hat                     Figs. 7, 11
fig_inputs.png             U1 .. U4                                    (extra)
=========================  ==========================================  ================

Case 3 overlays the three controllers in every figure. A flight that diverged is
plotted as far as it was recorded and its title says "diverged at t = ...".
Only matplotlib's object API with the Agg canvas is used, so importing this
module never changes the caller's pyplot backend.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

from quav_harness.common.palette import REFERENCE_COLOR, controller_color

from quav_harness.flight.metrics import mass_events
from .paper_values import CONTROLLER_NUMBER, controller_label, figure_number
from quav_harness.flight.series import FloatArray, Recorded, Run, Timeseries, has_run, load_run

RAD2DEG = 180.0 / math.pi

# Columns the figures use; the error columns are recomputed when a CSV lacks them.
PLOT_COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "z", "x_d", "y_d", "z_d", "phi", "theta", "psi", "psi_d",
    "phi_cmd", "theta_cmd", "U1", "U2", "U3", "U4", "m", "m_hat",
    "ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd",
)

REF_STYLE: dict[str, Any] = {"color": REFERENCE_COLOR, "linestyle": "--", "linewidth": 1.2}


def error_column(ts: Timeseries, name: str) -> FloatArray:
    """An error column of the harness CSV, recomputed from its definition if absent.

    ex = x - x_d (likewise y, z); e_phi_cmd = phi - phi_cmd, e_theta_cmd = theta - theta_cmd,
    e_psi_cmd = psi - psi_d [rad].
    """
    got = ts.get(name)
    if got is not None:
        return got
    pairs = {
        "ex": ("x", "x_d"), "ey": ("y", "y_d"), "ez": ("z", "z_d"),
        "e_phi_cmd": ("phi", "phi_cmd"), "e_theta_cmd": ("theta", "theta_cmd"), "e_psi_cmd": ("psi", "psi_d"),
    }
    a, b = pairs[name]
    return ts[a] - ts[b]


@dataclass
class _Flight:
    run: Run
    color: str

    @property
    def label(self) -> str:
        lab = controller_label(self.run.controller)
        t_div = divergence_time(self.run)
        return f"{lab}, diverged at t = {t_div:.3f} s" if t_div is not None else lab


def divergence_time(run: Run) -> float | None:
    """Divergence time from metrics.json; None when the run did not diverge."""
    if not run.diverged:
        return None
    t_div = run.divergence_time
    if t_div is None and len(run.series):
        t_div = float(run.series.t[-1])
    return t_div


def _title(case: int, kind: str, what: str, flights: Sequence[_Flight]) -> str:
    num = figure_number(case, kind)
    if case == 0:
        head = f"{what} (user scenario)"
    elif num is not None:
        head = f"Case {case}: {what} (cf. paper Fig. {num})"
    else:
        head = f"Case {case}: {what} (no figure in the paper)"
    notes = []
    for fl in flights:
        t_div = divergence_time(fl.run)
        if t_div is not None:
            who = f"{fl.run.controller} " if len(flights) > 1 else ""
            notes.append(f"{who}diverged at t = {t_div:.3f} s")
    return head + ("\n" + "; ".join(notes) if notes else "")


def _mark_divergence(ax: Axes, flights: Sequence[_Flight]) -> None:
    for fl in flights:
        t_div = divergence_time(fl.run)
        if t_div is not None:
            ax.axvline(t_div, color=fl.color, linestyle=":", linewidth=1.0)


def _mass_events(ts: Timeseries) -> tuple[list[float], list[tuple[float, float]]]:
    """Mass steps (times) and ramps (spans longer than 0.05 s) of the recorded true mass, for shading."""
    m = ts.get("m")
    t = ts.t
    if m is None or m.size < 3:
        return [], []
    steps, ramps = mass_events(t, m)
    return ([float(t[i + 1]) for i in steps],
            [(float(t[a]), float(t[b])) for a, b in ramps if t[b] - t[a] > 0.05])


def _shade_mass(ax: Axes, ts: Timeseries, label: bool) -> None:
    steps, spans = _mass_events(ts)
    for k, tt in enumerate(steps):
        ax.axvline(tt, color="grey", linewidth=0.8, alpha=0.6, label="mass step" if label and k == 0 else None)
    for k, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color="grey", alpha=0.08, label="mass ramp" if label and k == 0 else None)


def _new_figure(nrows: int, height_per_row: float = 2.1, width: float = 9.0) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(width, 1.0 + height_per_row * nrows), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(nrows, 1, i + 1) for i in range(nrows)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    return fig, axes


def _time_panels(
    flights: Sequence[_Flight],
    case: int,
    kind: str,
    what: str,
    panels: Sequence[tuple[str, str, float]],
    reference: dict[str, str] | None = None,
    zero_line: bool = True,
) -> Figure:
    """One row per (column, y label, scale); controllers overlaid; optional dashed reference."""
    fig, axes = _new_figure(len(panels))
    for row, (ax, (col, ylabel, scale)) in enumerate(zip(axes, panels, strict=True)):
        _shade_mass(ax, flights[0].run.series, label=row == 0)
        if zero_line:
            ax.axhline(0.0, color="black", linewidth=0.5, alpha=0.5)
        for k, fl in enumerate(flights):
            ts = fl.run.series
            y = error_column(ts, col) if col in ("ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd") else ts.get(col)
            if y is None:
                continue
            ax.plot(*_envelope(ts.t, y * scale), color=fl.color, linewidth=0.9, label=fl.label if row == 0 else None)
            if reference and col in reference and reference[col] in ts:
                ax.plot(*_envelope(ts.t, ts[reference[col]] * scale), color=fl.color if len(flights) > 1 else "black",
                        linestyle="--", linewidth=1.0, alpha=0.9)
        _mark_divergence(ax, flights)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    extra = []
    if reference:
        what_ref = "reference / command" if len(flights) == 1 else "reference / command (each controller's colour)"
        extra.append(Line2D([], [], label=f"{what_ref}, dashed", **REF_STYLE))
    _figure_legend(fig, axes[0], extra)
    fig.suptitle(_title(case, kind, what, flights))
    return fig


def _figure_legend(fig: Figure, ax: Axes, extra: Sequence[Line2D] = ()) -> None:
    """One legend below the panels, so that it never hides data."""
    handles, labels = ax.get_legend_handles_labels()
    handles = list(handles) + list(extra)
    labels = list(labels) + [str(h.get_label()) for h in extra]
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(3, len(handles)), fontsize=8)


def _envelope(t: FloatArray, y: FloatArray, bins: int = 1500) -> tuple[FloatArray, FloatArray]:
    """(t, y) thinned for a line plot without changing its look: per bin of consecutive
    samples, the minimum and the maximum in time order (a chattering torque keeps its
    envelope, which plain decimation would lose). A 9-inch panel is ~1,000 pixels wide; a
    30 s recording at 1 ms has 30,001 samples. Recordings that are short or not finite
    are returned as they are."""
    n = int(t.size)
    k = -(-n // bins)
    if n <= 2 * bins or k < 2 or not np.all(np.isfinite(y)):
        return t, y
    m = (n // k) * k
    rows = y[:m].reshape(-1, k)
    base = np.arange(0, m, k)
    lo, hi = base + np.argmin(rows, axis=1), base + np.argmax(rows, axis=1)
    idx = np.concatenate([np.sort(np.stack([lo, hi], axis=1), axis=1).ravel(), np.arange(m, n)])
    idx = np.unique(np.concatenate([[0], idx, [n - 1]]))
    return t[idx], y[idx]


def _step(n: int, target: int = 6000) -> int:
    return max(1, n // target)


def _trajectory3d(flights: Sequence[_Flight], case: int) -> Figure:
    fig = Figure(figsize=(8.0, 7.0), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    # The reference: the longest-recorded flight's x_d, y_d, z_d.
    longest = max(flights, key=lambda f: len(f.run.series))
    ts = longest.run.series
    k = _step(len(ts))
    ax.plot(ts["x_d"][::k], ts["y_d"][::k], ts["z_d"][::k], label="reference", **REF_STYLE)
    for fl in flights:
        s = fl.run.series
        k = _step(len(s))
        ax.plot(s["x"][::k], s["y"][::k], s["z"][::k], color=fl.color, linewidth=1.0, label=fl.label)
        ax.scatter([s["x"][0]], [s["y"][0]], [s["z"][0]], color=fl.color, marker="o", s=18)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(_title(case, "trajectory3d", "3D trajectory tracking (o = start)", flights))
    return fig


def _trajectory_xy(flights: Sequence[_Flight], case: int) -> Figure:
    fig = Figure(figsize=(7.0, 6.5), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    longest = max(flights, key=lambda f: len(f.run.series))
    ts = longest.run.series
    ax.plot(ts["x_d"], ts["y_d"], label="reference", **REF_STYLE)
    for fl in flights:
        s = fl.run.series
        ax.plot(s["x"], s["y"], color=fl.color, linewidth=1.0, label=fl.label)
        ax.plot([s["x"][0]], [s["y"][0]], marker="o", color=fl.color, markersize=4)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(_title(case, "trajectory_xy", "trajectory in the x-y plane (o = start)", flights))
    return fig


def _mass(flights: Sequence[_Flight], case: int) -> Figure:
    fig, axes = _new_figure(2, height_per_row=2.6)
    ax_err, ax_m = axes
    _shade_mass(ax_err, flights[0].run.series, label=True)
    _shade_mass(ax_m, flights[0].run.series, label=False)
    ax_err.axhline(0.0, color="black", linewidth=0.5, alpha=0.5)
    for fl in flights:
        s = fl.run.series
        ax_err.plot(*_envelope(s.t, s["m_hat"] - s["m"]), color=fl.color, linewidth=0.9, label=fl.label)
        ax_m.plot(*_envelope(s.t, s["m_hat"]), color=fl.color, linewidth=0.9, label=f"m_hat, {fl.run.controller}")
    longest = max(flights, key=lambda f: len(f.run.series)).run.series
    ax_m.plot(*_envelope(longest.t, longest["m"]), label="true mass m", **REF_STYLE)
    for ax in axes:
        _mark_divergence(ax, flights)
        ax.grid(True, alpha=0.3)
    ax_err.set_ylabel("m_hat - m [kg]")
    ax_m.set_ylabel("mass [kg]")
    ax_m.set_xlabel("t [s]")
    ax_m.legend(loc="best", fontsize=8)
    _figure_legend(fig, ax_err)
    fig.suptitle(_title(case, "mass_err", "mass-estimate error", flights))
    return fig


def _flights(case_dir: Path, controllers: Sequence[str], recorded: Recorded | None) -> list[_Flight]:
    out: list[_Flight] = []
    for i, c in enumerate(controllers):
        if not has_run(case_dir, c, recorded):
            continue
        out.append(_Flight(load_run(case_dir, c, PLOT_COLUMNS, recorded), controller_color(c, i)))
    # Paper order (controller 1, 2, 3) so legends match Tables 3-4.
    out.sort(key=lambda f: CONTROLLER_NUMBER.get(f.run.controller, 99))
    return out


def make_figures(case_dir: Path, case: int, controllers: Sequence[str], recorded: Recorded | None = None
                 ) -> dict[str, Figure]:
    """The case's figures by file name, not yet written (empty when no controller has a flight).

    ``recorded``: flights of this process (see :mod:`quav_harness.flight.series`); the rest are read
    from ``case_dir``.
    """
    flights = _flights(Path(case_dir), controllers, recorded)
    if not flights:
        return {}
    return {
        "fig_trajectory3d.png": _trajectory3d(flights, case),
        "fig_trajectory_xy.png": _trajectory_xy(flights, case),
        "fig_position.png": _time_panels(
            flights, case, "position", "position against the reference (dashed)",
            [("x", "x [m]", 1.0), ("y", "y [m]", 1.0), ("z", "z [m]", 1.0)],
            reference={"x": "x_d", "y": "y_d", "z": "z_d"}, zero_line=False,
        ),
        "fig_pos_err.png": _time_panels(
            flights, case, "pos_err", "position tracking errors",
            [("ex", "e_x = x - x_d [m]", 1.0), ("ey", "e_y = y - y_d [m]", 1.0), ("ez", "e_z = z - z_d [m]", 1.0)],
        ),
        "fig_att_err.png": _time_panels(
            flights, case, "att_err", "attitude errors against the commanded angles",
            [("e_phi_cmd", "phi - phi_cmd [deg]", RAD2DEG), ("e_theta_cmd", "theta - theta_cmd [deg]", RAD2DEG),
             ("e_psi_cmd", "psi - psi_d [deg]", RAD2DEG)],
        ),
        "fig_attitude.png": _time_panels(
            flights, case, "attitude", "attitude angles, commanded angles dashed",
            [("phi", "phi [rad]", 1.0), ("theta", "theta [rad]", 1.0), ("psi", "psi [rad]", 1.0)],
            reference={"phi": "phi_cmd", "theta": "theta_cmd", "psi": "psi_d"},
        ),
        "fig_mass_err.png": _mass(flights, case),
        "fig_inputs.png": _time_panels(
            flights, case, "inputs", "control inputs",
            [("U1", "U1 [N]", 1.0), ("U2", "U2 [N m]", 1.0), ("U3", "U3 [N m]", 1.0), ("U4", "U4 [N m]", 1.0)],
            zero_line=False,
        ),
    }


def plot_case(case_dir: Path, case: int, controllers: list[str], recorded: Recorded | None = None) -> list[Path]:
    """Write the case's figures into ``case_dir``; return the paths written (``recorded``: see make_figures)."""
    case_dir = Path(case_dir)
    written: list[Path] = []
    for name, fig in make_figures(case_dir, case, controllers, recorded).items():
        path = case_dir / name
        # zlib level 1: the PNGs are ~10 % larger and written several times faster
        fig.savefig(path, pil_kwargs={"compress_level": 1})
        written.append(path)
    return written
