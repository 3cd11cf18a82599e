"""``robustness.png``: the outcomes per controller and the max error against each drawn factor."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from quav_harness.common.palette import OUTCOME_COLORS, controller_color
from .draws import Sample
from .outcome import FlightRecord
from .settings import DRAW_PERIOD_S, StudySettings


def plot_study(records: Sequence[FlightRecord], settings: StudySettings, path: Path) -> Path:
    """Outcome bars per controller and max error after 5 s against each drawn factor."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7.2), dpi=80)
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 3)
    ctls = [c for c in settings.controllers if any(r.controller == c for r in records)]
    ax = axs[0, 0]
    x = np.arange(len(ctls))
    bottoms = np.zeros(len(ctls))
    for name, color in OUTCOME_COLORS.items():
        vals = np.array([sum(1 for r in records if r.controller == c and r.outcome == name) for c in ctls], float)
        n = np.array([sum(1 for r in records if r.controller == c) for c in ctls], float)
        ax.bar(x, vals / n, bottom=bottoms, color=color, label=name, width=0.6)
        bottoms += vals / n
    sat = np.array([sum(1 for r in records if r.controller == c and r.saturates) for c in ctls], float)
    n = np.array([sum(1 for r in records if r.controller == c) for c in ctls], float)
    ax.plot(x, sat / n, "kD", label="saturates")
    ax.set_xticks(x, [c.replace("asmc-", "") for c in ctls])
    ax.set_ylim(0, 1.3)
    ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_ylabel("fraction of flights")
    ax.set_title(f"outcomes ({settings.samples} samples each)")
    ax.legend(fontsize=7, loc="upper center", ncol=4, handletextpad=0.3, columnspacing=0.8)

    top = 30.0
    factors: list[tuple[str, Callable[[Sample], float]]] = [
        ("disturbance scale", lambda s: s.disturbance_scale),
        ("initial-offset level", lambda s: s.offset_level),
        ("noise level", lambda s: s.noise_level),
        ("delay [ms]", lambda s: s.delay * DRAW_PERIOD_S * 1e3),
        ("mass change m_end - m_0 [kg]", lambda s: s.mass_points[-1][1] - s.mass_points[0][1]),
    ]
    rng = np.random.default_rng(0)
    for k, (label, get) in enumerate(factors):
        ax = axs.flat[k + 1]
        for j, c in enumerate(ctls):
            rs = [r for r in records if r.controller == c]
            xs = np.array([get(r.sample) for r in rs], float)
            ys = np.array([min(r.max_err_m, top) if r.outcome != "diverges" else top for r in rs], float)
            ys = np.where(ys > 0, ys, 1e-3)
            jitter = rng.uniform(-0.1, 0.1, ys.size) * (top / 10) * (ys >= top)
            div = np.array([r.outcome == "diverges" for r in rs])
            ax.scatter(xs[~div], ys[~div], s=12, color=controller_color(c, j), alpha=0.7,
                       label=c.replace("asmc-", "") if k == 0 else None)
            ax.scatter(xs[div], ys[div] + jitter[div], s=22, marker="x", color=controller_color(c, j))
        ax.axhline(settings.threshold_m, color="k", linestyle="--", linewidth=1)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, top * 1.6)
        ax.set_xlabel(label)
        ax.set_ylabel("max ||p - p_d|| after 5 s [m]")
        if k == 0:
            ax.legend(fontsize=7, title="x at top: diverged", title_fontsize=7)
    fig.suptitle("Robustness study: realistic 2 kg quad, limits on (dashed: flies threshold)", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    return path
