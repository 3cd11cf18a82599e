"""quav_harness.reproduce.figures: the paper's Figs. 4-14 from recorded flights."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from quav_harness.reproduce import figures
from quav_harness.flight.series import load_timeseries
from synthetic_runs import ALL_COLUMNS, ERROR_COLUMNS, synthetic_columns, write_run, write_timeseries

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
REQUIRED = ("fig_trajectory3d.png", "fig_pos_err.png", "fig_att_err.png", "fig_mass_err.png", "fig_inputs.png")
CASE3 = ["asmc-smc", "asmc-bsmc", "asmc-arsmc"]


def _assert_pngs(paths: list[Path], case_dir: Path) -> None:
    names = [p.name for p in paths]
    for req in REQUIRED:
        assert req in names
    assert len(set(names)) == len(names)
    for p in paths:
        assert p.parent == case_dir
        data = p.read_bytes()
        assert data[:8] == PNG_MAGIC, p
        assert len(data) > 10_000, f"{p} looks empty ({len(data)} bytes)"


@pytest.mark.slow
def test_case1_writes_nonempty_pngs(tmp_path: Path) -> None:
    case_dir = tmp_path / "case1"
    write_run(case_dir, 1, "asmc-arsmc", dt=0.02)
    paths = figures.plot_case(case_dir, 1, ["asmc-arsmc"])
    _assert_pngs(paths, case_dir)


@pytest.mark.slow
def test_case3_overlays_three_controllers_and_the_dashed_reference(tmp_path: Path) -> None:
    case_dir = tmp_path / "case3"
    for c in CASE3:
        write_run(case_dir, 3, c, dt=0.02)
    figs = figures.make_figures(case_dir, 3, CASE3)
    assert "fig_trajectory_xy.png" in figs  # the 2D view of Fig. 12
    ax = figs["fig_pos_err.png"].axes[0]
    labels = [ln.get_label() for ln in ax.get_lines()]
    for c in CASE3:
        assert any(figures.controller_label(c) in lab for lab in labels)
    # paper figure numbers in the titles
    assert "Fig. 13" in figs["fig_pos_err.png"].get_suptitle()
    assert "Fig. 14" in figs["fig_att_err.png"].get_suptitle()
    assert "Fig. 12" in figs["fig_trajectory3d.png"].get_suptitle()
    # the reference is dashed in the trajectory and position plots
    traj = figs["fig_trajectory_xy.png"].axes[0]
    ref = [ln for ln in traj.get_lines() if ln.get_label() == "reference"]
    assert len(ref) == 1 and ref[0].get_linestyle() == "--"
    pos = figs["fig_position.png"].axes[0]
    assert any(ln.get_linestyle() == "--" for ln in pos.get_lines())
    # every axis has labels with units
    for name, fig in figs.items():
        for a in fig.axes:
            if a.name == "3d":
                continue
            assert "[" in a.get_ylabel(), (name, a.get_ylabel())
    paths = figures.plot_case(case_dir, 3, CASE3)
    _assert_pngs(paths, case_dir)


def test_diverged_run_is_plotted_and_says_when(tmp_path: Path) -> None:
    case_dir = tmp_path / "case3"
    write_run(case_dir, 3, "asmc-arsmc", dt=0.02)
    write_run(case_dir, 3, "asmc-smc", dt=0.02, diverge_at=4.5)
    metrics = json.loads((case_dir / "asmc-smc" / "metrics.json").read_text())
    t_div = metrics["divergence_time_s"]
    figs = figures.make_figures(case_dir, 3, ["asmc-smc", "asmc-arsmc"])
    for name in REQUIRED:
        assert f"diverged at t = {t_div:.3f} s" in figs[name].get_suptitle(), name
    # the diverged flight is drawn up to its last recorded sample
    ax = figs["fig_pos_err.png"].axes[0]
    smc = [ln for ln in ax.get_lines() if figures.controller_label("asmc-smc") in str(ln.get_label())]
    assert smc and float(np.max(smc[0].get_xdata())) == pytest.approx(t_div)


def test_mass_figure_shows_estimate_error(tmp_path: Path) -> None:
    case_dir = tmp_path / "case2"
    cols = write_run(case_dir, 2, "asmc-arsmc", dt=0.02)
    figs = figures.make_figures(case_dir, 2, ["asmc-arsmc"])
    fig = figs["fig_mass_err.png"]
    assert "Fig. 11" in fig.get_suptitle()
    err_line = fig.axes[0].get_lines()[-1]
    np.testing.assert_allclose(err_line.get_ydata(), cols["m_hat"] - cols["m"], atol=1e-8)
    assert fig.axes[0].get_ylabel() == "m_hat - m [kg]"


def test_user_scenario_has_no_paper_figure_numbers(tmp_path: Path) -> None:
    case_dir = tmp_path / "mine"
    write_run(case_dir, 1, "asmc-arsmc", dt=0.05, duration=8.0)
    figs = figures.make_figures(case_dir, 0, ["asmc-arsmc"])
    assert figs
    for fig in figs.values():
        assert "Fig." not in fig.get_suptitle()
        assert "user scenario" in fig.get_suptitle()


def test_missing_error_columns_are_recomputed(tmp_path: Path) -> None:
    cols = synthetic_columns(1, "asmc-arsmc", duration=3.0, dt=0.05)
    path = tmp_path / "ts.csv"
    names = [c for c in ALL_COLUMNS if c not in ERROR_COLUMNS]
    np.savetxt(path, np.column_stack([cols[c] for c in names]), delimiter=",", header=",".join(names), comments="")
    ts = load_timeseries(path)
    assert "ex" not in ts and "e_psi_cmd" not in ts
    np.testing.assert_allclose(figures.error_column(ts, "ez"), cols["z"] - cols["z_d"], atol=1e-12)
    np.testing.assert_allclose(figures.error_column(ts, "e_psi_cmd"), cols["psi"] - cols["psi_d"], atol=1e-12)


@pytest.mark.parametrize("with_hash", [True, False])
def test_loader_reads_both_header_styles(tmp_path: Path, with_hash: bool) -> None:
    cols = synthetic_columns(2, "asmc-arsmc", duration=2.0, dt=0.1)
    path = tmp_path / "ts.csv"
    write_timeseries(path, cols, with_hash=with_hash)
    ts = load_timeseries(path, ["z", "m"])
    assert set(ts.columns) == {"t", "z", "m"}
    np.testing.assert_allclose(ts["z"], cols["z"])
    assert len(ts) == cols["t"].size


def test_no_timeseries_writes_nothing(tmp_path: Path) -> None:
    (tmp_path / "case1").mkdir()
    assert figures.plot_case(tmp_path / "case1", 1, ["asmc-arsmc"]) == []
    assert list((tmp_path / "case1").iterdir()) == []


@pytest.mark.slow
def test_real_short_flight(tmp_path: Path) -> None:
    quavctl = pytest.importorskip("quavctl")
    assert hasattr(quavctl, "simulate")
    import dataclasses

    from quav_harness.flight.runner import Flight, run_flight
    from quav_harness.scenario.files import builtin_scenario

    sc = builtin_scenario(2)
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, duration=2.0))
    case_dir = tmp_path / "case2"
    run_flight(Flight(sc, "asmc-arsmc", case_dir / "asmc-arsmc", "case2/asmc-arsmc", 2))
    paths = figures.plot_case(case_dir, 2, ["asmc-arsmc"])
    _assert_pngs(paths, case_dir)
    figs = figures.make_figures(case_dir, 2, ["asmc-arsmc"])
    line = figs["fig_pos_err.png"].axes[2].get_lines()[-1]
    ts = load_timeseries(case_dir / "asmc-arsmc" / "timeseries.csv", ["z", "z_d"])
    np.testing.assert_allclose(line.get_ydata(), ts["z"] - ts["z_d"], atol=1e-6)


def test_envelope_thins_a_long_line_but_keeps_its_extremes() -> None:
    from quav_harness.reproduce.figures import _envelope

    t = np.linspace(0.0, 30.0, 30_001)
    y = np.sin(3.0 * t) + 0.01 * np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)  # a chattering signal
    tt, yy = _envelope(t, y, bins=1500)
    k = -(-t.size // 1500)  # 21 samples per bin: 1,428 bins and a tail of 13
    assert 2 * (t.size // k) <= tt.size <= 2 * (t.size // k) + k + 2 < 3_000
    assert np.all(np.diff(tt) > 0) and tt[0] == t[0] and tt[-1] == t[-1]
    assert yy.max() == y.max() and yy.min() == y.min()
    for b in (0, 700, t.size // k - 1):  # every bin keeps its own min and max
        seg = y[b * k:(b + 1) * k]
        inside = yy[(tt >= t[b * k]) & (tt <= t[min((b + 1) * k, t.size) - 1])]
        assert inside.min() == seg.min() and inside.max() == seg.max()
    short = np.arange(100.0)
    assert _envelope(short, short)[0] is short
    bad = y.copy()
    bad[5] = np.nan
    assert _envelope(t, bad)[1] is bad
