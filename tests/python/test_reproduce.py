"""`quav-harness reproduce`: the paper's three cases, end to end.

The full reproduction runs once per session (a session-scoped fixture) and the
tests read its files. Every metric is recomputed here from timeseries.csv with
this file's own numpy code, not with quav_harness.flight.metrics.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import sys
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import quav_harness
import quav_harness.reproduce
from quav_harness import cli
try:
    import quavctl

    HAVE_EXT = hasattr(quavctl, "simulate")
except ImportError:  # pragma: no cover
    HAVE_EXT = False
pytestmark = [pytest.mark.slow, pytest.mark.skipif(not HAVE_EXT, reason="the quavctl extension is not built")]

FLIGHTS = [(1, "asmc-arsmc"), (2, "asmc-arsmc"), (3, "asmc-arsmc"), (3, "asmc-smc"), (3, "asmc-bsmc")]
# case 3 also flies the PID baseline (beyond the paper; its own tests: test_linear.py, test_pid_baseline.cpp)
N_RUNS = len(FLIGHTS) + 1
PSI_D = math.pi / 6


class Run:
    def __init__(self, out: Path, rc: int, stdout: str, stderr: str, wall: float, calls: dict[str, list[Any]]):
        self.out, self.rc, self.stdout, self.stderr, self.wall, self.calls = out, rc, stdout, stderr, wall, calls
        self._series: dict[tuple[int, str], dict[str, np.ndarray]] = {}

    def metrics(self, case: int, ctl: str) -> dict[str, Any]:
        return json.loads((self.out / f"case{case}" / ctl / "metrics.json").read_text())

    def series(self, case: int, ctl: str) -> dict[str, np.ndarray]:
        key = (case, ctl)
        if key not in self._series:
            self._series[key] = self._load(case, ctl)
        return self._series[key]

    def _load(self, case: int, ctl: str) -> dict[str, np.ndarray]:
        path = self.out / f"case{case}" / ctl / "timeseries.csv"
        with path.open() as fh:
            header = fh.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        assert data.shape[1] == len(header)
        return {name: data[:, i] for i, name in enumerate(header)}


def _reproduce(out: Path, *extra: str, fake_plots: bool = True) -> Run:
    calls: dict[str, list[Any]] = {"plot_case": [], "write_report": []}
    figures = types.ModuleType("quav_harness.reproduce.figures")
    report = types.ModuleType("quav_harness.reproduce.report")

    def plot_case(case_dir: Path, case: int, controllers: list[str], recorded: object = None) -> list[Path]:
        # the flights' files exist when the figures are made
        for c in controllers:
            assert (case_dir / c / "metrics.json").is_file()
        calls["plot_case"].append((case_dir, case, list(controllers)))
        return []

    def write_report(out_dir: Path, cases: list[int], variant: str, recorded: object = None) -> Path:
        calls["write_report"].append((out_dir, list(cases), variant))
        return out_dir / "report.md"

    figures.plot_case = plot_case  # type: ignore[attr-defined]
    report.write_report = write_report  # type: ignore[attr-defined]
    so, se = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        if fake_plots:
            mp.setitem(sys.modules, "quav_harness.reproduce.figures", figures)
            mp.setitem(sys.modules, "quav_harness.reproduce.report", report)
            mp.setattr(quav_harness.reproduce, "figures", figures, raising=False)
            mp.setattr(quav_harness.reproduce, "report", report, raising=False)
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
            rc = cli.main(["reproduce", "--case", "all", "--out", str(out), *extra])
        wall = time.perf_counter() - t0
    return Run(out, rc, so.getvalue(), se.getvalue(), wall, calls)


@pytest.fixture(scope="session")
def consistent(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return _reproduce(tmp_path_factory.mktemp("reproduce") / "results")


@pytest.fixture(scope="session")
def printed(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return _reproduce(tmp_path_factory.mktemp("printed") / "results", "--variant", "as-printed", "--no-figures")


def own_errors(s: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    def wrap(a: np.ndarray) -> np.ndarray:
        return np.arctan2(np.sin(a), np.cos(a))

    return {
        "x": s["x"] - s["x_d"], "y": s["y"] - s["y_d"], "z": s["z"] - s["z_d"],
        "phi": wrap(s["phi"] - s["phi_cmd"]), "theta": wrap(s["theta"] - s["theta_cmd"]),
        "psi": wrap(s["psi"] - s["psi_d"]),
    }


def own_max(t: np.ndarray, y: np.ndarray, lo: float, hi: float = np.inf) -> float:
    sel = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    return float(np.abs(y[sel]).max())


# ----------------------------------------------------------------- the run itself

def test_reproduce_exits_0_and_writes_every_flight(consistent: Run):
    assert consistent.rc == 0, consistent.stderr
    for case, ctl in FLIGHTS:
        d = consistent.out / f"case{case}" / ctl
        assert (d / "timeseries.csv").stat().st_size > 1_000_000
        assert (d / "metrics.json").is_file()
    assert sorted(p.name for p in (consistent.out / "case3").iterdir() if p.is_dir()) == sorted(
        ["asmc-arsmc", "asmc-bsmc", "asmc-smc", "pid"])
    assert [p.name for p in (consistent.out / "case1").iterdir() if p.is_dir()] == ["asmc-arsmc"]


def test_reproduce_shows_progress_and_total_wall_time(consistent: Run):
    lines = consistent.stdout.splitlines()
    for k in range(1, N_RUNS + 1):
        assert any(ln.startswith(f"[{k}/{N_RUNS}] ") for ln in lines), consistent.stdout
    assert any(ln.startswith("total wall time: ") and ln.endswith(" s") for ln in lines)
    labels = {f"case{c}/{ctl}" for c, ctl in FLIGHTS}
    assert labels <= {ln.split(" ")[1].rstrip(":") for ln in lines if ln.startswith("[")}


def test_reproduce_takes_seconds(consistent: Run):
    # ~2.5 s of C++ in total plus CSV writing; generous for a loaded 2-core CI machine
    assert consistent.wall < 60.0, consistent.wall
    total = [ln for ln in consistent.stdout.splitlines() if ln.startswith("total wall time: ")][0]
    assert float(total.split(":")[1].strip().rstrip(" s")) <= consistent.wall + 0.5


def test_reproduce_calls_the_figure_and_report_interfaces(consistent: Run):
    out = consistent.out
    assert consistent.calls["plot_case"] == [
        (out / "case1", 1, ["asmc-arsmc"]),
        (out / "case2", 2, ["asmc-arsmc"]),
        (out / "case3", 3, ["asmc-smc", "asmc-bsmc", "asmc-arsmc", "pid"]),
    ]
    assert consistent.calls["write_report"] == [(out, [1, 2, 3], "consistent")]


@pytest.mark.parametrize("case, ctl", FLIGHTS)
def test_timeseries_layout(consistent: Run, case: int, ctl: str):
    s = consistent.series(case, ctl)
    for name in ("t", "x", "y", "z", "vx", "phi", "theta", "psi", "p", "q", "r", "x_d", "y_d", "z_d", "psi_d",
                 "phi_cmd", "theta_cmd", "U1", "U2", "U3", "U4", "m", "m_hat", "dhat_x", "b0_phi",
                 "ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd"):
        assert name in s, name
    t = s["t"]
    assert t.size == 30001 and t[0] == 0.0 and t[-1] == pytest.approx(30.0)
    np.testing.assert_allclose(np.diff(t), 1e-3, atol=1e-9)
    e = own_errors(s)
    for col, key in (("ex", "x"), ("ey", "y"), ("ez", "z"), ("e_phi_cmd", "phi"), ("e_theta_cmd", "theta"),
                     ("e_psi_cmd", "psi")):
        np.testing.assert_allclose(s[col], e[key], atol=1e-7, err_msg=col)
    # default initial conditions: at rest at p_d(0), level, psi = 0; m_hat(0) = 2 kg
    for k in ("vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r"):
        assert s[k][0] == 0.0
    assert (s["x"][0], s["y"][0], s["z"][0]) == pytest.approx((s["x_d"][0], s["y_d"][0], s["z_d"][0]), abs=1e-12)
    assert s["m_hat"][0] == pytest.approx(2.0) and s["m"][0] == pytest.approx(2.0)
    np.testing.assert_allclose(s["psi_d"], PSI_D, atol=1e-9)


# ----------------------------------------------------------------- acceptance (2): the consistent variant flies

@pytest.mark.parametrize("case, ctl", FLIGHTS)
def test_consistent_variant_flies(consistent: Run, case: int, ctl: str):
    s = consistent.series(case, ctl)
    m = consistent.metrics(case, ctl)
    t = s["t"]
    e = own_errors(s)
    assert m["diverged"] is False and m["divergence_time_s"] is None
    for ax in ("x", "y", "z"):
        assert own_max(t, e[ax], 5.0) < 0.5, (ax, own_max(t, e[ax], 5.0))
    for ax in ("phi", "theta", "psi"):
        assert np.rad2deg(own_max(t, e[ax], 25.0, 30.0)) < 1.0, ax
    assert np.all(np.isfinite(s["U1"])) and m["fault_steps"] == 0


@pytest.mark.parametrize("case, ctl", FLIGHTS)
def test_metrics_agree_with_an_independent_computation(consistent: Run, case: int, ctl: str):
    s = consistent.series(case, ctl)
    m = consistent.metrics(case, ctl)
    t = s["t"]
    e = own_errors(s)
    tol: dict[str, Any] = {"rel": 1e-6, "abs": 1e-7}
    for ax in ("x", "y", "z"):
        assert m["max_abs_pos_err_after_5s_m"][ax] == pytest.approx(own_max(t, e[ax], 5.0), **tol)
        assert m["mean_abs_pos_err_m"][ax] == pytest.approx(np.mean(np.abs(e[ax])), **tol)
        assert m["mean_abs_pos_m"][ax] == pytest.approx(np.mean(np.abs(s[ax])), **tol)
        assert m["mean_abs_ref_pos_m"][ax] == pytest.approx(np.mean(np.abs(s[f"{ax}_d"])), **tol)
    for ax in ("phi", "theta", "psi"):
        assert m["max_abs_att_err_after_5s_deg"][ax] == pytest.approx(np.rad2deg(own_max(t, e[ax], 5.0)), **tol)
        assert m["max_abs_att_err_25_30s_deg"][ax] == pytest.approx(
            np.rad2deg(own_max(t, e[ax], 25.0, 30.0)), rel=1e-6, abs=1e-5)
    assert m["max_abs_mass_err_after_5s_kg"] == pytest.approx(own_max(t, s["m_hat"] - s["m"], 5.0), **tol)
    assert m["max_abs_z_err_m"]["10-13"] == pytest.approx(own_max(t, e["z"], 10.0, 13.0), **tol)
    assert m["max_abs_z_err_m"]["20-23"] == pytest.approx(own_max(t, e["z"], 20.0, 23.0), **tol)
    assert m["theta_max_rad"] == pytest.approx(s["theta"].max(), **tol)
    assert m["theta_min_rad"] == pytest.approx(s["theta"].min(), **tol)
    assert m["phi_max_rad"] == pytest.approx(s["phi"].max(), **tol)
    assert m["phi_min_rad"] == pytest.approx(s["phi"].min(), **tol)
    assert m["peak_abs_U1_N"] == pytest.approx(np.abs(s["U1"]).max(), **tol)
    for u in ("U2", "U3", "U4"):
        assert m[f"peak_abs_{u}_Nm"] == pytest.approx(np.abs(s[u]).max(), rel=1e-6, abs=1e-9)
    # yaw rise time: first sample at or above 90 % minus first at or above 10 % of psi_d (psi(0) = 0)
    i10 = int(np.argmax(s["psi"] >= 0.1 * PSI_D))
    i90 = int(np.argmax(s["psi"] >= 0.9 * PSI_D))
    assert s["psi"][i90] >= 0.9 * PSI_D
    assert m["psi_rise_time_s"] == pytest.approx(t[i90] - t[i10], abs=1.5e-3)


@pytest.mark.parametrize("case, ctl", FLIGHTS)
def test_metrics_record_the_settings(consistent: Run, case: int, ctl: str):
    m = consistent.metrics(case, ctl)
    assert (m["case"], m["controller"], m["scenario"]) == (case, ctl, f"case{case}")
    assert m["variant"] == "consistent" and m["printed_forms"] == []
    assert m["dt"] == 1e-4 and m["duration_s"] == 30.0 and m["complete"] is True
    assert m["wall_time_s"] > 0 and m["disturbance"] == {"kind": "sines", "scale": 1.0}
    assert isinstance(m["fault_steps"], int)


def test_case3_reference_means_are_the_table3_values(consistent: Run):
    # NOTES.md: Table 3 lists mean |x_d|, |y_d|, |z_d| of trajectory (54) over 0-30 s
    m = consistent.metrics(3, "asmc-arsmc")
    assert m["mean_abs_ref_pos_m"]["x"] == pytest.approx(0.3253, abs=1e-3)
    assert m["mean_abs_ref_pos_m"]["y"] == pytest.approx(0.3117, abs=1e-3)
    assert m["mean_abs_ref_pos_m"]["z"] == pytest.approx(7.5, abs=1e-3)


def test_case_mass_profiles_are_flown(consistent: Run):
    s1 = consistent.series(1, "asmc-arsmc")
    t = s1["t"]
    np.testing.assert_allclose(s1["m"], np.where(t < 5, 2, np.where(t < 25, 2 - 0.05 * (t - 5), 1)), atol=1e-9)
    s2 = consistent.series(2, "asmc-arsmc")
    np.testing.assert_allclose(s2["m"], np.where(t < 10, 2, np.where(t < 20, 1.5, 1)), atol=1e-9)
    s3 = consistent.series(3, "asmc-smc")
    np.testing.assert_allclose(s3["m"], np.where(t < 10, 2, np.where(t < 20, 1.5 - t / 40, 1)), atol=1e-9)


# ----------------------------------------------------------------- acceptance (3): as printed diverges

@pytest.mark.parametrize("case, ctl", FLIGHTS)
def test_as_printed_reports_divergence_with_its_time(printed: Run, case: int, ctl: str):
    assert printed.rc == 0, printed.stderr
    m = printed.metrics(case, ctl)
    s = printed.series(case, ctl)
    assert m["diverged"] is True and m["complete"] is False
    assert m["variant"] == "as-printed" and len(m["printed_forms"]) == 10
    td = m["divergence_time_s"]
    assert isinstance(td, float) and 0.0 < td < 5.0
    assert s["t"][-1] == pytest.approx(td, abs=1e-9)
    assert m["divergence_reason"]
    assert "diverged" in m["metrics_over"]
    # nothing after 5 s was recorded
    assert all(v is None for v in m["max_abs_pos_err_after_5s_m"].values())
    assert m["max_abs_att_err_25_30s_deg"] == {"phi": None, "theta": None, "psi": None}
    assert m["max_abs_mass_err_after_5s_kg"] is None
    # the console says so in one line with the time
    line = [ln for ln in printed.stdout.splitlines() if f"case{case}/{ctl}:" in ln]
    assert len(line) == 1 and "DIVERGED at t = " in line[0] and f"{td:.3f}" in line[0]


def test_as_printed_run_is_fast(printed: Run):
    assert printed.wall < 30.0
    # the five paper flights diverge as printed; the PID baseline has no printed form and flies
    assert f"{N_RUNS} in" in printed.stdout and "(5 diverged)" in printed.stdout
