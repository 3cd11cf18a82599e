"""The quav-harness command line: exit codes, one-line errors, run, dispatch, figure hooks."""

from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import quav_harness
import quav_harness.bounds
import quav_harness.reproduce
from quav_harness import cli
try:
    import quavctl

    HAVE_EXT = hasattr(quavctl, "simulate")
except ImportError:  # pragma: no cover
    HAVE_EXT = False
needs_ext = pytest.mark.skipif(not HAVE_EXT, reason="the quavctl extension is not built")


def command() -> list[str]:
    """The installed console script, or the module when the script is not on disk."""
    script = Path(sys.executable).parent / "quav-harness"
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "quav_harness.cli"]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command() + list(args), capture_output=True, text=True, timeout=300, cwd=cwd)


SMALL = """
name = "small"
controllers = ["asmc-arsmc", "asmc-smc"]
[sim]
dt = 1e-4
duration = 1.5
[mass]
preset = "constant"
value = 2.0
[trajectory.z]
offset = 1.0
"""


def test_help_lists_the_subcommands():
    r = run_cli("--help")
    assert r.returncode == 0
    for word in ("reproduce", "run", "bounds"):
        assert word in r.stdout
    r = run_cli("reproduce", "--help")
    assert r.returncode == 0 and "--variant" in r.stdout and "--dt" in r.stdout and "--case" in r.stdout


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["reproduce", "--case", "4"], "--case"),
        (["reproduce", "--variant", "printed"], "--variant"),
        (["reproduce", "--dt", "-1"], "--dt"),
        (["frobnicate"], "invalid choice"),
        ([], "required"),
    ],
)
def test_bad_command_lines_exit_2_with_one_line(args, fragment):
    r = run_cli(*args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) >= 1 and fragment in r.stderr
    assert "Traceback" not in r.stderr


BAD_FILES = [
    ("syntax", "[sim\ndt = 1e-4\n", "TOML syntax error"),
    ("unknown", "[controller.arsmc.phi]\nalph = 1.5\n",
     "unknown key 'controller.arsmc.phi.alph' in [controller.arsmc.phi]; allowed keys: lam, alpha,"),
    ("unknown_top", "speed = 3\n", "allowed keys: name, description, case, controllers"),
    ("type", "[sim]\nduration = \"long\"\n", "sim.duration = 'long' has the wrong type"),
    ("bool", "[controller]\ntd_on_yaw = \"yes\"\n", "controller.td_on_yaw"),
    ("choice", "[disturbance]\nkind = \"storm\"\n", "disturbance.kind = 'storm' is not allowed: choose one of"),
]
BAD_RANGES = [
    ("alpha", "[controller.arsmc.phi]\nalpha = 2.5\n",
     "controller.arsmc.phi.alpha = 2.5 is outside the allowed range (1, 2)"),
    ("dt", "[sim]\ndt = 0.5\n", "sim.dt = 0.5 is outside the allowed range (0, 0.01]"),
    ("mass", "[vehicle]\nmass = -2\n", "vehicle.mass = -2 is outside the allowed range (0, inf)"),
    ("nu", "[controller.arsmc.theta]\nnu = 1.2\n", "controller.arsmc.theta.nu = 1.2 is outside the allowed range (0, 1)"),
]


def _check_one_line_error(r: subprocess.CompletedProcess[str], path: Path, fragment: str) -> None:
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert fragment in lines[0]
    assert str(path) in lines[0]
    assert lines[0].startswith("quav-harness: error:")


@pytest.mark.parametrize("name, text, fragment", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_malformed_scenario_exits_2_with_one_line(tmp_path, name, text, fragment):
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    r = run_cli("run", str(p), "--out", str(tmp_path / "out"), "--no-figures")
    _check_one_line_error(r, p, fragment)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("timeseries.csv"))


@needs_ext
@pytest.mark.parametrize("name, text, fragment", BAD_RANGES, ids=[b[0] for b in BAD_RANGES])
def test_out_of_range_scenario_exits_2_naming_field_and_range(tmp_path, name, text, fragment):
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    r = run_cli("run", str(p), "--out", str(tmp_path / "out"), "--no-figures")
    _check_one_line_error(r, p, fragment)


def test_missing_scenario_file_exits_2(tmp_path):
    p = tmp_path / "nowhere.toml"
    r = run_cli("run", str(p), "--no-figures")
    _check_one_line_error(r, p, "cannot read scenario file")


@needs_ext
def test_run_writes_the_layout_and_calls_plot_case(tmp_path, monkeypatch, capsys):
    calls: list[tuple[Path, int, list[str]]] = []
    fake = types.ModuleType("quav_harness.reproduce.figures")

    def plot_case(case_dir: Path, case: int, controllers: list[str], recorded: object = None) -> list[Path]:
        calls.append((case_dir, case, controllers))
        return [case_dir / "fake.png"]

    fake.plot_case = plot_case  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "quav_harness.reproduce.figures", fake)
    monkeypatch.setattr(quav_harness.reproduce, "figures", fake, raising=False)
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    rc = cli.main(["run", str(p), "--out", str(tmp_path / "res")])
    out = capsys.readouterr().out
    assert rc == 0
    folder = tmp_path / "res" / "small"
    for ctl in ("asmc-arsmc", "asmc-smc"):
        ts = folder / ctl / "timeseries.csv"
        header = ts.read_text().splitlines()[0].split(",")
        assert header[:4] == ["t", "x", "y", "z"] and header[-6:] == ["ex", "ey", "ez", "e_phi_cmd",
                                                                     "e_theta_cmd", "e_psi_cmd"]
        data = np.loadtxt(ts, delimiter=",", skiprows=1)
        assert data.shape == (1501, len(header))
        np.testing.assert_allclose(np.diff(data[:, 0]), 1e-3, atol=1e-9)
        m = json.loads((folder / ctl / "metrics.json").read_text())
        assert m["controller"] == ctl and m["scenario"] == "small" and m["case"] == 0
        assert m["diverged"] is False and m["duration_s"] == 1.5
        # needs data after 25 s: null for a 1.5 s flight
        assert m["max_abs_att_err_25_30s_deg"] == {"phi": None, "theta": None, "psi": None}
    assert json.loads((folder / "scenario.json").read_text())["name"] == "small"
    assert calls == [(folder, 0, ["asmc-arsmc", "asmc-smc"])]
    assert "[2/2]" in out and "total wall time" in out


@needs_ext
def test_run_reports_a_missing_figures_module_clearly(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "quav_harness.reproduce.figures", None)  # import raises ImportError
    monkeypatch.delattr(quav_harness.reproduce, "figures", raising=False)
    p = tmp_path / "small.toml"
    p.write_text(SMALL.replace('controllers = ["asmc-arsmc", "asmc-smc"]', 'controllers = ["asmc-bsmc"]'))
    rc = cli.main(["run", str(p), "--out", str(tmp_path / "res"), "-q"])
    cap = capsys.readouterr()
    assert rc == 0  # the flights are the result; the missing module is a warning
    assert "warning: figures skipped: quav_harness.reproduce.figures is not available" in cap.err
    assert (tmp_path / "res" / "small" / "asmc-bsmc" / "metrics.json").is_file()


@needs_ext
def test_overrides_reach_the_flight(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL.replace('controllers = ["asmc-arsmc", "asmc-smc"]', 'controllers = ["asmc-arsmc"]'))
    rc = cli.main(["run", str(p), "--out", str(tmp_path / "res"), "--dt", "5e-4", "--disturbance", "none",
                   "--variant", "consistent", "--no-figures", "-q"])
    assert rc == 0
    m = json.loads((tmp_path / "res" / "small" / "asmc-arsmc" / "metrics.json").read_text())
    assert m["dt"] == 5e-4 and m["disturbance"] == {"kind": "none", "scale": 1.0}
    assert m["variant"] == "consistent" and m["printed_forms"] == []


def test_dt_override_must_divide_the_recording_interval(tmp_path, capsys):
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    rc = cli.main(["run", str(p), "--dt", "3e-4", "--no-figures", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "--dt = 0.0003" in err and "whole multiple" in err and len(err.splitlines()) == 1


def test_bounds_dispatches_to_bounds_cli_main(monkeypatch):
    seen: list[list[str]] = []
    fake = types.ModuleType("quav_harness.bounds.command")

    def cli_main(argv: list[str]) -> int:
        seen.append(list(argv))
        return 7

    fake.cli_main = cli_main  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "quav_harness.bounds.command", fake)
    monkeypatch.setattr(quav_harness.bounds, "command", fake, raising=False)
    assert cli.main(["bounds", "--case", "1", "--help"]) == 7
    assert seen == [["--case", "1", "--help"]]


@needs_ext
def test_one_data_path_nothing_reads_the_timeseries_back(tmp_path, monkeypatch):
    """The figures of a run take the flights from memory: timeseries.csv is written, never read."""
    from quav_harness.reproduce import series

    def no_read(*a: object, **k: object) -> None:
        raise AssertionError("timeseries.csv read back in the run that wrote it")

    monkeypatch.setattr(series, "load_timeseries", no_read)
    monkeypatch.setattr(np, "loadtxt", no_read)
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    assert cli.main(["run", str(p), "--out", str(tmp_path / "res"), "-q"]) == 0
    folder = tmp_path / "res" / "small"
    assert (folder / "asmc-arsmc" / "timeseries.csv").stat().st_size > 0
    assert (folder / "fig_pos_err.png").stat().st_size > 0
