"""The quav-harness command line: subparsers, exit codes, one-line errors, --jobs/--out/--quiet, Ctrl-C, run."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path
from typing import Any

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


# ------------------------------------------------------------------ one parser, the same options everywhere

def test_every_command_is_a_real_subparser_with_its_function() -> None:
    parser = cli.build_parser()
    for name, (module, _setup, run, _help) in cli.COMMANDS.items():
        extra = {"run": ["x.toml"], "design": ["paper-quad"]}.get(name, [])
        args = parser.parse_args([name, *extra])
        assert args.command == name and args.func is getattr(importlib.import_module(module), run)
    args = parser.parse_args(["-q", "robustness", "--samples", "4"])
    assert args.quiet_all and args.samples == 4 and args.func.__module__ == "quav_harness.studies.robustness.command"


def test_only_the_named_command_is_imported() -> None:
    code = ("import sys; from quav_harness import cli; cli.build_parser(['reproduce']); "
            "print(sorted(m for m in ('quav_harness.bounds.command', 'quav_harness.tune.study', 'quav_harness.tune.command', "
            "'scipy.integrate', "
            "'quav_harness.studies.linear', 'control') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stderr


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_help_lists_the_exit_codes(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main([name, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    table = text[text.index("exit status:"):]
    codes = [ln.split()[0] for ln in table.splitlines()[1:] if ln.startswith("  ") and not ln.startswith("   ")]
    assert codes == ["0", "1", "2", "130"], table
    assert "pip install" in table and "bad input" in table
    for opt in ("--quiet",):
        assert opt in text


COMMON = {name: {"run": ["x.toml"], "design": ["paper-quad"]}.get(name, []) for name in cli.COMMANDS}


@pytest.mark.parametrize("name", [n for n in cli.COMMANDS if n not in ("linear", "margins")])  # print-only commands
def test_out_jobs_and_quiet_mean_the_same_everywhere(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    args = cli.build_parser([name]).parse_args([name, *COMMON[name]])
    assert args.jobs is None and args.quiet is False
    assert str(args.out).startswith("results")
    with pytest.raises(SystemExit) as exc:
        cli.main([name, *COMMON[name], "--jobs", "0"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.splitlines() == [
        f"quav-harness {name}: error: argument --jobs/-j: 0 is outside the allowed range [1, inf)"]
    with pytest.raises(SystemExit):
        cli.main([name, "--help"])
    helptext = " ".join(capsys.readouterr().out.split())
    assert "at once (default: the cpu count; never more than there are" in helptext


def test_resolve_jobs() -> None:
    from quav_harness.common.cli_args import resolve_jobs

    cpus = os.cpu_count() or 1
    assert resolve_jobs(None, 1000) == cpus and resolve_jobs(None, 1) == 1
    assert resolve_jobs(8, 3) == 3 and resolve_jobs(3, 8) == 3 and resolve_jobs(2, 0) == 1


def test_version_is_the_package_metadata() -> None:
    from importlib.metadata import version

    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"quav-harness {version('quavctl')}"
    assert quav_harness.__version__ == version("quavctl")


@pytest.mark.slow  # 16 flights and robustness.png: ~8 s (the parse alone is in the test above)
@needs_ext
def test_global_quiet_before_the_command(tmp_path: Path) -> None:
    """The acceptance command as typed: ``quav-harness -q robustness --samples 4`` (writes ./results)."""
    r = run_cli("-q", "robustness", "--samples", "4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == [
        f"robustness: 16 flights in {r.stdout.split(' in ')[1].split(' s ')[0]} s wall time; results in "
        "results/robustness"]
    assert r.stderr == ""
    for name in ("flights.csv", "summary.md", "study.json", "robustness.png"):
        assert (tmp_path / "results" / "robustness" / name).is_file()


# ------------------------------------------------------------------ a missing optional dependency: exit 1

@needs_ext
def test_missing_optuna_exits_1_with_the_install_command(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "optuna", None)
    assert cli.main(["tune", "case1", "--trials", "1", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "pip install 'quavctl[tune]'" in err
    assert not (tmp_path / "study.db").exists()


@needs_ext
def test_missing_dask_exits_1_with_the_install_command(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    rc = cli.main(["robustness", "--samples", "1", "--scheduler", "local", "--out", str(tmp_path), "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and err.splitlines() == [
        "quav-harness: error: --scheduler needs Dask (dask[distributed]): pip install 'quavctl[dask]'"]


@needs_ext
def test_missing_rotorpy_exits_1_with_the_install_command(monkeypatch, capsys, tmp_path) -> None:
    from quav_harness.flight import rotorpy_plant

    monkeypatch.setattr(rotorpy_plant, "available", lambda: False)
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    assert cli.main(["run", str(p), "--plant", "rotorpy", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "pip install 'quavctl[rotorpy]'" in err


@needs_ext
def test_tune_writes_under_results_by_default(monkeypatch, tmp_path) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.main(["tune", "case1", "--evaluate", "--duration", "2", "--dt", "5e-4", "-q"]) == 0
    assert (tmp_path / "results" / "tuning" / "evaluation.md").is_file()


# ------------------------------------------------------------------ Ctrl-C: write what there is, exit 130

def _interrupt_after(cmd: list[str], cwd: Path, wait_for: str, extra_s: float) -> tuple[int, str, str]:
    """Start the console script, wait for a line starting with ``wait_for``, then SIGINT after ``extra_s``."""
    p = subprocess.Popen(command() + cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         # a shell's background job ignores SIGINT: give the child the default back
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout is not None
    first = p.stdout.readline()
    assert first.startswith(wait_for), first
    time.sleep(extra_s)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert time.perf_counter() - t0 < 20  # no waiting for the rest of the study
    return p.returncode, first + out, err


@needs_ext
def test_ctrl_c_in_robustness_writes_the_finished_flights(tmp_path: Path) -> None:
    rc, out, err = _interrupt_after(["robustness", "--samples", "200", "--chunk", "1", "--jobs", "2",
                                     "--no-figures", "--out", "o"], tmp_path, "robustness: 200 samples", 2.0)
    assert rc == 130, err
    assert "robustness: interrupted after" in err and "marked as interrupted" in err
    d = tmp_path / "o" / "robustness"
    doc = json.loads((d / "study.json").read_text())
    assert doc["interrupted"] is True and doc["flights_planned"] == 800 and 0 < doc["flights_done"] < 800
    rows = (d / "flights.csv").read_text().splitlines()
    assert len(rows) == 1 + doc["flights_done"]
    assert (d / "summary.md").read_text().startswith(f"**Interrupted** (Ctrl-C) after {doc['flights_done']} of 800")


@needs_ext
def test_ctrl_c_in_robustness_keeps_the_records_in_order(monkeypatch, tmp_path, capsys) -> None:
    from quav_harness.studies import robustness
    from quav_harness.studies.robustness import flights

    real = flights.fly_chunk

    def fly_chunk(chunk: Any) -> Any:
        if any(k == 2 for k, _ in chunk[1]):
            raise KeyboardInterrupt
        return real(chunk)

    monkeypatch.setattr(flights, "fly_chunk", fly_chunk)  # run_study looks it up there
    rc = cli.main(["robustness", "--samples", "5", "--duration", "6", "--jobs", "1", "--no-figures",
                   "--out", str(tmp_path), "-q"])
    assert rc == 130
    flights = (tmp_path / "robustness" / "flights.csv").read_text().splitlines()[1:]
    n = len(robustness.CONTROLLERS)
    assert [int(r.split(",")[0]) for r in flights] == [0] * n + [1] * n
    assert "interrupted after 8 of 20 flights" in capsys.readouterr().err


@needs_ext
def test_ctrl_c_while_robustness_starts_writes_the_empty_study(monkeypatch, tmp_path, capsys) -> None:
    from quav_harness.studies.robustness import command

    def open_executor(*_args: Any, **_kw: Any) -> Any:
        raise KeyboardInterrupt  # before run_study's own handler: the executor is still starting

    monkeypatch.setattr(command, "open_executor", open_executor)  # the command opens the executor
    rc = cli.main(["robustness", "--samples", "3", "--duration", "6", "--no-figures", "--out", str(tmp_path), "-q"])
    assert rc == 130
    d = tmp_path / "robustness"
    doc = json.loads((d / "study.json").read_text())
    assert doc["interrupted"] is True and doc["flights_done"] == 0
    assert (d / "summary.md").read_text().startswith("**Interrupted** (Ctrl-C) after 0 of 12")
    assert "interrupted after 0 of 12 flights" in capsys.readouterr().err


@needs_ext
def test_ctrl_c_in_longflight_writes_the_finished_flight(monkeypatch, tmp_path, capsys) -> None:
    from quav_harness.studies import longflight

    real = longflight._fly

    def fly(settings: Any, variant: str) -> Any:
        if variant == "bounded":
            raise KeyboardInterrupt
        return real(settings, variant)

    monkeypatch.setattr(longflight, "_fly", fly)
    rc = cli.main(["longflight", "--hours", "0.005", "--jobs", "1", "--out", str(tmp_path), "-q"])
    assert rc == 130
    d = tmp_path / "longflight"
    assert (d / "estimates_paper.csv").is_file() and not (d / "estimates_bounded.csv").exists()
    doc = json.loads((d / "summary.json").read_text())
    assert doc["interrupted"] is True and list(doc["variants"]) == ["paper"]
    assert (d / "summary.md").read_text().startswith("**Interrupted** (Ctrl-C) with 1 of 2 flights finished (paper)")
    assert (d / "longflight.png").is_file()
    assert "longflight: interrupted after" in capsys.readouterr().err


@needs_ext
def test_ctrl_c_in_longflight_does_not_wait_for_the_flights_in_the_air(tmp_path: Path) -> None:
    rc, out, err = _interrupt_after(["longflight", "--hours", "1", "--out", "o"], tmp_path, "longflight: 1 h", 1.0)
    assert rc == 130, err
    doc = json.loads((tmp_path / "o" / "longflight" / "summary.json").read_text())
    assert doc["interrupted"] is True and doc["variants"] == {}


@needs_ext
def test_one_data_path_nothing_reads_the_timeseries_back(tmp_path, monkeypatch):
    """The figures of a run take the flights from memory: timeseries.csv is written, never read."""
    from quav_harness.flight import series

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


@pytest.mark.parametrize("name", [n for n in cli.COMMANDS if n != "margins"])
def test_out_naming_a_file_is_bad_input_before_any_work(name: str, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    # GIVEN --out naming an existing file (or a path under one) WHEN any command starts THEN one
    # line naming the argument, exit 2, and nothing flown (it used to crash after the work)
    f = tmp_path / "a-file"
    f.write_text("x")
    for out in (f, f / "sub"):
        with pytest.raises(SystemExit) as exc:
            cli.main([name, *COMMON[name], "--out", str(out)])
        err = capsys.readouterr().err.strip().splitlines()
        assert exc.value.code == 2 and len(err) == 1 and "argument --out" in err[0] and "not a folder" in err[0], err


def test_bounds_json_is_pure_json_on_stdout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(["bounds", "--json", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    json.loads(captured.out)  # the status line went to stderr
    assert rc in (0, 1) and "bounds: results in" in captured.err
